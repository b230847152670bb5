"""Axisymmetric vessels inside a 1D network: partitioned, strongly coupled time stepping.

A vessel with ``model: axisymmetric`` is solved by
:class:`~hemo_ros.axisym.AxisymmetricVessel` (velocity profile u(r, z, t), no assumed
profile); the rest of the network by the 1D :class:`~hemo_ros.oned.simulation.Simulation`
of a *reduced* case without it. At each end of the axisymmetric vessel that meets 1D vessels
(an *interface*), the reduced network gets a flow condition instead of the junction: the
distal end of an upstream 1D vessel becomes an outlet of kind 'flow', the proximal end of a
downstream one an inlet driven by ``set_inlet_override``. The axisymmetric vessel gets a
:class:`~hemo_ros.axisym.PressureBoundary` there, and keeps its own FlowInlet /
WindkesselOutlet where it holds the network inlet or an outlet of the case.

Coupling (Dirichlet-Neumann, strongly coupled: iterated to convergence in every step, same dt
on both sides). With P the interface pressures at the new time level:

1. predict P by linear extrapolation of the last two converged steps;
2. step the axisymmetric vessel with pressure P at its interfaces -> flow f_axi into each
   interface node;
3. distribute -f_axi over the m 1D ends at the node (m = 1 in a chain; m = 2 where the
   vessel is the parent or a daughter of a bifurcation) with the linear end model
   p_i = a_i - Z_i f_i (f_i the flow from 1D end i into the node, Z_i = rho c / A its
   characteristic impedance, a_i refreshed after every 1D solve), so that sum f_i = -f_axi
   exactly and the model pressures agree;
4. step the 1D network with those flows -> end pressures p_i, and the new interface value
   P~ = sum(p_i / Z_i) / sum(1 / Z_i);
5. restore both models to the step start and repeat from 2 with P <- P + omega (P~ - P)
   until every |p_i - P| < ``tol`` (1e-3 Pa by default), else raise SolverDivergence.

omega is Aitken's delta-squared relaxation (Irons & Tuck 1969, Int. J. Numer. Meth. Eng.
1:275; in this form Kuettler & Wall 2008, Comput. Mech. 43:61, eq. 45), applied per interface
(the two ends of one vessel interact only through waves, which take many steps to cross it).
It starts each step from the impedance estimate omega_0 = Z_axi / (Z_axi + Z_1D): linearised,
one pass of 2-4 maps dP to -(Z_1D / Z_axi) dP, about -dP for matched vessels, which plain
Dirichlet-Neumann cannot converge but this omega_0 nearly solves in one pass.

Mass is conserved across every interface to the 1D Newton residual (the 1D flows are set to
the axisymmetric flows, summing to them exactly); pressure is continuous to ``tol``.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Optional, Sequence

import numpy as np

from hemo_ros.axisym import (
    AxisymmetricVessel,
    FlowInlet,
    PressureBoundary,
    WindkesselOutlet,
)
from hemo_ros.axisym.case import (
    DEFAULT_GRADING,
    DEFAULT_NEWTON_TOL,
    axisym_segment,
    windkessel_outlet,
)
from hemo_ros.blocks.waveforms import BeatClock, PeriodicWaveform, validate_waveform
from hemo_ros.case import Case, Inlet, Outlet, Vessel
from hemo_ros.oned.simulation import (
    MAX_INLET_FLOW,
    Simulation,
    SolverDivergence,
    StepInfo,
    require_positive,
)

#: Coupling tolerance: largest pressure mismatch at an interface [Pa] (1e-7 of a typical
#: 10 kPa arterial pressure, far below the discretisation error).
COUPLING_TOL = 1.0e-3
#: Coupling iterations per step before the step is declared diverged.
MAX_COUPLING_ITERATIONS = 30
#: Newton tolerances used inside the coupling. They must leave each model's own iteration
#: error below the coupling tolerance: the axisymmetric update tolerance is relative to the
#: pressure (1e-8 x 13 kPa = 1.3e-4 Pa); the 1D one is the scaled residual (pressure rows
#: scaled by 10 kPa: 1e-9 -> 1e-5 Pa).
AXI_NEWTON_TOL = 1.0e-8
NEWTON_TOL_1D = 1.0e-9
#: Bounds on the Aitken factor (an unbounded factor from two nearly equal residuals would
#: throw the iterate away).
OMEGA_RANGE = (0.02, 1.5)


@dataclass(frozen=True)
class CoupledStepInfo(StepInfo):
    """StepInfo of a coupled step; ``newton_iterations`` sums every model's iterations.

    ``coupling_iterations`` passes of steps 2-4 (module docstring); ``interface_residual`` the
    final largest |p_i - P| [Pa].
    """

    coupling_iterations: int = 0
    interface_residual: float = 0.0


class _Value:
    """A value set from outside, read by a boundary object as ``f(t)``."""

    def __init__(self, value: float) -> None:
        self.value = float(value)

    def __call__(self, t: float) -> float:
        return self.value


@dataclass
class _End:
    """One 1D vessel end at an interface node."""

    vessel: str
    distal: bool           # True: the vessel's target is at the node ('flow' outlet)
    inlet: int = -1        # its coupling inlet in the reduced case (proximal ends)

    @property
    def sign(self) -> float:
        """+1 if the vessel's flow q runs into the node, -1 if out of it."""
        return 1.0 if self.distal else -1.0


@dataclass
class _Interface:
    """An end of an axisymmetric vessel that meets 1D vessels, and its iteration data."""

    axi: str
    proximal: bool         # the axisymmetric vessel's z = 0 end
    ends: list[_End]
    pressure: _Value
    P: float = 0.0                                 # converged interface pressure [Pa]
    P_old: float = 0.0                             # the step before [Pa]
    a: np.ndarray = field(default_factory=lambda: np.zeros(0))   # end-model intercepts [Pa]
    f: np.ndarray = field(default_factory=lambda: np.zeros(0))   # 1D flows into node [m^3/s]

    @property
    def name(self) -> str:
        return f"{self.axi}:{'proximal' if self.proximal else 'distal'}"


# ------------------------------------------------------------------------ case splitting
def axisymmetric_names(case: Case) -> tuple[str, ...]:
    """Names of the vessels of ``case`` with ``model == 'axisymmetric'``."""
    return tuple(v.name for v in case.vessels if v.model == 'axisymmetric')


def _attached(case: Case, vessel: Vessel, proximal: bool) -> list[_End]:
    """1D vessel ends at the proximal (source) or distal (target) node of ``vessel``."""
    node = vessel.source if proximal else vessel.target
    ends = []
    for v in case.vessels:
        if v.name == vessel.name:
            if (v.target if proximal else v.source) == node:
                raise ValueError(f"vessel '{v.name}' is a loop (source = target): not supported")
            continue
        for distal, n in ((True, v.target), (False, v.source)):
            if n != node:
                continue
            if v.model == 'axisymmetric':
                raise ValueError(
                    f"axisymmetric vessels '{vessel.name}' and '{v.name}' meet at node "
                    f"{node!r}: an axisymmetric vessel may only join 1D vessels. Fix: put a 1D "
                    f"vessel between them or make one of them model: 1d")
            ends.append(_End(v.name, distal))
    return ends


def _check_ends(case: Case, vessel: Vessel, proximal: bool, ends: list[_End]) -> None:
    """Each end is the network inlet, an outlet of the case, or joins 1D vessels."""
    where = 'proximal (source)' if proximal else 'distal (target)'
    inlet = [i for i in case.inlets if i.vessel == vessel.name]
    outlet = [o for o in case.outlets if o.vessel == vessel.name]
    bc = inlet if proximal else outlet
    if bc and ends:
        raise ValueError(f"the {where} end of axisymmetric vessel '{vessel.name}' carries a "
                         'boundary condition and also joins other vessels')
    if not bc and not ends:
        raise ValueError(f"the {where} end of axisymmetric vessel '{vessel.name}' is free: give "
                         f"it an {'inlet' if proximal else 'outlet'} or connect a 1D vessel")


def _coupling_inlet(vessel: str, period: float) -> Inlet:
    """A zero-flow placeholder waveform; the flow comes from ``set_inlet_override``."""
    t = tuple(float(x) for x in np.linspace(0.0, period, 4))
    return Inlet(vessel, t, (0.0,) * 4, period, 'flow', 1.0)


def _initial_pressure(case: Case) -> float:
    """The full network's starting pressure, as the 1D model estimates it."""
    return Simulation(replace(case, probes=())).initial_pressure()


def reduced_case(case: Case, p0: float) -> tuple[Optional[Case], list[_Interface]]:
    """The 1D network without the axisymmetric vessels, and the interfaces.

    Every 1D end at an interface node is moved to a node of its own (so the 1D ends of one
    interface do not form a junction), and gets a 'flow' outlet (distal ends) or a coupling
    inlet appended after the case's own inlets (proximal ends). Returns (None, interfaces)
    when no 1D vessel remains.
    """
    axi = set(axisymmetric_names(case))
    interfaces, renamed = [], {}
    for v in (v for v in case.vessels if v.name in axi):
        for proximal in (True, False):
            ends = _attached(case, v, proximal)
            _check_ends(case, v, proximal, ends)
            if ends:
                interfaces.append(_Interface(v.name, proximal, ends, _Value(p0)))
                for e in ends:
                    renamed[(e.vessel, e.distal)] = f'{v.name}:{int(proximal)}:{e.vessel}'
    keep = [v for v in case.vessels if v.name not in axi]
    if not keep:
        return None, interfaces
    vessels = tuple(replace(v, source=renamed.get((v.name, False), v.source),
                            target=renamed.get((v.name, True), v.target)) for v in keep)
    inlets = [i for i in case.inlets if i.vessel not in axi]
    outlets = [o for o in case.outlets if o.vessel not in axi]
    period = case.inlets[0].period
    for itf in interfaces:
        for e in itf.ends:
            if e.distal:
                outlets.append(Outlet(e.vessel, 'flow'))
            else:
                e.inlet = len(inlets)
                inlets.append(_coupling_inlet(e.vessel, period))
    solver = replace(case.solver, initial_pressure=p0,
                     newton_tol=min(case.solver.newton_tol, NEWTON_TOL_1D))
    probes = tuple(p for p in case.probes if p.vessel not in axi)
    return replace(case, name=f'{case.name} (1D part)', vessels=vessels, inlets=tuple(inlets),
                   outlets=tuple(outlets), probes=probes, solver=solver), interfaces


def impedance(rho: float, A: np.ndarray, dpdA: np.ndarray) -> np.ndarray:
    """Characteristic impedance Z = rho c / A = sqrt(rho dp/dA / A) [Pa s/m^3].

    Parameters
    ----------
    rho : float
        Blood density [kg/m^3].
    A, dpdA : ndarray
        Lumen area [m^2] and the wall law's elastic slope [Pa/m^2].
    """
    return np.sqrt(rho * np.asarray(dpdA) / np.asarray(A))


def _split(Z: np.ndarray, a: np.ndarray, f_axi: float) -> np.ndarray:
    """Flows f_i [m^3/s] of the 1D ends into the node with sum -f_axi and equal model pressure.

    Solves a_i - Z_i f_i = P*, sum f_i = -f_axi (module docstring, step 3).
    """
    Y = 1.0 / Z
    P_star = (np.sum(a * Y) + f_axi) / np.sum(Y)
    return (a - P_star) * Y


class CoupledSimulation:
    """A case with axisymmetric vessels inside a 1D network; the Simulation API.

    See the module docstring for the coupling. Besides the API of
    :class:`~hemo_ros.oned.simulation.Simulation` (``t``, ``dt``, ``period``,
    ``beat_index``, ``step``, ``segment_*``, ``probe_*``, ``save_state``/``restore_state``,
    the inlet and scale setters, ``topology``) it gives :meth:`axisymmetric_outputs` (wall
    shear stress along the vessel, velocity profiles at its probes) and
    :meth:`interface_state`.

    Parameters
    ----------
    case : Case
        With at least one vessel of ``model == 'axisymmetric'``. Each end of such a vessel
        must be the network inlet, an outlet of the case, or meet only 1D vessels.
    tol : float
        Coupling tolerance: largest interface pressure mismatch [Pa].
    max_iterations : int
        Coupling iterations per step before SolverDivergence.
    n_r, n_z : int, optional
        Radial / axial elements of the axisymmetric vessels (default: each vessel's
        ``radial_elements`` and ``elements``).
    inlet_profile : str
        Profile at an axisymmetric network inlet: 'womersley' or 'parabolic'.
    axi_newton_tol : float, optional
        Newton update tolerance of the axisymmetric vessels (default AXI_NEWTON_TOL, or the
        standalone model's DEFAULT_NEWTON_TOL when no vessel meets a 1D one).

    Raises
    ------
    ValueError
        No axisymmetric vessel, two axisymmetric vessels meeting, or an unsupported outlet.
    """

    def __init__(self, case: Case, tol: float = COUPLING_TOL,
                 max_iterations: int = MAX_COUPLING_ITERATIONS, n_r: Optional[int] = None,
                 n_z: Optional[int] = None, inlet_profile: str = 'womersley',
                 axi_newton_tol: Optional[float] = None) -> None:
        names = axisymmetric_names(case)
        if not names:
            raise ValueError(f"case '{case.name}' has no vessel with model: axisymmetric; use "
                             'Simulation (or hemo_ros.patient.build_model, which chooses)')
        require_positive('tol', tol)
        if max_iterations < 1:
            raise ValueError('`max_iterations` must be at least 1')
        self.case, self.tol, self.max_iterations = case, float(tol), int(max_iterations)
        self.rho = case.blood.density
        p0 = case.solver.initial_pressure
        p0 = _initial_pressure(case) if p0 is None else p0
        self.reduced, self.interfaces = reduced_case(case, p0)
        self.sim1d = Simulation(self.reduced) if self.reduced is not None else None
        self._map_inlets(names)
        if axi_newton_tol is None:      # no interface: the standalone model's tolerance
            axi_newton_tol = AXI_NEWTON_TOL if self.interfaces else DEFAULT_NEWTON_TOL
        self.axi = {n: self._build_axi(n, p0, n_r, n_z, inlet_profile, axi_newton_tol)
                    for n in names}
        self._base_outlets = {n: v.outlet for n, v in self.axi.items()}
        self._pending_resistance: Optional[float] = None
        self._axi_probes = {p.name: (p.vessel, p.at * self.axi[p.vessel].mesh.length)
                            for p in case.probes if p.vessel in self.axi}
        self.t = 0.0
        self._dt = 0.0
        self.dt = case.solver.dt
        self.last_step: Optional[CoupledStepInfo] = None
        for itf in self.interfaces:
            itf.P = itf.P_old = p0
            itf.f = np.zeros(len(itf.ends))
            itf.a = np.full(len(itf.ends), p0)
        self._p_ends = [np.full(len(i.ends), p0) for i in self.interfaces]

    # ------------------------------------------------------------------ set-up
    def _map_inlets(self, names: Sequence[str]) -> None:
        """Where each case inlet lives: ('1d', index in the reduced case) or ('axi', vessel)."""
        self._inlet_map: list[tuple[str, Any]] = []
        self.axi_clocks: dict[str, BeatClock] = {}
        k = 0
        for inlet in self.case.inlets:
            if inlet.vessel in names:
                self._inlet_map.append(('axi', inlet.vessel))
                wave = PeriodicWaveform(np.array(inlet.t), np.array(inlet.values), inlet.period)
                self.axi_clocks[inlet.vessel] = BeatClock(wave, inlet.scale)
            else:
                self._inlet_map.append(('1d', k))
                k += 1

    def _build_axi(self, name: str, p0: float, n_r: Optional[int], n_z: Optional[int],
                   profile: str, newton_tol: float) -> AxisymmetricVessel:
        vessel = next(v for v in self.case.vessels if v.name == name)
        ends = {i.proximal: i for i in self.interfaces if i.axi == name}
        if True in ends:
            inlet: FlowInlet | PressureBoundary = PressureBoundary(ends[True].pressure)
        else:
            spec = next(i for i in self.case.inlets if i.vessel == name)
            factor = np.pi * vessel.radius_proximal ** 2 if spec.kind == 'velocity' else 1.0

            def flow(t: float) -> float:
                return factor * self.axi_clocks[name].value(t)
            inlet = FlowInlet(flow, profile, spec.period)
        outlet = (PressureBoundary(ends[False].pressure) if False in ends
                  else windkessel_outlet(self.case, vessel))
        return axisym_segment(self.case, name, inlet, outlet, p0, n_r=n_r, n_z=n_z,
                              grading=DEFAULT_GRADING, newton_tol=newton_tol)

    @property
    def dt(self) -> float:
        """Time step of both models [s]."""
        return self._dt

    @dt.setter
    def dt(self, value: float) -> None:
        require_positive('dt', value)
        if self.sim1d is not None:
            self.sim1d.dt = value
        for v in self.axi.values():
            v.dt = float(value)
        for itf in self.interfaces:
            itf.P_old = itf.P              # no extrapolation across a change of dt
        self._dt = float(value)

    # ---------------------------------------------------------------- stepping
    def step(self) -> CoupledStepInfo:
        """Advance one coupled step; raise SolverDivergence (state unchanged) on failure."""
        start = self.save_state()
        beat_before = self.beat_index
        t_new = self.t + self.dt
        try:
            its, k, res = self._iterate(start, t_new)
        except SolverDivergence:
            self.restore_state(start)
            raise
        self.t = t_new
        new_beat = self.beat_index != beat_before
        if new_beat:
            self._on_new_beat()
        self.last_step = CoupledStepInfo(its, res, new_beat, k, res)
        return self.last_step

    def _iterate(self, start: dict, t_new: float) -> tuple[int, int, float]:
        """Coupling iterations of one step: (Newton iterations, coupling iterations, residual)."""
        itfs = self.interfaces
        Z_axi, Z_ends = self._impedances()
        P = np.array([2.0 * i.P - i.P_old for i in itfs])
        omega = np.array([za / (za + 1.0 / np.sum(1.0 / ze)) for za, ze in zip(Z_axi, Z_ends)])
        a = [p + z * i.f for p, z, i in zip(self._p_ends, Z_ends, itfs)]
        guesses: dict[str, np.ndarray] = {}
        newton, r_prev, mismatch = 0, None, 0.0
        for k in range(1, self.max_iterations + 1):
            for itf, p in zip(itfs, P):
                itf.pressure.value = float(p)
            if k > 1:
                self._restore_models(start)
            newton += self._step_axi(guesses, t_new)
            if self.sim1d is None:
                return newton, k, 0.0
            f_axi = self._axi_flows()
            flows = [_split(z, ai, f) for z, ai, f in zip(Z_ends, a, f_axi)]
            newton += self._step_1d(flows, t_new)
            p_ends = self._end_pressures()
            a = [p + z * f for p, z, f in zip(p_ends, Z_ends, flows)]
            mismatch = max(float(np.max(np.abs(p - Pj))) for p, Pj in zip(p_ends, P))
            if mismatch < self.tol:
                self._accept(P, p_ends, flows)
                return newton, k, mismatch
            P_tilde = np.array([np.sum(p / z) / np.sum(1.0 / z) for p, z in zip(p_ends, Z_ends)])
            r = P_tilde - P
            if r_prev is not None:
                dr = r - r_prev
                ok = np.abs(dr) > 1e-12
                omega = np.where(ok, -omega * r_prev * dr / np.where(ok, dr * dr, 1.0), omega)
                omega = np.clip(omega, *OMEGA_RANGE)
            P, r_prev = P + omega * r, r
        worst = int(np.argmax([np.max(np.abs(p - Pj)) for p, Pj in zip(p_ends, P)]))
        itf = itfs[worst]
        raise SolverDivergence(
            f'coupling did not converge in {self.max_iterations} iterations (pressure mismatch '
            f'{mismatch:.3g} Pa, tolerance {self.tol:g} Pa)', t_new, itf.axi,
            0.0 if itf.proximal else self.axi[itf.axi].mesh.length, 'interface pressure')

    def _accept(self, P: np.ndarray, p_ends: list, flows: list) -> None:
        for itf, p, pe, f in zip(self.interfaces, P, p_ends, flows):
            itf.P_old, itf.P, itf.f = itf.P, float(p), f.copy()
        self._p_ends = [p.copy() for p in p_ends]

    def _restore_models(self, state: dict) -> None:
        if self.sim1d is not None:
            self.sim1d.restore_state(state['1d'])
        for name, v in self.axi.items():
            v.restore_state(state['axi'][name])
        self.axi_clocks = {n: c.snapshot() for n, c in state['clocks'].items()}

    def _step_axi(self, guesses: dict, t_new: float) -> int:
        """Step every axisymmetric vessel (from the last iteration's solution if any)."""
        its = 0
        for name, v in self.axi.items():
            try:
                its += v.step(guesses.get(name))
            except RuntimeError as exc:
                z = getattr(exc, 'z', 0.5 * v.mesh.length)
                quantity = getattr(exc, 'quantity', 'axisymmetric Newton')
                raise SolverDivergence(str(exc), t_new, name, z, quantity) from exc
            guesses[name] = v.x.copy()
        return its

    def _step_1d(self, flows: list, t_new: float) -> int:
        """Step the reduced 1D network with the interface flows; its Newton iterations."""
        sim = self.sim1d
        for itf, f in zip(self.interfaces, flows):
            for e, fi in zip(itf.ends, f):
                q = e.sign * float(fi)
                if not (np.isfinite(q) and abs(q) <= MAX_INLET_FLOW):
                    raise SolverDivergence(f'interface flow {q!r} m^3/s is not finite or above '
                                           f'{MAX_INLET_FLOW:g}', t_new, itf.axi, 0.0,
                                           'interface flow')
                if e.distal:
                    sim.set_outlet_flow(e.vessel, q)
                else:
                    sim.set_inlet_override(q, inlet=e.inlet)
        return sim.step().newton_iterations

    def _axi_flows(self) -> np.ndarray:
        """Flow from each axisymmetric vessel into its interface node [m^3/s]."""
        out = []
        for itf in self.interfaces:
            q = self.axi[itf.axi].flow
            out.append(-q[0] if itf.proximal else q[-1])
        return np.array(out)

    def _end_pressures(self) -> list[np.ndarray]:
        """Pressure of every 1D end at every interface [Pa]."""
        out = []
        for itf in self.interfaces:
            out.append(np.array([self.sim1d.segment_fields(e.vessel)[0][-1 if e.distal else 0]
                                 for e in itf.ends]))
        return out

    def _impedances(self) -> tuple[list[float], list[np.ndarray]]:
        """Characteristic impedances of the axisymmetric and the 1D side of each interface."""
        Z_axi, Z_ends = [], []
        X = self.sim1d.fields() if self.sim1d is not None else None
        slope = self.sim1d.walls.elastic_slope(X[:, 0]) if X is not None else None
        for itf in self.interfaces:
            v = self.axi[itf.axi]
            A = np.pi * v.radius ** 2
            b = 0 if itf.proximal else -1
            Z_axi.append(float(impedance(self.rho, A[b], v.wall.elastic_pressure(A)[1][b])))
            nodes = [self.sim1d.mesh.vessels[e.vessel].last if e.distal
                     else self.sim1d.mesh.vessels[e.vessel].first for e in itf.ends]
            Z_ends.append(impedance(self.rho, X[nodes, 0], slope[nodes]))
        return Z_axi, Z_ends

    def _on_new_beat(self) -> None:
        """Adopt a pending resistance scale at a beat boundary of the first inlet."""
        if self._pending_resistance is not None:
            f = self._pending_resistance
            for name, o in self._base_outlets.items():
                if isinstance(o, WindkesselOutlet):
                    self.axi[name].setwindkessel_outlet(WindkesselOutlet(f * o.R1, o.C, f * o.R2,
                                                               o.venous_pressure))
            self._pending_resistance = None
        sim = self.sim1d
        if sim is not None and self._inlet_map[0][0] == 'axi':
            # the 1D part's own clock never starts a beat (its inlets are driven by the
            # coupling): adopt its pending scale here
            sim.apply_pending_changes()

    # ------------------------------------------------------------------ outputs
    def _master_clock(self) -> BeatClock:
        kind, key = self._inlet_map[0]
        return self.axi_clocks[key] if kind == 'axi' else self.sim1d.clocks[key]

    @property
    def clocks(self) -> list[BeatClock]:
        """Beat clocks of the case's inlets, in case order."""
        return [self.axi_clocks[k] if kind == 'axi' else self.sim1d.clocks[k]
                for kind, k in self._inlet_map]

    @property
    def period(self) -> float:
        """Current cardiac period of the first inlet [s]."""
        return self._master_clock().period

    @property
    def beat_index(self) -> int:
        """Number of completed beats."""
        return self._master_clock().beat_index

    @property
    def segment_names(self) -> tuple[str, ...]:
        """All vessel names (1D and axisymmetric) in case order."""
        return tuple(v.name for v in self.case.vessels)

    @property
    def probe_names(self) -> tuple[str, ...]:
        """Probe names in case order."""
        return tuple(p.name for p in self.case.probes)

    def segment_positions(self, name: str) -> np.ndarray:
        """Axial node positions of vessel ``name`` [m], shape (nnodes,)."""
        if name in self.axi:
            return self.axi[name].mesh.z.copy()
        return self.sim1d.segment_positions(name)

    def segment_fields(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nodal (p [Pa], q [m^3/s], A [m^2]) of vessel ``name``; A = pi R^2 (axisymmetric)."""
        if name in self.axi:
            v = self.axi[name]
            return v.pressure.copy(), v.flow, np.pi * v.radius ** 2
        return self.sim1d.segment_fields(name)

    def probe_values(self) -> dict[str, tuple[float, float, float]]:
        """(p, q, A) at every probe (case order)."""
        one_d = self.sim1d.probe_values() if self.sim1d is not None else {}
        out = {}
        for name in self.probe_names:
            if name in self._axi_probes:
                vessel, z = self._axi_probes[name]
                p, q, A = self.segment_fields(vessel)
                v = self.axi[vessel]
                out[name] = (v.at(z, p), v.at(z, q), v.at(z, A))
            else:
                out[name] = one_d[name]
        return out

    @property
    def axisymmetric_segments(self) -> tuple[str, ...]:
        """Names of the axisymmetric vessels, in case order."""
        return tuple(self.axi)

    def axisymmetric_outputs(self) -> dict[str, dict[str, Any]]:
        """Wall shear stress and velocity profiles of every axisymmetric vessel.

        Returns {vessel: {'z': z-nodes [m], 'wall_shear_stress': tau_w at them [Pa],
        'profiles': {probe: (r [m], u [m/s])}}}, profiles from the axis to the wall.
        """
        out = {}
        for name, v in self.axi.items():
            profiles = {p: v.profile(z) for p, (vessel, z) in self._axi_probes.items()
                        if vessel == name}
            out[name] = {'z': v.mesh.z.copy(), 'wall_shear_stress': v.wall_shear_stress(),
                         'profiles': profiles}
        return out

    def interface_state(self) -> list[dict[str, Any]]:
        """Both sides of every interface now.

        Each entry: 'P' the imposed pressure [Pa], 'axi_pressure' the axisymmetric nodal
        pressure there [Pa], 'axi_flow' its flow into the node [m^3/s], 'ends' a list of
        (1D vessel, pressure [Pa], flow into the node [m^3/s]).
        """
        out = []
        for itf, f_axi in zip(self.interfaces, self._axi_flows()):
            v = self.axi[itf.axi]
            b = 0 if itf.proximal else -1
            ends = []
            for e in itf.ends:
                p, q, _ = self.sim1d.segment_fields(e.vessel)
                k = -1 if e.distal else 0
                ends.append((e.vessel, float(p[k]), e.sign * float(q[k])))
            out.append({'name': itf.name, 'P': itf.P, 'axi_pressure': float(v.pressure[b]),
                        'axi_flow': float(f_axi), 'ends': ends})
        return out

    def topology(self) -> dict:
        """JSON-serialisable description (as Simulation's), each segment with its 'model'."""
        c = self.case
        segs = []
        for v in c.vessels:
            seg = {'name': v.name, 'source': v.source, 'target': v.target, 'length': v.length,
                   'model': v.model, 'z': self.segment_positions(v.name).tolist()}
            if v.name in self.axi:
                seg['radial_elements'] = self.axi[v.name].mesh.n_r
            segs.append(seg)
        return {
            'segments': segs,
            'inlets': [{'vessel': i.vessel, 'type': i.kind} for i in c.inlets],
            'outlets': [{'vessel': o.vessel, 'type': o.kind} for o in c.outlets],
            'probes': [{'name': p.name, 'vessel': p.vessel, 'at': p.at} for p in c.probes],
            'units': {'pressure': 'Pa', 'flow': 'm^3/s', 'area': 'm^2', 'position': 'm',
                      'time': 's', 'wall_shear_stress': 'Pa', 'velocity': 'm/s',
                      'radius': 'm'},
            'coupling': {'method': 'Dirichlet-Neumann with Aitken relaxation, iterated to '
                                   'convergence each step', 'tolerance_pa': self.tol,
                         'interfaces': [{'name': i.name, 'vessels': [e.vessel for e in i.ends]}
                                        for i in self.interfaces]},
        }

    # ------------------------------------------------------------- live control
    def save_state(self) -> dict[str, Any]:
        """Snapshot of both models, the inlet clocks and the interface history."""
        return {'t': self.t,
                '1d': self.sim1d.save_state() if self.sim1d is not None else None,
                'axi': {n: v.save_state() for n, v in self.axi.items()},
                'clocks': {n: c.snapshot() for n, c in self.axi_clocks.items()},
                'interfaces': [(i.P, i.P_old, i.f.copy()) for i in self.interfaces],
                'p_ends': [p.copy() for p in self._p_ends]}

    def restore_state(self, state: dict[str, Any]) -> None:
        """Return to a snapshot taken by :meth:`save_state`."""
        self._restore_models(state)
        self.t = state['t']
        for itf, (P, P_old, f) in zip(self.interfaces, state['interfaces']):
            itf.P, itf.P_old, itf.f = P, P_old, f.copy()
        self._p_ends = [p.copy() for p in state['p_ends']]

    def set_inlet_waveform(self, t: np.ndarray, values: np.ndarray, inlet: int = 0,
                           period: float | None = None) -> None:
        """Adopt a new periodic inlet cycle (t from 0 [s]) at the next beat boundary."""
        kind, key = self._inlet(inlet)
        if kind == '1d':
            self.sim1d.set_inlet_waveform(t, values, inlet=key, period=period)
            return
        t, values = validate_waveform(t, values, 'inlet waveform', MAX_INLET_FLOW)
        wf = PeriodicWaveform(t, values, t[-1] if period is None else period)
        self.axi_clocks[key].pending['waveform'] = wf

    def set_inlet_override(self, value: float | None, inlet: int = 0) -> None:
        """Use a streamed inlet value [m^3/s] instead of the waveform (None: back to it)."""
        kind, key = self._inlet(inlet)
        if kind == '1d':
            self.sim1d.set_inlet_override(value, inlet=key)
            return
        self.axi_clocks[key].set_override(value, self.t, MAX_INLET_FLOW)

    def _inlet(self, inlet: int) -> tuple[str, Any]:
        if not 0 <= inlet < len(self._inlet_map):
            raise ValueError(f'inlet index {inlet} out of range: the case has '
                             f'{len(self._inlet_map)} inlet(s)')
        return self._inlet_map[inlet]

    def set_heart_rate_scale(self, factor: float) -> None:
        """Heart rate x ``factor`` (period / factor) from the next beat."""
        require_positive('heart_rate_scale', factor)
        if self.sim1d is not None:
            self.sim1d.set_heart_rate_scale(factor)
        for c in self.axi_clocks.values():
            c.pending['rate_scale'] = float(factor)

    def set_flow_scale(self, factor: float) -> None:
        """Inlet waveform amplitude x ``factor`` (relative to the case) from the next beat."""
        require_positive('flow_scale', factor)
        if self.sim1d is not None:
            self.sim1d.set_flow_scale(factor)
        for spec in self.case.inlets:
            if spec.vessel in self.axi_clocks:
                self.axi_clocks[spec.vessel].pending['scale'] = spec.scale * float(factor)

    def set_resistance_scale(self, factor: float) -> None:
        """All outlet resistances x ``factor`` (relative to the case) from the next beat."""
        require_positive('resistance_scale', factor)
        if self.sim1d is not None:
            self.sim1d.set_resistance_scale(factor)
        self._pending_resistance = float(factor)
