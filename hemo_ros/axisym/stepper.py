"""Python side of the compiled axisymmetric step: the arrays :mod:`.kernels` works on.

:class:`AxisymStepper` gathers, once per vessel, the mesh, pattern, wall and blood arrays of
an :class:`~hemo_ros.axisym.solver.AxisymmetricVessel` into the tuples the kernels
take, and owns the fixed-order sparse LU of its tangent (ordering from one SuperLU
factorisation, :func:`hemo_ros.oned.stepper.fixed_order_lu`; recomputed if a pivot
degenerates).
"""
from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from hemo_ros.axisym import kernels
from hemo_ros.laws.blood import NewtonianBlood
from hemo_ros.oned.kernels import lu_numeric_tol
from hemo_ros.oned.stepper import fixed_order_lu, viscosity_table

MASKED_BLOCKS = (0, 1, 2, 3, 4, 9, 10, 11)   # evolution rows: dropped on Dirichlet rows
# minimum-degree order on A^T + A: 27k entries in L + U on the shipped carotid (COLAMD:
# 41k), so the solves are 1.5x faster
PERMC_SPEC, PIVOT_THRESHOLD = 'MMD_AT_PLUS_A', 0.1
TABLE_TOL = 1e-8        # largest relative error of the viscosity table between its nodes
# shear rates tabulated [1/s]: below, the first node's value (a regularised law's mu(0) to
# ~1e-9), above, linear in ln gd; the section's shear rate peaks at ~1e4 in the carotid
TABLE_RANGE = (1.0e-12, 1.0e9)


def blood_table(vessel: Any) -> tuple[np.ndarray, float]:
    """Viscosity table of the vessel's blood and its Newtonian viscosity (empty table).

    The table (``kernels.viscosity_table``) is refined until it matches the law to
    ``TABLE_TOL`` at the midpoints of its intervals.
    """
    blood = vessel.blood
    if isinstance(blood, NewtonianBlood):
        return np.zeros((3, 0)), float(blood.mu)
    law = SimpleNamespace(viscosity_and_derivative=vessel.shear_viscosity)
    if hasattr(blood, 'shear_rate_min'):
        law.shear_rate_min = blood.shear_rate_min
    for per_decade in (64, 128, 256, 512, 1024):
        tab = viscosity_table(law, per_decade, TABLE_RANGE)
        mid = np.exp(0.5 * (tab[0, 1:] + tab[0, :-1]))
        exact = vessel.shear_viscosity(mid, derivative=False)[0]
        approx = np.array([kernels.viscosity_table(g, tab)[0] for g in mid])
        if np.max(np.abs(approx - exact) / exact) < TABLE_TOL:
            break
    return tab, 0.0


class AxisymStepper:
    """Kernel arguments of one axisymmetric vessel and the reusable LU of its tangent."""

    def __init__(self, vessel: Any) -> None:
        """``vessel``: an :class:`~hemo_ros.axisym.solver.AxisymmetricVessel`."""
        v, m = vessel, vessel.mesh
        self.v = v
        f64 = np.ascontiguousarray

        def i64(a: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(a, dtype=np.int64)
        tab, mu0 = blood_table(v)
        self.fe = (i64(m.t), i64(m.tz), f64(2.0 / m.h_eta), f64(2.0 / m.h_z), f64(m.eta_q),
                   f64(m.dx), f64(m.phi), f64(m.dphi_dxi), f64(m.dphi_dzeta), f64(m.psi),
                   f64(m.dpsi), f64(v.element_mass), f64(tab), mu0, v.rho,
                   f64((2.0 / m.h_z)[:, None, None]
                       * np.einsum('eq,iq,mq->eim', -m.dx * m.eta_q, m.dphi_dzeta, m.psi)))
        self.line = (i64(m.tz1), f64(2.0 / m.hz1), f64(m.dz1), f64(m.psi1), f64(m.dpsi1),
                     f64(m.section_weights))
        self.lay = ((int(m.n_eta), int(m.n_zn), int(v.iP), int(v.iR), int(v.iC),
                     int(v.has_wk), int(v.flow_inlet)), i64(v.in_nodes), i64(v.out_nodes),
                     i64(v.dirichlet), i64(v.inlet_dir))
        p = v.pattern
        mult = np.concatenate([v.keep_block[i] if i in MASKED_BLOCKS else np.ones(s)
                               for i, s in enumerate(p.sizes)])
        self.pat = (i64(p.slot), f64(mult, dtype=float),
                    i64(np.concatenate([[0], np.cumsum(p.sizes)])))
        nz, law = m.n_zn, v.wall
        self._wall_const = (np.full(nz, law.form, np.int64), self._nodal(law.A_ref),
                            self._nodal(law.elastic_terms()[1]))
        self.lu: tuple | None = None
        self.nstate = np.zeros(3)       # refactorise first, tangent fresh, factorisations
        self.dx = np.zeros(v.n)

    def _nodal(self, a: Any) -> np.ndarray:
        nz = self.v.mesh.n_zn
        if isinstance(a, np.ndarray) and a.shape == (nz,) and a.dtype == np.float64 \
                and a.flags.c_contiguous:
            return a
        return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), (nz,)))

    def step_arrays(self) -> tuple[tuple, tuple]:
        """(``bnd``, ``wall``) of the step from the committed state to t + dt."""
        v = self.v
        t1 = v.t + v.dt
        p_in = 0.0 if v.flow_inlet else float(v.inlet.pressure(t1))
        o = v.outlet
        if v.has_wk:
            p_out, R1, C, R2, pven = 0.0, o.R1, o.C, o.R2, o.venous_pressure
        else:
            p_out, R1, C, R2, pven = float(o.pressure(t1)), 0.0, 0.0, 1.0, 0.0
        vals = np.array([v.theta, v.dt, p_in, p_out, float(np.atleast_1d(v.R_ref)[0]), R1, C,
                         R2, pven])
        g = np.ascontiguousarray(v.inlet_values(t1), dtype=float) if v.flow_inlet \
            else np.zeros(0)
        p0, k = v.wall.step_terms(v.wall_state, v.dt)
        return (vals, g), self._wall_const + (self._nodal(p0), self._nodal(k))

    def evaluate(self, x: np.ndarray, tangent: bool = True
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Residual F(x), S(x) and the tangent's CSC data (if ``tangent``) at ``x``.

        For the vessel's step from its committed state to t + dt.
        """
        v = self.v
        bnd, wall = self.step_arrays()
        nz = v.mesh.n_zn
        F, S = np.empty(v.n), np.empty(v.n)
        pw, dpdA, Ub = np.empty(nz), np.empty(nz), np.empty(nz)
        ok = kernels.residual(x, v.x, v.S_old, self.fe, self.line, self.lay, bnd, wall, F, S,
                              pw, dpdA, Ub)
        if not ok:
            v.wall.pressure(np.pi * x[v.iR:v.iC] ** 2, v.wall_state, v.dt)   # raises
        if not tangent:
            return F, S, None
        data = np.empty(v.pattern.nnz)
        kernels.tangent(x, self.fe, self.line, self.lay, bnd, dpdA, self.pat, Ub, data)
        return F, S, data

    def _order(self, data: np.ndarray) -> None:
        p = self.v.pattern
        self.lu = fixed_order_lu(data, p.indices.astype(np.int64), p.indptr.astype(np.int64),
                                 self.v.n, PIVOT_THRESHOLD, PERMC_SPEC)

    def refactor(self, x: np.ndarray, reorder: bool = False) -> np.ndarray:
        """Factorise the tangent at ``x`` (with a new pivot order if ``reorder``); S(x)."""
        F, S, data = self.evaluate(x)
        tol = kernels.PIVOT_TOL
        if self.lu is None or reorder or not lu_numeric_tol(data, self.lu, tol):
            self._order(data)
            if not lu_numeric_tol(data, self.lu, tol):
                raise RuntimeError('axisymmetric model: singular tangent')
        self.lu.data[:] = data
        return S

    def solve(self, b: np.ndarray) -> np.ndarray:
        """Solve with the last factorised tangent."""
        return kernels.solve(self.lu, np.ascontiguousarray(b, dtype=float), self.lay)

    def newton(self, x: np.ndarray, refactor_first: bool, opts: np.ndarray
               ) -> tuple[int, int, int, np.ndarray, np.ndarray]:
        """Compiled Newton iteration of one step from ``x`` (updated in place).

        Returns (status, iterations, factorisations, S(x), scales).
        """
        v = self.v
        bnd, wall = self.step_arrays()
        x_start = x.copy()
        f0 = self.nstate[2]
        self.nstate[0] = 1.0 if refactor_first else 0.0
        self.nstate[1] = 1.0 if v.lu_fresh else 0.0
        S, scale = np.empty(v.n), np.empty(v.n)
        for _ in range(3):
            if self.lu is None:
                self._order(self.evaluate(x)[2])
                self.nstate[0] = 1.0
            status, it = kernels.newton_step(x, v.x, v.S_old, self.fe, self.line, self.lay,
                                             bnd, wall, self.pat, self.lu, opts, self.nstate,
                                             scale, S, self.dx)
            if status != kernels.PIVOT_LOST:
                break
            self._order(self.lu.data)     # re-pivot on the tangent that lost its pivot
            x[:] = x_start
            self.nstate[0] = 1.0
        if status == kernels.WALL_DOMAIN:
            v.wall.pressure(np.pi * x[v.iR:v.iC] ** 2, v.wall_state, v.dt)   # raises
        return status, it, int(self.nstate[2] - f0), S, scale
