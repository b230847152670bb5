"""Time stepping of a 1D arterial network: theta rule or BDF2 in time, Newton in each step.

Each step solves R(x) = 0 for the new state x = (A, q, p per node; Windkessel pressures)
with the analytic tangent, on one sparse system for the whole network. Rows and columns
are scaled to O(1) (areas by A_ref, flows by A_ref * 1 m/s, pressures by 10 kPa,
compatibility rows by the wave speed), so the tolerance is a relative one. The factorised
tangent is reused across iterations and steps while that is cheaper (modified Newton).
"""
from __future__ import annotations

import copy
from typing import Any, NamedTuple, Sequence

import numpy as np

from hemo_ros.blocks.circuit import UNIT_SCALE, heart_clock
from hemo_ros.blocks.waveforms import (
    BeatClock,
    BeatClocked,
    PeriodicWaveform,
    validate_waveform,
)
from hemo_ros.case import Case
from hemo_ros.laws.blood import blood_from_case
from hemo_ros.laws.profiles import profile_coefficients
from hemo_ros.numerics.newton import SolverDivergence, StepInfo
from hemo_ros.numerics.timestepping import BDF2, GALERKIN, TimeScheme, theta_method
from hemo_ros.oned import aot, kernels
from hemo_ros.oned.conditions import BoundaryRows
from hemo_ros.oned.elements import (
    ElementLineP2,
    Elements,
    element_record,
    galerkin_pattern,
    line_quadrature,
    lumped_mass,
)
from hemo_ros.oned.network import A_, P_, Q_, NetworkMesh
from hemo_ros.oned.periodic_start import BeatExtrapolator, mean_inflows, steady_state
from hemo_ros.oned.stepper import CompiledStepper, viscosity_table
from hemo_ros.oned.walls import WallSet

P_SCALE = 1.0e4          # pressure scale [Pa]
U_SCALE = 1.0            # velocity scale [m/s]
MAX_INLET_FLOW = 2.0e-3  # |q| above 120 l/min is rejected as a unit error [m^3/s]
ROW_NAMES = ('mass', 'momentum', 'wall law')
MAX_TANGENT_AGE = 10     # steps a factorised tangent is kept at most (modified Newton)


class TangentLayout(NamedTuple):
    """Where each assembled tangent entry goes and how it is scaled (``kernels.matrix_data``).

    The entries are the Galerkin blocks (``elements.galerkin_pattern``), the tube-law rows'
    (p, A) entries of every node, then the boundary rows (``BoundaryRows.rows``), in that
    order; the scaling changes with dt.
    """

    mass_end: np.ndarray        # Galerkin entries of mass rows at vessel ends
    mass_end_index: np.ndarray  # and the end each belongs to
    coo_to_csc: np.ndarray      # entry -> position in the CSC data (duplicates add)
    entry_scale: np.ndarray     # row scale x column scale of every entry
    nnz: int                    # CSC entries
    row_scale: np.ndarray       # (ndofs,)
    col_scale: np.ndarray       # (ndofs,)


class Simulation(BeatClocked):
    """A 1D network case stepped in time. See the module docstring for the method.

    What the compiled step (:class:`~hemo_ros.oned.stepper.CompiledStepper`) reads is public:
    ``elements`` (the element record), ``bnd`` (boundary rows and their record), ``walls``,
    ``node_delta``, ``csc_indices`` / ``csc_indptr`` (the tangent's CSC pattern),
    ``tangent_layout``, ``x``, ``x_prev``, ``dt`` and the Newton options (``tol``,
    ``max_newton``, ``reuse_jacobian``, ``max_tangent_age``).
    """

    def __init__(self, case: Case) -> None:
        self.case = case
        self.mesh = NetworkMesh(case)
        self.walls = WallSet(case, self.mesh)
        self.clocks = [BeatClock(PeriodicWaveform(i.t, i.values, i.period), i.scale)
                       for i in case.inlets]
        if case.circulation is not None:
            self.clocks = [heart_clock(case.circulation)]
        self.bnd = BoundaryRows(case, self.mesh)
        self.circuit = self.bnd.circuit
        self.block_probe_names = case.circulation.probes if self.circuit else ()
        self.elements = self._elements()
        self.mass_sink = self.elements.sink    # [m^3/s] drawn at each node (haemorrhage)
        self.lumped = lumped_mass(self.mesh.enodes, self.elements, self.mesh.nnodes)  # [m]
        self.theta = case.solver.theta
        self.time_scheme = case.solver.time_scheme
        self._history = False
        self.tol = case.solver.newton_tol
        self.max_newton = case.solver.max_newton
        self.reuse_jacobian = case.solver.reuse_jacobian
        self.max_tangent_age = MAX_TANGENT_AGE
        self.factorisations = 0
        self.ndofs = self.bnd.ndofs
        self._last_rs = np.zeros(self.ndofs)
        self._build_pattern()
        self.stepper = CompiledStepper(self)
        self._dt = 0.0
        self.dt = case.solver.dt
        heart = [o.vessel for o in self.bnd.heart_outlets]
        self._outlet_groups = tuple([o.vessel for o in case.outlets if o.kind == kind
                                     and o.vessel not in heart]
                                    for kind in ('windkessel3', 'resistance')) + (heart,)
        self._resistance = dict.fromkeys(sum(self._outlet_groups, []), 1.0)
        self._pending_resistance: dict[str, float] | None = None
        self.t = 0.0
        self._probes = self._locate_probes()
        self._probe_nodes = np.array([n for n, _ in self._probes.values()], dtype=np.int64)
        self._probe_basis = np.array([b for _, b in self._probes.values()], dtype=float)
        self._probe_fields = aot.Checked('probe_fields', kernels.probe_fields)
        self.reset()

    # ------------------------------------------------------------------ set-up
    def _elements(self) -> Elements:
        """The element record: profile coefficients, and the shear-thinning friction table."""
        nu = self.case.blood.viscosity / self.case.blood.density
        coef = [profile_coefficients(v.profile, nu, self.clocks[0].period)
                for v in self.case.vessels]
        delta, k0, k1 = (np.array([getattr(c, f) for c in coef]) for f in ('delta', 'k0', 'k1'))
        self.node_delta = np.ascontiguousarray(delta[self.mesh.node_vessel], dtype=float)
        ev = self.mesh.element_vessel
        #: (delta, k0, k1) of each element's velocity profile (K_R = k0 + k1 sqrt(A) [m^2/s])
        self.element_coefficients = (delta[ev], k0[ev], k1[ev])
        rheology = self._rheology()
        if rheology[0].shape[1] != 0:             # shear-thinning: k0 is the law's 2 pi / rho
            k0 = np.full(len(self.case.vessels), 2 * np.pi / self.case.blood.density)
        quad = line_quadrature(self.mesh.element_length)
        return element_record(self.mesh.enodes, quad, (delta[ev], k0[ev], k1[ev]), rheology,
                              self.mesh.nnodes)

    def _rheology(self) -> tuple[np.ndarray, ...]:
        """Viscosity table, profile order and wall-layer thickness [m] per element.

        Empty table for Newtonian blood (the friction is then k0 + k1 sqrt(A)).
        """
        case, ev = self.case, self.mesh.element_vessel
        if case.blood.model == 'newtonian':
            return np.zeros((3, 0)), np.zeros(ev.size), np.zeros(ev.size)
        profiles = [case.vessels[i].profile for i in ev]
        gamma = np.array([p.gamma if p.kind == 'polynomial' else 2.0 for p in profiles])
        nu = case.blood.viscosity / case.blood.density
        d = np.sqrt(nu * self.clocks[0].period / (2.0 * np.pi))   # as shear_thinning_friction
        layer = np.array([d if p.kind == 'flat' else 0.0 for p in profiles])
        return viscosity_table(blood_from_case(case.blood)), gamma, layer

    def _build_pattern(self) -> None:
        """Fixed sparsity of the global matrix and the map from COO entries to CSC data."""
        nn, bnd = self.mesh.nnodes, self.bnd
        rows, cols = (rc.ravel() for rc in galerkin_pattern(self.mesh.enodes))
        end_index = np.full(nn, -1)
        end_index[bnd.end_nodes] = np.arange(bnd.end_nodes.size)
        node, kind = rows // 3, rows % 3
        at_end = end_index[node] >= 0
        self._end_set = set(bnd.end_nodes.tolist())
        self._mass_end = np.flatnonzero(at_end & (kind == A_)).astype(np.int64)
        self._mass_end_idx = end_index[node[self._mass_end]].astype(np.int64)
        rows[at_end & (kind == Q_)] -= 1          # momentum rows join the compatibility row
        n = np.arange(nn)
        self.rows = np.concatenate([rows, 3 * n + P_, 3 * n + P_, bnd.rows])
        self.cols = np.concatenate([cols, 3 * n + P_, 3 * n + A_, bnd.cols])
        keys = self.cols.astype(np.int64) * self.ndofs + self.rows
        ukeys, coo_to_csc = np.unique(keys, return_inverse=True)
        self._coo_to_csc = coo_to_csc.ravel().astype(np.int64)
        #: CSC row indices and column pointers of the tangent
        self.csc_indices = (ukeys % self.ndofs).astype(np.int32)
        col_of_key = ukeys // self.ndofs
        self.csc_indptr = np.searchsorted(col_of_key, np.arange(self.ndofs + 1)).astype(np.int32)
        self._nnz = int(ukeys.size)

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return self._dt

    @dt.setter
    def dt(self, value: float) -> None:
        if not value > 0.0:
            raise ValueError('`dt` must be positive.')
        self._dt = float(value)
        self.stepper.rescale()
        if hasattr(self, 'x'):
            self._x_prev = self._x_prev2 = self.x.copy()   # no extrapolation across a dt change
            self._history = False
        self._scales()

    def _scales(self) -> None:
        """Row and column scales that make the Newton system O(1)."""
        nn, bnd, h = self.mesh.nnodes, self.bnd, self.lumped
        A_s = self.walls.A_ref
        q_s = A_s * U_SCALE
        col = np.empty(self.ndofs)
        col[0:3 * nn].reshape(-1, 3)[:] = np.stack([A_s, q_s, np.full(nn, P_SCALE)], axis=1)
        col[bnd.wk.pc_dofs] = P_SCALE
        row = np.empty(self.ndofs)
        row[0:3 * nn].reshape(-1, 3)[:] = np.stack(
            [self.dt / (A_s * h), self.dt / (q_s * h), np.full(nn, 1.0 / P_SCALE)], axis=1)
        e = bnd.end_nodes
        c0 = np.sqrt(A_s * self.walls.elastic_slope(A_s) / self.case.blood.density)
        # compatibility rows ~ c * (mass row): scale back to the mass row's size
        row[3 * e + A_] = self.dt / (A_s[e] * h[e] * np.maximum(c0[e] / U_SCALE, 1.0))
        row[3 * e + Q_] = 1.0 / q_s[e]
        for nodes in (bnd.wk.nodes, bnd.res.nodes):
            row[3 * nodes + Q_] = 1.0 / P_SCALE
        for j in self.mesh.junctions:
            row[3 * j.nodes[1:] + Q_] = 1.0 / P_SCALE
        row[bnd.wk.pc_dofs] = 1.0 / q_s[bnd.wk.nodes]
        if self.circuit is not None:
            self._circuit_scales(row, col)
        self.row_scale, self.col_scale = row, col
        self.tangent_layout = TangentLayout(self._mass_end, self._mass_end_idx, self._coo_to_csc,
                                            row[self.rows] * col[self.cols], self._nnz, row, col)

    def _circuit_scales(self, row: np.ndarray, col: np.ndarray) -> None:
        """Scales of the circulation's own unknowns and rows, by unit.

        Its rows on 1D boundary rows keep the flow scale of their vessel end.
        """
        s = self.circuit.stamps
        first = s.first
        col[first:] = [UNIT_SCALE[u] for u in s.units]
        for r, unit in s.row_units.items():
            if r >= first:
                row[r] = 1.0 / UNIT_SCALE[unit]

    def _locate_probes(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        probes = {}
        for p in self.case.probes:
            e, xi = self.mesh.vessels[p.vessel].locate(p.at)
            probes[p.name] = (self.mesh.enodes[e], ElementLineP2.basis(xi)[:, 0])
        return probes

    def initial_pressure(self) -> float:
        """Starting pressure [Pa]: the case's, else mean inflow x parallel outlet resistance."""
        if self.case.solver.initial_pressure is not None:
            return self.case.solver.initial_pressure
        wk, res = self.bnd.wk, self.bnd.res
        with np.errstate(divide='ignore'):       # a pressure outlet (R1 = 0): infinite
            conductance = np.sum(1.0 / (wk.R1 + wk.R2)) + np.sum(1.0 / res.R1)
        p_ven = np.concatenate([wk.p_ven, res.p_ven])
        q_mean = float(np.sum(mean_inflows(self)))
        if conductance <= 0.0:
            return float(np.mean([w.reference_pressure for w in
                                  (v.wall for v in self.case.vessels)]))
        return float((np.mean(p_ven) if p_ven.size else 0.0) + q_mean / conductance)

    def reset(self, steady: bool = True) -> None:
        """State at t = 0: the steady flow at the mean inflow, else a uniform rest state.

        The steady state (``periodic_start.steady_state``) unless ``steady=False``, the case
        sets ``initial_pressure`` or an outlet has no resistance; the rest state has the
        pressure ``initial_pressure()`` everywhere and no flow.
        """
        nn = self.mesh.nnodes
        steady = steady and self.circuit is None
        x = steady_state(self) if steady and self.case.solver.initial_pressure is None \
            else None
        if x is None:
            p0 = np.full(nn, self.initial_pressure())
            x = np.zeros(self.ndofs)
            x[0:3 * nn].reshape(-1, 3)[:] = np.stack([self.walls.area(p0), np.zeros(nn), p0],
                                                     axis=1)
            x[self.bnd.wk.pc_dofs] = p0[0]
            if self.circuit is not None:
                self.circuit.initial_state(x, p0[0])
        self.walls.reset(x[0:3 * nn:3])
        self.x, self.t = x, 0.0
        self._x_prev = self._x_prev2 = x.copy()
        self._history = False

    # ---------------------------------------------------------------- stepping
    @property
    def x_prev(self) -> np.ndarray:
        """The state one step before ``x`` (the state itself after a reset or a dt change)."""
        return self._x_prev

    def next_scheme(self) -> TimeScheme:
        """Time scheme of the next step.

        BDF2 starts (and restarts after a change of dt) with one backward-Euler step, since
        it needs a previous step of the same length.
        """
        if self.time_scheme == 'bdf2':
            return BDF2 if self._history else theta_method(1.0)
        if self.time_scheme == 'galerkin':
            return GALERKIN
        return theta_method(self.theta)

    def step(self) -> StepInfo:
        """Advance one time step; raise SolverDivergence (state unchanged) on failure.

        Newton-Raphson from a quadratic extrapolation of the last three states, compiled in
        one call (``kernels.newton_step``). With ``reuse_jacobian`` the factorised tangent of
        an earlier iteration (or step) is kept while that is cheaper than rebuilding it
        (modified Newton: the iterations a rebuilt tangent would save at the observed
        contraction are weighed against its cost, taken as ``2 + ndofs / 900`` iterations);
        if the iterations fail, the step is retried with a tangent rebuilt from the predictor.
        """
        t_new = self.t + self.dt
        clocks = [c.snapshot() for c in self.clocks]
        beat_before = self.clocks[0].beat_index
        inflow = np.array([c.value(t_new) for c in self.clocks])
        if self.circuit is not None:
            self.circuit.beat_update(self.clocks[0], t_new)
        p0, k = self.walls.step_terms(self.dt)
        x = np.empty(self.ndofs)
        rs = self._last_rs
        status, iterations, res = self.stepper.step(self.x, self._x_prev, self._x_prev2,
                                                     inflow, self.next_scheme(), p0, k, x, rs)
        if status != kernels.OK:
            self.clocks = clocks
            self._fail(rs, t_new, self._failure(status, rs))
        new_beat = self.clocks[0].beat_index != beat_before
        self._commit(x, t_new, new_beat)
        return StepInfo(iterations, res, new_beat)

    def _failure(self, status: int, rs: np.ndarray) -> str:
        """What went wrong in a failed compiled step, for SolverDivergence."""
        if status == kernels.NOT_FINITE:
            return 'residual is not finite (or a tube law left its domain)'
        if status == kernels.AREA_NONPOSITIVE:
            return 'lumen area became non-positive'
        if status == kernels.PIVOT_LOST:
            return 'the tangent became singular'
        return (f'Newton did not converge in {self.max_newton} iterations (scaled residual '
                f'{np.max(np.abs(rs)):.2e}, tolerance {self.tol:.1e})')

    def _fail(self, rs: np.ndarray, t_new: float, detail: str) -> None:
        """Raise SolverDivergence at the DOF with the largest scaled residual."""
        bad = np.where(np.isfinite(rs), np.abs(rs), np.inf)
        dof = int(np.argmax(bad))
        if self.circuit is not None and dof >= self.circuit.stamps.first:
            raise SolverDivergence(detail, t_new, 'circulation', 0.0,
                                   self.circuit.unknown_name(dof))
        if dof >= 3 * self.mesh.nnodes:
            k = dof - 3 * self.mesh.nnodes
            node, quantity = int(self.bnd.wk.nodes[k]), 'Windkessel pressure'
        else:
            node, quantity = dof // 3, ROW_NAMES[dof % 3] + ' equation'
            if node in self._end_set and dof % 3 != P_:
                quantity = ('characteristic compatibility', 'boundary condition')[dof % 3]
        raise SolverDivergence(detail, t_new, self.mesh.vessel_at_node(node),
                               float(self.mesh.z[node]), quantity)

    def _commit(self, x: np.ndarray, t_new: float, new_beat: bool) -> None:
        self.walls.commit(x[0:3 * self.mesh.nnodes:3], self.dt)
        self._x_prev2, self._x_prev, self.x, self.t = self._x_prev, self.x, x, t_new
        self._history = True
        if self.circuit is not None:
            self.circuit.after_step(self.dt)
        if new_beat and self._pending_resistance is not None:
            self._apply_resistance(self._pending_resistance)
            self._pending_resistance = None

    def beat_extrapolator(self) -> BeatExtrapolator | None:
        """Accelerator of the approach to the periodic state (``run_periodic``).

        None with a heart, whose beat-start state the extrapolation does not model.
        """
        return BeatExtrapolator(self) if self.circuit is None else None

    # ------------------------------------------------------------------ outputs
    @property
    def segment_names(self) -> tuple[str, ...]:
        """Vessel names in case order."""
        return tuple(self.mesh.vessels)

    @property
    def probe_names(self) -> tuple[str, ...]:
        """Probe names in case order."""
        return tuple(self._probes)

    def probe_vessel(self, name: str) -> str:
        """The vessel probe ``name`` sits on."""
        return next(p.vessel for p in self.case.probes if p.name == name)

    def segment_positions(self, name: str) -> np.ndarray:
        """Axial node positions of vessel ``name`` [m], shape (nnodes,)."""
        return self.mesh.vessels[name].z.copy()

    def segment_fields(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nodal (p [Pa], q [m^3/s], A [m^2]) of vessel ``name`` (copies)."""
        m = self.mesh.vessels[name]
        X = self.x[3 * m.first: 3 * (m.last + 1)].reshape(-1, 3)
        return X[:, P_].copy(), X[:, Q_].copy(), X[:, A_].copy()

    def probe_values(self) -> dict[str, tuple[float, float, float]]:
        """(p, q, A) at every probe, interpolated with the element shape functions."""
        if not self._probes:
            return {}
        V = self._probe_fields(self.x, self._probe_nodes, self._probe_basis)
        return dict(zip(self._probes, map(tuple, V.tolist())))

    def segment_wall_stress(self, name: str) -> np.ndarray:
        """Circumferential wall stress sigma_tt [Pa] at the nodes of vessel ``name``.

        Mid-wall (innermost layer for a layered wall); NaN where the wall law stores no
        thickness.
        """
        m = self.mesh.vessels[name]
        X = self.x[0:3 * self.mesh.nnodes].reshape(-1, 3)
        return self.walls.stresses(X[:, A_], X[:, P_])[m.first: m.last + 1, 1]

    def probe_wall_stress(self) -> dict[str, tuple[float, float, float]]:
        """(hoop strain, sigma_tt [Pa], sigma_rr [Pa]) at every probe (innermost layer)."""
        X = self.x[0:3 * self.mesh.nnodes].reshape(-1, 3)
        S = self.walls.stresses(X[:, A_], X[:, P_])
        return {name: tuple(float(v) for v in N @ S[nodes])
                for name, (nodes, N) in self._probes.items()}

    def block_values(self) -> dict[str, tuple[float, float]]:
        """(p, V) of each probed chamber, (p, q) of each probed compartment [SI]."""
        return {n: self.circuit.probe(n, self.x) for n in self.block_probe_names}

    def block_fields(self, name: str) -> tuple[str, str]:
        """Column names of block ``name`` (:meth:`Circuit.block_fields`)."""
        return self.circuit.block_fields(name)

    def heart_sample(self) -> tuple[float, ...] | None:
        """(aortic flow, LV volume, CVP, PA pressure, blood volume) now [SI].

        None without a heart; see :meth:`Circuit.heart_sample`.
        """
        if self.circuit is None:
            return None
        return self.circuit.heart_sample(self.x) + (self.blood_volume(),)

    def _windkessel(self, vessel: str) -> tuple[int, float]:
        site = self.bnd.windkessel_site(vessel)
        if site is None:
            raise ValueError(f'vessel {vessel!r} has no Windkessel outlet (windkessel3); '
                             'a photoplethysmogram needs one: pick a terminal vessel that '
                             'has one')
        return site

    def outlet_volume(self, vessel: str) -> float:
        """Blood in the compliance of ``vessel``'s Windkessel outlet, C p_c [m^3]."""
        dof, C = self._windkessel(vessel)
        return C * float(self.x[dof])

    def outlet_compliance(self, vessel: str) -> float:
        """Compliance C [m^3/Pa] of ``vessel``'s Windkessel outlet (ValueError if none)."""
        return self._windkessel(vessel)[1]

    def ventricular_onset(self) -> float:
        """Delay [s] of the left ventricle's activation onset after the beat start.

        The R peak of the ECG. 0 without a heart (the beat starts with the inflow).
        """
        if self.circuit is None:
            return 0.0
        chambers = self.circuit.chambers
        lv = chambers.get('LV') or next(iter(chambers.values()))
        return float(lv.activation.t_shift)

    def arterial_inflow(self) -> float:
        """Flow into the arteries [m^3/s]: through the aortic valve(s), else the inlets'."""
        if self.circuit is not None:
            return float(self.circuit.heart_sample(self.x)[0])
        return float(sum(self.x[3 * n + Q_] for n in self.bnd.inlet_nodes))

    def vessel_volume(self) -> float:
        """Blood in the 1D vessels [m^3]: the integral of A along each, by the element rule."""
        return float(self.lumped @ self.x[0:3 * self.mesh.nnodes:3])

    def blood_volume(self) -> float:
        """Blood in the vessels, Windkessels, compartments and chambers [m^3]."""
        return self.vessel_volume() + (self.circuit.volume(self.x) if self.circuit else 0.0)

    def fields(self) -> np.ndarray:
        """All nodal values, shape (nnodes, 3) with columns A, q, p (a copy)."""
        return self.x[0:3 * self.mesh.nnodes].reshape(-1, 3).copy()

    def topology(self) -> dict:
        """JSON-serialisable description of segments, boundaries, probes and units."""
        c = self.case
        return {
            'segments': [{'name': v.name, 'source': v.source, 'target': v.target,
                          'length': v.length, 'z': self.mesh.vessels[v.name].z.tolist()}
                         for v in c.vessels],
            'inlets': [{'vessel': i.vessel, 'type': i.kind} for i in c.inlets],
            'outlets': [{'vessel': o.vessel, 'type': o.kind} for o in c.outlets],
            'probes': [{'name': p.name, 'vessel': p.vessel, 'at': p.at} for p in c.probes],
            'units': {'pressure': 'Pa', 'flow': 'm^3/s', 'area': 'm^2', 'position': 'm',
                      'time': 's'},
        }

    # ------------------------------------------------------------- live control
    def save_state(self) -> dict[str, Any]:
        """Snapshot of everything that evolves in time."""
        return {'x': self.x.copy(), 'x_prev': self._x_prev.copy(),
                'x_prev2': self._x_prev2.copy(), 't': self.t,
                'outlet_flow': self.bnd.flow_value.copy(), 'history': self._history,
                'walls': self.walls.snapshot(), 'clocks': [c.snapshot() for c in self.clocks],
                'circuit': self.circuit.state() if self.circuit else None}

    def restore_state(self, state: dict[str, Any]) -> None:
        """Return to a snapshot taken by ``save_state``."""
        self.x, self._x_prev, self.t = state['x'].copy(), state['x_prev'].copy(), state['t']
        self._x_prev2 = state['x_prev2'].copy()
        self.bnd.flow_value[:] = state['outlet_flow']
        self._history = state['history']
        self.walls.state = copy.deepcopy(state['walls'])
        self.clocks = [c.snapshot() for c in state['clocks']]
        if self.circuit is not None:
            self.circuit.set_state(state['circuit'])

    def set_inlet_waveform(self, t: np.ndarray, values: np.ndarray, inlet: int = 0,
                           period: float | None = None) -> None:
        """Adopt a new periodic inlet cycle (t from 0 [s]) at the next beat boundary."""
        t, values = validate_waveform(t, values, 'inlet waveform', MAX_INLET_FLOW)
        wf = PeriodicWaveform(t, values, t[-1] if period is None else period)
        self.clocks[inlet].pending['waveform'] = wf

    def set_inlet_override(self, value: float | None, inlet: int = 0) -> None:
        """Use a streamed inlet value [m^3/s] instead of the waveform (None: back to it)."""
        self.clocks[inlet].set_override(value, self.t, MAX_INLET_FLOW)

    def set_outlet_flow(self, vessel: str, value: float) -> None:
        """Flow [m^3/s] leaving the distal end of ``vessel``, an outlet of kind 'flow'."""
        nodes = self.bnd.flow.nodes
        hit = np.flatnonzero(nodes == self.mesh.vessels[vessel].last)
        if hit.size != 1:
            raise ValueError(f"vessel {vessel!r} has no outlet of type 'flow'")
        self.bnd.flow_value[hit[0]] = float(value)

    def set_heart_rate_scale(self, factor: float) -> None:
        """Heart rate x ``factor`` (period / factor) from the next beat."""
        require_positive('heart_rate_scale', factor)
        for c in self.clocks:
            c.pending['rate_scale'] = float(factor)

    def set_flow_scale(self, factor: float) -> None:
        """Inlet waveform amplitude x ``factor`` (relative to the case) from the next beat."""
        require_positive('flow_scale', factor)
        for c, inlet in zip(self.clocks, self.case.inlets):
            c.pending['scale'] = inlet.scale * float(factor)

    def set_resistance_scale(self, factor: float, outlets: Sequence[str] | None = None) -> None:
        """Outlet resistances x ``factor`` (relative to the case) from the next beat.

        ``outlets`` names the vessels whose Windkessel or resistance outlets change (default
        all); the others keep their current factor.
        """
        require_positive('resistance_scale', factor)
        scales = dict(self._pending_resistance or self._resistance)
        for name in scales if outlets is None else outlets:
            if name not in scales:
                raise ValueError(f'`outlets`: {name!r} has no windkessel3 or resistance outlet '
                                 f'(have {sorted(scales)})')
            scales[name] = float(factor)
        self._pending_resistance = scales

    def resistance_scales(self) -> dict[str, float]:
        """Current resistance factor of every Windkessel or resistance outlet, by vessel."""
        return dict(self._resistance)

    def apply_pending_changes(self) -> None:
        """Adopt a pending resistance scale now rather than at this model's next beat.

        For a network whose beat is kept by another model (coupling): its inlets are driven
        from outside, so its own beat clock never starts a beat.
        """
        if self._pending_resistance is not None:
            self._apply_resistance(self._pending_resistance)
            self._pending_resistance = None

    def _apply_resistance(self, scales: dict[str, float]) -> None:
        f_wk, f_res, f_heart = (np.array([scales[n] for n in group], dtype=float)
                                for group in self._outlet_groups)
        self.bnd.scale_resistances(f_wk, f_res)
        if self.circuit is not None:
            self.circuit.set_outlet_resistance(f_heart)
        self._resistance = dict(scales)

    @property
    def axisymmetric_segments(self) -> tuple[str, ...]:
        """None: every vessel is 1D (:class:`~hemo_ros.patient.model.Model` protocol)."""
        return ()

    def axisymmetric_outputs(self) -> dict[str, dict[str, Any]]:
        """Nothing: no axisymmetric vessels (:class:`~hemo_ros.patient.model.Model` protocol)."""
        return {}


def require_positive(name: str, value: float) -> None:
    """Raise ValueError naming ``name`` unless ``value`` is a positive finite number."""
    if not (np.isfinite(value) and value > 0.0):
        raise ValueError(f'`{name}` must be a positive finite number, got {value!r}')
