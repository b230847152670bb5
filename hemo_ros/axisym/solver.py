"""Axisymmetric vessel: evolving velocity profile u(r, z, t) with a compliant wall.

Equations (long-wave, pressure uniform over the section; SCIENCE.md section 2):

    rho (du/dt + u du/dz + v du/dr) = -dp/dz + (1/r) d/dr(mu r du/dr),  v = (r/R) dR/dt,
    d(pi R^2)/dt + dq/dz = 0,  q = int_0^R 2 pi r u dr,  p = P(pi R^2, history),

with u = 0 at r = R and du/dr = 0 at r = 0. In the mapped coordinate eta = r/R(z, t) (mesh
nodes at r = eta R, so the radial mesh velocity is eta dR/dt = v) the time derivative at fixed
eta absorbs the radial convection exactly, du/dt|_eta = du/dt|_r + v du/dr, and

    d/dz|_r = d/dz|_eta - eta (R_z / R) d/d eta,   d/dr = (1/R) d/d eta.

Multiplying by a test function w(eta, z) and eta, integrating over [0, 1] x [0, L] and by
parts in eta (viscous term) and in z (pressure term):

    int rho w (du/dt + u (u_z - eta R_z/R u_eta)) eta + int mu eta w_eta u_eta / R^2
        - int w_z p eta + [int w p* eta d eta]_{z=0}^{z=L} = 0,

where p* is the boundary pressure (prescribed, or the Windkessel's p_c + R1 q), imposed
weakly as a traction, so the outlet flux enters the section-mass equation naturally and the
scheme conserves volume exactly. Mass uses quadratic line elements along z (Galerkin, dq/dz
not integrated by parts; q_h = 2 pi R_h^2 sum_a m_a u_a is continuous). The wall law is
collocated at the z-nodes. Time: theta-method (theta = 1/2: Crank-Nicolson) on all
evolution rows; the wall law and the Dirichlet rows hold at the new level. Each step is
solved by (modified) Newton's method with the analytic tangent (checked against finite
differences in test/axisym/test_axisym.py). The step runs compiled (:mod:`.kernels`,
numba: one call per step for the residual, tangent, fixed-order sparse LU and the iteration);
the numpy assembly here (``_residual_jacobian``) is its reference, checked against it to
round-off in test/axisym/test_kernels_axisym.py.

Blood: any object with ``density`` [kg/m^3] and ``viscosity(shear_rate)`` [Pa s]; the shear
rate is gamma_dot = |du/dr| = |u_eta| / R at the quadrature points, and the tangent includes
d mu / d gamma_dot (from ``viscosity_derivative`` when the object has it, else a central
difference), so shear-thinning models converge quadratically too.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any, Callable, Optional, Union

import numpy as np

from hemo_ros.axisym import kernels
from hemo_ros.axisym.assembly import SparsePattern, scatter
from hemo_ros.axisym.mesh import AxisymmetricMesh
from hemo_ros.axisym.stepper import AxisymStepper
from hemo_ros.axisym.womersley import WomersleyFlowProfile
from hemo_ros.laws.wall import TubeLaw


class AxisymmetricDivergence(RuntimeError):
    """A step failed (state unchanged); ``z`` [m] and ``quantity`` say where and what."""

    def __init__(self, detail: str, z: float, quantity: str) -> None:
        super().__init__(f'{detail} (z = {z:.4g} m, {quantity})')
        self.detail, self.z, self.quantity = detail, z, quantity


@dataclass(frozen=True)
class FlowInlet:
    """Prescribed inlet flow rate Q(t) [m^3/s] with an imposed inlet profile.

    ``profile``: 'parabolic', 'womersley' (needs ``period`` [s]; built from the Fourier
    harmonics of Q), or a callable ``shape(eta) -> ndarray`` (scaled to carry Q exactly).
    """

    flow: Callable[[float], float]
    profile: Union[str, Callable[[np.ndarray], np.ndarray]] = 'parabolic'
    period: Optional[float] = None


@dataclass(frozen=True)
class PressureBoundary:
    """Prescribed pressure p(t) [Pa], imposed weakly (traction) at an inlet or outlet."""

    pressure: Callable[[float], float]


@dataclass(frozen=True)
class WindkesselOutlet:
    """Three-element Windkessel: R1 [Pa s/m^3] in series with (C [m^3/Pa] || R2 [Pa s/m^3]).

    C dp_c/dt = q - (p_c - p_ven)/R2,  p = p_c + R1 q (SCIENCE.md section 4).
    """

    R1: float
    C: float
    R2: float
    venous_pressure: float = 0.0

    def __post_init__(self) -> None:
        if self.R2 <= 0.0 or self.R1 < 0.0 or self.C < 0.0:
            raise ValueError('WindkesselOutlet needs R2 > 0, R1 >= 0 and C >= 0')


class AxisymmetricVessel:
    """One axisymmetric vessel with its inlet and outlet, advanced by :meth:`step`.

    Parameters
    ----------
    mesh : AxisymmetricMesh
        (eta, z) mesh; the wall law must have one entry per z-node (``mesh.n_zn``).
    blood : object
        ``density`` [kg/m^3] and ``viscosity(shear_rate) -> ndarray`` [Pa s].
    wall_law : TubeLaw
        ``pressure(A, state, dt) -> (p, dp/dA)`` etc. (hemo_ros.laws.wall).
    inlet : FlowInlet or PressureBoundary
        Condition at z = 0.
    outlet : WindkesselOutlet or PressureBoundary
        Condition at z = L.
    dt : float
        Time step [s].
    theta : float
        Time-integration parameter (0.5 = Crank-Nicolson, 1 = backward Euler).
    initial_pressure : float
        Uniform initial pressure [Pa]; the initial radius is the wall law's equilibrium.
    wall_thickness : float or ndarray, optional
        Wall thickness h [m] for the thin-wall hoop stress p R / h.
    newton_tol : float
        Relative update tolerance of Newton's method.
    max_newton : int
        Iteration limit; a step that does not converge raises RuntimeError.
    reuse_jacobian : bool
        Modified Newton: keep a factorised tangent across iterations and steps while the
        iteration contracts (see :meth:`step`); False rebuilds it at every iteration.
    max_contraction : float
        Largest accepted ratio of successive update norms with a reused tangent; above it
        the tangent is refactorised at the current iterate.
    initial_velocity : callable, optional
        u0(eta, z) [m/s] on node arrays (default 0).

    Attributes read by the compiled step (:class:`~.stepper.AxisymStepper`): ``element_mass``
    (rho int phi_k phi_j per element, (nelems, k, k)), ``keep_block`` (per pattern block, 0 on
    the Dirichlet rows it drops), ``S_old`` (the spatial residual at the committed state),
    ``lu_fresh`` (the factorised tangent is the current step's), :meth:`shear_viscosity` and
    :meth:`inlet_values`.
    """

    def __init__(self, mesh: AxisymmetricMesh, blood: Any, wall_law: Any,
                 inlet: Union[FlowInlet, PressureBoundary],
                 outlet: Union[WindkesselOutlet, PressureBoundary], dt: float,
                 theta: float = 0.5, initial_pressure: float = 0.0,
                 wall_thickness: Optional[Union[float, np.ndarray]] = None,
                 newton_tol: float = 1e-8, max_newton: int = 12,
                 reuse_jacobian: bool = True, max_contraction: float = 0.2,
                 initial_velocity: Optional[Callable[[np.ndarray, np.ndarray], np.ndarray]]
                 = None) -> None:
        _check_inputs(mesh, wall_law, inlet, outlet, dt, theta)
        self.mesh, self.blood, self.wall = mesh, blood, wall_law
        self._wall_history = type(wall_law).update_state is not TubeLaw.update_state
        self.inlet, self.outlet = inlet, outlet
        self.dt, self.theta = float(dt), float(theta)
        self.rho = float(blood.density)
        self.newton_tol, self.max_newton = newton_tol, max_newton
        self.reuse_jacobian, self.max_contraction = bool(reuse_jacobian), float(max_contraction)
        self._lu, self.lu_fresh, self.factorizations = None, False, 0
        self.wall_thickness = wall_thickness
        self._layout()
        self._build_pattern()
        self._mass_matrix()
        self._init_state(initial_pressure, initial_velocity)
        self.newton_iterations = 0
        self._kernel = AxisymStepper(self)

    # ------------------------------------------------------------------ set-up
    def _layout(self) -> None:
        m = self.mesh
        self.iP, self.iR = m.n_nodes, m.n_nodes + m.n_zn
        self.iC = m.n_nodes + 2 * m.n_zn
        self.has_wk = isinstance(self.outlet, WindkesselOutlet)
        self.n = self.iC + (1 if self.has_wk else 0)
        self.flow_inlet = isinstance(self.inlet, FlowInlet)
        self.in_nodes = m.section_nodes(0)
        self.out_nodes = m.section_nodes(m.n_zn - 1)
        inlet_dir = self.in_nodes[:-1] if self.flow_inlet else np.zeros(0, int)
        self.dirichlet = np.concatenate([m.wall_nodes, inlet_dir])
        self.inlet_dir = inlet_dir
        keep = np.ones(self.n)
        keep[self.dirichlet] = 0.0
        self.keep = keep
        self.R_ref = np.sqrt(np.asarray(self.wall.A_ref, dtype=float) / np.pi) \
            if hasattr(self.wall, 'A_ref') else None
        if self.flow_inlet:
            self._inlet_profile = _inlet_profile(self.inlet, self.blood, self.R_ref, m)

    def _build_pattern(self) -> None:
        m, iP, iR, iC = self.mesh, self.iP, self.iR, self.iC
        t, tz, tz1 = m.t, m.tz, m.tz1
        sec = np.arange(m.n_eta)
        ucols = (tz1[:, :, None] * m.n_eta + sec[None, None, :]).reshape(m.n_z, -1)
        b = np.arange(m.n_zn)
        empty = np.zeros(0, int)
        wk = self.has_wk
        o, N = self.out_nodes, m.n_zn - 1
        blocks = [
            (t[:, :, None], t[:, None, :]),                  # 0 momentum-u
            (t[:, :, None], iR + tz[:, None, :]),            # 1 momentum-R
            (t[:, :, None], iP + tz[:, None, :]),            # 2 momentum-p
            (iP + tz1[:, :, None], iR + tz1[:, None, :]),    # 3 mass-R
            (iP + tz1[:, :, None], ucols[:, None, :]),       # 4 mass-u
            (iR + b, iP + b),                                # 5 wall-p
            (iR + b, iR + b),                                # 6 wall-R
            (self.dirichlet, self.dirichlet),                # 7 Dirichlet rows
            (self.inlet_dir, np.full(self.inlet_dir.size, iR)),   # 8 inlet-R0
            (o[:, None] if wk else empty, o[None, :] if wk else empty),     # 9 WK traction-u
            (o if wk else empty, np.full(o.size if wk else 0, iR + N)),    # 10 traction-R
            (o if wk else empty, np.full(o.size if wk else 0, iC)),        # 11 traction-pc
            (np.full(o.size + 2 if wk else 0, iC),
             np.concatenate([o, [iR + N, iC]]) if wk else empty),         # 12 WK row
        ]
        self.pattern = SparsePattern(blocks, self.n)
        self.keep_block = [self.keep[r] for r in self.pattern.block_rows]

    def _mass_matrix(self) -> None:
        m = self.mesh
        ph, de, dz, ps, dp = m.phi, m.dphi_dxi, m.dphi_dzeta, m.psi, m.dpsi

        def prod(a, b):
            return (a[:, None, :] * b[None, :, :]).reshape(-1, a.shape[1]).T   # (Q, ka*kb)
        self._products = {'pp': prod(ph, ph), 'pz': prod(ph, dz), 'pe': prod(ph, de),
                          'ee': prod(de, de), 'pd': prod(ph, dp), 'pq': prod(ph, ps),
                          'eq': prod(de, ps), 'zq': prod(dz, ps)}
        Me = self.rho * np.einsum('kq,jq,eq->ekj', m.phi, m.phi, m.dx * m.eta_q)
        self.element_mass = Me
        from scipy import sparse
        rows = np.broadcast_to(m.t[:, :, None], Me.shape).ravel()
        cols = np.broadcast_to(m.t[:, None, :], Me.shape).ravel()
        self._M = sparse.csr_matrix((Me.ravel(), (rows, cols)), shape=(m.n_nodes, m.n_nodes))

    def _init_state(self, p0: float,
                    u0: Optional[Callable[[np.ndarray, np.ndarray], np.ndarray]]) -> None:
        m = self.mesh
        P = np.full(m.n_zn, float(p0))
        A = self.wall.area(P)
        R = np.sqrt(A / np.pi)
        if self.R_ref is None:
            self.R_ref = R.copy()
        U = np.zeros(m.n_nodes)
        if u0 is not None:
            ee, zz = np.meshgrid(m.eta, m.z, indexing='xy')
            U = np.asarray(u0(ee.ravel(), zz.ravel()), dtype=float).copy()
        U[m.wall_nodes] = 0.0
        self.x = np.concatenate([U, P, R, [p0] if self.has_wk else []])
        self.t = 0.0
        self._history = [self.x.copy()]
        self.wall_state = self.wall.init_state(A)
        self.S_old = self._spatial(self.x, self.t, jac=False)[0]

    # ------------------------------------------------------------------ physics
    def _split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        pc = x[self.iC] if self.has_wk else 0.0
        return x[:self.iP], x[self.iP:self.iR], x[self.iR:self.iC], pc

    def shear_viscosity(self, gdot: np.ndarray,
                        derivative: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Viscosity mu(gdot) [Pa s] and, for the tangent, d mu / d gdot [Pa s^2].

        One model call when it has ``viscosity_and_derivative``; none for the derivative
        when only a residual is needed.
        """
        if not derivative:
            return np.asarray(self.blood.viscosity(gdot), dtype=float) * np.ones_like(gdot), None
        if hasattr(self.blood, 'viscosity_and_derivative'):
            mu, dmu = self.blood.viscosity_and_derivative(gdot)
            return (np.asarray(mu, dtype=float) * np.ones_like(gdot),
                    np.asarray(dmu, dtype=float) * np.ones_like(gdot))
        mu = np.asarray(self.blood.viscosity(gdot), dtype=float) * np.ones_like(gdot)
        if hasattr(self.blood, 'viscosity_derivative'):
            dmu = np.asarray(self.blood.viscosity_derivative(gdot), dtype=float)
        else:
            h = 1e-6 * (1.0 + gdot)
            dmu = (np.asarray(self.blood.viscosity(gdot + h)) -
                   np.asarray(self.blood.viscosity(np.maximum(gdot - h, 0.0)))) / \
                  (gdot + h - np.maximum(gdot - h, 0.0))
        return mu, dmu * np.ones_like(gdot)

    def _section_flux(self, U: np.ndarray) -> np.ndarray:
        """Ubar_b = int_0^1 u eta d eta at every z-node (n_zn,)."""
        m = self.mesh
        return U.reshape(m.n_zn, m.n_eta) @ m.section_weights

    def _momentum(self, U, P, R, jac):
        """Element residuals (E, 9) and tangent blocks of the spatial momentum operator."""
        m, rho = self.mesh, self.rho
        Ue, Re, Pe = U[m.t], R[m.tz], P[m.tz]
        ge, gz = (2.0 / m.h_eta)[:, None], (2.0 / m.h_z)[:, None]
        u = Ue @ m.phi
        ue, uz = (Ue @ m.dphi_dxi) * ge, (Ue @ m.dphi_dzeta) * gz
        Rq, Rz, pq = Re @ m.psi, (Re @ m.dpsi) * gz, Pe @ m.psi
        eta, W = m.eta_q, m.dx
        gdot = np.abs(ue) / Rq
        mu, dmu = self.shear_viscosity(gdot, derivative=jac)
        s = eta * Rz / Rq
        adv = uz - s * ue
        f0 = W * rho * u * adv * eta
        f1 = W * mu * eta * ue / Rq ** 2
        f2 = -W * pq * eta
        Fe = f0 @ m.phi.T + ge * (f1 @ m.dphi_dxi.T) + gz * (f2 @ m.dphi_dzeta.T)
        if not jac:
            return Fe, None
        # products of basis functions (kj, Q) precomputed on the reference element: every
        # element integral is then one (E, Q) @ (Q, 81) matrix product (BLAS)
        B = self._products
        c0 = W * rho * eta
        Juu = (adv * c0) @ B['pp'] + gz * ((c0 * u) @ B['pz']) - ge * ((c0 * u * s) @ B['pe']) \
            + ge ** 2 * ((W * eta * (mu + dmu * gdot) / Rq ** 2) @ B['ee'])
        cR = -c0 * u * ue * eta
        JuR = gz * ((cR / Rq) @ B['pd']) - (cR * Rz / Rq ** 2) @ B['pq'] \
            + ge * ((-W * eta * ue * (dmu * gdot + 2.0 * mu) / Rq ** 3) @ B['eq'])
        Jup = gz * ((-W * eta) @ B['zq'])
        E = m.nelems
        Juu, JuR, Jup = Juu.reshape(E, 9, 9), JuR.reshape(E, 9, 3), Jup.reshape(E, 9, 3)
        return Fe, (Juu, JuR, Jup)

    def _mass_flux(self, U, R, jac):
        """Spatial part of the section-mass rows: int psi_i dq/dz dz, (n_z, 3), + tangent."""
        m = self.mesh
        Ub = self._section_flux(U)
        g = (2.0 / m.hz1)[:, None]
        Rq, Rz = R[m.tz1] @ m.psi1, (R[m.tz1] @ m.dpsi1) * g
        Uq, Uz = Ub[m.tz1] @ m.psi1, (Ub[m.tz1] @ m.dpsi1) * g
        qz = 2.0 * np.pi * (2.0 * Rq * Rz * Uq + Rq ** 2 * Uz)
        Fe = (m.dz1 * qz) @ m.psi1.T
        if not jac:
            return Fe, None
        dpsi = m.dpsi1[None] * g[:, :, None]                          # (n_z, 3, nq)
        w = 2.0 * np.pi * m.dz1
        JR = (np.einsum('iq,mq,eq->eim', m.psi1, m.psi1, w * 2.0 * (Rz * Uq + Rq * Uz))
              + np.einsum('iq,emq,eq->eim', m.psi1, dpsi, w * 2.0 * Rq * Uq))
        JUb = (np.einsum('iq,bq,eq->eib', m.psi1, m.psi1, w * 2.0 * Rq * Rz)
               + np.einsum('iq,ebq,eq->eib', m.psi1, dpsi, w * Rq ** 2))
        JU = JUb[:, :, :, None] * m.section_weights[None, None, None, :]
        return Fe, (JR, JU.reshape(m.n_z, 3, -1))

    def _boundary_pressures(self, x, t):
        """Traction pressures p*_0, p*_L [Pa] and the outlet flow q_L [m^3/s]."""
        U, P, R, pc = self._split(x)
        qL = 2.0 * np.pi * R[-1] ** 2 * self._section_flux(U)[-1]
        p_in = 0.0 if self.flow_inlet else float(self.inlet.pressure(t))
        if self.has_wk:
            p_out = pc + self.outlet.R1 * qL
        else:
            p_out = float(self.outlet.pressure(t))
        return p_in, p_out, qL

    def _spatial(self, x, t, jac):
        """Spatial operator S(x, t) over all evolution rows, and its tangent blocks."""
        m = self.mesh
        U, P, R, pc = self._split(x)
        Fm, Jm = self._momentum(U, P, R, jac)
        Fq, Jq = self._mass_flux(U, R, jac)
        S = np.zeros(self.n)
        S[:self.iP] = scatter(m.n_nodes, m.t, Fm)
        S[self.iP:self.iR] = scatter(m.n_zn, m.tz1, Fq)
        p_in, p_out, qL = self._boundary_pressures(x, t)
        w = m.section_weights
        S[self.out_nodes] += w * p_out
        S[self.in_nodes] -= w * p_in
        if self.has_wk:
            S[self.iC] = -(qL - (pc - self.outlet.venous_pressure) / self.outlet.R2)
        return S, (Jm, Jq)

    # ------------------------------------------------------------------ Newton step
    def _residual_jacobian(self, x, jac):
        """Residual F(x) of the step from the committed state to t + dt, and its tangent."""
        th, dt = self.theta, self.dt
        t1 = self.t + dt
        U, P, R, pc = self._split(x)
        U0, _, R0, pc0 = self._split(self.x)
        S, (Jm, Jq) = self._spatial(x, t1, jac)
        self._S_last = S
        F = th * S + (1.0 - th) * self.S_old
        F[:self.iP] += self._M @ (U - U0) / dt
        F[self.iP:self.iR] += self._area_rate(R, R0)
        A = np.pi * R ** 2
        p_w, dpdA = self.wall.pressure(A, self.wall_state, dt)
        wscale = 1.0 / (dpdA * 2.0 * np.pi * R)
        F[self.iR:self.iC] = (P - p_w) * wscale
        F[self.dirichlet] = U[self.dirichlet]
        if self.flow_inlet:
            g = self.inlet_values(t1)
            F[self.inlet_dir] -= (self.R_ref[0] / R[0]) ** 2 * g
        if self.has_wk:
            o = self.outlet
            F[self.iC] = o.R2 * (F[self.iC] + o.C * (pc - pc0) / dt)
        if not jac:
            return F, None
        return F, self._jacobian(x, Jm, Jq, wscale, dpdA, t1)

    def inlet_values(self, t1: float) -> np.ndarray:
        """Inlet nodal velocities at t1 at the reference radius, cached for the step."""
        if getattr(self, '_g_cache', (None,))[0] != t1:
            self._g_cache = (t1, self._inlet_profile(t1))
        return self._g_cache[1]

    def _area_rate(self, R, R0):
        m = self.mesh
        dA = np.pi * ((R[m.tz1] @ m.psi1) ** 2 - (R0[m.tz1] @ m.psi1) ** 2) / self.dt
        return scatter(m.n_zn, m.tz1, (m.dz1 * dA) @ m.psi1.T)

    def _jacobian(self, x, Jm, Jq, wscale, dpdA, t1):
        m, th, dt = self.mesh, self.theta, self.dt
        U, P, R, pc = self._split(x)
        Juu, JuR, Jup = Jm
        JqR, JqU = Jq
        Rq = R[m.tz1] @ m.psi1
        JA = np.einsum('iq,mq,eq->eim', m.psi1, m.psi1, m.dz1 * 2.0 * np.pi * Rq) / dt
        data = [self.element_mass / dt + th * Juu, th * JuR, th * Jup, JA + th * JqR, th * JqU,
                wscale, -dpdA * 2.0 * np.pi * R * wscale, np.ones(self.dirichlet.size)]
        if self.flow_inlet:
            g = self.inlet_values(t1)
            data.append(2.0 * self.R_ref[0] ** 2 / R[0] ** 3 * g)
        else:
            data.append(np.zeros(0))
        data += self._windkessel_blocks(U, R, pc)
        masked = (0, 1, 2, 3, 4, 9, 10, 11)   # evolution rows: dropped on Dirichlet rows
        data = [np.ravel(d) * self.keep_block[i] if i in masked else d
                for i, d in enumerate(data)]
        return self.pattern.matrix(data)

    def _windkessel_blocks(self, U, R, pc):
        if not self.has_wk:
            return [np.zeros(0)] * 4
        m, th, o = self.mesh, self.theta, self.outlet
        w = m.section_weights
        Ub = self._section_flux(U)[-1]
        dq_du = 2.0 * np.pi * R[-1] ** 2 * w
        dq_dR = 4.0 * np.pi * R[-1] * Ub
        trac_u = th * o.R1 * w[:, None] * dq_du[None, :]
        trac_R = th * o.R1 * w * dq_dR
        trac_c = th * w
        row = o.R2 * np.concatenate([-th * dq_du, [-th * dq_dR, o.C / self.dt + th / o.R2]])
        return [trac_u, trac_R, trac_c, row]

    def step(self, guess: Optional[np.ndarray] = None) -> int:
        """Advance one time step dt; returns the number of Newton iterations.

        ``guess`` (shape (n,)), e.g. the solution of an earlier coupling iteration of the
        same step, replaces the extrapolated starting iterate.

        Modified Newton (``reuse_jacobian=True``, the default): the factorised tangent of an
        earlier iterate, possibly of an earlier step, is reused while the iteration contracts
        by at least ``max_contraction`` per iteration; otherwise the tangent is rebuilt and
        refactorised at the current iterate (full Newton as the fallback). The iteration
        stops when the scaled update, or the error estimate theta/(1 - theta) |dx| of a
        linearly converging iteration with observed contraction theta, is below
        ``newton_tol`` (Hairer & Wanner 1996, Solving ODEs II, section IV.8, eq. 8.10).

        Raises
        ------
        AxisymmetricDivergence
            A RuntimeError: Newton's method did not converge within ``max_newton``
            iterations, an update was not finite or the radius became non-positive.
        """
        x = self._predict() if guess is None else np.array(guess, dtype=float)
        x_start = x.copy()
        key = (self.newton_tol, self.max_newton, self.reuse_jacobian, self.max_contraction)
        if getattr(self, '_opts', (None,))[0] != key:
            self._opts = (key, np.array(key, dtype=float))
        refactor = self._lu is None or not self.reuse_jacobian or self._lu_dt != self.dt
        status, it, nfact, S, scale = self._kernel.newton(x, refactor, self._opts[1])
        if nfact:
            self.factorizations += nfact
            self._lu, self.lu_fresh, self._lu_dt = self._kernel.lu, True, self.dt
        self._S_last = S
        if status == kernels.NOT_FINITE:
            self._diverged(self._kernel.dx, scale, 'the Newton update is not finite')
        elif status != kernels.OK:
            x, it = self._damped_newton(x_start, scale)
        if x[self.iR:self.iC].min() <= 0.0:
            self._diverged(np.where(x[:self.iC] <= 0.0, 1.0, 0.0), np.ones(self.iC),
                           'the wall radius became non-positive')
        self._commit(x)
        self.newton_iterations = it
        return it

    def _damped_newton(self, x: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, int]:
        """Damped Newton, the fallback when the plain iteration stalls.

        A fresh tangent, pivoted afresh, at every iterate and step-length halving until the
        natural monotonicity test
        |J^-1 F(x + lam dx)| <= (1 - lam/2) |dx| holds (Deuflhard 2004, Newton Methods for
        Nonlinear Problems, section 3.3). Needed, e.g., for a regularised yield-stress
        (Casson) blood, whose viscosity varies over decades within a step.
        """
        it = 0
        for it in range(1, 3 * self.max_newton + 1):
            self._refactor(x, reorder=True)
            dx = self._kernel.solve(-self._residual(x))
            nrm = float(np.max(np.abs(dx) / scale))
            if not np.isfinite(nrm):
                break
            if nrm <= self.newton_tol:
                return x + dx, it
            lam = 1.0
            while lam >= 1.0 / 64.0:
                trial = x + lam * dx
                if np.min(trial[self.iR:self.iC]) > 0.0:
                    corr = self._kernel.solve(-self._residual(trial))
                    if float(np.max(np.abs(corr) / scale)) <= (1.0 - 0.5 * lam) * nrm:
                        break
                lam *= 0.5
            x = trial
        self._diverged(dx, scale, f'Newton did not converge in {self.max_newton} iterations '
                       '(nor damped); reduce dt')
        raise AssertionError('unreachable')

    def _diverged(self, dx: np.ndarray, scale: np.ndarray, detail: str) -> None:
        """Raise AxisymmetricDivergence at the z-node of the largest scaled update."""
        bad = np.abs(dx[:self.iC]) / scale[:self.iC]
        dof = int(np.argmax(np.where(np.isfinite(bad), bad, np.inf)))
        if dof < self.iP:
            node, quantity = dof // self.mesh.n_eta, 'axial velocity'
        else:
            node = (dof - self.iP) % self.mesh.n_zn
            quantity = 'pressure' if dof < self.iR else 'wall radius'
        raise AxisymmetricDivergence(f'axisymmetric model: {detail} at t = '
                                     f'{self.t + self.dt:.6g} s', float(self.mesh.z[node]),
                                     quantity)

    def save_state(self) -> dict[str, Any]:
        """Snapshot of everything that evolves in time (fields, wall history, time)."""
        return {'x': self.x.copy(), 't': self.t, 'history': [h.copy() for h in self._history],
                'wall_state': copy.deepcopy(self.wall_state), 'S_old': self.S_old.copy()}

    def restore_state(self, state: dict[str, Any]) -> None:
        """Return to a snapshot of :meth:`save_state` (the factorised tangent is kept)."""
        self.x, self.t = state['x'].copy(), state['t']
        self._history = [h.copy() for h in state['history']]
        self.wall_state = copy.deepcopy(state['wall_state'])
        self.S_old = state['S_old'].copy()
        self._g_cache = (None,)

    def set_outlet(self, outlet: WindkesselOutlet) -> None:
        """Replace the Windkessel parameters (e.g. a resistance scale) from the next step."""
        if not (self.has_wk and isinstance(outlet, WindkesselOutlet)):
            raise ValueError('set_outlet needs a vessel built with a WindkesselOutlet and a '
                             'WindkesselOutlet')
        self.outlet = outlet
        self._lu = None

    def _refactor(self, x: np.ndarray, reorder: bool = False) -> None:
        """Build the tangent at ``x`` and factorise it (compiled, fixed-order sparse LU).

        ``reorder``: pivot afresh on this tangent (SuperLU) rather than in the kept order.
        """
        self._S_last = self._kernel.refactor(x, reorder)
        self._lu = self._kernel.lu
        self.lu_fresh, self._lu_dt = True, self.dt
        self.factorizations += 1

    def _residual(self, x: np.ndarray) -> np.ndarray:
        """Compiled residual F(x) of the step (``_residual_jacobian`` is its reference)."""
        F, self._S_last, _ = self._kernel.evaluate(x, tangent=False)
        return F

    def _predict(self) -> np.ndarray:
        """Starting iterate: quadratic extrapolation of the last three committed states."""
        h = self._history
        if len(h) >= 3:
            return 3.0 * (h[-1] - h[-2]) + h[-3]
        if len(h) == 2:
            return 2.0 * h[-1] - h[-2]
        return self.x.copy()

    def _update_scale(self) -> np.ndarray:
        U, P, R, pc = self._split(self.x)
        su = max(np.max(np.abs(U)), 1e-3)
        # pressure of a near-rigid wall carries round-off of order eps * A dp/dA: the floor
        # 1e-6 A dp/dA keeps the test above it (1e-8 * 1e-6 * K/2 << 1 Pa for K < 1e14 Pa)
        A = np.pi * R ** 2
        _, dpdA = self.wall.pressure(A, self.wall_state, self.dt)
        sp = max(np.max(np.abs(P)), 1.0, 1e-6 * np.max(dpdA * A))
        scale = np.empty(self.n)
        scale[:self.iP] = su
        scale[self.iP:self.iR] = sp
        scale[self.iR:self.iC] = np.max(R)
        if self.has_wk:
            scale[self.iC] = sp
        return scale

    def _commit(self, x: np.ndarray) -> None:
        t1 = self.t + self.dt
        if self._wall_history:
            R = x[self.iR:self.iC]
            self.wall_state = self.wall.update_state(np.pi * R ** 2, self.wall_state, self.dt)
        self.x = x
        self.t = t1
        self._history = (self._history + [x.copy()])[-3:]
        self.S_old = self._S_last   # the last residual was evaluated at x, at t1

    def run(self, t_end: float, callback: Optional[Callable[['AxisymmetricVessel'], None]]
            = None) -> None:
        """Step until ``t`` reaches ``t_end`` [s], calling ``callback(self)`` after each step."""
        nsteps = int(round((t_end - self.t) / self.dt))
        for _ in range(nsteps):
            self.step()
            if callback is not None:
                callback(self)

    # ------------------------------------------------------------------ outputs
    @property
    def velocity(self) -> np.ndarray:
        """Nodal axial velocity u [m/s], shape (n_zn, n_eta) (axis to wall)."""
        return self.x[:self.iP].reshape(self.mesh.n_zn, self.mesh.n_eta)

    @property
    def pressure(self) -> np.ndarray:
        """Nodal pressure p(z) [Pa], shape (n_zn,)."""
        return self.x[self.iP:self.iR]

    @property
    def radius(self) -> np.ndarray:
        """Nodal wall radius R(z) [m], shape (n_zn,)."""
        return self.x[self.iR:self.iC]

    @property
    def flow(self) -> np.ndarray:
        """Nodal flow rate q(z) = 2 pi R^2 int_0^1 u eta d eta [m^3/s], shape (n_zn,)."""
        return 2.0 * np.pi * self.radius ** 2 * self._section_flux(self.x[:self.iP])

    @property
    def windkessel_pressure(self) -> float:
        """Windkessel capacitor pressure p_c [Pa] (NaN without a Windkessel outlet)."""
        return float(self.x[self.iC]) if self.has_wk else float('nan')

    def volume(self) -> float:
        """Lumen volume int pi R_h^2 dz [m^3] (exact Gauss quadrature of the interpolant)."""
        m = self.mesh
        return float(np.sum(m.dz1 * np.pi * (self.radius[m.tz1] @ m.psi1) ** 2))

    def wall_shear_stress(self) -> np.ndarray:
        """Wall shear stress tau_w = -tau_rz(R) = -mu du/dr at r = R [Pa], shape (n_zn,).

        Positive when the fluid drags the wall forward (+z); tau_rz = mu du/dr itself is
        negative for forward flow. du/d eta at eta = 1 is the derivative of the quadratic
        wall element.
        """
        m = self.mesh
        u = self.velocity[:, -3:]
        h = m.eta[-1] - m.eta[-3]
        due = (0.5 * u[:, 0] - 2.0 * u[:, 1] + 1.5 * u[:, 2]) * 2.0 / h
        dudr = due / self.radius
        mu, _ = self.shear_viscosity(np.abs(dudr), derivative=False)
        return -mu * dudr

    def hoop_stress(self) -> np.ndarray:
        """Thin-wall circumferential stress sigma_tt = p R / h [Pa], shape (n_zn,).

        Laplace's law for a thin cylinder; needs ``wall_thickness``.
        """
        if self.wall_thickness is None:
            raise ValueError('hoop_stress needs wall_thickness [m] in the constructor')
        return self.pressure * self.radius / self.wall_thickness

    def profile(self, z: float) -> tuple[np.ndarray, np.ndarray]:
        """Velocity profile at axial position ``z`` [m]: radii r [m] and u(r) [m/s]."""
        nodes, w = self.mesh.locate(z)
        u = w @ self.velocity[nodes]
        R = w @ self.radius[nodes]
        return self.mesh.eta * R, u

    def at(self, z: float, field: np.ndarray) -> float:
        """Quadratic interpolation of a nodal z-field (n_zn,) at position ``z`` [m]."""
        nodes, w = self.mesh.locate(z)
        return float(w @ np.asarray(field)[nodes])


def _check_inputs(mesh, wall_law, inlet, outlet, dt, theta) -> None:
    if dt <= 0.0:
        raise ValueError('dt must be positive [s]')
    if not 0.5 <= theta <= 1.0:
        raise ValueError('theta must be in [0.5, 1] (0.5 = Crank-Nicolson)')
    if not isinstance(inlet, (FlowInlet, PressureBoundary)):
        raise ValueError('inlet must be a FlowInlet or a PressureBoundary')
    if not isinstance(outlet, (WindkesselOutlet, PressureBoundary)):
        raise ValueError('outlet must be a WindkesselOutlet or a PressureBoundary')
    A_ref = getattr(wall_law, 'A_ref', None)
    if A_ref is not None and np.size(A_ref) not in (1, mesh.n_zn):
        raise ValueError(f'wall_law has {np.size(A_ref)} nodes; the mesh has {mesh.n_zn} '
                         'z-nodes (build it with from_specs over mesh.z)')


def _inlet_profile(inlet: FlowInlet, blood: Any, R_ref: np.ndarray,
                   mesh: AxisymmetricMesh) -> Callable[[float], np.ndarray]:
    """g(t): inlet nodal velocities (axis .. last node before the wall) at radius R_ref[0].

    Scaled so that the discrete flux 2 pi R_ref^2 sum_a m_a g_a equals Q(t) exactly; the
    solver multiplies by (R_ref / R_0)^2 so the flux is exact at the actual inlet radius.
    """
    eta, w = mesh.eta, mesh.section_weights
    R0 = float(np.atleast_1d(R_ref)[0])
    if callable(inlet.profile):
        base = np.asarray(inlet.profile(eta), dtype=float)
    elif inlet.profile in ('parabolic', 'womersley'):
        base = 1.0 - eta ** 2
    else:
        raise ValueError("FlowInlet.profile must be 'parabolic', 'womersley' or a callable")
    base = base / (2.0 * np.pi * R0 ** 2 * (w @ base))
    if inlet.profile == 'womersley':
        if inlet.period is None:
            raise ValueError("FlowInlet.period [s] is needed for the 'womersley' profile")
        mu0 = float(np.mean(blood.viscosity(np.array([100.0]))))
        wom = WomersleyFlowProfile(inlet.flow, inlet.period, R0, blood.density, mu0)
        B = wom.basis(eta)

        def g(t: float) -> np.ndarray:
            uw = wom.velocity(eta, t, B)
            uw[-1] = 0.0
            err = float(inlet.flow(t)) - 2.0 * np.pi * R0 ** 2 * (w @ uw)
            return (uw + err * base)[:-1]
        return g
    return lambda t: float(inlet.flow(t)) * base[:-1]
