"""Numpy reference of the 1D system: the test oracle of the compiled step (``kernels``).

Only tests import this module (``test/package/test_architecture.py`` checks): a run evaluates every
row with :mod:`hemo_ros.oned.kernels`; ``test/oned/test_kernels.py`` checks that both give the
same residual and tangent to round-off, and ``test/oned/test_tangent.py`` checks this tangent
against finite differences of this residual.

:class:`GalerkinOperator`: vectorised Galerkin assembly of the 1D mass and momentum equations.

Weak form on quadratic elements, for every test function N_i:

    mass:      int N_i (dA/dt + dq/dz) dz = 0
    momentum:  int N_i (dq/dt + d(delta q^2/A)/dz + (A/rho) (dp/dz + g_s) + K_R q/A) dz = 0

with K_R = k0 + k1 sqrt(A) per element (see ``profiles``) and g_s = (s_lin + s_quad |q|) q
the pressure gradient of a lumped stenosis loss spread over its elements (zero elsewhere;
see ``lesions``). Python loops run only over
the 3 x 3 local basis pairs at set-up; every evaluation is broadcast over
(elements, quadrature points). :class:`BoundaryReference`: the rows of
:class:`~hemo_ros.oned.conditions.BoundaryRows`. :class:`SystemReference`: the whole scaled
residual and tangent of a :class:`~hemo_ros.oned.simulation.Simulation`'s next step.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np
from scipy.sparse import csc_matrix

from hemo_ros.blocks.kernels import circuit_residual, circuit_values
from hemo_ros.laws.blood import blood_from_case
from hemo_ros.laws.profiles import shear_thinning_friction
from hemo_ros.numerics.timestepping import TimeScheme
from hemo_ros.oned.conditions import BoundaryRows
from hemo_ros.oned.elements import galerkin_pattern, line_quadrature, lumped_mass
from hemo_ros.oned.network import A_, P_, Q_


class GalerkinOperator:
    """Element integrals of the 1D equations for all vessels at once.

    Parameters
    ----------
    enodes : ndarray of int, shape (nelems, 3)
        Global node indices of each element.
    length : ndarray, shape (nelems,)
        Element lengths [m].
    delta, k0, k1 : ndarray, shape (nelems,)
        Momentum-flux coefficient [-] and friction coefficients (K_R = k0 + k1 sqrt(A)).
    density : float
        Blood density [kg/m^3].
    nnodes : int
        Total number of nodes.
    friction : callable, optional
        ``friction(q, A) -> (K_R, dK_dq, dK_dA)`` at the quadrature points, for blood whose
        friction depends on the flow (shear-thinning); default: K_R = k0 + k1 sqrt(A).
    """

    def __init__(self, enodes: np.ndarray, length: np.ndarray, delta: np.ndarray,
                 k0: np.ndarray, k1: np.ndarray, density: float, nnodes: int,
                 friction: Callable | None = None) -> None:
        quad = line_quadrature(length)
        self.N, dN = quad.N, quad.dN                            # (3, nqp)
        self.enodes, self.nnodes, self.rho = enodes, nnodes, density
        self.friction = friction or self._newtonian_friction
        self._any_k1 = bool(np.any(k1 != 0.0))
        self.delta, self.k0, self.k1 = delta[:, None], k0[:, None], k1[:, None]
        # stenosis loss gradient coefficients per element [Pa s/m^4], [Pa s^2/m^7]; set in place
        self.s_lin, self.s_quad = np.zeros(enodes.shape[0]), np.zeros(enodes.shape[0])
        self.dz = quad.dz[:, None]                             # dxi/dz (nelems, 1)
        self.dN = dN                                           # (3, nqp)
        self.W = quad.W                                        # weights * detJ
        self.NN = (self.N[:, None, :] * self.N[None, :, :]).reshape(9, -1).T   # (nqp, 9)
        self.NdN = (self.N[:, None, :] * dN[None, :, :]).reshape(9, -1).T     # (nqp, 9)
        self.mass_local = quad.mass_local                      # (nelems, 9)
        self.lumped = lumped_mass(enodes, quad, nnodes)
        self.rows, self.cols = galerkin_pattern(enodes)
        self._scatter_index = (2 * enodes[:, None, :] + np.arange(2)[None, :, None]).ravel()
        # rows: A of every element, then q, then p (field-major), columns the 3 nodes
        self._gather = (3 * enodes[None, :, :] + np.array([A_, Q_, P_])[:, None, None]
                        ).reshape(-1, 3)
        self._NT = np.ascontiguousarray(self.N.T)                # (nqp, 3)

    def _newtonian_friction(self, q: np.ndarray, A: np.ndarray) -> tuple[np.ndarray, ...]:
        """K_R = k0 + k1 sqrt(A) [m^2/s] and its derivatives w.r.t. q and A."""
        if not self._any_k1:
            return self.k0, 0.0, 0.0
        sA = np.sqrt(A)
        return self.k0 + self.k1 * sA, 0.0, 0.5 * self.k1 / sA

    def _at_points(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """A, dA/dz, q, dq/dz, dp/dz at the quadrature points, each (nelems, nqp).

        One gather of the (field, element) nodal rows and two matrix products with N and
        dN/dxi, so every result is a contiguous (nelems, nqp) block.
        """
        X = x[self._gather]                                      # (3 * nelems, 3)
        ne = self.enodes.shape[0]
        V = (X[:2 * ne] @ self.N).reshape(2, ne, -1)             # A, q
        D = (X @ self.dN).reshape(3, ne, -1) * self.dz           # dA, dq, dp per dz
        return V[0], D[A_], V[1], D[Q_], D[P_]

    def _integrands(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """A, q and the spatial terms of the mass and momentum equations at the points."""
        A, dA, q, dq, dp = self._at_points(x)
        K = self.friction(q, A)[0]
        g_s = (self.s_lin[:, None] + self.s_quad[:, None] * np.abs(q)) * q
        fM = (self.delta * (2.0 * q * dq / A - q * q * dA / (A * A)) + A * (dp + g_s) / self.rho
              + K * q / A)
        return A, q, dq, fM

    def old_terms(self, x_old: np.ndarray, x_older: np.ndarray, dt: float,
                  scheme: TimeScheme) -> np.ndarray:
        """The known part of the time-discrete integrands, shape (nelems, 2, nqp)."""
        A, q, fm, fM = self._integrands(x_old)
        w_old = scheme.old_weight
        old = np.stack([scheme.a1 * A / dt + w_old * fm, scheme.a1 * q / dt + w_old * fM],
                       axis=1)
        if scheme.a2:
            pts = self._at_points(x_older)
            A2, q2 = pts[0], pts[2]
            old += np.stack([scheme.a2 * A2 / dt, scheme.a2 * q2 / dt], axis=1)
        return old

    def residual_rows(self, x: np.ndarray, x_old: np.ndarray, old: np.ndarray, dt: float,
                      scheme: TimeScheme) -> tuple[np.ndarray, np.ndarray]:
        """Galerkin mass and momentum residuals of the time-discrete system, (nnodes,) each.

        ``old`` comes from ``old_terms`` at the start of the step.
        """
        c = scheme.a0 / dt
        f = old.copy()
        for tau, w in scheme.gauss:
            A, q, fm, fM = self._integrands(x if tau == 1.0 else x_old + tau * (x - x_old))
            f += np.stack([w * fm, w * fM], axis=1)
        if scheme.gauss[-1][0] != 1.0:
            A, _, q, _, _ = self._at_points(x)
        f += np.stack([c * A, c * q], axis=1)
        nqp = self.W.shape[1]
        local = (self.W[:, None, :] * f).reshape(-1, nqp) @ self._NT     # (nelems * 2, 3)
        out = np.bincount(self._scatter_index, local.ravel(), 2 * self.nnodes)
        return out[0::2], out[1::2]

    def mass_times(self, a: np.ndarray) -> np.ndarray:
        """Consistent mass matrix times the nodal vector ``a``, shape (nnodes,)."""
        M = self.mass_local.reshape(-1, 3, 3)
        out = np.einsum('eij,ej->ei', M, a[self.enodes])
        return np.bincount(self.enodes.ravel(), out.ravel(), self.nnodes)

    def jacobian_values(self, x: np.ndarray, x_old: np.ndarray, dt: float,
                        scheme: TimeScheme) -> np.ndarray:
        """Values of d(residual)/dx for the pattern ``rows, cols``, shape (5, nelems, 9)."""
        Mdt = self.mass_local * (scheme.a0 / dt)
        J = np.stack([Mdt, 0.0 * Mdt, 0.0 * Mdt, Mdt, 0.0 * Mdt])
        for tau, w in scheme.gauss:
            xg = x if tau == 1.0 else x_old + tau * (x - x_old)
            J += (w * tau) * self._spatial_jacobian(xg)
        return J

    def _spatial_jacobian(self, x: np.ndarray) -> np.ndarray:
        """d(spatial terms)/dx at ``x`` in the blocks of ``rows, cols``, (5, nelems, 9)."""
        A, dA, q, dq, dp = self._at_points(x)
        d, rho = self.delta, self.rho
        K, dK_dq, dK_dA = self.friction(q, A)
        sl, sq = self.s_lin[:, None], self.s_quad[:, None] * np.abs(q)
        f_A = (d * (-2.0 * q * dq / A ** 2 + 2.0 * q * q * dA / A ** 3)
               + (dp + (sl + sq) * q) / rho + q * (dK_dA / A - K / A ** 2))
        f_dA = -d * q * q / A ** 2
        f_q = (d * (2.0 * dq / A - 2.0 * q * dA / A ** 2) + (K + q * dK_dq) / A
               + A * (sl + 2.0 * sq) / rho)
        f_dq = 2.0 * d * q / A
        f_dp = A / rho
        W, Wz = self.W, self.W * self.dz
        return np.stack([
            np.zeros_like(self.mass_local),
            Wz @ self.NdN,
            (W * f_A) @ self.NN + (Wz * f_dA) @ self.NdN,
            (W * f_q) @ self.NN + (Wz * f_dq) @ self.NdN,
            (Wz * f_dp) @ self.NdN,
        ])


def scheme_coefficients(scheme: TimeScheme) -> np.ndarray:
    """(a0, a1, a2, theta) of ``scheme``, as the compiled circulation rows take them."""
    return np.array([scheme.a0, scheme.a1, scheme.a2, scheme.theta])


class BoundaryReference:
    """Residual and tangent entries of the rows of ``b`` (a :class:`BoundaryRows`), in numpy."""

    def __init__(self, b: BoundaryRows) -> None:
        self.b, self.rho = b, b.rho

    def compat_coefficients(self, x: np.ndarray, delta: np.ndarray,
                            dpdA: np.ndarray) -> np.ndarray:
        """l_A at every vessel end from state ``x`` (outgoing characteristic), (nends,)."""
        return self._char(x, delta, dpdA, self.b.end_nodes, self.b.end_side)

    def _char(self, x: np.ndarray, delta: np.ndarray, dpdA: np.ndarray, nodes: np.ndarray,
              side: np.ndarray) -> np.ndarray:
        A, q = x[3 * nodes + A_], x[3 * nodes + Q_]
        d, u = delta[nodes], q / A
        s = np.sqrt(A * dpdA[nodes] / self.rho + d * (d - 1.0) * u * u)
        return (d * u + side * s) - 2.0 * d * u

    def incoming_coefficients(self, x: np.ndarray, delta: np.ndarray,
                              dpdA: np.ndarray) -> np.ndarray:
        """l_A of the incoming characteristic at the non-reflecting outlets, (k,)."""
        n = self.b.nonrefl.nodes
        return self._char(x, delta, dpdA, n, -np.ones(n.size))

    def residual(self, x: np.ndarray, x_old: np.ndarray, x_older: np.ndarray,
                 inflow: np.ndarray, l_in: np.ndarray, dt: float, scheme: TimeScheme,
                 r: np.ndarray) -> None:
        """Write the boundary rows 3b+1 and the Windkessel rows of residual ``r`` in place.

        ``inflow`` holds each inlet's prescribed flow [m^3/s] or mean velocity [m/s] at the
        new time level.
        """
        b = self.b.inlet_nodes
        A, q, p = (x[0: 3 * self.b.mesh.nnodes].reshape(-1, 3)[:, k] for k in (A_, Q_, P_))
        r[3 * b + Q_] = q[b] - np.where(self.b.inlet_velocity, A[b], 1.0) * inflow
        w = self.b.wk
        pc, pc_old, pc_older = x[w.pc_dofs], x_old[w.pc_dofs], x_older[w.pc_dofs]
        r[3 * w.nodes + Q_] = p[w.nodes] - pc - w.R1 * q[w.nodes]
        q_old, th = x_old[3 * w.nodes + Q_], scheme.theta
        rate = (scheme.a0 * pc + scheme.a1 * pc_old + scheme.a2 * pc_older) / dt
        r[w.pc_dofs] = (w.C * rate - th * (q[w.nodes] - (pc - w.p_ven) / w.R2)
                        - (1.0 - th) * (q_old - (pc_old - w.p_ven) / w.R2))
        g = self.b.res
        r[3 * g.nodes + Q_] = p[g.nodes] - g.p_ven - g.R1 * q[g.nodes]
        n = self.b.nonrefl.nodes
        r[3 * n + Q_] = (l_in * (A[n] - x_old[3 * n + A_]) + (q[n] - x_old[3 * n + Q_]))
        r[3 * self.b.flow.nodes + Q_] = q[self.b.flow.nodes] - self.b.flow_value
        f, n = self.b.j_rest_first, self.b.j_rest
        bd = self.b
        r[3 * bd.j_first + Q_] = np.bincount(bd.j_index, bd.j_signs * q[bd.j_nodes],
                                             bd.j_first.size)
        r[3 * n + Q_] = (p[f] + self._kinetic(A[f], q[f])) - (p[n] + self._kinetic(A[n], q[n]))
        if self.b.circuit is not None:
            circuit_residual(x, x_old, x_older, dt, scheme_coefficients(scheme), self.b.cz, r)

    def _kinetic(self, A: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Rho u^2 / 2 for total-pressure junctions, 0 for static ones [Pa]."""
        return 0.5 * self.rho * (q / A) ** 2 if self.b.junction_total else 0.0 * A

    def values(self, x: np.ndarray, inflow: np.ndarray, l_in: np.ndarray, dt: float,
               scheme: TimeScheme) -> np.ndarray:
        """Jacobian values in the order of ``rows, cols``."""
        A, q = (x[0: 3 * self.b.mesh.nnodes].reshape(-1, 3)[:, k] for k in (A_, Q_))
        b = self.b.inlet_nodes
        v = [np.ones(b.size), -np.where(self.b.inlet_velocity, inflow, 0.0)]
        for g in (self.b.wk, self.b.res):
            v += [np.ones(g.nodes.size), -g.R1]
        w = self.b.wk
        th = scheme.theta
        v += [-np.ones(w.nodes.size), w.C * scheme.a0 / dt + th / w.R2,
              -th * np.ones(w.nodes.size)]
        v += [l_in, np.ones(l_in.size), np.ones(self.b.flow.nodes.size)]
        v += [self.b.j_signs]
        for node, sign in ((self.b.j_rest_first, 1.0), (self.b.j_rest, -1.0)):
            dA, dq = self._kinetic_derivatives(A[node], q[node])
            v += [np.full(node.size, sign), sign * dA, sign * dq]
        if self.b.circuit is not None:
            v.append(np.empty(self.b.circuit.nvalues))
            circuit_values(x, dt, scheme_coefficients(scheme), self.b.cz, v[-1])
        return np.concatenate(v)

    def _kinetic_derivatives(self, A: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, ...]:
        if not self.b.junction_total:
            return 0.0 * A, 0.0 * A
        return -self.rho * q * q / A ** 3, self.rho * q / A ** 2


class SystemReference:
    """Scaled residual and tangent of ``sim``'s next step, assembled in numpy.

    The reference of ``CompiledStepper.evaluate``; it shares ``sim``'s live data (stenosis
    losses, mass sinks, outlet parameters, wall state).
    """

    def __init__(self, sim: Any) -> None:
        self.sim = sim
        case, fe = sim.case, sim.elements
        delta, k0, k1 = sim.element_coefficients
        friction = None
        if case.blood.model != 'newtonian':
            nu = case.blood.viscosity / case.blood.density
            friction = shear_thinning_friction([v.profile for v in case.vessels],
                                               sim.mesh.element_vessel,
                                               blood_from_case(case.blood), nu,
                                               sim.clocks[0].period)
        self.op = GalerkinOperator(sim.mesh.enodes, sim.mesh.element_length, delta, k0, k1,
                                   case.blood.density, sim.mesh.nnodes, friction)
        self.op.s_lin, self.op.s_quad = fe.s_lin, fe.s_quad
        self.bnd = BoundaryReference(sim.bnd)

    def context(self, t_new: float) -> dict:
        """Quantities frozen over the step to ``t_new``: old state, inflow, characteristics.

        The characteristic directions are taken at the mid-step state extrapolated from the
        last two steps.
        """
        sim = self.sim
        x_old = sim.x
        nA = slice(0, 3 * sim.mesh.nnodes, 3)
        x_mid = x_old + 0.5 * (x_old - sim.x_prev)
        x_mid[nA] = np.maximum(x_mid[nA], 0.5 * x_old[nA])
        slope = sim.walls.elastic_slope(x_mid[nA])
        inflow = np.array([c.value(t_new) for c in sim.clocks])
        scheme = sim.next_scheme()
        return {'x_old': x_old, 'inflow': inflow, 'scheme': scheme,
                'old': self.op.old_terms(x_old, sim.x_prev, sim.dt, scheme),
                'l_end': self.bnd.compat_coefficients(x_mid, sim.node_delta, slope),
                'l_in': self.bnd.incoming_coefficients(x_mid, sim.node_delta, slope)}

    def residual(self, x: np.ndarray, ctx: dict) -> tuple[np.ndarray, np.ndarray]:
        """Full residual at the trial state ``x`` and the nodal dp/dA of the wall laws."""
        sim = self.sim
        nn, dt, scheme, sink = sim.mesh.nnodes, sim.dt, ctx['scheme'], sim.elements.sink
        X = x[0:3 * nn].reshape(-1, 3)
        rm, rM = self.op.residual_rows(x, ctx['x_old'], ctx['old'], dt, scheme)
        p_wall, dpdA = sim.walls.pressure(X[:, A_], dt)
        r = np.empty(sim.ndofs)
        R = r[0:3 * nn].reshape(-1, 3)
        R[:, A_], R[:, Q_], R[:, P_] = rm + sink, rM, X[:, P_] - p_wall
        e = sim.bnd.end_nodes
        r[3 * e + A_] = ctx['l_end'] * (rm[e] + sink[e]) + rM[e]
        self.bnd.residual(x, ctx['x_old'], sim.x_prev, ctx['inflow'], ctx['l_in'], dt,
                          scheme, r)
        return r, dpdA

    def matrix(self, x: np.ndarray, dpdA: np.ndarray, ctx: dict) -> csc_matrix:
        """Scaled tangent matrix at ``x`` (CSC)."""
        sim, lay = self.sim, self.sim.tangent_layout
        gal = self.op.jacobian_values(x, ctx['x_old'], sim.dt, ctx['scheme']).ravel()
        gal[lay.mass_end] *= ctx['l_end'][lay.mass_end_index]
        nn = sim.mesh.nnodes
        vals = np.concatenate([gal, np.ones(nn), -dpdA,
                               self.bnd.values(x, ctx['inflow'], ctx['l_in'], sim.dt,
                                               ctx['scheme'])])
        data = np.bincount(lay.coo_to_csc, vals * lay.entry_scale, lay.nnz)
        return csc_matrix((data, sim.csc_indices, sim.csc_indptr), shape=(sim.ndofs,) * 2)
