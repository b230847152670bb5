"""Python side of the compiled time step: the arrays :mod:`~hemo_ros.oned.kernels` works on.

:class:`CompiledStepper` gathers, once per simulation, the records the kernels take (the
element record ``Simulation.elements``, the boundary records of ``BoundaryRows``, the walls,
the tangent layout) into a :class:`NetworkModel` and a :class:`NewtonSystem`, and owns the
sparse LU: its row and column orders come from one SuperLU factorisation
(COLAMD columns, threshold row pivoting), the symbolic pattern is computed once, and every
later tangent is refactorised numerically in that order inside the compiled step. The first
order is taken on the compiled tangent at the current state (:meth:`CompiledStepper.evaluate`);
if a pivot degenerates the order is recomputed from the current tangent.

The factorised system is the tangent with the nodal pressures eliminated
(:func:`eliminate_pressure`): the compiled step keeps every nodal p on its tube law p = f(A)
exactly, so each tube-law row only ties dp to dA and folds into the A columns. On ADAN56 this
takes the LU from 5848 to 3909 unknowns and its fill by about 40 %.
"""
from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from scipy.sparse import csc_matrix
from scipy.sparse.linalg import splu

from hemo_ros.laws.blood import BloodModel
from hemo_ros.numerics.timestepping import TimeScheme
from hemo_ros.oned import aot, kernels
from hemo_ros.oned.conditions import BoundaryArrays, EndNodes
from hemo_ros.oned.elements import Elements
from hemo_ros.oned.kernels import A_, P_
from hemo_ros.oned.walls import step_kernels

# SuperLU threshold pivoting for the row order: keep the diagonal unless it is below 0.1 x the
# column's largest entry. On the scaled system this cuts ADAN56's LU fill from 85k to 55k
# (the default 1.0 pivots for size alone); solve residuals stay ~1e-16.
PIVOT_THRESHOLD = 0.1
FOLD_PRESSURE = aot.Checked('fold_pressure', kernels.fold_pressure)
LU_SYMBOLIC = aot.Checked('lu_symbolic', kernels.lu_symbolic)


def scheme_arrays(scheme: TimeScheme) -> SchemeArrays:
    """(a0, a1, a2, theta, old weight), Gauss times tau_g and weights w_g of ``scheme``."""
    coef = np.array([scheme.a0, scheme.a1, scheme.a2, scheme.theta, scheme.old_weight])
    taus = np.array([t for t, _ in scheme.gauss])
    wts = np.array([w for _, w in scheme.gauss])
    return SchemeArrays(coef, taus, wts)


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


class SchemeArrays(NamedTuple):
    """A time scheme as the kernels take it (:func:`scheme_arrays`)."""

    coef: np.ndarray    # (a0, a1, a2, theta, old weight): slots kernels.A0 ... OLD_WEIGHT
    taus: np.ndarray    # Gauss times of the trial states in the step [-]
    wts: np.ndarray     # and their weights


class WallArrays(NamedTuple):
    """Nodal tube laws of the compiled step (``WallSet.kernel_arrays``, shared in place)."""

    form: np.ndarray    # law code (the tube law's form, laws/registry.py)
    A_ref: np.ndarray   # reference area [m^2]
    k: np.ndarray       # elastic stiffness [Pa]
    jm: np.ndarray      # Gent limit [-]


class NetworkModel(NamedTuple):
    """The equations of one network: what ``kernels.newton_step`` evaluates."""

    fe: Elements              # element record (``Simulation.elements``)
    bc: BoundaryArrays        # boundary rows (``BoundaryRows.arrays``)
    wall: WallArrays
    ends: EndNodes            # vessel ends (``BoundaryRows.ends``)
    node_delta: np.ndarray    # momentum-flux coefficient per node [-]
    rho: float                # blood density [kg/m^3]


class PressureElimination(NamedTuple):
    """The tangent without the nodal pressures (:func:`eliminate_pressure`), int64 arrays."""

    keep: np.ndarray      # kept dofs
    indices: np.ndarray   # reduced CSC row indices
    indptr: np.ndarray    # and column pointers
    src: np.ndarray       # per source entry of the full tangent: that entry
    tgt: np.ndarray       # its reduced entry
    fold: np.ndarray      # the node whose pressure column it came from (-1: none)
    a: np.ndarray         # per node: entry of dr/dp of its tube-law row
    b: np.ndarray         # and of dr/dA


class FixedLU(NamedTuple):
    """A fixed-order sparse LU (:func:`fixed_order_lu`); values refilled in place."""

    order: np.ndarray      # entry p of B = Pr A Pc is A's data[order[p]]
    B_indptr: np.ndarray   # CSC pattern of B
    B_rows: np.ndarray
    L_indptr: np.ndarray   # symbolic and numeric L (unit diagonal not stored)
    L_rows: np.ndarray
    L_vals: np.ndarray
    U_indptr: np.ndarray   # and U (diagonal in U_diag)
    U_rows: np.ndarray
    U_vals: np.ndarray
    U_diag: np.ndarray
    perm_r: np.ndarray     # row and column permutations
    perm_c: np.ndarray
    work: np.ndarray       # (n,) scratch column
    data: np.ndarray       # the last factorised matrix (CSC data of A)


class Workspace(NamedTuple):
    """Scratch of the compiled step, allocated once."""

    F: np.ndarray       # (nelems, 2, nqp) integrands
    old: np.ndarray     # (nelems, 2, nqp) old terms
    gal: np.ndarray     # (5, nelems, 9) Galerkin tangent blocks
    f: np.ndarray       # (nelems, 2, nqp) trial-state sums
    rm: np.ndarray      # (nnodes,) Galerkin mass rows
    rM: np.ndarray      # (nnodes,) and momentum rows
    ratio: np.ndarray   # (nnodes,) dp/dA of the eliminated pressures


class NewtonOptions(NamedTuple):
    """Tolerance and modified-Newton policy of a step."""

    tol: float          # scaled residual tolerance
    max_newton: int     # iterations at most
    reuse: bool         # keep a factorised tangent across iterations and steps
    max_age: float      # steps a factorised tangent is kept at most


class NewtonSystem(NamedTuple):
    """The Newton system of one network and its reusable LU (``kernels.newton_step``)."""

    pat: Any                      # ``simulation.TangentLayout``
    nbnd: int                     # boundary entries of the tangent
    red: PressureElimination
    full: np.ndarray              # the last assembled (scaled) tangent, CSC data
    lu: FixedLU
    opts: NewtonOptions
    nstate: np.ndarray            # kept across steps, slots ``kernels.LU_VALID`` ...
    spatial: np.ndarray           # integrands at the last converged state
    ws: Workspace


class CompiledStepper:
    """Kernel arguments of one simulation and the reusable LU of its tangent."""

    def __init__(self, sim: Any) -> None:
        self.sim = sim
        fe, bnd = sim.elements, sim.bnd
        self.model = NetworkModel(fe, bnd.arrays, WallArrays(*sim.walls.kernel_arrays()),
                                  bnd.ends, sim.node_delta, float(sim.case.blood.density))
        self.kernels = step_kernels(self.model.wall.form)   # or a JIT copy: run-time laws
        self.nbnd = int(bnd.rows.size)
        self.reduce = PressureElimination(*eliminate_pressure(
            sim.csc_indices, sim.csc_indptr, sim.ndofs, sim.mesh.nnodes))
        self.full = np.zeros(int(sim.csc_indices.size))
        self.nstate = np.zeros(5)
        self.spatial = np.zeros((fe.W.shape[0], 2, fe.W.shape[1]))
        self.ws = self.workspace()
        self._spatial_for: np.ndarray | None = None   # the state `spatial` was computed at
        self.lu: FixedLU | None = None
        self._scheme: tuple = (None, None)     # last time scheme and its arrays
        self._system: NewtonSystem | None = None
        self._settings: tuple = ()
        shipped = self.kernels is kernels
        self._newton_step = (aot.Checked('newton_step', kernels.newton_step) if shipped
                             else self.kernels.newton_step)
        self._evaluate = (aot.Checked('evaluate', kernels.evaluate) if shipped
                          else self.kernels.evaluate)

    def workspace(self) -> Workspace:
        """Fresh scratch space of the step."""
        ne, nqp = self.model.fe.W.shape
        nn = self.model.node_delta.size
        return Workspace(np.empty((ne, 2, nqp)), np.empty((ne, 2, nqp)), np.empty((5, ne, 9)),
                         np.empty((ne, 2, nqp)), np.empty(nn), np.empty(nn), np.zeros(nn))

    def rescale(self) -> None:
        """Drop the pattern scaling and the factorised tangent (after a change of dt)."""
        self._system = None
        self.nstate[kernels.LU_VALID] = 0.0

    def system(self) -> NewtonSystem:
        """The Newton system now: the current LU, layout and options (rebuilt on change)."""
        sim, sys_ = self.sim, self._system
        settings = (sim.tol, sim.max_newton, sim.reuse_jacobian, sim.max_tangent_age)
        if sys_ is None or sys_.lu is not self.lu or settings != self._settings:
            self._settings = settings       # compared as read: no record built per step
            opts = NewtonOptions(float(settings[0]), int(settings[1]), bool(settings[2]),
                                 float(settings[3]))
            sys_ = self._system = NewtonSystem(
                sim.tangent_layout, self.nbnd, self.reduce, self.full, self.lu, opts,
                self.nstate, self.spatial, self.ws)
        return sys_

    def scheme(self, scheme: TimeScheme) -> SchemeArrays:
        """The kernels' arrays of ``scheme`` (kept for the last scheme)."""
        if scheme is not self._scheme[0]:
            self._scheme = (scheme, scheme_arrays(scheme))
        return self._scheme[1]

    def step(self, x: np.ndarray, x_prev: np.ndarray, x_prev2: np.ndarray,
             inflow: np.ndarray, scheme: TimeScheme, p0: np.ndarray, k: np.ndarray,
             x_out: np.ndarray, rs_out: np.ndarray) -> tuple[int, int, float]:
        """One compiled Newton step; returns (status, iterations, scaled residual norm)."""
        arrays = self.scheme(scheme)
        sim = self.sim
        if x is not self._spatial_for:
            self.nstate[kernels.SPATIAL_VALID] = 0.0
        for _ in range(3):
            if self.lu is None:
                _, _, full = self.evaluate(x, x, x_prev, inflow, scheme, p0, k)
                self.lu = self.factor_order(self.reduced(full))
            out = self._newton_step(x, x_prev, x_prev2, inflow, sim.dt, arrays, p0, k,
                                    self.model, self.system(), x_out, rs_out)
            if out[0] != kernels.PIVOT_LOST:
                sim.factorisations = int(self.nstate[kernels.FACTORISATIONS])
                self._spatial_for = x_out
                return out
            self.lu = self.factor_order(self.lu.data)
        return out

    def evaluate(self, x: np.ndarray, x_cur: np.ndarray, x_prev: np.ndarray,
                 inflow: np.ndarray, scheme: TimeScheme, p0: np.ndarray, k: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Residual, nodal dp/dA and scaled tangent (CSC data) at trial state ``x``.

        For the step from ``x_cur`` (``x_prev`` the state before), with the inflow, time
        scheme and wall terms ``p0``, ``k`` of that step; nothing of the running step changes.
        """
        sim = self.sim
        r, dpdA, data = np.empty(sim.ndofs), np.empty(sim.mesh.nnodes), np.empty(self.full.size)
        self._evaluate(x, x_cur, x_prev, inflow, sim.dt, scheme_arrays(scheme), p0, k,
                       self.model, sim.tangent_layout, self.nbnd, np.empty_like(self.spatial),
                       self.workspace(), r, dpdA, data)
        return r, dpdA, data

    def reduced(self, full: np.ndarray) -> np.ndarray:
        """The tangent ``full`` (CSC data) with the nodal pressures eliminated (CSC data)."""
        data = np.empty(self.reduce.indices.size)
        FOLD_PRESSURE(full, self.reduce, data, np.empty(self.sim.mesh.nnodes))
        return data

    def factor_order(self, data: np.ndarray) -> FixedLU:
        """Row/column order from SuperLU on the reduced tangent ``data``, symbolic L, U patterns.

        The factorised tangent is invalid until the next numeric refactorisation.
        """
        self.nstate[kernels.LU_VALID] = 0.0
        return fixed_order_lu(data, self.reduce.indices, self.reduce.indptr,
                              self.reduce.keep.size)


def fixed_order_lu(data: np.ndarray, indices: np.ndarray, indptr: np.ndarray, n: int,
                   pivot_threshold: float = PIVOT_THRESHOLD, permc_spec: str = 'COLAMD'
                   ) -> FixedLU:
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
    return FixedLU(order.astype(np.int64), B_indptr, B_rows, L_ip, L_rows,
                   np.zeros(L_rows.size), U_ip, U_rows, np.zeros(U_rows.size), np.zeros(n),
                   perm_r, perm_c, np.zeros(n), np.zeros(data.size))
