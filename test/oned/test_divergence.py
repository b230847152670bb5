"""A failing step is reported with time, vessel, position and quantity; nothing is kept."""
import dataclasses

import numpy as np
import pytest

from hemo_ros.case import Outlet
from hemo_ros.numerics.newton import SolverDivergence
from hemo_ros.oned.simulation import Simulation

from cases1d import tube

EQUATIONS = ('mass equation', 'momentum equation', 'wall law equation',
             'characteristic compatibility', 'boundary condition', 'Windkessel pressure')


def _running(**solver):
    sim = Simulation(tube(elements=4, radius=1e-3, thickness=1e-4, **solver))
    for _ in range(20):
        sim.step()
    return sim


def test_collapse_raises_and_keeps_the_last_good_state():
    sim = _running()
    before = sim.save_state()
    sim.set_inlet_override(-1e-3)               # 1.3 km/s backwards through a 1 mm artery
    with pytest.raises(SolverDivergence) as info:
        for _ in range(50):
            sim.step()
    err = info.value
    assert err.vessel == 'v' and 0.0 <= err.position <= 0.126
    assert err.time > before['t']
    assert 'vessel' in str(err) and 'z =' in str(err)
    assert np.all(np.isfinite(sim.x)) and np.all(sim.fields()[:, 0] > 0)
    t_fail = sim.t
    sim.set_inlet_override(None)
    sim.restore_state(before)                   # the node's recovery path
    assert sim.t == before['t'] and sim.t <= t_fail
    for _ in range(5):
        sim.step()                              # and the run goes on


def test_newton_budget_exhausted_names_the_equation():
    sim = _running()
    sim.max_newton, sim.tol, sim.reuse_jacobian = 1, 1e-14, False
    t, x = sim.t, sim.x.copy()
    with pytest.raises(SolverDivergence, match='did not converge') as info:
        sim.step()
    assert info.value.quantity in EQUATIONS
    assert sim.t == t
    np.testing.assert_array_equal(sim.x, x)


def test_invalid_live_inputs_are_refused():
    sim = _running()
    with pytest.raises(ValueError, match='heart_rate_scale'):
        sim.set_heart_rate_scale(0.0)
    with pytest.raises(ValueError, match='inlet flow'):
        sim.set_inlet_override(float('nan'))
    with pytest.raises(ValueError, match='strictly increasing'):
        sim.set_inlet_waveform([0.0, 0.2, 0.1, 0.3], [1e-6] * 4)
    with pytest.raises(ValueError, match='units'):
        sim.set_inlet_waveform([0.0, 0.1, 0.2, 0.3], [5.0] * 4)


def test_live_changes_take_effect_at_the_next_beat():
    case = tube(elements=4, dt=2e-3)
    case = dataclasses.replace(case, outlets=(Outlet('v', R1=2.4875e8, C=1.7529e-10,
                                                     R2=1.8697e9),))
    sim = Simulation(case)
    while sim.t < 0.5:
        sim.step()
    sim.set_heart_rate_scale(1.25)
    sim.set_resistance_scale(2.0)
    assert sim.period == pytest.approx(1.1)
    while sim.beat_index < 1:
        sim.step()
    assert sim.period == pytest.approx(1.1 / 1.25)
    assert sim.bnd.wk.R2[0] == pytest.approx(2 * 1.8697e9)
    start = sim.t
    while sim.beat_index < 2:
        sim.step()
    assert sim.t - start == pytest.approx(0.88, abs=2 * sim.dt)


def test_new_waveform_is_blended_in_without_a_jump():
    sim = Simulation(tube(elements=4, dt=1e-3))
    t = np.linspace(0.0, 1.0, 50)
    sim.set_inlet_waveform(t, 8e-6 + 2e-6 * np.sin(2 * np.pi * t))
    q_in = []
    while sim.beat_index < 1 or sim.t < 1.3:
        sim.step()
        q_in.append(sim.probe_values()['z0'][1])
    jumps = np.abs(np.diff(q_in))
    assert jumps.max() < 0.2e-6                 # < 2.5 % of the flow per ms: no step change
    assert sim.period == pytest.approx(1.0)
