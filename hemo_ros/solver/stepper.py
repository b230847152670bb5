"""Python side of the compiled time step: the arrays :mod:`~hemo_ros.solver.kernels` works on.

:class:`CompiledStepper` gathers, once per simulation, the element, boundary, wall and pattern
arrays of a :class:`~hemo_ros.solver.simulation.Simulation` into the tuples the kernels take,
and owns the sparse LU: its row and column orders come from one SuperLU factorisation
(COLAMD columns, threshold row pivoting), the symbolic pattern is computed once, and every
later tangent is refactorised numerically in that order inside the compiled step. If a pivot
degenerates the order is recomputed from the current tangent.

The factorised system is the tangent with the nodal pressures eliminated
(:func:`eliminate_pressure`): the compiled step keeps every nodal p on its tube law p = f(A)
exactly, so each tube-law row only ties dp to dA and folds into the A columns. On ADAN56 this
takes the LU from 5848 to 3909 unknowns and its fill by about 40 %.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse import csc_matrix
from scipy.sparse.linalg import splu

from hemo_ros.solver import aot, kernels
from hemo_ros.solver.kernels import A_, P_
from hemo_ros.solver.models.blood import BloodModel, blood_from_case
from hemo_ros.solver.timestepping import TimeScheme
from hemo_ros.solver.walls import step_kernels

if TYPE_CHECKING:
    from hemo_ros.solver.simulation import Simulation

# SuperLU threshold pivoting for the row order: keep the diagonal unless it is below 0.1 x the
# column's largest entry. On the scaled system this cuts ADAN56's LU fill from 85k to 55k
# (the default 1.0 pivots for size alone); solve residuals stay ~1e-16.
PIVOT_THRESHOLD = 0.1
FOLD_PRESSURE = aot.Checked('fold_pressure', kernels.fold_pressure)
LU_SYMBOLIC = aot.Checked('lu_symbolic', kernels.lu_symbolic)


def scheme_arrays(scheme: TimeScheme) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a0, a1, a2, theta, old weight), Gauss times tau_g and weights w_g of ``scheme``."""
    coef = np.array([scheme.a0, scheme.a1, scheme.a2, scheme.theta, scheme.old_weight])
    taus = np.array([t for t, _ in scheme.gauss])
    wts = np.array([w for _, w in scheme.gauss])
    return coef, taus, wts


TABLE_NODES_PER_DECADE = 64   # Hermite error ~ (ln 10 / 64)^4 / 384 ~ 4e-9 of mu
TABLE_RANGE = (1.0e-8, 1.0e6)  # shear rates tabulated [1/s]; physiological ones are 1e-2..1e4


def viscosity_table(model: BloodModel, nodes_per_decade: int = TABLE_NODES_PER_DECADE,
                    shear_range: tuple[float, float] = TABLE_RANGE) -> np.ndarray:
    """Rows (ln gd, mu, d mu / d ln gd) of ``model`` on a log grid, for ``kernels``.

    The grid spans ``shear_range`` [1/s] and starts at the law's ``shear_rate_min`` where it
    has one (the power law is held constant below it, so the table is exact there too).
    """
    lo = getattr(model, 'shear_rate_min', shear_range[0])
    decades = np.log10(shear_range[1] / lo)
    lg = np.linspace(np.log(lo), np.log(shear_range[1]),
                     int(np.ceil(decades * nodes_per_decade)) + 1)
    gd = np.exp(lg)
    mu, dmu = model.viscosity_and_derivative(gd)
    dmu[0] = model.viscosity_and_derivative(gd[:1] * (1.0 + 1e-9))[1][0]   # right-sided
    return np.stack([lg, mu, gd * dmu])


def eliminate_pressure(indices: np.ndarray, indptr: np.ndarray, n: int, nnodes: int
                       ) -> tuple[np.ndarray, ...]:
    """Pattern of the tangent without the nodal pressure rows and columns, and the map to it.

    The tangent (CSC ``indices``, ``indptr``, size ``n``) has at node j the tube-law row
    a_j dp_j + b_j dA_j = -r_j; with r_j = 0 (p_j = f(A_j) held exactly), dp_j = -(b_j / a_j)
    dA_j, so column p_j of every other row folds into column A_j. Returns (keep: the kept
    dofs, reduced CSC indices and indptr, and for each kept entry its source entry ``src``,
    target ``tgt`` and the node ``fold`` whose pressure column it came from (-1: none); ``a``,
    ``b``: the entry indices of a_j and b_j per node) as int64 arrays.
    """
    rows = np.asarray(indices, dtype=np.int64)
    cols = np.repeat(np.arange(n), np.diff(indptr))
    is_p = np.zeros(n, np.bool_)
    is_p[3 * np.arange(nnodes) + P_] = True
    in_p_row = is_p[rows]
    a = np.flatnonzero(in_p_row & (cols == rows))
    b = np.flatnonzero(in_p_row & (cols == rows - P_ + A_))
    if a.size != nnodes or b.size != nnodes or in_p_row.sum() != 2 * nnodes:
        raise RuntimeError('tangent pattern: a tube-law row is not (p, A) of its own node')
    keep = np.flatnonzero(~is_p)
    red = np.full(n, -1)
    red[keep] = np.arange(keep.size)
    src = np.flatnonzero(~in_p_row)
    c = cols[src]
    fold = np.where(is_p[c], c // 3, -1)
    tcol = red[np.where(is_p[c], c - P_ + A_, c)]
    nk = keep.size
    ukeys, tgt = np.unique(tcol * nk + red[rows[src]], return_inverse=True)
    red_indptr = np.searchsorted(ukeys // nk, np.arange(nk + 1))
    return tuple(np.ascontiguousarray(v, dtype=np.int64) for v in
                 (keep, ukeys % nk, red_indptr, src, tgt.ravel(), fold, a[np.argsort(rows[a])],
                  b[np.argsort(rows[b])]))


class CompiledStepper:
    """Kernel arguments of one simulation and the reusable LU of its tangent."""

    def __init__(self, sim: 'Simulation') -> None:
        op, bnd, walls = sim.op, sim.bnd, sim.walls
        self.sim = sim
        self.rho = rho = float(sim.case.blood.density)
        tab, gamma, layer = self._rheology(sim)
        k0 = op.k0[:, 0].copy() if tab.shape[1] == 0 else np.full(gamma.size, 2 * np.pi / rho)
        self.fe = (op.enodes.astype(np.int64), op.W, op.dz[:, 0].copy(), op.N.copy(),
                   op.dN.copy(), op.delta[:, 0].copy(), k0, op.k1[:, 0].copy(),
                   op.mass_local, tab, gamma, layer, op.s_lin, op.s_quad, sim.mass_sink)
        wk, res = bnd.wk, bnd.res
        self.bc = (bnd.inlet_nodes.astype(np.int64), bnd.inlet_velocity.astype(np.bool_),
                   wk.nodes, wk.R1, wk.C, wk.R2, wk.p_ven, wk.pc_dofs.astype(np.int64),
                   res.nodes, res.R1, res.p_ven, bnd.nonrefl.nodes, bnd.flow.nodes,
                   bnd.flow_value, bnd.j_first, bnd.j_nodes, bnd.j_signs, bnd.j_index,
                   bnd.j_rest, bnd.j_rest_first, bool(bnd.junction_total))
        self.bc = tuple(np.ascontiguousarray(a, dtype=np.int64) if isinstance(a, np.ndarray)
                        and a.dtype.kind == 'i' else a for a in self.bc) + (bnd.cz,)
        self.wall = walls.kernel_arrays()
        self.kernels = step_kernels(self.wall[0])    # kernels, or a JIT copy with run-time laws
        self.ends = (bnd.end_nodes.astype(np.int64), bnd.end_side.astype(float),
                     bnd.nonrefl.nodes.astype(np.int64))
        self.node_delta = np.ascontiguousarray(sim.node_delta, dtype=float)
        self.nbnd = int(bnd.rows.size)
        self.reduce = eliminate_pressure(sim._indices, sim._indptr, sim.ndofs, sim.mesh.nnodes)
        self.full = np.zeros(int(sim._nnz))      # the last assembled (scaled) tangent
        # LU valid, LU age, contraction, factorisations, integrands of `spatial` valid
        self.nstate = np.zeros(5)
        self.spatial = np.zeros((op.W.shape[0], 2, op.W.shape[1]))
        self.ws = self.workspace()
        self._spatial_for: np.ndarray | None = None   # the state `spatial` was computed at
        self.lu: tuple | None = None
        self._scheme: tuple = (None, None)     # last time scheme and its arrays
        self.pat: tuple | None = None
        self._opts: tuple = (None, None)
        self._newton_step = (aot.Checked('newton_step', kernels.newton_step)
                             if self.kernels is kernels else self.kernels.newton_step)

    @staticmethod
    def _rheology(sim: 'Simulation') -> tuple[np.ndarray, ...]:
        """Viscosity table, profile order and wall-layer thickness [m] per element.

        Empty table for Newtonian blood (the friction is then k0 + k1 sqrt(A)).
        """
        case, ne = sim.case, sim.mesh.element_vessel.size
        if case.blood.model == 'newtonian':
            return np.zeros((3, 0)), np.zeros(ne), np.zeros(ne)
        profiles = [case.vessels[i].profile for i in sim.mesh.element_vessel]
        gamma = np.array([p.gamma if p.kind == 'polynomial' else 2.0 for p in profiles])
        nu = case.blood.viscosity / case.blood.density
        d = np.sqrt(nu * sim.clocks[0].period / (2.0 * np.pi))   # as shear_thinning_friction
        layer = np.array([d if p.kind == 'flat' else 0.0 for p in profiles])
        return viscosity_table(blood_from_case(case.blood)), gamma, layer

    def workspace(self) -> tuple[np.ndarray, ...]:
        """Scratch of the step: integrands, old terms, tangent, Galerkin rows, dp/dA ratios."""
        ne, nqp = self.fe[1].shape
        nn = self.node_delta.size
        return (np.empty((ne, 2, nqp)), np.empty((ne, 2, nqp)), np.empty((5, ne, 9)),
                np.empty((ne, 2, nqp)), np.empty(nn), np.empty(nn), np.zeros(nn))

    def rescale(self) -> None:
        """Drop the pattern scaling and the factorised tangent (after a change of dt)."""
        self.pat = None
        self.nstate[0] = 0.0

    def _pattern(self) -> tuple:
        sim = self.sim
        if self.pat is None:
            self.pat = (sim._mass_end.astype(np.int64), sim._mass_end_idx.astype(np.int64),
                        sim._coo_to_csc.astype(np.int64), sim._entry_scale, int(sim._nnz),
                        sim.row_scale, sim.col_scale)
        return self.pat

    def step(self, x: np.ndarray, x_prev: np.ndarray, x_prev2: np.ndarray,
             inflow: np.ndarray, scheme: TimeScheme, p0: np.ndarray, k: np.ndarray,
             x_out: np.ndarray, rs_out: np.ndarray) -> tuple[int, int, float]:
        """One compiled Newton step; returns (status, iterations, scaled residual norm)."""
        if scheme is not self._scheme[0]:
            self._scheme = (scheme, scheme_arrays(scheme))
        coef, taus, wts = self._scheme[1]
        sim = self.sim
        key = (sim.tol, sim.max_newton, sim.reuse_jacobian, sim.max_tangent_age)
        if self._opts[0] != key:
            self._opts = (key, np.array(key, dtype=float))
        opts = self._opts[1]
        if x is not self._spatial_for:
            self.nstate[4] = 0.0
        for _ in range(3):
            if self.lu is None:
                self.lu = self._factor_order(x)
            out = self._newton_step(x, x_prev, x_prev2, inflow, sim.dt, coef, taus, wts,
                                      self.fe, self.bc, self.wall, p0, k, self.ends,
                                      self.node_delta, self.rho, self._pattern(), self.nbnd,
                                      self.reduce, self.full, self.lu, opts, self.nstate,
                                      self.spatial, self.ws, x_out, rs_out)
            if out[0] != kernels.PIVOT_LOST:
                sim.factorisations = int(self.nstate[3])
                self._spatial_for = x_out
                return out
            self.lu = self._factor_order(x, self.lu[13])
        return out

    def evaluate(self, x: np.ndarray, inflow: np.ndarray, scheme: TimeScheme,
                 p0: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Residual, nodal dp/dA and scaled tangent (CSC data) at trial state ``x``.

        The compiled counterparts of ``Simulation._residual`` and ``_matrix`` for the step
        from the simulation's current state, for tests against that reference.
        """
        sim, kernels = self.sim, self.kernels     # this network's compiled step
        coef, taus, wts = scheme_arrays(scheme)
        spatial = np.empty_like(self.spatial)
        ws = self.workspace()
        F, old, gal = ws[:3]
        l_end, l_in, old = kernels.frozen_terms(sim.x, sim._x_prev, sim.dt, coef, self.fe,
                                                self.wall, self.ends, self.node_delta,
                                                self.rho, spatial, False, F, old)
        r, dpdA = np.empty(sim.ndofs), np.empty(sim.mesh.nnodes)
        kernels.residual(x, sim.x, sim._x_prev, old, inflow, l_end, l_in, sim.dt, coef,
                         taus, wts, self.fe, self.bc, self.wall, p0, k, self.ends[0], self.rho,
                         r, dpdA, spatial, ws, False)
        data = kernels.matrix_data(x, sim.x, dpdA, inflow, l_end, l_in, sim.dt, coef, taus,
                                   wts, self.fe, self.bc, self.rho, self._pattern(), self.nbnd,
                                   gal, np.empty(self.sim._nnz))
        return r, dpdA, data

    def _factor_order(self, x: np.ndarray, data: np.ndarray | None = None) -> tuple:
        """Row/column order from SuperLU on a reduced tangent, and the symbolic L, U patterns.

        ``data``: the reduced tangent to order; by default the one at ``x``.
        """
        sim = self.sim
        if data is None:
            ctx = sim._context(sim.t + sim.dt)
            r, dpdA = sim._residual(x, ctx)
            data = np.empty(self.reduce[1].size)
            FOLD_PRESSURE(sim._matrix(x, dpdA, ctx).data, self.reduce, data,
                          np.empty(sim.mesh.nnodes))
        self.nstate[0] = 0.0
        return fixed_order_lu(data, self.reduce[1], self.reduce[2], self.reduce[0].size)


def fixed_order_lu(data: np.ndarray, indices: np.ndarray, indptr: np.ndarray, n: int,
                   pivot_threshold: float = PIVOT_THRESHOLD, permc_spec: str = 'COLAMD'
                   ) -> tuple:
    """Storage of a fixed-order sparse LU (``kernels.lu_numeric`` / ``lu_solve``).

    The row and column orders come from one SuperLU factorisation of the CSC matrix
    (``data``, ``indices``, ``indptr``) of size ``n`` (column order ``permc_spec``, row
    pivoting with threshold ``pivot_threshold``); the symbolic L, U patterns of the permuted
    matrix are computed once. The numeric values are zero until ``kernels.lu_numeric`` fills them.
    """
    A = csc_matrix((data, indices, indptr), shape=(n, n))
    lu = splu(A, permc_spec=permc_spec, diag_pivot_thresh=pivot_threshold)
    perm_r, perm_c = lu.perm_r.astype(np.int64), lu.perm_c.astype(np.int64)
    # B = Pr A Pc (scipy's convention): B[perm_r[i], perm_c[j]] = A[i, j]
    cols = np.repeat(np.arange(n), np.diff(indptr))
    brow, bcol = perm_r[indices], perm_c[cols]
    order = np.lexsort((brow, bcol))         # B's entry p is A's data[order[p]]
    B_indptr = np.searchsorted(bcol[order], np.arange(n + 1)).astype(np.int64)
    B_rows = brow[order].astype(np.int64)
    capacity = 8 * (lu.L.nnz + lu.U.nnz) + n
    L_ip, L_rows, U_ip, U_rows = LU_SYMBOLIC(B_indptr, B_rows, n, capacity)
    if L_rows.size == 0 and U_rows.size == 0 and n > 1:
        raise RuntimeError('symbolic LU failed: structurally zero pivot')
    return (order.astype(np.int64), B_indptr, B_rows, L_ip, L_rows, np.zeros(L_rows.size),
            U_ip, U_rows, np.zeros(U_rows.size), np.zeros(n), perm_r, perm_c, np.zeros(n),
            np.zeros(data.size))
