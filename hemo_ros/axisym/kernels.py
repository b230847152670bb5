"""Compiled time step of the axisymmetric model: assembly, sparse LU and modified Newton.

One call of :func:`newton_step` runs the whole (modified) Newton iteration of a step of
:class:`hemo_ros.axisym.solver.AxisymmetricVessel`: the residual (momentum over the
9-node elements, section mass over the 3-node line elements, tube law at the z-nodes,
Dirichlet, inlet and Windkessel rows), the tangent in CSC order of the fixed pattern, its
numeric refactorisation in a fixed order and the solves (``hemo_ros.oned.kernels.lu_*``).
The equations are those of ``AxisymmetricVessel._residual_jacobian``, the numpy reference
kept as the test oracle (``test/axisym/test_kernels_axisym.py``).

Arguments are grouped in tuples built once by
:class:`hemo_ros.axisym.stepper.AxisymStepper`:

* ``fe``: 9-node element data (t, tz, 2/h_eta, 2/h_z, eta and weights at the quadrature
  points, phi, dphi/dxi, dphi/dzeta, psi, dpsi, element mass matrices rho phi phi eta),
  the viscosity table (rows ln gd, mu, d mu / d ln gd; empty: Newtonian), the Newtonian
  viscosity, the density and the element matrices of the (linear) pressure term,
  -int dw/dz p eta;
* ``line``: line elements along z (tz1, 2/h, weights, psi1, dpsi1) and the section weights;
* ``lay``: integer layout (n_eta, n_zn, iP, iR, iC, has Windkessel, flow inlet) and index
  arrays (inlet section, outlet section, Dirichlet rows, inlet Dirichlet rows);
* ``bnd``: per-step boundary values (theta, dt, p_in, p_out, R_ref0, R1, C, R2, p_ven) and
  the inlet nodal velocities g;
* ``wall``: tube-law form, A_ref, Gent J_m and the step's (p0, k) (``kernels.wall_pressure``);
* ``pat``: CSC slot and Dirichlet mask (0 or 1) of every tangent triplet, block offsets.

Compiled on first use and cached like the JIT of :mod:`hemo_ros.oned.kernels`
(:mod:`hemo_ros.numerics.jit`; ``__pycache__`` or numba's user cache).
"""
from __future__ import annotations

import numpy as np

from hemo_ros.numerics.jit import njit
from hemo_ros.oned.kernels import (
    NOT_CONVERGED,
    NOT_FINITE,
    OK,
    PIVOT_LOST,
    lu_numeric_tol,
    lu_solve,
    max_abs,
    viscosity_table,
    wall_pressure,
)

WALL_DOMAIN = 5        # a tube law evaluated outside its domain (Gent limit)
# smallest |pivot| / column maximum kept by the fixed-order refactorisation: 0, only a zero
# (or NaN) pivot re-pivots. A near-rigid wall leaves a pressure mode controlled only by its
# compliance, with pivots at round-off level (4e-16 .. 1e-13 of their column in the rigid
# tests of test_axisym*.py) whatever the order, so any positive bound would re-pivot
# forever; a poor pivot shows as a stalled iteration, whose damped fallback re-pivots
PIVOT_TOL = 0.0
TWO_PI = 2.0 * np.pi
# reassociation lets the quadrature sums vectorise; no finite-math assumptions (NaN checks).
# All kernels use numpy's error model: a division by zero gives inf / NaN, as in the numpy
# reference, caught by the finiteness test of the update, and divisions need no branch
FAST = {'reassoc', 'contract'}


@njit(cache=True, error_model='numpy')
def _viscosity(gd, tab, mu0):
    """Mu [Pa s] and d mu / d gd [Pa s^2]: the table, or ``mu0`` if it is empty."""
    if tab.shape[1] == 0:
        return mu0, 0.0
    return viscosity_table(gd, tab)


@njit(cache=True, error_model='numpy')
def _section_flux(x, n_eta, n_zn, sw, Ub):
    """Ub_b = sum_a m_a u_(b, a) at every z-node into ``Ub``."""
    for b in range(n_zn):
        s = 0.0
        for a in range(n_eta):
            s += sw[a] * x[b * n_eta + a]
        Ub[b] = s


@njit(cache=True, error_model='numpy')
def _line_point(v0, v1, v2, psi1, dpsi1, q, g):
    """Value and z-derivative of a quadratic line field at point ``q``."""
    return (v0 * psi1[0, q] + v1 * psi1[1, q] + v2 * psi1[2, q],
            (v0 * dpsi1[0, q] + v1 * dpsi1[1, q] + v2 * dpsi1[2, q]) * g)


@njit(cache=True, fastmath=FAST, error_model='numpy')
def spatial(x, fe, line, lay, bnd, S, Ub):
    """Spatial operator S(x) over all evolution rows into ``S`` (``_spatial``)."""
    t, tz, ge, gz, eta, W, phi, dxi, dze, psi, dpsi = fe[:11]
    tab, mu0, rho, G = fe[12], fe[13], fe[14], fe[15]
    tz1, g1, dz1, psi1, dpsi1, sw = line
    n_eta, n_zn, iP, iR, iC, wk, _ = lay[0]
    in_nodes, out_nodes = lay[1], lay[2]
    p_in, p_out, R1, R2, pven = bnd[0][2], bnd[0][3], bnd[0][5], bnd[0][7], bnd[0][8]
    S[:] = 0.0
    ne, nq = W.shape
    newtonian = tab.shape[1] == 0
    uq, ueq, uzq = np.empty(nq), np.empty(nq), np.empty(nq)
    f0, f1 = np.empty(nq), np.empty(nq)
    muq = np.full(nq, mu0)
    for e in range(ne):
        for q in range(nq):
            uq[q] = ueq[q] = uzq[q] = 0.0
        for i in range(9):
            ui = x[t[e, i]]
            for q in range(nq):
                uq[q] += ui * phi[i, q]
                ueq[q] += ui * dxi[i, q]
                uzq[q] += ui * dze[i, q]
        r0, r1, r2 = x[iR + tz[e, 0]], x[iR + tz[e, 1]], x[iR + tz[e, 2]]
        p0, p1, p2 = x[iP + tz[e, 0]], x[iP + tz[e, 1]], x[iP + tz[e, 2]]
        gee, gze = ge[e], gz[e]
        if not newtonian:
            for q in range(nq):
                Rq = r0 * psi[0, q] + r1 * psi[1, q] + r2 * psi[2, q]
                muq[q] = viscosity_table(abs(ueq[q] * gee) / Rq, tab)[0]
        for q in range(nq):       # no call inside: vectorised
            ue, uz = ueq[q] * gee, uzq[q] * gze
            Rq = r0 * psi[0, q] + r1 * psi[1, q] + r2 * psi[2, q]
            Rz = (r0 * dpsi[0, q] + r1 * dpsi[1, q] + r2 * dpsi[2, q]) * gze
            et, w = eta[e, q], W[e, q]
            rinv = 1.0 / Rq
            adv = uz - et * Rz * rinv * ue
            f0[q] = w * rho * uq[q] * adv * et
            f1[q] = gee * (w * muq[q] * et * ue * rinv * rinv)
        for i in range(9):
            acc = G[e, i, 0] * p0 + G[e, i, 1] * p1 + G[e, i, 2] * p2   # pressure: linear
            for q in range(nq):
                acc += f0[q] * phi[i, q] + f1[q] * dxi[i, q]
            S[t[e, i]] += acc
    _section_flux(x, n_eta, n_zn, sw, Ub)
    for e in range(tz1.shape[0]):
        b0, b1, b2 = tz1[e, 0], tz1[e, 1], tz1[e, 2]
        for q in range(dz1.shape[1]):
            Rq, Rz = _line_point(x[iR + b0], x[iR + b1], x[iR + b2], psi1, dpsi1, q, g1[e])
            Uq, Uz = _line_point(Ub[b0], Ub[b1], Ub[b2], psi1, dpsi1, q, g1[e])
            f = dz1[e, q] * (TWO_PI * (2.0 * Rq * Rz * Uq + Rq ** 2 * Uz))
            for i in range(3):
                S[iP + tz1[e, i]] += f * psi1[i, q]
    qL = TWO_PI * x[iR + n_zn - 1] ** 2 * Ub[n_zn - 1]
    if wk:
        p_out = x[iC] + R1 * qL
    for a in range(n_eta):
        S[out_nodes[a]] += sw[a] * p_out
        S[in_nodes[a]] -= sw[a] * p_in
    if wk:
        S[iC] = -(qL - (x[iC] - pven) / R2)


@njit(cache=True, error_model='numpy')
def _wall(x, iR, n_zn, wall, pw, dpdA):
    """Tube-law pressure and dp/dA at the radii of ``x``; False outside the law's domain."""
    A = np.empty(n_zn)
    for b in range(n_zn):
        A[b] = np.pi * x[iR + b] ** 2
    return wall_pressure(A, wall[0], wall[1], wall[3], wall[4], wall[2], pw, dpdA)


@njit(cache=True, fastmath=FAST, error_model='numpy')
def residual(x, x_old, S_old, fe, line, lay, bnd, wall, F, S, pw, dpdA, Ub):
    """Residual F(x) of the step from ``x_old`` into ``F`` (``_residual_jacobian``).

    S(x) goes to ``S``, the wall's p and dp/dA to ``pw``, ``dpdA``. Returns False outside
    a tube law's domain.
    """
    t, Me = fe[0], fe[11]
    tz1, dz1, psi1 = line[0], line[2], line[3]
    _, n_zn, iP, iR, iC, wk, flow_inlet = lay[0]
    dirichlet, inlet_dir = lay[3], lay[4]
    th, dt, R_ref0, C, R2 = bnd[0][0], bnd[0][1], bnd[0][4], bnd[0][6], bnd[0][7]
    g = bnd[1]
    spatial(x, fe, line, lay, bnd, S, Ub)
    for i in range(x.size):
        F[i] = th * S[i] + (1.0 - th) * S_old[i]
    dU = np.empty(9)
    for e in range(t.shape[0]):
        for j in range(9):
            dU[j] = x[t[e, j]] - x_old[t[e, j]]
        for i in range(9):
            acc = 0.0
            for j in range(9):
                acc += Me[e, i, j] * dU[j]
            F[t[e, i]] += acc / dt
    for e in range(tz1.shape[0]):
        for q in range(dz1.shape[1]):
            Rn = Ro = 0.0
            for i in range(3):
                Rn += x[iR + tz1[e, i]] * psi1[i, q]
                Ro += x_old[iR + tz1[e, i]] * psi1[i, q]
            f = dz1[e, q] * (np.pi * (Rn ** 2 - Ro ** 2) / dt)
            for i in range(3):
                F[iP + tz1[e, i]] += f * psi1[i, q]
    ok = _wall(x, iR, n_zn, wall, pw, dpdA)
    for b in range(n_zn):
        F[iR + b] = (x[iP + b] - pw[b]) * (1.0 / (dpdA[b] * TWO_PI * x[iR + b]))
    for d in dirichlet:
        F[d] = x[d]
    if flow_inlet:
        f = (R_ref0 / x[iR]) ** 2
        for a in range(inlet_dir.size):
            F[inlet_dir[a]] -= f * g[a]
    if wk:
        F[iC] = R2 * (F[iC] + C * (x[iC] - x_old[iC]) / dt)
    return ok


@njit(cache=True, fastmath=FAST, error_model='numpy')
def tangent(x, fe, line, lay, bnd, dpdA, pat, Ub, data):
    """Tangent of ``residual`` at ``x`` in CSC order of the fixed pattern into ``data``.

    ``dpdA`` is the wall's dp/dA at ``x`` (from ``residual``); the blocks and their order
    are those of ``AxisymmetricVessel._build_pattern``.
    """
    t, tz, ge, gz, eta, W, phi, dxi, dze, psi, dpsi, Me = fe[:12]
    tab, mu0, rho, G = fe[12], fe[13], fe[14], fe[15]
    tz1, g1, dz1, psi1, dpsi1, sw = line
    n_eta, n_zn, iP, iR, iC, wk, flow_inlet = lay[0]
    inlet_dir = lay[4]
    th, dt, R_ref0, R1, C, R2 = bnd[0][0], bnd[0][1], bnd[0][4], bnd[0][5], bnd[0][6], \
        bnd[0][7]
    g = bnd[1]
    slot, mult, off = pat[0], pat[1], pat[2]
    data[:] = 0.0
    ne, nq = W.shape
    Ue = np.empty(9)
    Juu = np.empty((9, 9))
    JuR = np.empty((9, 3))
    va = np.empty(9)
    vb = np.empty(9)
    for e in range(ne):
        for i in range(9):
            Ue[i] = x[t[e, i]]
        Juu[:] = 0.0
        JuR[:] = 0.0
        r0, r1, r2 = x[iR + tz[e, 0]], x[iR + tz[e, 1]], x[iR + tz[e, 2]]
        gee, gze = ge[e], gz[e]
        for q in range(nq):
            u = ue = uz = 0.0
            for i in range(9):
                u += Ue[i] * phi[i, q]
                ue += Ue[i] * dxi[i, q]
                uz += Ue[i] * dze[i, q]
            ue *= gee
            uz *= gze
            Rq = r0 * psi[0, q] + r1 * psi[1, q] + r2 * psi[2, q]
            Rz = (r0 * dpsi[0, q] + r1 * dpsi[1, q] + r2 * dpsi[2, q]) * gze
            et, w = eta[e, q], W[e, q]
            gd = abs(ue) / Rq
            mu, dmu = _viscosity(gd, tab, mu0)
            s = et * Rz / Rq
            adv = uz - s * ue
            c0 = w * rho * et
            # Juu[i, j] = phi_i (a phi_j + bz dzeta_j + be dxi_j) + dxi_i cv dxi_j
            a_, bz, be = adv * c0, gze * c0 * u, -gee * c0 * u * s
            cv = gee ** 2 * (w * et * (mu + dmu * gd) / Rq ** 2)
            for j in range(9):
                va[j] = a_ * phi[j, q] + bz * dze[j, q] + be * dxi[j, q]
                vb[j] = cv * dxi[j, q]
            for i in range(9):
                pi_, di = phi[i, q], dxi[i, q]
                for j in range(9):
                    Juu[i, j] += pi_ * va[j] + di * vb[j]
            cR = -c0 * u * ue * et
            kd, kq = gze * cR / Rq, -cR * Rz / Rq ** 2
            ke = gee * (-w * et * ue * (dmu * gd + 2.0 * mu) / Rq ** 3)
            for m in range(3):
                pm, dm = psi[m, q], dpsi[m, q]
                for i in range(9):
                    JuR[i, m] += phi[i, q] * (kd * dm + kq * pm) + dxi[i, q] * ke * pm
        for i in range(9):
            for j in range(9):
                k = off[0] + 81 * e + 9 * i + j
                data[slot[k]] += (Me[e, i, j] / dt + th * Juu[i, j]) * mult[k]
            for m in range(3):
                k = off[1] + 27 * e + 3 * i + m
                data[slot[k]] += (th * JuR[i, m]) * mult[k]
                k = off[2] + 27 * e + 3 * i + m
                data[slot[k]] += (th * G[e, i, m]) * mult[k]
    # section mass: d/dR (area rate + flux) and d/du (flux through the section weights)
    _section_flux(x, n_eta, n_zn, sw, Ub)
    nu = 3 * n_eta
    JR = np.empty((3, 3))
    JU = np.empty((3, 3))
    for e in range(tz1.shape[0]):
        b0, b1, b2 = tz1[e, 0], tz1[e, 1], tz1[e, 2]
        JR[:] = 0.0
        JU[:] = 0.0
        ge1 = g1[e]
        for q in range(dz1.shape[1]):
            Rq, Rz = _line_point(x[iR + b0], x[iR + b1], x[iR + b2], psi1, dpsi1, q, ge1)
            Uq, Uz = _line_point(Ub[b0], Ub[b1], Ub[b2], psi1, dpsi1, q, ge1)
            w = TWO_PI * dz1[e, q]
            aA = dz1[e, q] * TWO_PI * Rq / dt
            aR, dR = w * 2.0 * (Rz * Uq + Rq * Uz), ge1 * w * 2.0 * Rq * Uq
            aU, dU = w * 2.0 * Rq * Rz, ge1 * w * Rq ** 2
            for i in range(3):
                for m in range(3):
                    pp, pd = psi1[i, q] * psi1[m, q], psi1[i, q] * dpsi1[m, q]
                    JR[i, m] += aA * pp + th * (aR * pp + dR * pd)
                    JU[i, m] += aU * pp + dU * pd
        for i in range(3):
            for m in range(3):
                k = off[3] + 9 * e + 3 * i + m
                data[slot[k]] += JR[i, m] * mult[k]
                for a in range(n_eta):
                    k = off[4] + 3 * nu * e + nu * i + n_eta * m + a
                    data[slot[k]] += (th * (JU[i, m] * sw[a])) * mult[k]
    for b in range(n_zn):
        R = x[iR + b]
        wscale = 1.0 / (dpdA[b] * TWO_PI * R)
        k = off[5] + b
        data[slot[k]] += wscale * mult[k]
        k = off[6] + b
        data[slot[k]] += (-dpdA[b] * TWO_PI * R * wscale) * mult[k]
    for m in range(off[8] - off[7]):
        k = off[7] + m
        data[slot[k]] += mult[k]
    if flow_inlet:
        f = 2.0 * R_ref0 ** 2 / x[iR] ** 3
        for a in range(inlet_dir.size):
            k = off[8] + a
            data[slot[k]] += (f * g[a]) * mult[k]
    if wk:
        RL = x[iR + n_zn - 1]
        dq_dR = 2.0 * TWO_PI * RL * Ub[n_zn - 1]
        for a in range(n_eta):
            dq_du = TWO_PI * RL ** 2 * sw[a]
            for b in range(n_eta):
                k = off[9] + n_eta * a + b
                data[slot[k]] += (th * R1 * sw[a] * (TWO_PI * RL ** 2 * sw[b])) * mult[k]
            k = off[10] + a
            data[slot[k]] += (th * R1 * sw[a] * dq_dR) * mult[k]
            k = off[11] + a
            data[slot[k]] += (th * sw[a]) * mult[k]
            k = off[12] + a
            data[slot[k]] += (R2 * (-th * dq_du)) * mult[k]
        k = off[12] + n_eta
        data[slot[k]] += (R2 * (-th * dq_dR)) * mult[k]
        k = off[12] + n_eta + 1
        data[slot[k]] += (R2 * (C / dt + th / R2)) * mult[k]


@njit(cache=True, error_model='numpy')
def step_scale(x_old, lay, wall, scale):
    """Scales of the Newton update test (``AxisymmetricVessel._update_scale``)."""
    _, n_zn, iP, iR, iC, wk, _ = lay[0]
    pw, dpdA = np.empty(n_zn), np.empty(n_zn)
    _wall(x_old, iR, n_zn, wall, pw, dpdA)
    su = max(max_abs(x_old[:iP]), 1e-3)
    big = 0.0
    for b in range(n_zn):
        big = max(big, dpdA[b] * np.pi * x_old[iR + b] ** 2)
    sp = max(max_abs(x_old[iP:iR]), 1.0, 1e-6 * big)
    sR = np.max(x_old[iR:iC])
    scale[:iP] = su
    scale[iP:iR] = sp
    scale[iR:iC] = sR
    if wk:
        scale[iC] = sp


@njit(cache=True, error_model='numpy')
def _scaled_norm(dx, scale):
    """Max |dx| / scale (NaN propagates)."""
    m = 0.0
    for i in range(dx.size):
        a = abs(dx[i]) / scale[i]
        if not a <= m:
            m = a
    return m


@njit(cache=True, error_model='numpy')
def solve(lu, b, lay):
    """Solve with the factors in ``lu``; the wall rows u = 0 exactly (their row is u itself).

    The fixed row order need not pivot a wall row on its own column, which would leave
    round-off (~1e-21 m/s) in the no-slip velocity.
    """
    x = lu_solve(lu, b)
    n_zn, wall_rows = lay[0][1], lay[3]
    for k in range(n_zn):
        x[wall_rows[k]] = b[wall_rows[k]]
    return x


@njit(cache=True, error_model='numpy')
def refactor(x, fe, line, lay, bnd, dpdA, pat, lu, Ub):
    """Tangent at ``x`` (``dpdA`` of the last residual there) refactorised into ``lu``."""
    data = lu.data
    tangent(x, fe, line, lay, bnd, dpdA, pat, Ub, data)
    return lu_numeric_tol(data, lu, PIVOT_TOL)


@njit(cache=True, error_model='numpy')
def newton_step(x, x_old, S_old, fe, line, lay, bnd, wall, pat, lu, opts, nstate, scale,
                S, dx):
    """Newton iteration of one step from the committed ``x_old``, starting at ``x``.

    The policy of ``AxisymmetricVessel.step`` (modified Newton with the contraction test,
    full Newton when ``reuse`` is 0). ``opts`` = (tol, max_newton, reuse, max_contraction);
    ``nstate`` = [refactorise first, tangent fresh, factorisations] persists across steps.
    ``x`` is updated in place; S(x) of the last residual goes to ``S``, the scales to
    ``scale``, the last update to ``dx``. Returns (status, iterations).
    """
    tol, max_newton, reuse, maxc = opts[0], int(opts[1]), opts[2] != 0.0, opts[3]
    n = x.size
    n_zn = lay[0][1]
    F = np.empty(n)
    pw, dpdA, Ub = np.empty(n_zn), np.empty(n_zn), np.empty(n_zn)
    rhs = np.empty(n)
    step_scale(x_old, lay, wall, scale)
    if not residual(x, x_old, S_old, fe, line, lay, bnd, wall, F, S, pw, dpdA, Ub):
        return WALL_DOMAIN, 0
    if nstate[0] != 0.0:
        if not refactor(x, fe, line, lay, bnd, dpdA, pat, lu, Ub):
            return PIVOT_LOST, 0
        nstate[0], nstate[1] = 0.0, 1.0
        nstate[2] += 1.0
    fresh = nstate[1] != 0.0
    prev = -1.0           # no previous update norm
    it = 0
    while it < max_newton:
        for i in range(n):
            rhs[i] = -F[i]
        dx[:] = solve(lu, rhs, lay)
        nrm = _scaled_norm(dx, scale)
        theta = nrm / prev if prev > 0.0 else 0.0
        finite = np.isfinite(nrm)
        if fresh and not finite:
            return NOT_FINITE, it
        if (not fresh and prev >= 0.0 and theta > maxc) or not finite:
            if not refactor(x, fe, line, lay, bnd, dpdA, pat, lu, Ub):
                return PIVOT_LOST, it
            nstate[1] = 1.0
            nstate[2] += 1.0
            fresh, prev = True, -1.0
            continue
        it += 1
        for i in range(n):
            x[i] += dx[i]
        if nrm <= tol or (0.0 < theta < 1.0 and theta / (1.0 - theta) * nrm <= tol):
            # converged: only S(x), the next step's old-level operator, is needed
            spatial(x, fe, line, lay, bnd, S, Ub)
            return (OK if _wall(x, lay[0][3], n_zn, wall, pw, dpdA) else WALL_DOMAIN), it
        if not residual(x, x_old, S_old, fe, line, lay, bnd, wall, F, S, pw, dpdA, Ub):
            return WALL_DOMAIN, it
        prev, fresh = nrm, False
        if not reuse:
            if not refactor(x, fe, line, lay, bnd, dpdA, pat, lu, Ub):
                return PIVOT_LOST, it
            nstate[2] += 1.0
            fresh = True
    return NOT_CONVERGED, it
