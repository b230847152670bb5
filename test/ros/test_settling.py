"""Settled start without ROS: Settler to the periodic state, the state cache and its keys."""
import dataclasses
from pathlib import Path
import threading

import pytest

from hemo_ros.case import load_case
from hemo_ros.io import state_cache
from hemo_ros.numerics.newton import SolverDivergence
from hemo_ros.patient.model import build_model
from hemo_ros.patient.vitals import BeatMonitor
from hemo_ros.ros.settling import Settler

DEFAULT = Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'default.yaml'


def go_live(case, enabled=True, key='auto', steps=220):
    """Settle a fresh model of ``case``; (report, model, vitals of the first live beat)."""
    sim = build_model(case)
    live, logs = threading.Event(), []
    if key == 'auto':
        key = state_cache.state_key(case, sim.dt)
    settler = Settler(sim, enabled, lambda report: live.set(),
                      lambda level, text: logs.append((level, text)), SolverDivergence, key)
    settler.start()
    assert live.wait(60), logs
    monitor = BeatMonitor(sim, case)
    for _ in range(steps + 1):                       # one beat of the default case: 220 steps
        sim.step()
        monitor.after_step()
    beats = monitor.pop()
    return settler.report, sim, (beats[0] if beats else None), logs


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(state_cache.CACHE_ENV, str(tmp_path / 'cache'))
    return tmp_path / 'cache'


def test_settles_caches_and_restarts_from_the_cache(cache):
    case = load_case(DEFAULT)
    first, sim1, beat1, logs = go_live(case)
    assert first.source == 'computed' and first.periodic and first.beats >= 2
    assert first.live_since_sim_time == pytest.approx(first.beats * 1.1)   # at a beat start
    assert max(first.change) < case.solver.periodic_tol
    assert 'patient live at' in logs[-1][1] and 'settling beats' in logs[-1][1]
    files = list(cache.glob('*.pickle'))
    assert len(files) == 1 and first.cache == str(files[0]) and first.cache in logs[-1][1]
    again, sim2, beat2, logs = go_live(case)
    assert again.source == 'cache' and again.beats == first.beats
    assert 'from the cached periodic state' in logs[-1][1]
    assert again.live_since_sim_time == first.live_since_sim_time and sim2.t == sim1.t
    # the same state goes on the same way, up to Newton's tolerance (the modified-Newton
    # tangent of the settling run is not part of the state): measured 3e-7 relative
    for name in beat1.systolic:
        assert beat2.systolic[name] == pytest.approx(beat1.systolic[name], rel=1e-6)
        assert beat2.diastolic[name] == pytest.approx(beat1.diastolic[name], rel=1e-6)


def test_a_changed_case_or_dt_misses_the_cache(cache):
    case = load_case(DEFAULT)
    key = state_cache.state_key(case, 5e-3)
    outlets = tuple(dataclasses.replace(o, R2=o.R2 * 1.1) for o in case.outlets)
    assert state_cache.state_key(dataclasses.replace(case, outlets=outlets), 5e-3) != key
    assert state_cache.state_key(case, 4e-3) != key
    assert state_cache.state_key(case, 5e-3, {'resistance_scale': 2.0}) != key
    # the path of the case file is no part of the key, its content is
    assert state_cache.state_key(dataclasses.replace(case, source_path='/elsewhere.yaml'),
                                 5e-3) == key
    assert state_cache.load_state(key) is None


def test_an_unwritable_cache_still_goes_live(tmp_path, monkeypatch):
    blocker = tmp_path / 'a_file'
    blocker.write_text('not a directory')
    monkeypatch.setenv(state_cache.CACHE_ENV, str(blocker / 'cache'))
    report, _, beat, logs = go_live(load_case(DEFAULT))
    assert report.live and report.source == 'computed' and beat is not None
    assert report.cache.startswith('not cached (') and report.cache in logs[-1][1]


def test_settle_disabled_goes_live_from_rest(cache):
    report, sim, beat, logs = go_live(load_case(DEFAULT), enabled=False)
    assert report.source == 'off' and report.live_since_sim_time == 0.0
    assert 'from rest (settle:=false)' in logs[-1][1]
    assert not list(cache.glob('*'))
    # from rest the first beat is the start-up transient (147 vs 129 mmHg)
    settled, _, beat_settled, _ = go_live(load_case(DEFAULT), key=None)
    assert beat.systolic['aorta_mid'] > 1.1 * beat_settled.systolic['aorta_mid']
