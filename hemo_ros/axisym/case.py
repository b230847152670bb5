"""Case-file front end of the axisymmetric model: build, run to a periodic state, write, plot.

:func:`axisym_from_case` builds an :class:`~hemo_ros.axisym.AxisymmetricVessel` from
one vessel of a hemo_ros :class:`~hemo_ros.case.Case` (blood law, wall law through
``WALL_MODELS[...].from_specs``, the inlet waveform as the 1D model's periodic spline, and
the Windkessel or resistance outlet). :func:`run_axisym_periodic` steps it beat after beat
until the cycle-to-cycle change is below a tolerance and returns the last beat
(:class:`AxisymCycle`: p, q, R and wall shear stress along z, velocity profiles u(r) at the
probes). :mod:`hemo_ros.io.cycles` writes it (the columns of ``hemo-sim run`` plus
NAME/wss, and an .npz of the profiles) and :func:`hemo_ros.plotting.plot_profiles` draws u(r).

Here the model runs a single vessel with its own inlet and outlet; :func:`axisym_segment`
builds one with caller-given boundaries, which :mod:`hemo_ros.axisym.coupled` uses to place an
axisymmetric segment inside a 1D network.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from hemo_ros.axisym import (
    AxisymmetricMesh,
    AxisymmetricVessel,
    FlowInlet,
    PressureBoundary,
    WindkesselOutlet,
)
from hemo_ros.blocks.waveforms import PeriodicWaveform
from hemo_ros.case import Case, Vessel, Wall
from hemo_ros.laws.blood import blood_from_case
from hemo_ros.laws.wall import WALL_MODELS

#: Radial elements meeting the Womersley accuracy of test/axisym/test_axisym.py for alpha <= 15
#: (graded 2 toward the wall: profile < 0.5 %, wall shear stress < 1 %).
DEFAULT_N_R = 8
DEFAULT_GRADING = 2.0
#: Scaled Newton update tolerance. The remaining iteration error (< newton_tol of the
#: velocity / pressure scale per step) is three orders below the discretisation error of
#: the default mesh (~1e-3 of the Womersley profile), and the carotid benchmark errors are
#: identical to four digits with 1e-8 (bench/bench_axisym.py).
DEFAULT_NEWTON_TOL = 1e-6


# ---------------------------------------------------------------------------- building
def _vessel(case: Case, vessel_name: Optional[str]) -> Vessel:
    names = [v.name for v in case.vessels]
    if vessel_name is None:
        if len(names) != 1:
            raise ValueError(f"case '{case.name}' has {len(names)} vessels {names}: pass "
                             'vessel_name (the axisymmetric model runs one vessel)')
        vessel_name = names[0]
    if vessel_name not in names:
        raise ValueError(f"vessel_name '{vessel_name}' is not in case '{case.name}' "
                         f'(vessels: {names})')
    return case.vessels[names.index(vessel_name)]


def _inlet_flow(case: Case, vessel: Vessel) -> tuple[Callable[[float], float], float]:
    """Inlet Q(t) [m^3/s] (periodic spline of the case table, scaled) and the period [s]."""
    inlets = [i for i in case.inlets if i.vessel == vessel.name]
    if len(inlets) != 1:
        raise ValueError(f"vessel '{vessel.name}' of case '{case.name}' needs exactly one inlet "
                         f'for the axisymmetric model, found {len(inlets)} (a vessel inside a '
                         '1D network is not supported: run a single-vessel case)')
    inlet = inlets[0]
    wave = PeriodicWaveform(np.array(inlet.t), np.array(inlet.values), inlet.period)
    # a mean-velocity inlet is converted to flow at the reference lumen area, as the 1D
    # model's initial-pressure estimate does
    factor = inlet.scale * (np.pi * vessel.radius_proximal ** 2 if inlet.kind == 'velocity'
                            else 1.0)

    def flow(t: float) -> float:
        return factor * wave.at_phase(t / inlet.period)
    return flow, float(inlet.period)


def windkessel_outlet(case: Case, vessel: Vessel) -> WindkesselOutlet:
    """The axisymmetric outlet of ``vessel``: its case outlet as a Windkessel (C = 0 for R)."""
    outlets = [o for o in case.outlets if o.vessel == vessel.name]
    if len(outlets) != 1:
        raise ValueError(f"vessel '{vessel.name}' of case '{case.name}' needs exactly one outlet "
                         f'for the axisymmetric model, found {len(outlets)}')
    o = outlets[0]
    if o.kind == 'windkessel3':
        return WindkesselOutlet(o.R1, o.C, o.R2, o.venous_pressure)
    if o.kind == 'resistance':   # p - p_ven = R q: a Windkessel with C = 0 and R1 = 0
        return WindkesselOutlet(0.0, 0.0, o.R1, o.venous_pressure)
    raise ValueError(f"outlet type '{o.kind}' of vessel '{vessel.name}' is not supported by the "
                     "axisymmetric model: use 'windkessel3' or 'resistance'")


def _wall_thickness(walls: list[Wall]) -> Optional[np.ndarray]:
    """Thickness [m] at the nodes of ``walls`` (layers summed); None without a thickness."""
    h = np.array([w.thickness if w.thickness > 0.0 else sum(la.thickness for la in w.layers)
                  for w in walls])
    return h if np.all(h > 0.0) else None


def axisym_from_case(case: Case, vessel_name: Optional[str] = None, n_r: int = DEFAULT_N_R,
                     n_z: Optional[int] = None, dt: Optional[float] = None,
                     grading: float = DEFAULT_GRADING, inlet_profile: str = 'womersley',
                     newton_tol: float = DEFAULT_NEWTON_TOL) -> AxisymmetricVessel:
    """Axisymmetric model of one vessel of a case, with its inlet and outlet.

    Parameters
    ----------
    case : Case
        A case whose vessel ``vessel_name`` carries exactly one inlet and one outlet.
    vessel_name : str, optional
        The vessel (default: the only one).
    n_r : int
        Elements across the radius (9-node biquadratic).
    n_z : int, optional
        Elements along the vessel (default: the case's 1D element count).
    dt : float, optional
        Time step [s] (default: the case's).
    grading : float
        Radial clustering toward the wall (1 = uniform).
    inlet_profile : str
        Profile imposed at the inlet section: 'womersley' (harmonics of the inlet flow) or
        'parabolic'.
    newton_tol : float
        Scaled update tolerance of the (modified) Newton iteration.

    Returns
    -------
    AxisymmetricVessel
        At rest at the initial pressure (the case's, else mean inflow times R1 + R2 plus the
        venous pressure), ready to step.

    Raises
    ------
    ValueError
        The vessel is missing, has no single inlet/outlet, or an unsupported wall/outlet.
    """
    vessel = _vessel(case, vessel_name)
    flow, period = _inlet_flow(case, vessel)
    outlet = windkessel_outlet(case, vessel)
    p0 = case.solver.initial_pressure
    if p0 is None:
        q_mean = float(np.mean([flow(t) for t in np.linspace(0.0, period, 512, endpoint=False)]))
        p0 = outlet.venous_pressure + q_mean * (outlet.R1 + outlet.R2)
    return axisym_segment(case, vessel.name, FlowInlet(flow, inlet_profile, period), outlet,
                          p0, n_r=n_r, n_z=n_z, dt=dt, grading=grading, newton_tol=newton_tol)


def axisym_segment(case: Case, vessel_name: str, inlet: FlowInlet | PressureBoundary,
                   outlet: WindkesselOutlet | PressureBoundary, initial_pressure: float,
                   n_r: Optional[int] = None, n_z: Optional[int] = None,
                   dt: Optional[float] = None, grading: float = DEFAULT_GRADING,
                   newton_tol: float = DEFAULT_NEWTON_TOL) -> AxisymmetricVessel:
    """Axisymmetric model of vessel ``vessel_name`` with boundary conditions given by the caller.

    Used by :mod:`hemo_ros.axisym.coupled` for a vessel inside a 1D network, where one or both ends
    carry a :class:`PressureBoundary` set by the network.

    Parameters
    ----------
    case : Case
        Supplies the vessel's geometry and wall, the blood and the time settings.
    vessel_name : str
        The vessel.
    inlet, outlet : boundary objects
        Conditions at z = 0 and z = L.
    initial_pressure : float
        Uniform starting pressure [Pa].
    n_r : int, optional
        Radial elements (default: the vessel's ``radial_elements``).
    n_z, dt, grading, newton_tol
        As :func:`axisym_from_case`.
    """
    vessel = _vessel(case, vessel_name)
    if vessel.wall.kind not in WALL_MODELS:
        raise ValueError(f"unknown wall type '{vessel.wall.kind}' of vessel '{vessel.name}': "
                         f'use one of {sorted(WALL_MODELS)}')
    mesh = AxisymmetricMesh(vessel.length, vessel.radial_elements if n_r is None else n_r,
                            vessel.elements if n_z is None else n_z, grading)
    s = mesh.z / vessel.length
    R_ref, walls = vessel.radius_at(s), vessel.walls_at(s)
    wall = WALL_MODELS[vessel.wall.kind].from_specs(walls, R_ref)
    return AxisymmetricVessel(
        mesh, blood_from_case(case.blood), wall, inlet, outlet,
        dt=case.solver.dt if dt is None else dt, theta=case.solver.theta,
        initial_pressure=float(initial_pressure), wall_thickness=_wall_thickness(walls),
        newton_tol=newton_tol, max_newton=max(case.solver.max_newton, 12),
        reuse_jacobian=case.solver.reuse_jacobian)


def case_probes(case: Case, vessel: AxisymmetricVessel, vessel_name: Optional[str] = None
                ) -> dict[str, float]:
    """Probe name -> axial position [m] of the case's probes on the vessel (default: midpoint)."""
    v = _vessel(case, vessel_name)
    probes = {p.name: p.at * vessel.mesh.length for p in case.probes if p.vessel == v.name}
    return probes or {f'{v.name}_mid': 0.5 * vessel.mesh.length}


# ---------------------------------------------------------------------------- running
@dataclass
class AxisymCycle:
    """The last beat of an axisymmetric run, sampled at the start of every step.

    Attributes
    ----------
    t : ndarray, shape (nt,)
        Time from the beat start [s].
    z : ndarray, shape (n_zn,)
        Axial node positions [m].
    p, q, R, wss : ndarray, shape (nt, n_zn)
        Pressure [Pa], flow [m^3/s], wall radius [m], wall shear stress -mu du/dr at r = R
        [Pa] at every node.
    eta : ndarray, shape (n_eta,)
        Mapped radial node positions r / R [-].
    probe_names : tuple of str
    probe_z : ndarray, shape (nprobes,)
        Probe positions [m].
    u : ndarray, shape (nt, nprobes, n_eta)
        Axial velocity profile [m/s] at the probes, axis to wall (r = eta R_probe).
    period : float
        Beat length [s].
    """

    t: np.ndarray
    z: np.ndarray
    p: np.ndarray
    q: np.ndarray
    R: np.ndarray
    wss: np.ndarray
    eta: np.ndarray
    probe_names: tuple[str, ...]
    probe_z: np.ndarray
    u: np.ndarray
    period: float
    cycles: int = 0
    converged: bool = False
    errors: list[tuple[float, float]] = field(default_factory=list)
    newton_iterations: float = 0.0

    def _weights(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        z, zk = self.z, self.probe_z[k]
        # quadratic elements: nodes 2j, 2j+1, 2j+2
        j = min(int(np.searchsorted(z[::2], zk, side='right')) - 1, (z.size - 1) // 2 - 1)
        nodes = 2 * j + np.arange(3)
        x = 2.0 * (zk - z[nodes[0]]) / (z[nodes[2]] - z[nodes[0]]) - 1.0
        return nodes, np.array([0.5 * x * (x - 1.0), 1.0 - x * x, 0.5 * x * (x + 1.0)])

    def at_probe(self, name: str) -> dict[str, np.ndarray]:
        """Series at probe ``name``: keys 'p' [Pa], 'q' [m^3/s], 'A' [m^2], 'R' [m], 'wss' [Pa]."""
        if name not in self.probe_names:
            raise ValueError(f"probe '{name}' not recorded (have {list(self.probe_names)})")
        nodes, w = self._weights(self.probe_names.index(name))
        out = {k: getattr(self, k)[:, nodes] @ w for k in ('p', 'q', 'R', 'wss')}
        out['A'] = np.pi * out['R'] ** 2
        return out


def _record(v: AxisymmetricVessel, probe_nodes: list, rows: dict) -> None:
    rows['p'].append(v.pressure.copy())
    rows['q'].append(v.flow)
    rows['R'].append(v.radius.copy())
    rows['wss'].append(v.wall_shear_stress())
    U = v.velocity
    rows['u'].append(np.array([w @ U[n] for n, w in probe_nodes]))


def _cycle_change(new: dict, old: dict) -> tuple[float, float]:
    p, q = np.array(new['p']), np.array(new['q'])
    dp = np.max(np.abs(p - np.array(old['p']))) / abs(np.mean(p))
    dq = np.max(np.abs(q - np.array(old['q']))) / max(np.max(np.abs(q)), 1e-30)
    return float(dp), float(dq)


def run_axisym_periodic(vessel: AxisymmetricVessel, period: float, probes: dict[str, float],
                        max_cycles: int = 20, tol: float = 1e-3, min_cycles: int = 2,
                        progress: Optional[Callable[[int, int, tuple[float, float]], None]]
                        = None) -> AxisymCycle:
    """Step beat after beat until the cycle-to-cycle change is below ``tol``; return the last.

    Parameters
    ----------
    vessel : AxisymmetricVessel
        The model (e.g. from :func:`axisym_from_case`); ``period`` must be a multiple of dt.
    period : float
        Beat length [s].
    probes : dict
        Probe name -> axial position [m].
    max_cycles, min_cycles : int
        Limits on the number of beats (``min_cycles == max_cycles`` runs a fixed number).
    tol : float
        Largest change between two beats at equal phase, relative to the mean pressure and
        to the peak |q| over all nodes (as the 1D runner's ``cycle_change``).
    progress : callable, optional
        Called as progress(k, max_cycles, (p_change, q_change)) after each beat.
    """
    nsteps = int(round(period / vessel.dt))
    if abs(nsteps * vessel.dt - period) > 1e-9 * period:
        raise ValueError(f'dt = {vessel.dt:g} s must divide the period {period:g} s')
    if max_cycles < 1 or min_cycles > max_cycles:
        raise ValueError('max_cycles must be >= 1 and >= min_cycles')
    probe_nodes = [vessel.mesh.locate(z) for z in probes.values()]
    prev, errors, its, converged = None, [], [], False
    for k in range(1, max_cycles + 1):
        rows = {key: [] for key in ('p', 'q', 'R', 'wss', 'u')}
        for _ in range(nsteps):
            _record(vessel, probe_nodes, rows)
            its.append(vessel.step())
        err = _cycle_change(rows, prev) if prev is not None else (np.inf, np.inf)
        errors.append(err)
        if progress is not None:
            progress(k, max_cycles, err)
        prev = rows
        if k >= max(min_cycles, 2) and max(err) < tol:
            converged = True
            break
    arr = {key: np.array(val) for key, val in prev.items()}
    return AxisymCycle(np.arange(nsteps) * vessel.dt, vessel.mesh.z.copy(), arr['p'], arr['q'],
                       arr['R'], arr['wss'], vessel.mesh.eta.copy(), tuple(probes),
                       np.array(list(probes.values()), dtype=float), arr['u'], float(period),
                       k, converged, errors, float(np.mean(its)))


def run_case_axisymmetric(case: Case, vessel_name: Optional[str] = None, n_r: int = DEFAULT_N_R,
                          n_z: Optional[int] = None, dt: Optional[float] = None,
                          cycles: Optional[int] = None,
                          progress: Optional[Callable[[int, int, tuple[float, float]], None]]
                          = None, **kwargs) -> AxisymCycle:
    """Build the vessel from ``case`` and run it to a periodic state (or ``cycles`` beats).

    The case's solver settings give the tolerance and cycle limits; ``kwargs`` go to
    :func:`axisym_from_case`. Probes: the case's probes on the vessel (default: midpoint).
    """
    v = axisym_from_case(case, vessel_name, n_r=n_r, n_z=n_z, dt=dt, **kwargs)
    period = _inlet_flow(case, _vessel(case, vessel_name))[1]
    s = case.solver
    fixed = cycles is not None
    return run_axisym_periodic(v, period, case_probes(case, v, vessel_name),
                               max_cycles=cycles if fixed else s.cycles,
                               tol=0.0 if fixed else s.periodic_tol,
                               min_cycles=cycles if fixed else s.min_cycles,
                               progress=progress)


def refine_profile(eta: np.ndarray, u: np.ndarray, per_element: int = 8
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate the quadratic-element profile between its nodes (for smooth plots).

    Parameters
    ----------
    eta : ndarray, shape (2 n_r + 1,)
        Radial node positions r / R [-] (vertices and midnodes).
    u : ndarray, shape (2 n_r + 1,)
        Nodal velocities [m/s].
    per_element : int
        Points per element.
    """
    x = np.linspace(-1.0, 1.0, per_element + 1)[:-1]
    L = np.array([0.5 * x * (x - 1.0), 1.0 - x * x, 0.5 * x * (x + 1.0)])   # (3, n)
    idx = 2 * np.arange((eta.size - 1) // 2)[:, None] + np.arange(3)[None, :]
    fine_eta = np.append((eta[idx] @ L).ravel(), eta[-1])
    return fine_eta, np.append((u[idx] @ L).ravel(), u[-1])
