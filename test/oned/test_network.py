"""Network (junction) validation of the 1D solver: conservation and continuity at junctions,
linear wave reflection at a bifurcation, a steady resistance bifurcation with an analytic
answer, and topology errors.

The 3D-benchmark and whole-body networks are in test_network_benchmarks.py.
"""
import dataclasses
import math

import numpy as np
from numpy.testing import assert_allclose
import pytest

from hemo_ros.case import (
    Blood,
    Case,
    Inlet,
    Outlet,
    Probe,
    Profile,
    SolverSettings,
    Vessel,
    Wall,
    case_from_dict,
)
from hemo_ros.importers.svoned import import_svoned
from hemo_ros.oned.simulation import P_SCALE, U_SCALE, Simulation

from cases1d import bifurcation, reference_file

RHO = 1060.0


# ---- helpers -----------------------------------------------------------------------------

def junction_ends(case: Case) -> dict[str, list[tuple[str, int, float]]]:
    """Graph nodes shared by several vessels: [(vessel, node index 0 / -1, sign)] each.

    sign is +1 where flow enters the junction (a vessel's distal end), -1 where it leaves.
    """
    ends: dict[str, list[tuple[str, int, float]]] = {}
    for v in case.vessels:
        ends.setdefault(v.source, []).append((v.name, 0, -1.0))
        ends.setdefault(v.target, []).append((v.name, -1, 1.0))
    return {k: e for k, e in ends.items() if len(e) > 1}


def junction_state(sim: Simulation, ends: list[tuple[str, int, float]]) -> tuple[np.ndarray, ...]:
    """(p, q, A, sign) of every vessel end meeting at one junction."""
    vals = []
    for name, k, sign in ends:
        p, q, A = sim.segment_fields(name)
        vals.append((p[k], q[k], A[k], sign))
    return tuple(np.array(c) for c in zip(*vals))


def merging_case(junction_pressure: str) -> Case:
    """Two inlet vessels merge into one (as the vertebrals into the basilar artery), which
    then splits into two Windkessel branches: one merging and one splitting junction."""
    t = np.linspace(0.0, 1.0, 101)
    q = 4e-6 * (1.0 + np.sin(2 * np.pi * t) ** 2)
    wall = Wall(E=6e5, thickness=4e-4, reference_pressure=1e4)
    prof = Profile('polynomial', 9.0)
    vessels = (Vessel('left', 0.08, 2.0e-3, 2.0e-3, 4, '1', '3', wall, prof),
               Vessel('right', 0.08, 1.8e-3, 1.8e-3, 4, '2', '3', wall, prof),
               Vessel('trunk', 0.05, 2.6e-3, 2.6e-3, 3, '3', '4', wall, prof),
               Vessel('b1', 0.06, 1.8e-3, 1.8e-3, 3, '4', '5', wall, prof),
               Vessel('b2', 0.06, 1.6e-3, 1.6e-3, 3, '4', '6', wall, prof))
    inlets = (Inlet('left', tuple(t), tuple(q), 1.0),
              Inlet('right', tuple(t), tuple(0.6 * q), 1.0))
    outlets = (Outlet('b1', R1=2e8, C=1e-10, R2=1.6e9), Outlet('b2', R1=3e8, C=8e-11, R2=2.2e9))
    return Case(name='merge', blood=Blood(RHO, 4e-3), vessels=vessels, inlets=inlets,
                outlets=outlets, probes=(Probe('trunk_mid', 'trunk', 0.5),),
                solver=SolverSettings(dt=1e-3, junction_pressure=junction_pressure))


# ---- conservation and continuity at junctions ---------------------------------------------

@pytest.mark.parametrize('build', ['bifurcation', 'merging'])
@pytest.mark.parametrize('junction_pressure', ['static', 'total'])
def test_junction_mass_and_pressure_at_every_step(build, junction_pressure):
    """At every converged step: sum of signed flows = 0 and equal static (or total) pressure.

    The Newton loop stops when every scaled residual is below newton_tol; the junction mass
    row is scaled by 1 / (A_ref * U_SCALE) of its first end and the continuity rows by
    1 / P_SCALE, so |sum q| <= tol A_ref U_SCALE and |p_i - p_0| <= tol P_SCALE. The bound
    uses the current area, within 2x of A_ref at these pressures, hence the factor 2.
    """
    if build == 'bifurcation':
        case = bifurcation(elements=6, junction_pressure=junction_pressure, dt=1e-3)
    else:
        case = merging_case(junction_pressure)
    sim = Simulation(case)
    tol = case.solver.newton_tol
    junctions = junction_ends(case)
    assert len(junctions) == (1 if build == 'bifurcation' else 2)
    worst_q = worst_p = 0.0
    peak_q = 0.0
    for _ in range(400):                     # 0.4 s: the whole systolic up- and downstroke
        sim.step()
        for ends in junctions.values():
            p, q, A, sign = junction_state(sim, ends)
            head = p + (0.5 * RHO * (q / A) ** 2 if junction_pressure == 'total' else 0.0)
            worst_q = max(worst_q, abs(np.sum(sign * q)) / (tol * A[0] * U_SCALE))
            worst_p = max(worst_p, np.max(np.abs(head - head[0])) / (tol * P_SCALE))
            peak_q = max(peak_q, np.max(np.abs(q)))
    assert worst_q <= 2.0, f'junction mass imbalance {worst_q:.2f} x tolerance'
    assert worst_p <= 2.0, f'junction pressure jump {worst_p:.2f} x tolerance'
    assert peak_q > 1e-6                     # real flow passed through the junctions


def test_total_pressure_junction_differs_from_static_by_the_kinetic_jump():
    """With 'total' continuity the static pressures at the junction differ by exactly
    rho/2 (u_0^2 - u_i^2); with 'static' they are equal (checked above)."""
    sim = Simulation(bifurcation(elements=6, junction_pressure='total', dt=1e-3))
    ends = junction_ends(sim.case)['2']
    jumps = []
    for _ in range(400):                     # through systole
        sim.step()
        p, q, A, _ = junction_state(sim, ends)
        u = q / A
        assert_allclose(p[1:] - p[0], 0.5 * RHO * (u[0] ** 2 - u[1:] ** 2), rtol=0, atol=1e-3)
        jumps.append(abs(p[1] - p[0]))
    print(f"largest kinetic jump {max(jumps):.2f} Pa")
    assert max(jumps) > 1.0                  # the kinetic jump is resolved (> 1 Pa at peak)


# ---- linear wave reflection -----------------------------------------------------------------

def _wave_speed(wall: Wall, radius: float) -> float:
    """c = sqrt(E h / (2 rho R (1 - nu^2))) of the linear thin-wall law at A = A_ref [m/s]."""
    return math.sqrt(wall.E * wall.thickness / (2 * RHO * radius * (1 - wall.poisson ** 2)))


def _admittance(wall: Wall, radius: float) -> float:
    """Y = A / (rho c) [m^4 s/kg]."""
    return math.pi * radius ** 2 / (RHO * _wave_speed(wall, radius))


def _pulse_bifurcation(daughters: list[tuple[float, float]]) -> Case:
    """Parent r0 = 4 mm, h = r/10, E = 400 kPa, and two daughters (radius factor, E factor),
    each 1 m long, inviscid, non-reflecting outlets, at rest at the reference pressure."""
    r0, E0, L = 4e-3, 4e5, 1.0
    t = np.linspace(0.0, 1.0, 2001)
    # u / c ~ 4e-4: linear regime; the exponent is capped so the tail is a constant 2e-29
    # (no denormal slopes for the inlet interpolant)
    q = 1e-7 * np.exp(-np.minimum(((t - 0.05) / 0.008) ** 2, 50.0))
    prof = Profile('polynomial', 2.0)
    vessels = [Vessel('parent', L, r0, r0, 60, '1', '2',
                      Wall(E=E0, thickness=0.1 * r0, reference_pressure=1e4), prof)]
    for k, (fr, fe) in enumerate(daughters, start=1):
        r = fr * r0
        vessels.append(Vessel(f'd{k}', L, r, r, 60, '2', str(2 + k),
                              Wall(E=fe * E0, thickness=0.1 * r, reference_pressure=1e4), prof))
    return Case(name='pulse', blood=Blood(RHO, 1e-9), vessels=tuple(vessels),
                inlets=(Inlet('parent', tuple(t), tuple(q), 1.0),),
                outlets=tuple(Outlet(v.name, 'non_reflecting') for v in vessels[1:]),
                probes=(Probe('parent_mid', 'parent', 0.5), Probe('d1_mid', 'd1', 0.5)),
                solver=SolverSettings(dt=5e-4, initial_pressure=1e4))


@pytest.mark.parametrize('daughters', [
    [(1 / math.sqrt(2), 1.0), (1 / math.sqrt(2), 1.0)],    # matched: sum Y = Y0, R = 0
    [(0.6, 2.0), (0.7, 1.0)],                               # R = +0.146 (closed-end like)
    [(0.85, 1.0), (0.85, 1.0)],                             # R = -0.182 (open-end like)
], ids=['matched', 'mismatched', 'negative'])
def test_linear_wave_reflection_coefficient(daughters):
    """Pressure reflection R = (Y0 - sum Yi) / (Y0 + sum Yi), transmission 1 + R.

    The coefficients come from time integrals of p - p0 over the separated incident,
    reflected and transmitted pulses at the vessel midpoints (the zero-frequency content,
    which the scheme's small dispersion does not change). Pulse centre 0.05 s, c = 5 m/s:
    the incident pulse passes the parent midpoint at 0.15 s, the reflection at 0.35 s, the
    transmitted pulse the daughter midpoint at 0.35 s; windows of +-0.1 s (12 pulse
    widths sigma) keep them apart. Tolerance 0.002 on R: the junction is exact for linear
    waves and CN/P2 at 60 elements per metre resolve the pulse (sigma = 4 cm); measured
    errors are below 1e-4, so 0.002 leaves room for platform round-off only.
    """
    case = _pulse_bifurcation(daughters)
    sim = Simulation(case)
    c0 = _wave_speed(case.vessels[0].wall, case.vessels[0].radius_proximal)
    Y = [_admittance(v.wall, v.radius_proximal) for v in case.vessels]
    R_expected = (Y[0] - sum(Y[1:])) / (Y[0] + sum(Y[1:]))
    t_inc, t_ref = 0.05 + 0.5 / c0, 0.05 + 1.5 / c0
    t, pm, pd = [], [], []
    while sim.t < t_ref + 0.1:
        sim.step()
        pv = sim.probe_values()
        t.append(sim.t)
        pm.append(pv['parent_mid'][0] - 1e4)
        pd.append(pv['d1_mid'][0] - 1e4)
    t, pm, pd = np.array(t), np.array(pm), np.array(pd)

    def area(y, centre):
        w = np.abs(t - centre) <= 0.1
        return np.trapezoid(y[w], t[w])

    incident = area(pm, t_inc)
    assert incident > 0.0
    # the analytic incident pulse: p = rho c q / A of the inlet flow (integral rho c V / A)
    assert_allclose(incident, RHO * c0 * 1e-7 * 0.008 * math.sqrt(math.pi)
                    / (math.pi * 4e-3 ** 2), rtol=1e-2)
    R = area(pm, t_ref) / incident
    T = area(pd, t_ref) / incident
    print(f'R = {R:.4f} (analytic {R_expected:.4f}), T = {T:.4f}')
    assert abs(R - R_expected) < 0.002, f'R = {R:.4f}, expected {R_expected:.4f}'
    assert abs(T - (1.0 + R_expected)) < 0.002, f'T = {T:.4f}, expected {1 + R_expected:.4f}'


# ---- steady resistance bifurcation (svOneDSolver bifurcation_R) ----------------------------

def test_steady_resistance_bifurcation_matches_svoned_analytic_pressures():
    """svOneDSolver's bifurcation_R deck: steady 7.985 cm^3/s, rigid (Olufsen k1 = 1e15 cgs)
    tubes, resistance outlets. Its stated answers (cgs): P_0_in 3997.464, P_1_in 3984.677,
    P_1_out 3958.005 dyn/cm^2, Q = 3.9925 cm^3/s per branch.

    Backward Euler (theta = 1) and dt = 10 ms: the steady state does not depend on theta, and
    it damps the start-up transient that Crank-Nicolson leaves ringing in rigid tubes. The
    answers are given to 7 digits; at the steady state the Newton residual is far below the
    case tolerance (1e-6 scaled, 0.01 Pa): rtol 1e-6.
    """
    case = import_svoned(reference_file('xiao2014_svOneDSolver/svOneD_bifurcation_R.in'))
    case = dataclasses.replace(case, solver=dataclasses.replace(case.solver, theta=1.0, dt=0.01))
    sim = Simulation(case)
    while sim.t < 1.0:                       # transient is gone after ~0.2 s
        sim.step()
    parent, d1, d2 = (sim.segment_fields(v.name) for v in case.vessels)
    dyn = 10.0                               # dyn/cm^2 per Pa
    assert_allclose([parent[0][0] * dyn, d1[0][0] * dyn, d1[0][-1] * dyn, d2[0][-1] * dyn],
                    [3997.464, 3984.677, 3958.005, 3958.005], rtol=1e-6)
    assert_allclose([d1[1][-1], d2[1][-1], parent[1][-1]], [3.9925e-6, 3.9925e-6, 7.985e-6],
                    rtol=1e-6)


# ---- topology errors --------------------------------------------------------------------------
# test_case.py already refuses free ends (no outlet / free source), self-loops and a
# disconnected sub-network that has its own inlet and outlet. Added here: loops.

def _vessel(name, source, target):
    return {'name': name, 'source': source, 'target': target, 'length': 0.1, 'radius': 3e-3,
            'elements': 2, 'wall': {'type': 'linear_elastic', 'E': 4e5, 'thickness': 3e-4}}


def _network(vessels, inlets=('a',), outlets=('c',)):
    table = [[0.0, 1e-6], [0.3, 5e-6], [0.6, 2e-6], [1.0, 1e-6]]
    return {'name': 'net', 'blood': {'density': RHO, 'viscosity': 4e-3}, 'vessels': vessels,
            'inlets': [{'vessel': v, 'type': 'flow', 'table': table} for v in inlets],
            'outlets': [{'vessel': v, 'type': 'resistance', 'R1': 1e9} for v in outlets]}


def test_detached_loop_without_junction_is_refused():
    """A ring of vessels that touches the rest of the network nowhere (a cycle with no
    junction to the tree): refused as disconnected, naming the ring's vessels."""
    d = _network([_vessel('a', 1, 2), _vessel('c', 2, 3),
                  _vessel('r1', 7, 8), _vessel('r2', 8, 9), _vessel('r3', 9, 7)])
    with pytest.raises(ValueError) as info:
        case_from_dict(d, source='bad.yaml')
    message = str(info.value)
    assert 'disconnected' in message and 'Fix: ' in message
    assert all(name in message for name in ('r1', 'r2', 'r3'))


def test_loop_without_boundaries_is_refused():
    """A network that is only a closed loop has no inlet and no outlet: refused."""
    d = _network([_vessel('a', 1, 2), _vessel('c', 2, 1)], inlets=(), outlets=())
    with pytest.raises(ValueError, match='inlets'):
        case_from_dict(d, source='bad.yaml')


def test_loop_through_junctions_is_accepted_and_runs():
    """An anastomosis (two parallel paths 2 -> 3, as in the circle of Willis) is a valid
    loop through junctions: accepted, and the flow splits by the two paths' conductances."""
    d = _network([_vessel('a', 1, 2), _vessel('top', 2, 3), _vessel('bottom', 2, 3),
                  _vessel('c', 3, 4)])
    d['vessels'][2]['radius'] = 2e-3
    d['solver'] = {'dt': 1e-2, 'theta': 1.0}
    t = np.linspace(0.0, 1.0, 5)
    d['inlets'][0]['table'] = [[x, 2e-6] for x in t]        # steady inflow
    case = case_from_dict(d, source='loop.yaml')
    sim = Simulation(case)
    while sim.t < 8.0:                      # 20 time constants R C (0.4 s) of the network
        sim.step()
    q_top = sim.segment_fields('top')[1][-1]
    q_bot = sim.segment_fields('bottom')[1][-1]
    assert_allclose(q_top + q_bot, 2e-6, rtol=1e-6)
    # equal pressure drop over equal lengths; Poiseuille-type friction ~ q / A^2, so each
    # path conducts 1 / integral(dz / A^2) (the convective term is negligible at u ~ 1 cm/s)
    resistance = {n: np.trapezoid(1.0 / sim.segment_fields(n)[2] ** 2, sim.segment_positions(n))
                  for n in ('top', 'bottom')}
    assert_allclose(q_top / q_bot, resistance['bottom'] / resistance['top'], rtol=1e-3)
    assert 4.5 < q_top / q_bot < 6.0                      # about (3 / 2)^4
