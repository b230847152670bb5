"""SolverRunner (the node's solver thread) in-process, on a test double of the Simulation."""
import os
import threading
import time

import numpy as np
import pytest

from hemo_ros.ros.runner import Monitors, RunnerConfig, SolverRunner

from ros_helpers import FakeDivergence, FakeSimulation


def _wait_finished(runner, timeout=10.0):
    """Wait until the runner's thread ends by itself (max_sim_time); fail after ``timeout`` s.

    Every test here runs at most 2.5 simulated seconds of the fake (well under 1 s of wall
    time); a runner still going after 10 s is stuck, and the test fails instead of hanging.
    """
    end = time.monotonic() + timeout
    while runner.running and time.monotonic() < end:
        time.sleep(0.01)
    if runner.running:
        runner.stop()
        raise AssertionError(f'runner still running after {timeout:g} s: {runner.stats()}')


class _Slack:
    """Records the deadlines the runner hands its sink (what ``Sink.send_until`` gets)."""

    def __init__(self):
        self.deadlines = []

    def send_until(self, deadline):
        self.deadlines.append(deadline)
        return 0


def _run(sim, config, publish=None, timeout=10.0):
    frames, logs = [], []
    runner = SolverRunner(sim, config, publish or frames.append,
                          lambda level, text: logs.append((level, text)),
                          divergence_error=FakeDivergence)
    runner.start()
    _wait_finished(runner, timeout)
    runner.stop()
    return runner, frames, logs


def test_fast_mode_publishes_every_k_steps_until_max_sim_time():
    sim = FakeSimulation(dt=1e-3)
    runner, frames, _ = _run(sim, RunnerConfig(realtime=False, publish_every=10,
                                               max_sim_time=0.2))
    st = runner.stats()
    assert st.steps == 200 and st.finished
    assert [f.step for f in frames] == list(range(0, 201, 10))
    np.testing.assert_allclose([f.t for f in frames], np.arange(0, 201, 10) * 1e-3)
    assert st.overruns == 0 and st.divergences == 0


def test_realtime_never_runs_ahead_of_the_wall_clock():
    sim = FakeSimulation(dt=1e-3)
    t0 = time.monotonic()
    runner, frames, _ = _run(sim, RunnerConfig(realtime=True, publish_every=20,
                                               max_sim_time=0.3))
    elapsed = time.monotonic() - t0
    # step k is not started before its deadline, so 300 steps take at least 0.3 s minus one
    # step (the last deadline is not waited for)
    assert elapsed >= 0.3 - 1e-3
    assert runner.stats().steps == 300


def test_pacing_lead_runs_steps_in_bursts_never_more_than_the_lead_ahead():
    """With lead_s the thread sleeps once per burst, and no frame leaves lead_s before its time."""
    lead, dt = 0.02, 1e-3
    published, slack = [], _Slack()
    sleeps = slack.deadlines
    sim = FakeSimulation(dt=dt)
    runner = SolverRunner(sim, RunnerConfig(realtime=True, publish_every=5, max_sim_time=0.3,
                                            lead_s=lead),
                          lambda frame: published.append((time.monotonic(), frame.step)),
                          lambda level, text: None, sink=slack)
    t0 = time.monotonic()
    runner.start()
    _wait_finished(runner, 10.0)
    runner.stop()
    elapsed = time.monotonic() - t0
    assert runner.stats().steps == 300
    # one sleep per burst of ~lead/2 of simulated time (15 for 0.3 s), not one per step (300);
    # the bound leaves room for a few extra sleeps after a late wake-up on a busy machine
    assert len(sleeps) <= 0.3 / (0.5 * lead) + 15
    assert elapsed >= 0.3 - lead - 1e-3
    t_first = published[0][0]       # frame 0 goes out as the run starts, at its own time
    early = [step * dt - (t - t_first) for t, step in published]
    assert max(early) <= lead + 2e-3, f'a frame left {max(early):.4f} s before its time'


def test_slow_publisher_counts_overruns_and_catches_up():
    sim = FakeSimulation(dt=1e-3)
    frames = []

    def slow(frame):
        frames.append(frame)
        time.sleep(0.03)     # 30 ms of work every 10 steps (10 ms of budget)
    runner, _, _ = _run(sim, RunnerConfig(realtime=True, publish_every=10, max_sim_time=0.1,
                                          max_lag_s=10.0), publish=slow)
    st = runner.stats()
    assert st.steps == 100 and st.overruns > 0 and st.resyncs == 0
    assert len(frames) == 11       # every frame still published: catch-up, nothing dropped


def test_divergence_restores_last_good_state_and_stream_inlet():
    sim = FakeSimulation(dt=1e-3, diverge_at=(25,))
    frames = []
    runner = SolverRunner(sim, RunnerConfig(realtime=False, publish_every=10, max_sim_time=0.06),
                          frames.append, divergence_error=FakeDivergence)
    runner.submit_flow(3e-4)
    runner.start()
    _wait_finished(runner)
    st = runner.stats()
    assert st.divergences == 1 and 'forced divergence' in st.last_divergence
    assert sim.restored == 1 and sim.override == 3e-4    # last good inlet kept
    assert frames[-1].t == 0.06 and st.steps == 60 + 5   # steps 20..25 were redone
    assert np.all(np.diff([f.step for f in frames]) > 0)   # no duplicate or backward frame


def test_repeated_divergence_reverts_to_case_inlet_and_unit_scales():
    sim = FakeSimulation(dt=1e-3)
    runner = SolverRunner(sim, RunnerConfig(realtime=False, publish_every=10, max_sim_time=0.05),
                          lambda f: None, divergence_error=FakeDivergence)
    runner.set_scale('flow', 3.0)
    runner.submit_flow(4e-4)
    sim.diverge_at = {12}
    original_step = sim.step

    def step_failing_three_times():
        if sim.steps == 12 and runner.stats().divergences < 3:
            sim.diverge_at.add(12)
        return original_step()
    sim.step = step_failing_three_times
    runner.start()
    _wait_finished(runner)
    st = runner.stats()
    assert st.divergences == 3
    assert sim.override is None and sim.scales['flow'] == 1.0
    assert 'reverted' in st.inlet_source and st.finished


def test_stream_timeout_falls_back_to_waveform():
    sim = FakeSimulation(dt=1e-3)
    runner = SolverRunner(sim, RunnerConfig(realtime=True, publish_every=10, max_sim_time=0.4,
                                            inlet_timeout_s=0.1), lambda f: None)
    runner.start()
    runner.submit_flow(2e-4)
    time.sleep(0.05)
    assert runner.stats().inlet_source == 'inlet/flow stream'
    _wait_finished(runner)
    assert 'timed out' in runner.stats().inlet_source and sim.override is None


def test_waveform_refused_by_the_solver_is_counted():
    sim = FakeSimulation(dt=1e-3)
    runner = SolverRunner(sim, RunnerConfig(realtime=False, publish_every=10, max_sim_time=0.05),
                          lambda f: None)
    runner.submit_waveform(np.array([0.0, 1.0]), np.array([-1.0, -1.0]))
    runner.submit_waveform(np.array([0.0, 1.0]), np.array([1e-4, 1e-4]))
    runner.start()
    _wait_finished(runner)
    st = runner.stats()
    assert st.rejected_waveforms == 1 and len(sim.waveforms) == 1


def test_repeated_divergence_bridges_to_the_last_good_waveform():
    """A submitted waveform that keeps diverging is replaced by the case cycle at once."""
    case_wf = (np.array([0.0, 0.5, 1.0]), np.array([1e-4, 3e-4, 1e-4]))
    sim = FakeSimulation(dt=1e-2, beat_steps=100)       # 1 s beats
    overrides = []
    runner = SolverRunner(sim, RunnerConfig(realtime=False, publish_every=5, max_sim_time=2.5,
                                            case_waveform=case_wf),
                          lambda f: overrides.append((f.t, sim.override)),
                          divergence_error=FakeDivergence)
    runner.submit_waveform(np.array([0.0, 1.0]), np.array([9e-4, 9e-4]))
    # the trial waveform is adopted at t = 1 s; make steps 120..122 fail three times
    sim.diverge_at = set()
    original_step = sim.step

    def step():
        if sim.steps == 120 and runner.stats().divergences < 3:
            sim.diverge_at.add(120)
        return original_step()
    sim.step = step
    runner.start()
    _wait_finished(runner)
    st = runner.stats()
    assert st.divergences == 3 and 'reverted' in st.inlet_source
    # bridged through the override with the case cycle until the next beat (t = 2 s) ...
    bridged = [(t, q) for t, q in overrides if 1.2 < t < 1.99]
    assert bridged and all(q is not None for _, q in bridged)
    np.testing.assert_allclose([q for _, q in bridged],
                               np.interp([t % 1.0 for t, _ in bridged], *case_wf), rtol=0.05)
    # ... where the re-submitted case waveform takes over
    t_last, q_last = sim.waveforms[-1]
    assert np.array_equal(t_last, case_wf[0]) and np.array_equal(q_last, case_wf[1])
    assert all(q is None for t, q in overrides if t > 2.01)


def test_solver_thread_takes_the_configured_nice_value():
    """A higher nice value (needs no privilege) applies to the solver thread only."""
    before = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())
    target = min(before + 5, 19)
    seen = []

    def publish(frame):
        seen.append(os.getpriority(os.PRIO_PROCESS, threading.get_native_id()))
    _, _, logs = _run(FakeSimulation(dt=1e-3), RunnerConfig(realtime=False, publish_every=10,
                                                           max_sim_time=0.02, nice=target),
                      publish=publish)
    assert seen and set(seen) == {target}, logs
    assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) == before


def test_fields_every_copies_segment_fields_into_every_nth_frame():
    runner, frames, _ = _run(FakeSimulation(dt=1e-3),
                             RunnerConfig(realtime=False, publish_every=2, max_sim_time=0.02,
                                          fields_every=3))
    assert [bool(f.fields) for f in frames] == [k % 3 == 0 for k in range(len(frames))]
    assert all(f.probes for f in frames)


def test_the_sink_gets_the_slack_and_a_final_call():
    slack = _Slack()
    deadlines = slack.deadlines
    sim = FakeSimulation(dt=2e-3)
    runner = SolverRunner(sim, RunnerConfig(realtime=True, publish_every=5, max_sim_time=0.05),
                          lambda frame: None, sink=slack)
    runner.start()
    _wait_finished(runner, 10.0)
    runner.stop()
    finite = [d for d in deadlines if d != float('inf')]
    assert finite and all(b > a for a, b in zip(finite, finite[1:]))   # next deadlines, in order
    assert deadlines[-1] == float('inf')          # what is still queued goes out at the end

class _Observer:
    """Records what the runner tells a step observer (a BeatMonitor in the node); its
    ``pop()`` hands out the times of the steps since the last frame, as finished beats."""

    def __init__(self, sim):
        self.sim, self.steps, self.restores, self.popped = sim, [], [], 0

    def pop(self):
        out, self.popped = self.steps[self.popped:], len(self.steps)
        return out

    def after_step(self):
        self.steps.append(self.sim.t)

    def after_restore(self):
        self.restores.append(self.sim.t)


def test_observer_sees_every_step_and_every_restore_and_max_sim_time_counts_from_start():
    sim = FakeSimulation(dt=1e-3, diverge_at=(1025,))
    for _ in range(1000):                     # a settled model: it starts at t = 1 s
        sim.step()
    observer, frames = _Observer(sim), []
    runner = SolverRunner(sim, RunnerConfig(realtime=False, publish_every=10, max_sim_time=0.06),
                          frames.append, divergence_error=FakeDivergence)
    runner.start(Monitors(beats=observer))
    _wait_finished(runner)
    # 60 steps after the start at t = 1 s, steps 1021..1025 redone after the rewind to the
    # frame at step 1020: the observer saw each step taken and the restore
    assert sim.t == 1.06 and runner.stats().sim_time == 1.06
    assert observer.restores == [1.02]
    np.testing.assert_allclose(observer.steps, np.r_[np.arange(1001, 1026), np.arange(1021, 1061)]
                               * 1e-3)
    # each frame carries what the monitor finished since the previous frame, nothing twice
    np.testing.assert_allclose(np.concatenate([f.beats for f in frames]), observer.steps)
    assert frames[0].beats == [] and frames[0].bedside is None


def test_an_exception_in_a_command_is_a_fault_rewound_and_the_run_goes_on():
    """Any exception (here a ZeroDivisionError in a queued call) is counted with its reason,
    the inlet reverts to the case's with unit scales, the model rewinds to the last good beat
    start, every other queued command is still applied, and frames go on, stamps increasing."""
    sim = FakeSimulation(dt=1e-3, beat_steps=20)
    frames, logs = [], []
    runner = SolverRunner(sim, RunnerConfig(realtime=False, publish_every=5, max_sim_time=0.1),
                          frames.append, lambda level, text: logs.append((level, text)),
                          divergence_error=FakeDivergence)
    fired = []

    def hook():
        if sim.steps == 47 and not fired:
            fired.append(sim.t)
            runner.submit_call(lambda: 1 / 0)
            runner.set_scale('flow', 2.0)
    runner.step_hooks.append(hook)
    runner.start()
    _wait_finished(runner)
    st = runner.stats()
    assert st.faults == 1 and 'ZeroDivisionError' in st.last_fault and not st.failed
    assert st.extra['rewinds'] == 1 and 'waveform (reverted' in st.inlet_source
    assert sim.scales['flow'] == 1.0                  # set, then reverted with the fault
    assert np.all(np.diff([f.clock for f in frames]) > 0)
    assert frames[-1].t == pytest.approx(0.1, abs=1e-9)     # max_sim_time still counted
    assert any('solver fault' in text and 'ZeroDivisionError' in text for _, text in logs)


def test_a_persistent_fault_stops_the_thread_with_the_reason_and_publishes_nothing_more():
    sim = FakeSimulation(dt=1e-3, beat_steps=20)
    frames = []

    def hook():
        if sim.steps >= 30:
            raise RuntimeError('hook broken')
    runner = SolverRunner(sim, RunnerConfig(realtime=False, publish_every=5, max_sim_time=1.0),
                          frames.append, divergence_error=FakeDivergence)
    runner.step_hooks.append(hook)
    runner.start()
    _wait_finished(runner)
    st = runner.stats()
    cfg = runner.config
    assert st.finished and st.faults == cfg.max_consecutive_faults + 1
    assert 'faults in a row' in st.failed and 'hook broken' in st.failed
    assert max(f.step for f in frames) <= 30          # nothing past the failing step
