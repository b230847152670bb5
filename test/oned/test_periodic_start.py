"""Steady start and beat-to-beat extrapolation (hemo_ros.oned.periodic_start), issue 12.

Figures measured on the development machine (bench/bench_periodic.py prints them for every
shipped case).
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import Inlet, Outlet, load_case
from hemo_ros.oned.network import P_, Q_
from hemo_ros.oned.periodic_start import mean_inflows, steady_state
from hemo_ros.oned.simulation import Simulation
from hemo_ros.patient.runner import run_periodic

from cases1d import tube

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'


def _constant_inflow(case, q: float):
    t = tuple(np.linspace(0.0, case.inlets[0].period, 5))
    inlet = dataclasses.replace(case.inlets[0], t=t, values=(q,) * 5)
    return dataclasses.replace(case, inlets=(inlet,))


def test_steady_start_is_the_resistive_solution_of_the_network():
    """Mean pressure = mean flow x total resistance + outflow pressure, at every outlet.

    The bifurcation of the shipped case: inlet pressure = Q (R_parent + (R_d + R1 + R2) / 2)
    + p_ven, each Windkessel p_c = p_ven + R2 Q / 2, and the flows conserve mass (round-off).
    """
    sim = Simulation(load_case(CASES / 'aortic_bifurcation.yaml'))
    x = steady_state(sim)
    q_mean = mean_inflows(sim)[0]
    assert q_mean == pytest.approx(7.9853e-6, rel=2e-3)      # the benchmark's mean inflow
    wk = sim.bnd.wk
    np.testing.assert_allclose(x[3 * wk.nodes + Q_], q_mean / 2, rtol=1e-12)
    np.testing.assert_allclose(x[wk.pc_dofs], wk.R2 * q_mean / 2, rtol=1e-12)
    np.testing.assert_allclose(x[3 * wk.nodes + P_], (wk.R1 + wk.R2) * q_mean / 2,
                               rtol=1e-12)
    parent = sim.mesh.vessels['parent']
    p_in = x[3 * parent.first + P_]
    assert p_in > x[3 * parent.last + P_] > x[3 * wk.nodes[0] + P_]   # friction drops
    # the vessels' share is small against the terminals' (Poiseuille, gamma = 9)
    assert p_in == pytest.approx((wk.R1[0] + wk.R2[0]) * q_mean / 2, rel=2e-3)


def test_steady_start_stays_steady_under_its_inflow():
    """Stepped with the constant mean inflow, the steady start does not move.

    A carotid tube (gamma = 2) with a Windkessel: after 200 steps of 1 ms the pressures
    change by less than 0.5 Pa (the 1D steady equations also carry the convective term and
    the area change along the tube, which the resistive solve leaves out: measured 0.06 Pa
    at 13 kPa), the flows by less than 1e-4 of the mean.
    """
    case = tube(elements=8)
    q = float(np.mean(case.inlets[0].values))
    case = _constant_inflow(case, q)
    sim = Simulation(case)
    x0 = sim.x.copy()
    for _ in range(200):
        sim.step()
    p, p0 = sim.x[P_:3 * sim.mesh.nnodes:3], x0[P_:3 * sim.mesh.nnodes:3]
    assert np.max(np.abs(p - p0)) < 0.5
    assert np.max(np.abs(sim.x[Q_:3 * sim.mesh.nnodes:3] - q)) < 1e-4 * q


def test_steady_start_is_skipped_without_resistive_outlets():
    """A non-reflecting outlet leaves the steady pressure undefined: uniform start instead."""
    case = tube(outlet=Outlet('v', 'non_reflecting'))
    sim = Simulation(case)
    assert steady_state(sim) is None
    np.testing.assert_allclose(sim.x[P_:3 * sim.mesh.nnodes:3], sim.initial_pressure())


def _deviation(res, truth) -> float:
    p, P = res.last.values[:, :, 0], truth.last.values[:, :, 0]
    return float(np.max(np.abs(p - P)) / np.mean(P))


def test_extrapolation_reaches_the_periodic_state_in_fewer_beats():
    """The shipped bifurcation at its own tolerance 1e-3.

    Measured: plain stepping from a uniform rest state 12 beats, its last beat 1.8e-3 (of
    the mean pressure) from the periodic state (a run to 1e-6); steady start with
    extrapolation 6 beats, 3e-4 away. Bounds: at least 4 beats fewer and 3x closer.
    """
    case = load_case(CASES / 'aortic_bifurcation.yaml')
    truth = run_periodic(Simulation(case), tol=1e-6, cycles=100, accelerate=False)
    assert truth.converged
    plain = Simulation(case)
    plain.reset(steady=False)
    before = run_periodic(plain, accelerate=False)
    after = run_periodic(Simulation(case))
    print(f'beats {before.cycles} -> {after.cycles}; left to periodic '
          f'{_deviation(before, truth):.1e} -> {_deviation(after, truth):.1e}')
    assert before.converged and after.converged
    assert after.cycles <= before.cycles - 4
    assert _deviation(after, truth) < _deviation(before, truth) / 3


def test_extrapolation_carries_the_wall_history():
    """Standard-linear-solid walls: their history is extrapolated with the state.

    The shipped bifurcation with SLS walls (tau_sigma = 12 ms, tau_epsilon = 10 ms) at the
    case tolerance 1e-3: measured 12 -> 6 beats, 1 extrapolation, the last beat 2e-4 of the
    mean pressure from a plain run to 1e-6 (plain stepping: 1.8e-3).
    """
    case = load_case(CASES / 'aortic_bifurcation.yaml')
    vessels = tuple(dataclasses.replace(v, wall=dataclasses.replace(
        v.wall, kind='sls', tau_sigma=0.012, tau_epsilon=0.01)) for v in case.vessels)
    case = dataclasses.replace(case, vessels=vessels)
    truth = run_periodic(Simulation(case), tol=1e-6, cycles=100, accelerate=False)
    plain = Simulation(case)
    plain.reset(steady=False)
    before = run_periodic(plain, accelerate=False)
    sim = Simulation(case)
    ex = sim.beat_extrapolator()
    sim.beat_extrapolator = lambda: ex
    after = run_periodic(sim)
    print(f'SLS bifurcation: beats {before.cycles} -> {after.cycles}, {ex.jumps} '
          f'extrapolations, left {_deviation(before, truth):.1e} -> '
          f'{_deviation(after, truth):.1e}')
    assert ex.jumps >= 1 and after.converged
    assert after.cycles <= before.cycles - 4
    assert _deviation(after, truth) < _deviation(before, truth) / 3


def test_inlet_check_uses_flow_units():
    """Velocity inlets: the steady flow is the mean velocity x the inlet's reference area."""
    case = tube(elements=4)
    u = tuple(np.array(case.inlets[0].values) / (np.pi * 3e-3 ** 2))
    inlet = Inlet('v', case.inlets[0].t, u, case.inlets[0].period, kind='velocity')
    sim = Simulation(dataclasses.replace(case, inlets=(inlet,)))
    assert mean_inflows(sim)[0] == pytest.approx(
        np.mean(Simulation(case).clocks[0].waveform.mean), rel=1e-12)


def test_steady_start_of_an_inviscid_network_is_uniform():
    """No viscosity: no friction drop, the steady pressure is Q (R1 + R2) everywhere.

    To 1e-5: each vessel keeps the floor resistance 1e-6 x (R1 + R2) (RESISTANCE_FLOOR);
    flows to 1e-9 (round-off of flows from near-equal pressures, about 1e-16 / 1e-6).
    """
    case = tube(elements=4, viscosity=0.0)
    sim = Simulation(case)
    x = steady_state(sim)
    q = mean_inflows(sim)[0]
    o = case.outlets[0]
    np.testing.assert_allclose(x[P_:3 * sim.mesh.nnodes:3], q * (o.R1 + o.R2), rtol=1e-5)
    np.testing.assert_allclose(x[Q_:3 * sim.mesh.nnodes:3], q, rtol=1e-9)


def test_a_pressure_outlet_r1_zero_starts_at_its_venous_pressure():
    """An outlet {type: resistance, R1: 0} (a pressure outlet, as svOneDSolver's) used to
    raise ZeroDivisionError here; its end now sits at the venous pressure (floor 1e-6 of the
    smallest non-zero terminal resistance, or of the plausible range)."""
    p_ven = 1.0e3
    case = tube(elements=4, outlet=Outlet('v', 'resistance', R1=0.0, venous_pressure=p_ven))
    sim = Simulation(case)
    x = steady_state(sim)
    assert x is not None and np.all(np.isfinite(x))
    last = sim.mesh.vessels['v'].last
    assert x[3 * last + P_] == pytest.approx(p_ven, abs=1.0)
