"""Compiled time step of the 1D network: assembly, boundary rows, sparse LU and Newton.

One call of :func:`newton_step` advances the whole network by one step: the quantities frozen
over the step (old-level integrals, characteristic directions), the Newton iterations with the
modified-Newton policy, the residual and tangent of every row (Galerkin, tube law, inlet,
outlets, junctions) and the factorisation and solves; :func:`evaluate` gives the residual and
tangent at a trial state (the first tangent, whose LU order the run keeps). This is the one
evaluation a run uses. The row layout is that of :mod:`hemo_ros.oned.conditions` (pattern)
and :class:`hemo_ros.oned.simulation.TangentLayout`; the numpy oracle
:mod:`hemo_ros.oned.assembly`, which only tests import, writes the same equations, and
``test/oned/test_kernels.py`` checks that both give the same residual and tangent to round-off on
every shipped case.

Arguments are grouped in records with named fields (``NamedTuple``), each built by the module
that owns its data and read by field name here:

* ``fe``: :class:`hemo_ros.oned.elements.Elements` (element geometry and quadrature, momentum
  and friction coefficients, shear-thinning friction table, lumped stenosis losses of
  :mod:`hemo_ros.oned.lesions`, nodal mass sinks [m^3/s]);
* ``bc``: :class:`hemo_ros.oned.conditions.BoundaryArrays` (inlets, outlets, junctions, and
  the heart and lumped circulation, see :mod:`hemo_ros.blocks.kernels`);
  ``ends``: :class:`hemo_ros.oned.conditions.EndNodes`;
* ``wall``: :class:`hemo_ros.oned.stepper.WallArrays` (nodal tube-law form, A_ref, elastic
  stiffness, Gent limit);
* ``pat``: :class:`hemo_ros.oned.simulation.TangentLayout` (the fixed COO pattern mapped to
  CSC, and the scaling);
* ``red``, ``lu``, ``ws``: :class:`hemo_ros.oned.stepper.PressureElimination`,
  :class:`~hemo_ros.oned.stepper.FixedLU` (permuted pattern, L and U storage overwritten in
  place, the last reduced tangent) and :class:`~hemo_ros.oned.stepper.Workspace`.

A run calls the entry points through :mod:`hemo_ros.oned.aot`: machine code compiled ahead
of time from this file by ``make venv``, loaded without importing numba. Otherwise (and in the
tests that call single kernels) numba compiles them on first use (:mod:`hemo_ros.numerics.jit`,
``cache=True``): the machine code is cached in ``__pycache__`` next to this file, or, where the
installed package is not writable, in numba's user-wide cache (``~/.cache/numba``;
``NUMBA_CACHE_DIR`` overrides both), so only the first start compiles.
"""
from __future__ import annotations

import numpy as np

from hemo_ros.blocks.kernels import (
    A0,
    A1,
    A2,
    THETA,
    circuit_residual,
    circuit_values,
    valves_switched,
)
from hemo_ros.laws import registry
from hemo_ros.numerics.jit import FAST, njit

A_, Q_, P_ = 0, 1, 2

OK, NOT_CONVERGED, NOT_FINITE, AREA_NONPOSITIVE, PIVOT_LOST = 0, 1, 2, 3, 4
OLD_WEIGHT = 4   # slot of the old level's spatial weight in a scheme's coefficients (A0 ...)
# slots of the Newton state array ``NewtonSystem.nstate`` kept across steps
LU_VALID, LU_AGE, CONTRACTION, FACTORISATIONS, SPATIAL_VALID = 0, 1, 2, 3, 4


# --------------------------------------------------------------------------- tube laws
# tube_law(A, form, A_ref, p0, k, c) -> (p [Pa], dp/dA [Pa/m^2], in domain): one node's tube
# law over the step, the compiled law of code ``form`` (p0, k: the step's terms; c: the
# law's constant), dispatched over the shipped laws of the registry (laws/registry.py).
tube_law = registry.tube_law_dispatch(registry.shipped_forms())
LINEAR = registry.WALL_MODELS['linear_elastic'].form   # p0 + k (s - 1)


@njit(cache=True, error_model='numpy', fastmath=FAST)
def wall_pressure(A, form, A_ref, p0, k, jm, p, dpdA):
    """Nodal pressure [Pa] and dp/dA [Pa/m^2] of the step's tube laws, written in place.

    Returns False if a node's area is outside its law's domain (see ``tube_law``).
    """
    n = A.size
    root = 0
    for i in range(n):
        root += form[i] == LINEAR
    if root == n:   # every node linear elastic: its law written out, a loop vectorised
        for i in range(n):
            s = np.sqrt(A[i] / A_ref[i])
            p[i] = p0[i] + k[i] * (s - 1.0)
            dpdA[i] = 0.5 * k[i] / (s * A_ref[i])
        return True
    ok = True
    for i in range(n):
        p[i], dpdA[i], inside = tube_law(A[i], form[i], A_ref[i], p0[i], k[i], jm[i])
        ok = ok and inside
    return ok


# --------------------------------------------------------------------- Galerkin terms
# The element loops evaluate the fields at each quadrature point from the element's nodal
# values and reduce at once. Helpers called inside them take scalars only: an array argument
# (or an array taken out of a tuple) inside a loop costs reference counting, several times
# the arithmetic (measured on ADAN56).
@njit(cache=True, error_model='numpy', fastmath=FAST)
def _trial(v, v_old, tau):
    """v_old + tau (v - v_old), a nodal value of the trial state (v itself for tau = 1)."""
    return v if tau == 1.0 else v_old + tau * (v - v_old)


@njit(cache=True, error_model='numpy', fastmath=FAST)
def _point(v0, v1, v2, n0, n1, n2, d0, d1, d2):
    """A field and its z-derivative at a point from its three nodal values."""
    return v0 * n0 + v1 * n1 + v2 * n2, v0 * d0 + v1 * d1 + v2 * d2


@njit(cache=True, error_model='numpy', fastmath=FAST)
def _fields(A0, A1, A2, q0, q1, q2, p0, p1, p2, h0, h1, h2, d0, d1, d2):
    """(A, dA/dz, q, dq/dz, dp/dz) at a point from the element's nodal values."""
    A, dA = _point(A0, A1, A2, h0, h1, h2, d0, d1, d2)
    q, dq = _point(q0, q1, q2, h0, h1, h2, d0, d1, d2)
    return A, dA, q, dq, p0 * d0 + p1 * d1 + p2 * d2


@njit(cache=True, error_model='numpy', fastmath=FAST)
def _tested(s, fa, fq, h0, h1, h2):
    """The element's six row sums ``s`` (mass at its 3 nodes, then momentum) plus one point."""
    return (s[0] + fa * h0, s[1] + fa * h1, s[2] + fa * h2,
            s[3] + fq * h0, s[4] + fq * h1, s[5] + fq * h2)


@njit(cache=True, error_model='numpy')
def viscosity_table(gd, tab):
    """Mu [Pa s] and d mu / d gd [Pa s^2] at shear rate ``gd`` from a Hermite table.

    ``tab`` rows: ln gd nodes (equally spaced), mu, d mu / d ln gd. Cubic Hermite in ln gd
    inside the table; below its first node the law's value there (a Newtonian core), above
    its last node linear in ln gd.
    """
    lg, mu, dmu = tab[0], tab[1], tab[2]
    m = lg.size
    if gd <= 0.0 or np.log(gd) <= lg[0]:
        return mu[0], 0.0
    u = np.log(gd)
    if u >= lg[m - 1]:
        return mu[m - 1] + dmu[m - 1] * (u - lg[m - 1]), dmu[m - 1] / gd
    h = lg[1] - lg[0]
    i = min(int((u - lg[0]) / h), m - 2)
    s = (u - lg[i]) / h
    s2, s3 = s * s, s * s * s
    val = ((2 * s3 - 3 * s2 + 1) * mu[i] + (s3 - 2 * s2 + s) * h * dmu[i]
           + (-2 * s3 + 3 * s2) * mu[i + 1] + (s3 - s2) * h * dmu[i + 1])
    der = ((6 * s2 - 6 * s) * (mu[i] - mu[i + 1]) / h + (3 * s2 - 4 * s + 1) * dmu[i]
           + (3 * s2 - 2 * s) * dmu[i + 1])
    return val, der / gd


@njit(cache=True, error_model='numpy', fastmath=FAST)
def _friction_newtonian(k0, k1, A):
    """K_R = k0 + k1 sqrt(A) [m^2/s], dK/dq = 0 and dK/dA [1/s] (Newtonian blood)."""
    if k1 == 0.0:
        return k0, 0.0, 0.0
    sA = np.sqrt(A)
    return k0 + k1 * sA, 0.0, 0.5 * k1 / sA


@njit(cache=True, error_model='numpy')
def _friction_shear(q, A, c0, gamma, layer, tab):
    """K_R [m^2/s], dK/dq [1/m] and dK/dA [1/s] of shear-thinning blood at (q, A).

    The viscosity at the assumed profile's wall shear rate (``rheology_pipe.effective_friction``),
    from the polynomial profile of order ``gamma`` or, where ``layer`` > 0, the flat profile with
    a wall layer of that thickness [m] (``effective_friction_flat``); ``c0`` = 2 pi / rho.
    """
    sign = 1.0 if q > 0.0 else (-1.0 if q < 0.0 else 0.0)
    if layer > 0.0:
        R = np.sqrt(A / np.pi)
        gd = abs(q) / (A * layer)
        mu, dmu = viscosity_table(gd, tab)
        c = c0 / layer
        return (c * R * mu, c * R * dmu * sign / (A * layer),
                c * (mu * R / (2.0 * A) - R * dmu * gd / A))
    gd = (gamma + 2.0) * abs(q) * np.sqrt(np.pi) / A ** 1.5
    mu, dmu = viscosity_table(gd, tab)
    c = c0 * (gamma + 2.0)
    dgd_dq = (gamma + 2.0) * sign * np.sqrt(np.pi) / A ** 1.5
    return c * mu, c * dmu * dgd_dq, c * dmu * (-1.5 * gd / A)


@njit(cache=True, error_model='numpy', fastmath=FAST)
def _momentum(A, dA, q, dq, dp, K, d, irho, s_lin, s_quad):
    """Spatial integrand of the momentum row at a point [m^3/s^2 per m]."""
    iA = 1.0 / A
    return (q * iA * (d * (2.0 * dq - q * dA * iA) + K)
            + A * irho * (dp + (s_lin + s_quad * abs(q)) * q))


@njit(cache=True, error_model='numpy', fastmath=FAST)
def element_rows(x, x_old, old, c, taus, wts, fe, rho, spatial, f, rm, rM):
    """Galerkin mass and momentum rows into ``rm``, ``rM`` (nnodes,), element by element.

    At each quadrature point: the old terms ``old`` (nelems, 2, nqp), the spatial integrands
    at the trial states x_old + tau (x - x_old) of the scheme (``taus``, ``wts``) and the
    time derivative ``c`` (A, q) at ``x``, reduced with the element's test functions. The
    integrands at tau = 1 are written to ``spatial``; ``f`` (the shape of ``old``) is scratch.
    """
    rm[:] = 0.0
    rM[:] = 0.0
    if taus.size == 1 and taus[0] == 1.0:
        _rows_at_x(x, old, c, wts[0], fe, rho, spatial, rm, rM)
    else:
        _rows_trial_states(x, x_old, old, c, taus, wts, fe, rho, spatial, f, rm, rM)


@njit(cache=True, error_model='numpy', fastmath=FAST)
def _rows_at_x(x, old, c, w, fe, rho, spatial, rm, rM):
    """:func:`element_rows` of a scheme whose one trial state is x (theta rule, BDF2).

    Each point's terms go straight into the element's sums (no scratch): 30 % faster.
    """
    enodes, W, dz, N, dN = fe.enodes, fe.W, fe.dz, fe.N, fe.dN
    delta, k0, k1, tab, gamma, layer = fe.delta, fe.k0, fe.k1, fe.tab, fe.gamma, fe.layer
    s_lin, s_quad = fe.s_lin, fe.s_quad
    newtonian = tab.shape[1] == 0
    irho = 1.0 / rho
    ne, nqp = W.shape
    for e in range(ne):
        n0, n1, n2 = enodes[e, 0], enodes[e, 1], enodes[e, 2]
        b0, b1, b2 = 3 * n0, 3 * n1, 3 * n2
        A0, A1, A2 = x[b0], x[b1], x[b2]
        q0, q1, q2 = x[b0 + 1], x[b1 + 1], x[b2 + 1]
        p0, p1, p2 = x[b0 + 2], x[b1 + 2], x[b2 + 2]
        ze, de, sl, sq = dz[e], delta[e], s_lin[e], s_quad[e]
        sums = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        for g in range(nqp):
            h0, h1, h2 = N[0, g], N[1, g], N[2, g]
            A, dA, q, dq, dp = _fields(A0, A1, A2, q0, q1, q2, p0, p1, p2, h0, h1, h2,
                                       dN[0, g] * ze, dN[1, g] * ze, dN[2, g] * ze)
            if newtonian:
                K = _friction_newtonian(k0[e], k1[e], A)[0]
            else:
                K = _friction_shear(q, A, k0[e], gamma[e], layer[e], tab)[0]
            fM = _momentum(A, dA, q, dq, dp, K, de, irho, sl, sq)
            spatial[e, 0, g] = dq
            spatial[e, 1, g] = fM
            sums = _tested(sums, W[e, g] * ((old[e, 0, g] + w * dq) + c * A),
                           W[e, g] * ((old[e, 1, g] + w * fM) + c * q), h0, h1, h2)
        nodes = (n0, n1, n2)
        for i in range(3):
            rm[nodes[i]] += sums[i]
            rM[nodes[i]] += sums[3 + i]


@njit(cache=True, error_model='numpy', fastmath=FAST)
def _rows_trial_states(x, x_old, old, c, taus, wts, fe, rho, spatial, f, rm, rM):
    """:func:`element_rows` of a scheme with several trial states (Galerkin in time)."""
    enodes, W, dz, N, dN = fe.enodes, fe.W, fe.dz, fe.N, fe.dN
    delta, k0, k1, tab, gamma, layer = fe.delta, fe.k0, fe.k1, fe.tab, fe.gamma, fe.layer
    s_lin, s_quad = fe.s_lin, fe.s_quad
    newtonian = tab.shape[1] == 0
    irho = 1.0 / rho
    ne, nqp = W.shape
    for e in range(ne):
        n0, n1, n2 = enodes[e, 0], enodes[e, 1], enodes[e, 2]
        b0, b1, b2 = 3 * n0, 3 * n1, 3 * n2
        for g in range(nqp):
            f[e, 0, g] = old[e, 0, g]
            f[e, 1, g] = old[e, 1, g]
        for t in range(taus.size):
            tau, w = taus[t], wts[t]
            A0, A1, A2 = (_trial(x[b0], x_old[b0], tau), _trial(x[b1], x_old[b1], tau),
                          _trial(x[b2], x_old[b2], tau))
            q0, q1, q2 = (_trial(x[b0 + 1], x_old[b0 + 1], tau),
                          _trial(x[b1 + 1], x_old[b1 + 1], tau),
                          _trial(x[b2 + 1], x_old[b2 + 1], tau))
            p0, p1, p2 = (_trial(x[b0 + 2], x_old[b0 + 2], tau),
                          _trial(x[b1 + 2], x_old[b1 + 2], tau),
                          _trial(x[b2 + 2], x_old[b2 + 2], tau))
            for g in range(nqp):
                h0, h1, h2 = N[0, g], N[1, g], N[2, g]
                A, dA, q, dq, dp = _fields(A0, A1, A2, q0, q1, q2, p0, p1, p2, h0, h1, h2,
                                           dN[0, g] * dz[e], dN[1, g] * dz[e], dN[2, g] * dz[e])
                K = (_friction_newtonian(k0[e], k1[e], A)[0] if newtonian
                     else _friction_shear(q, A, k0[e], gamma[e], layer[e], tab)[0])
                fM = _momentum(A, dA, q, dq, dp, K, delta[e], irho, s_lin[e], s_quad[e])
                f[e, 0, g] += w * dq
                f[e, 1, g] += w * fM
                if tau == 1.0:
                    spatial[e, 0, g] = dq
                    spatial[e, 1, g] = fM
        sums = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        for g in range(nqp):
            h0, h1, h2 = N[0, g], N[1, g], N[2, g]
            Ax = x[b0] * h0 + x[b1] * h1 + x[b2] * h2
            qx = x[b0 + 1] * h0 + x[b1 + 1] * h1 + x[b2 + 1] * h2
            sums = _tested(sums, W[e, g] * (f[e, 0, g] + c * Ax), W[e, g] * (f[e, 1, g] + c * qx),
                           h0, h1, h2)
        nodes = (n0, n1, n2)
        for i in range(3):
            rm[nodes[i]] += sums[i]
            rM[nodes[i]] += sums[3 + i]


@njit(cache=True, error_model='numpy', fastmath=FAST)
def old_terms(x_old, x_older, dt, scheme, fe, rho, spatial, have_spatial, F, old):
    """Known part of the time-discrete integrands into ``old`` (nelems, 2, nqp).

    ``spatial`` holds the spatial integrands at ``x_old`` when ``have_spatial`` (kept from
    the last residual of the previous step, which was evaluated at its converged state);
    ``F`` (nelems, 2, nqp) is scratch space.
    """
    a1, a2, w_old = scheme[A1], scheme[A2], scheme[OLD_WEIGHT]
    enodes, N = fe.enodes, fe.N
    ne, nqp = fe.W.shape
    if w_old != 0.0 and not have_spatial:
        nn = x_old.size // 3
        one = np.ones(1)
        element_rows(x_old, x_old, np.zeros_like(F), 0.0, one, one, fe, rho, F,
                     np.empty_like(F), np.empty(nn), np.empty(nn))
        spatial = F
    for e in range(ne):
        b0, b1, b2 = 3 * enodes[e, 0], 3 * enodes[e, 1], 3 * enodes[e, 2]
        for g in range(nqp):
            n0, n1, n2 = N[0, g], N[1, g], N[2, g]
            o0 = w_old * spatial[e, 0, g] if w_old != 0.0 else 0.0
            o1 = w_old * spatial[e, 1, g] if w_old != 0.0 else 0.0
            if a1 != 0.0:
                o0 += (a1 / dt) * (x_old[b0] * n0 + x_old[b1] * n1 + x_old[b2] * n2)
                o1 += (a1 / dt) * (x_old[b0 + 1] * n0 + x_old[b1 + 1] * n1
                                   + x_old[b2 + 1] * n2)
            if a2 != 0.0:
                o0 += (a2 / dt) * (x_older[b0] * n0 + x_older[b1] * n1 + x_older[b2] * n2)
                o1 += (a2 / dt) * (x_older[b0 + 1] * n0 + x_older[b1 + 1] * n1
                                   + x_older[b2 + 1] * n2)
            old[e, 0, g] = o0
            old[e, 1, g] = o1
    return old


@njit(cache=True, error_model='numpy', fastmath=FAST)
def _momentum_derivatives(A, dA, q, dq, dp, K, dK_dq, dK_dA, d, rho, sl, sq):
    """Derivatives of the momentum integrand by A, dA/dz, q and dq/dz (by dp/dz: A / rho)."""
    f_A = (d * (-2.0 * q * dq / A ** 2 + 2.0 * q * q * dA / A ** 3)
           + (dp + (sl + sq) * q) / rho + q * (dK_dA / A - K / A ** 2))
    f_dA = -d * q * q / A ** 2
    f_q = (d * (2.0 * dq / A - 2.0 * q * dA / A ** 2) + (K + q * dK_dq) / A
           + A * (sl + 2.0 * sq) / rho)
    return f_A, f_dA, f_q, 2.0 * d * q / A


@njit(cache=True, error_model='numpy', fastmath=FAST)
def galerkin_jacobian(x, x_old, dt, scheme, taus, wts, fe, rho, out):
    """Tangent of the Galerkin rows in the blocks (mass-A, mass-q, mom-A, mom-q, mom-p).

    ``out`` has shape (5, nelems, 9), local entry i * 3 + j (test i, trial j).
    """
    enodes, W, dz, N, dN, delta = fe.enodes, fe.W, fe.dz, fe.N, fe.dN, fe.delta
    k0, k1, tab, gamma, layer = fe.k0, fe.k1, fe.tab, fe.gamma, fe.layer
    s_lin, s_quad, mass_local = fe.s_lin, fe.s_quad, fe.mass_local
    newtonian = tab.shape[1] == 0
    ne, nqp = W.shape
    c = scheme[A0] / dt
    out[:] = 0.0
    out[0] = c * mass_local
    out[3] = c * mass_local
    nod = np.empty(9)     # the element's trial nodal values (A, q, p) x 3
    for t in range(taus.size):
        s, tau = wts[t] * taus[t], taus[t]
        for e in range(ne):
            b0, b1, b2 = 3 * enodes[e, 0], 3 * enodes[e, 1], 3 * enodes[e, 2]
            for i in range(3):
                nod[i] = _trial(x[b0 + i], x_old[b0 + i], tau)
                nod[3 + i] = _trial(x[b1 + i], x_old[b1 + i], tau)
                nod[6 + i] = _trial(x[b2 + i], x_old[b2 + i], tau)
            for g in range(nqp):
                n0, n1, n2 = N[0, g], N[1, g], N[2, g]
                d0, d1, d2 = dN[0, g] * dz[e], dN[1, g] * dz[e], dN[2, g] * dz[e]
                A, dA = _point(nod[0], nod[3], nod[6], n0, n1, n2, d0, d1, d2)
                q, dq = _point(nod[1], nod[4], nod[7], n0, n1, n2, d0, d1, d2)
                dp = nod[2] * d0 + nod[5] * d1 + nod[8] * d2
                if newtonian:
                    K, dK_dq, dK_dA = _friction_newtonian(k0[e], k1[e], A)
                else:
                    K, dK_dq, dK_dA = _friction_shear(q, A, k0[e], gamma[e], layer[e], tab)
                f_A, f_dA, f_q, f_dq = _momentum_derivatives(
                    A, dA, q, dq, dp, K, dK_dq, dK_dA, delta[e], rho, s_lin[e],
                    s_quad[e] * abs(q))
                f_dp = A / rho
                w = s * W[e, g]
                wz = w * dz[e]
                for i in range(3):
                    for j in range(3):
                        nn_ = N[i, g] * N[j, g]
                        nd = N[i, g] * dN[j, g]
                        ij = 3 * i + j
                        out[1, e, ij] += wz * nd
                        out[2, e, ij] += w * f_A * nn_ + wz * f_dA * nd
                        out[3, e, ij] += w * f_q * nn_ + wz * f_dq * nd
                        out[4, e, ij] += wz * f_dp * nd


# ------------------------------------------------------------------- boundary rows
@njit(cache=True, error_model='numpy')
def characteristic(x, delta, wall, nodes, side, rho):
    """l_A of the characteristic leaving (side +1 at a distal end) or entering, per node.

    The wave speed comes from the elastic tube law ``wall`` = (form, A_ref, k, J_m).
    """
    form, A_ref, k_el, jm = wall.form, wall.A_ref, wall.k, wall.jm
    out = np.empty(nodes.size)
    for m in range(nodes.size):
        n = nodes[m]
        A, q = x[3 * n + A_], x[3 * n + Q_]
        slope = tube_law(A, form[n], A_ref[n], 0.0, k_el[n], jm[n])[1]
        d, u = delta[n], q / A
        s = np.sqrt(A * slope / rho + d * (d - 1.0) * u * u)
        out[m] = (d * u + side[m] * s) - 2.0 * d * u
    return out


@njit(cache=True, error_model='numpy')
def _kinetic(A, q, rho, total):
    """Rho u^2 / 2 and its derivatives (dA, dq) for total-pressure junctions, else 0."""
    if not total:
        return 0.0, 0.0, 0.0
    return 0.5 * rho * (q / A) ** 2, -rho * q * q / A ** 3, rho * q / A ** 2


@njit(cache=True, error_model='numpy')
def boundary_residual(x, x_old, x_older, inflow, l_in, dt, scheme, bc, rho, r):
    """Write the inlet, outlet, junction and Windkessel rows of ``r`` in place."""
    inlet_nodes, inlet_vel = bc.inlet_nodes, bc.inlet_velocity
    wk_nodes, R1, C, R2 = bc.wk_nodes, bc.wk_R1, bc.wk_C, bc.wk_R2
    pven, pc, res_nodes, res_R1, res_pven = (bc.wk_p_ven, bc.wk_pc, bc.res_nodes, bc.res_R1,
                                             bc.res_p_ven)
    nr_nodes, flow_nodes, flow_value = bc.nonrefl_nodes, bc.flow_nodes, bc.flow_value
    j_first, j_nodes, j_signs, j_index = bc.j_first, bc.j_nodes, bc.j_signs, bc.j_index
    j_rest, j_rest_first, total = bc.j_rest, bc.j_rest_first, bc.junction_total
    a0, a1, a2, th = scheme[A0], scheme[A1], scheme[A2], scheme[THETA]
    for k in range(inlet_nodes.size):
        b = 3 * inlet_nodes[k]
        scale = x[b + A_] if inlet_vel[k] else 1.0
        r[b + Q_] = x[b + Q_] - scale * inflow[k]
    for k in range(wk_nodes.size):
        b, d = 3 * wk_nodes[k], pc[k]
        q = x[b + Q_]
        r[b + Q_] = x[b + P_] - x[d] - R1[k] * q
        rate = (a0 * x[d] + a1 * x_old[d] + a2 * x_older[d]) / dt
        r[d] = (C[k] * rate - th * (q - (x[d] - pven[k]) / R2[k])
                - (1.0 - th) * (x_old[b + Q_] - (x_old[d] - pven[k]) / R2[k]))
    for k in range(res_nodes.size):
        b = 3 * res_nodes[k]
        r[b + Q_] = x[b + P_] - res_pven[k] - res_R1[k] * x[b + Q_]
    for k in range(nr_nodes.size):
        b = 3 * nr_nodes[k]
        r[b + Q_] = l_in[k] * (x[b + A_] - x_old[b + A_]) + (x[b + Q_] - x_old[b + Q_])
    for k in range(flow_nodes.size):
        b = 3 * flow_nodes[k]
        r[b + Q_] = x[b + Q_] - flow_value[k]
    for k in range(j_first.size):
        r[3 * j_first[k] + Q_] = 0.0
    for k in range(j_nodes.size):
        r[3 * j_first[j_index[k]] + Q_] += j_signs[k] * x[3 * j_nodes[k] + Q_]
    for k in range(j_rest.size):
        f, n = 3 * j_rest_first[k], 3 * j_rest[k]
        kf = _kinetic(x[f + A_], x[f + Q_], rho, total)[0]
        kn = _kinetic(x[n + A_], x[n + Q_], rho, total)[0]
        r[n + Q_] = (x[f + P_] + kf) - (x[n + P_] + kn)
    circuit_residual(x, x_old, x_older, dt, scheme, bc.circuit, r)


@njit(cache=True, error_model='numpy')
def boundary_values(x, inflow, l_in, dt, scheme, bc, rho, out):
    """Tangent entries of the boundary rows, in the order of ``BoundaryRows.rows/cols``."""
    inlet_nodes, inlet_vel, wk_nodes = bc.inlet_nodes, bc.inlet_velocity, bc.wk_nodes
    R1, C, R2, res_nodes, res_R1 = bc.wk_R1, bc.wk_C, bc.wk_R2, bc.res_nodes, bc.res_R1
    nr_nodes, flow_nodes = bc.nonrefl_nodes, bc.flow_nodes
    j_nodes, j_signs = bc.j_nodes, bc.j_signs
    j_rest, j_rest_first, total = bc.j_rest, bc.j_rest_first, bc.junction_total
    a0, th = scheme[A0], scheme[THETA]
    m = 0
    nb = inlet_nodes.size
    for k in range(nb):
        out[m + k] = 1.0
        out[m + nb + k] = -inflow[k] if inlet_vel[k] else 0.0
    m += 2 * nb
    for nodes, R in ((wk_nodes, R1), (res_nodes, res_R1)):
        n = nodes.size
        for k in range(n):
            out[m + k] = 1.0
            out[m + n + k] = -R[k]
        m += 2 * n
    nw = wk_nodes.size
    for k in range(nw):
        out[m + k] = -1.0
        out[m + nw + k] = C[k] * a0 / dt + th / R2[k]
        out[m + 2 * nw + k] = -th
    m += 3 * nw
    n = nr_nodes.size
    for k in range(n):
        out[m + k] = l_in[k]
        out[m + n + k] = 1.0
    m += 2 * n
    for k in range(flow_nodes.size):
        out[m + k] = 1.0
    m += flow_nodes.size
    for k in range(j_nodes.size):
        out[m + k] = j_signs[k]
    m += j_nodes.size
    n = j_rest.size
    for nodes, sign in ((j_rest_first, 1.0), (j_rest, -1.0)):
        for k in range(n):
            b = 3 * nodes[k]
            _, kA, kq = _kinetic(x[b + A_], x[b + Q_], rho, total)
            out[m + k] = sign
            out[m + n + k] = sign * kA
            out[m + 2 * n + k] = sign * kq
        m += 3 * n
    circuit_values(x, dt, scheme, bc.circuit, out[m:])


# ------------------------------------------------------------------ global system
@njit(cache=True, error_model='numpy')
def residual(x, x_old, x_older, old, inflow, l_end, l_in, dt, scheme, taus, wts, fe, bc,
             wall, p0, k, end_nodes, rho, r, dpdA, spatial, ws, hold_p):
    """Full residual at trial state ``x`` into ``r``; nodal dp/dA into ``dpdA``.

    With ``hold_p`` the nodal pressures of ``x`` are first set to their tube laws p = f(A)
    (in place), so the tube-law rows are exactly zero. ``ws`` = (F, old, gal, f, rm, rM) is
    scratch space. Returns False where a tube law is evaluated outside its domain.
    """
    nn = dpdA.size
    A = x[0:3 * nn:3].copy()
    p = np.empty(nn)
    ok = wall_pressure(A, wall.form, wall.A_ref, p0, k, wall.jm, p, dpdA)
    if hold_p:
        for n in range(nn):
            x[3 * n + P_] = p[n]
    rm, rM = ws.rm, ws.rM
    element_rows(x, x_old, old, scheme[A0] / dt, taus, wts, fe, rho, spatial, ws.f, rm, rM)
    sink = fe.sink
    for n in range(nn):
        r[3 * n + A_] = rm[n] + sink[n]
        r[3 * n + Q_] = rM[n]
        r[3 * n + P_] = x[3 * n + P_] - p[n]
    for m in range(end_nodes.size):
        e = end_nodes[m]
        r[3 * e + A_] = l_end[m] * (rm[e] + sink[e]) + rM[e]
    boundary_residual(x, x_old, x_older, inflow, l_in, dt, scheme, bc, rho, r)
    return ok


@njit(cache=True, error_model='numpy', fastmath=FAST)
def matrix_data(x, x_old, dpdA, inflow, l_end, l_in, dt, scheme, taus, wts, fe, bc, rho,
                pat, nbnd, gal, data):
    """Scaled tangent values in CSC order of the fixed pattern, written to ``data``."""
    mass_end, mass_end_idx, coo_to_csc = pat.mass_end, pat.mass_end_index, pat.coo_to_csc
    entry_scale, nnz = pat.entry_scale, pat.nnz
    galerkin_jacobian(x, x_old, dt, scheme, taus, wts, fe, rho, gal)
    flat = gal.ravel()
    for m in range(mass_end.size):
        flat[mass_end[m]] *= l_end[mass_end_idx[m]]
    nn = dpdA.size
    ng = flat.size
    bvals = np.empty(nbnd)
    boundary_values(x, inflow, l_in, dt, scheme, bc, rho, bvals)
    data[:nnz] = 0.0
    for m in range(ng):
        data[coo_to_csc[m]] += flat[m] * entry_scale[m]
    for n in range(nn):
        data[coo_to_csc[ng + n]] += entry_scale[ng + n]
        data[coo_to_csc[ng + nn + n]] -= dpdA[n] * entry_scale[ng + nn + n]
    off = ng + 2 * nn
    for m in range(nbnd):
        data[coo_to_csc[off + m]] += bvals[m] * entry_scale[off + m]
    return data


@njit(cache=True, error_model='numpy', fastmath=FAST)
def fold_pressure(full, red, out, ratio):
    """Tangent with the nodal pressures eliminated (``stepper.eliminate_pressure``) into ``out``.

    ``full`` is the scaled tangent in CSC order; each pressure column p_j enters column A_j
    times ratio_j = -b_j / a_j of its tube-law row, written to ``ratio`` (nnodes,) for
    :func:`reduced_solve`.
    """
    src, tgt, fold, a, b = red.src, red.tgt, red.fold, red.a, red.b
    for j in range(a.size):
        ratio[j] = -full[b[j]] / full[a[j]]
    out[:] = 0.0
    for m in range(src.size):
        v = full[src[m]]
        j = fold[m]
        if j >= 0:
            v *= ratio[j]
        out[tgt[m]] += v


@njit(cache=True, error_model='numpy')
def reduced_solve(lu, red, ratio, rhs, dx):
    """Newton update ``dx`` (scaled, all dofs) of J dx = ``rhs``; returns max |dx|.

    The tube-law rows of ``rhs`` are zero (pressures held on their laws): the kept dofs come
    from the LU of the pressure-eliminated tangent, each dp_j = ratio_j dA_j (``ratio`` of
    :func:`fold_pressure`).
    """
    keep = red.keep
    perm_r, perm_c = lu.perm_r, lu.perm_c
    y = np.empty(keep.size)
    for i in range(keep.size):
        y[perm_r[i]] = rhs[keep[i]]
    lu_substitute(lu, y)
    for i in range(keep.size):
        dx[keep[i]] = y[perm_c[i]]
    for j in range(ratio.size):
        dx[3 * j + P_] = ratio[j] * dx[3 * j + A_]
    return max_abs(dx)


# --------------------------------------------------------------- sparse LU (fixed order)
@njit(cache=True, error_model='numpy')
def lu_symbolic(B_indptr, B_rows, n, capacity):
    """Patterns of L (strictly lower) and U (strictly upper) of B = L U without pivoting.

    Column j of U holds the rows k < j reached from B's column j through the columns of L
    already known (sorted ascending); L's column j the rows > j. Returns the CSC index
    arrays, or empty ones if the pattern exceeds ``capacity`` or a diagonal is missing.
    """
    mark = np.zeros(n, np.bool_)
    L_indptr = np.zeros(n + 1, np.int64)
    U_indptr = np.zeros(n + 1, np.int64)
    L_rows = np.empty(capacity, np.int64)
    U_rows = np.empty(capacity, np.int64)
    nl = nu = 0
    for j in range(n):
        for p in range(B_indptr[j], B_indptr[j + 1]):
            mark[B_rows[p]] = True
        for kk in range(j):
            if mark[kk]:
                for p in range(L_indptr[kk], L_indptr[kk + 1]):
                    mark[L_rows[p]] = True
        if not mark[j]:
            return L_indptr, L_rows[:0], U_indptr, U_rows[:0]
        for i in range(n):
            if mark[i]:
                mark[i] = False
                if i < j:
                    if nu >= capacity:
                        return L_indptr, L_rows[:0], U_indptr, U_rows[:0]
                    U_rows[nu] = i
                    nu += 1
                elif i > j:
                    if nl >= capacity:
                        return L_indptr, L_rows[:0], U_indptr, U_rows[:0]
                    L_rows[nl] = i
                    nl += 1
        L_indptr[j + 1] = nl
        U_indptr[j + 1] = nu
    return L_indptr, L_rows[:nl].copy(), U_indptr, U_rows[:nu].copy()


@njit(cache=True, error_model='numpy')
def lu_numeric(data, lu):
    """Refactorise in place: B = Pr A Pc from CSC ``data`` of A, then B = L U.

    Returns False if a pivot falls below 1e-10 of its column's largest entry (the fixed
    row order no longer suits the matrix; the caller re-pivots).
    """
    return lu_numeric_tol(data, lu, 1e-10)


@njit(cache=True, error_model='numpy', fastmath=FAST)
def lu_numeric_tol(data, lu, pivot_tol):
    """:func:`lu_numeric` with the smallest accepted |pivot| / column maximum ``pivot_tol``."""
    from_B, B_indptr, B_rows, w = lu.order, lu.B_indptr, lu.B_rows, lu.work
    L_indptr, L_rows, L_vals = lu.L_indptr, lu.L_rows, lu.L_vals
    U_indptr, U_rows, U_vals, U_diag = lu.U_indptr, lu.U_rows, lu.U_vals, lu.U_diag
    n = U_diag.size
    for j in range(n):
        big = 0.0
        for p in range(B_indptr[j], B_indptr[j + 1]):
            v = data[from_B[p]]
            w[B_rows[p]] = v
            big = max(big, abs(v))
        for p in range(U_indptr[j], U_indptr[j + 1]):
            kk = U_rows[p]
            ukj = w[kk]
            w[kk] = 0.0
            U_vals[p] = ukj
            if ukj != 0.0:
                for s in range(L_indptr[kk], L_indptr[kk + 1]):
                    w[L_rows[s]] -= L_vals[s] * ukj
        piv = w[j]
        w[j] = 0.0
        if not abs(piv) > pivot_tol * big:
            return False
        U_diag[j] = piv
        for p in range(L_indptr[j], L_indptr[j + 1]):
            i = L_rows[p]
            L_vals[p] = w[i] / piv
            w[i] = 0.0
    return True


@njit(cache=True, error_model='numpy', fastmath=FAST)
def lu_substitute(lu, y):
    """Forward and back substitution in place: y <- U^-1 L^-1 y (the permuted system)."""
    L_indptr, L_rows, L_vals = lu.L_indptr, lu.L_rows, lu.L_vals
    U_indptr, U_rows, U_vals, U_diag = lu.U_indptr, lu.U_rows, lu.U_vals, lu.U_diag
    n = y.size
    for j in range(n):
        yj = y[j]
        if yj != 0.0:
            for p in range(L_indptr[j], L_indptr[j + 1]):
                y[L_rows[p]] -= L_vals[p] * yj
    for j in range(n - 1, -1, -1):
        y[j] /= U_diag[j]
        yj = y[j]
        if yj != 0.0:
            for p in range(U_indptr[j], U_indptr[j + 1]):
                y[U_rows[p]] -= U_vals[p] * yj


@njit(cache=True, error_model='numpy')
def lu_solve(lu, b):
    """Solve A x = b with the factors of ``lu_numeric``."""
    perm_r, perm_c = lu.perm_r, lu.perm_c
    n = b.size
    y = np.empty(n)
    for i in range(n):
        y[perm_r[i]] = b[i]
    lu_substitute(lu, y)
    x = np.empty(n)
    for i in range(n):
        x[i] = y[perm_c[i]]
    return x


# ------------------------------------------------------------------------- outputs
@njit(cache=True, error_model='numpy')
def probe_fields(x, nodes, basis):
    """(p, q, A) at each probe: ``basis`` (nprobes, 3) weights of its element's ``nodes``."""
    out = np.zeros((nodes.shape[0], 3))
    for m in range(nodes.shape[0]):
        for i in range(3):
            b, w = 3 * nodes[m, i], basis[m, i]
            out[m, 0] += w * x[b + P_]
            out[m, 1] += w * x[b + Q_]
            out[m, 2] += w * x[b + A_]
    return out


# ------------------------------------------------------------------------ one step
@njit(cache=True, error_model='numpy')
def max_abs(v):
    """Largest |v_i|, or NaN if any entry is NaN.

    Four running maxima, so that each comparison does not wait for the one before (3x faster
    on ADAN56's 5848 rows).
    """
    n = v.size
    m0 = m1 = m2 = m3 = 0.0
    nan = False
    i = 0
    while i + 4 <= n:
        a0, a1, a2, a3 = abs(v[i]), abs(v[i + 1]), abs(v[i + 2]), abs(v[i + 3])
        m0 = a0 if a0 > m0 else m0
        m1 = a1 if a1 > m1 else m1
        m2 = a2 if a2 > m2 else m2
        m3 = a3 if a3 > m3 else m3
        nan |= (a0 != a0) | (a1 != a1) | (a2 != a2) | (a3 != a3)
        i += 4
    for j in range(i, n):
        a = abs(v[j])
        m0 = a if a > m0 else m0
        nan |= a != a
    return np.nan if nan else max(max(m0, m1), max(m2, m3))


@njit(cache=True, error_model='numpy')
def _worth_refactoring(rho_c, r_norm, tol, ndofs):
    """Refactor the LU? If rho_c >= 0.5 or the iterations left cost more than one (NaN: fresh)."""
    if np.isnan(rho_c):
        return False
    if rho_c >= 0.5:
        return True
    remaining = np.log(tol / r_norm) / np.log(rho_c) if r_norm > tol else 0.0
    return remaining - 2.0 > 2.0 + ndofs / 900.0


@njit(cache=True, error_model='numpy')
def frozen_terms(x_cur, x_prev, dt, scheme, fe, wall, ends, node_delta, rho, spatial,
                 have_spatial, F, old):
    """What is frozen over a step: l_A at the ends and non-reflecting outlets, old terms.

    The characteristics are taken at the mid-step state extrapolated from the last two.
    """
    end_nodes, end_side, nr_nodes = ends.nodes, ends.side, ends.nonrefl
    nn = node_delta.size
    x_mid = x_cur + 0.5 * (x_cur - x_prev)
    for i in range(nn):
        x_mid[3 * i] = max(x_mid[3 * i], 0.5 * x_cur[3 * i])
    l_end = characteristic(x_mid, node_delta, wall, end_nodes, end_side, rho)
    l_in = characteristic(x_mid, node_delta, wall, nr_nodes, -np.ones(nr_nodes.size), rho)
    old_terms(x_cur, x_prev, dt, scheme, fe, rho, spatial, have_spatial, F, old)
    return l_end, l_in, old


@njit(cache=True, error_model='numpy')
def evaluate(x, x_cur, x_prev, inflow, dt, scheme, p0, k, model, pat, nbnd, spatial, ws, r, dpdA,
             data):
    """Residual ``r``, nodal dp/dA ``dpdA`` and scaled tangent ``data`` (CSC) at trial state x.

    For the step from ``x_cur`` (``x_prev`` the state before it), with the records of
    :func:`newton_step`; ``spatial`` and ``ws`` are scratch, so nothing of a running step
    changes. Returns False where a tube law is evaluated outside its domain.
    """
    coef, taus, wts = scheme.coef, scheme.taus, scheme.wts
    fe, bc, wall, ends, rho = model.fe, model.bc, model.wall, model.ends, model.rho
    l_end, l_in, old = frozen_terms(x_cur, x_prev, dt, coef, fe, wall, ends, model.node_delta,
                                    rho, spatial, False, ws.F, ws.old)
    ok = residual(x, x_cur, x_prev, old, inflow, l_end, l_in, dt, coef, taus, wts, fe, bc, wall,
                  p0, k, ends.nodes, rho, r, dpdA, spatial, ws, False)
    matrix_data(x, x_cur, dpdA, inflow, l_end, l_in, dt, coef, taus, wts, fe, bc, rho, pat, nbnd,
                ws.gal, data)
    return ok


@njit(cache=True, error_model='numpy')
def newton_step(x_cur, x_prev, x_prev2, inflow, dt, scheme, p0, k, model, system, x_out,
                rs_out):
    """Advance one step from ``x_cur``; the new state goes to ``x_out``.

    ``scheme`` is the time scheme's ``stepper.SchemeArrays`` (coefficients, Gauss times and
    weights); ``model`` the network's equations (``stepper.NetworkModel``: element, boundary,
    wall and end records, nodal delta, density); ``system`` the Newton system
    (``stepper.NewtonSystem``). The nodal pressures are held on their tube laws at every
    iterate (``residual`` with ``hold_p``), so the Newton system is solved with them
    eliminated: ``system.red`` is the map of ``stepper.eliminate_pressure``, ``system.full``
    the last assembled tangent and ``system.lu`` the LU of its reduced form.
    ``system.nstate`` (indexed by ``LU_VALID`` ... ``SPATIAL_VALID``) persists across steps;
    ``system.spatial`` holds the integrands at ``x_cur`` when ``nstate[SPATIAL_VALID]``;
    ``system.ws`` is scratch space allocated once. Returns (status, iterations, scaled
    residual norm); ``rs_out`` holds the last scaled residual (or the non-positive-area
    indicator) for diagnostics.
    """
    coef, taus, wts = scheme.coef, scheme.taus, scheme.wts
    fe, bc, wall, ends, node_delta, rho = (model.fe, model.bc, model.wall, model.ends,
                                           model.node_delta, model.rho)
    pat, nbnd, red, full, lu = system.pat, system.nbnd, system.red, system.full, system.lu
    opts, nstate, spatial, ws = system.opts, system.nstate, system.spatial, system.ws
    end_nodes = ends.nodes
    row_scale, col_scale = pat.row_scale, pat.col_scale
    nn = node_delta.size
    n = x_cur.size
    F, old, gal = ws.F, ws.old, ws.gal
    l_end, l_in, old = frozen_terms(x_cur, x_prev, dt, coef, fe, wall, ends, node_delta, rho,
                                    spatial, nstate[SPATIAL_VALID] != 0.0, F, old)
    nstate[SPATIAL_VALID] = 0.0
    x0 = 3.0 * (x_cur - x_prev) + x_prev2
    for i in range(nn):
        x0[3 * i] = max(x0[3 * i], 0.5 * x_cur[3 * i])
    tol, max_newton, reuse, max_age = opts.tol, opts.max_newton, opts.reuse, opts.max_age
    r = np.empty(n)
    dpdA = np.empty(nn)
    rhs = np.empty(n)
    dxs = np.empty(n)
    for attempt in range(2):
        use_old = reuse and attempt == 0
        if not use_old and attempt == 1 and not reuse:
            break
        if nstate[LU_AGE] >= max_age:
            nstate[LU_VALID] = 0.0
        have = use_old and nstate[LU_VALID] != 0.0
        rho_c = nstate[CONTRACTION] if use_old else np.nan
        x = x0.copy()
        dx_norm = np.inf
        status = NOT_CONVERGED
        for it in range(max_newton + 1):
            ok = residual(x, x_cur, x_prev, old, inflow, l_end, l_in, dt, coef, taus, wts,
                          fe, bc, wall, p0, k, end_nodes, rho, r, dpdA, spatial, ws, True)
            for i in range(n):
                rs_out[i] = r[i] * row_scale[i]
            r_norm = max_abs(rs_out)
            if not (ok and np.isfinite(r_norm)):
                return NOT_FINITE, it, r_norm
            if r_norm < tol and dx_norm < np.sqrt(tol):
                nstate[CONTRACTION] = rho_c
                nstate[LU_AGE] += 1.0
                nstate[SPATIAL_VALID] = 1.0 if taus[taus.size - 1] == 1.0 else 0.0
                x_out[:] = x
                return OK, it, r_norm
            if it == max_newton:
                break
            fresh = ((not have) or _worth_refactoring(rho_c, r_norm, tol, n)
                     or valves_switched(x, bc.circuit, False))
            if fresh:
                valves_switched(x, bc.circuit, True)
                matrix_data(x, x_cur, dpdA, inflow, l_end, l_in, dt, coef, taus, wts, fe, bc,
                            rho, pat, nbnd, gal, full)
                fold_pressure(full, red, lu.data, ws.ratio)
                if not lu_numeric(lu.data, lu):
                    nstate[LU_VALID] = 0.0
                    return PIVOT_LOST, it, r_norm
                nstate[LU_VALID] = 1.0
                nstate[LU_AGE] = 0.0
                nstate[FACTORISATIONS] += 1.0
                have = True
                rho_c = np.nan
            for i in range(n):
                rhs[i] = -rs_out[i]
            new_dx = reduced_solve(lu, red, ws.ratio, rhs, dxs)
            if not fresh and np.isfinite(dx_norm):
                rho_c = new_dx / max(dx_norm, 1e-300)
            dx_norm = new_dx
            bad = False
            for i in range(n):
                x[i] += dxs[i] * col_scale[i]
            for i in range(nn):
                if x[3 * i] <= 0.0:
                    bad = True
            if bad:
                if use_old:
                    status = NOT_CONVERGED
                    break
                for i in range(n):
                    rs_out[i] = 1.0 if (i < 3 * nn and x[i] <= 0.0) else 0.0
                return AREA_NONPOSITIVE, it, r_norm
        if status == NOT_CONVERGED and not use_old:
            break
    return NOT_CONVERGED, max_newton, max_abs(rs_out)
