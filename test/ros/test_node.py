"""hemo_node in a real subprocess, observed from a listener node in the test process.

Each test starts ``python -m hemo_ros.ros.node`` on the small test bifurcation at dt = 2 ms
(about twice faster than real time here) in this process's own ROS_DOMAIN_ID.
"""
import json
import signal
import struct
import time

import numpy as np
import pytest

pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray, String  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.oned.simulation import Simulation  # noqa: E402
from hemo_ros.ros import messages, qos  # noqa: E402

from ros_helpers import (  # noqa: E402
    CASE_Q,
    CASE_T,
    START_DELAY_S,
    Listener,
    NodeProcess,
    diagnostics_values,
    positions_in_log,
    read_mcap,
    wait_for_output,
    write_test_case,
)

DT = 2e-3


@pytest.fixture
def listener(ros_domain_id):
    node = Listener()
    yield node
    node.close()


@pytest.fixture
def case_path(tmp_path):
    return write_test_case(tmp_path)


def _offline(case_path, t_end, publish_every):
    """Offline Simulation: {step: (fields, probes)} at every publish step up to t_end."""
    sim = Simulation(load_case(case_path))
    sim.dt = DT
    out = {}
    for k in range(round(t_end / DT) + 1):
        if k % publish_every == 0:
            out[k] = ({n: sim.segment_fields(n)[:2] for n in sim.segment_names},
                      sim.probe_values())
        if k < round(t_end / DT):
            sim.step()
    return out


def _diag(listener):
    msgs = listener.messages('/diagnostics')
    return diagnostics_values(msgs[-1][1]) if msgs else {}


def test_layout_rate_and_latched_network(listener, case_path, tmp_path):
    for topic in ('segments/parent/pressure', 'segments/left/flow'):
        listener.subscribe(topic, Float64MultiArray, qos.sensor_qos(50))
    listener.subscribe('probes/mid/pressure', FluidPressure, qos.sensor_qos(50))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    with NodeProcess({'case': str(case_path), 'dt': DT, 'publish_rate_hz': 50.0},
                     tmp_path / 'node.log') as node:
        listener.wait_for(lambda: len(listener.messages('probes/mid/pressure')) > 10, 30,
                          'probe messages')
        n0 = len(listener.messages('probes/mid/pressure'))
        t0 = listener.messages('probes/mid/pressure')[-1][0]
        listener.wait_for(lambda: len(listener.messages('probes/mid/pressure')) >= n0 + 100,
                          20, '100 more probe messages')
        rx = listener.messages('probes/mid/pressure')
        # a late subscriber still receives the transient-local network description
        listener.subscribe('network', String, qos.latched_qos())
        listener.wait_for(lambda: listener.messages('network'), 10, 'latched network')
        listener.wait_for(lambda: _diag(listener), 5, 'diagnostics')
        assert node.proc.poll() is None, node.output()
    # the schedule, from the stamps (simulated time in real-time mode): one message per
    # 20 ms, at 50 Hz of stamped time; best effort may drop one (a doubled spacing), so the
    # median spacing is exact and the count over the stamped span within 15 %
    stamps = np.array([messages.stamp_ns(m.header.stamp) for _, m in rx[n0 - 1:]]) * 1e-9
    assert np.median(np.diff(stamps)) == pytest.approx(0.02, abs=1e-6)
    assert (len(stamps) - 1) / (stamps[-1] - stamps[0]) == pytest.approx(50.0, rel=0.15)
    # the pacing: stamped time advances with the wall clock when the solver keeps up, and at
    # the achieved real-time factor on a loaded 2-core machine: min(1, RTF) +- 15 %
    pace = (stamps[-1] - stamps[0]) / (rx[-1][0] - t0)
    rtf = float(_diag(listener)['real_time_factor'])
    assert pace == pytest.approx(min(1.0, rtf), rel=0.15), node.output()
    net = json.loads(listener.messages('network')[0][1].data)
    z = {s['name']: s['z'] for s in net['segments']}
    assert net['topics']['segments']['parent']['pressure'] == 'segments/parent/pressure'
    assert net['units']['pressure'] == 'Pa'
    for topic, seg in (('segments/parent/pressure', 'parent'), ('segments/left/flow', 'left')):
        msg = listener.messages(topic)[-1][1]
        (dim,) = msg.layout.dim
        assert (dim.label, dim.size, dim.stride) == ('node', len(z[seg]), len(z[seg]))
        assert len(msg.data) == len(z[seg]) and np.all(np.isfinite(msg.data))
    probe = rx[-1][1]
    assert probe.header.frame_id == 'mid' and np.isfinite(probe.fluid_pressure)


def test_values_equal_offline_solver_in_fast_mode(listener, case_path, tmp_path):
    """realtime:=false with /clock; every received value equals the offline Simulation."""
    t_end, every = 0.6, 10
    # the outputs are best effort (sensor-data QoS): subscribe best effort with a deep queue
    listener.subscribe('probes/mid/pressure', FluidPressure, qos.sensor_qos(1000))
    listener.subscribe('segments/right/flow', Float64MultiArray, qos.sensor_qos(1000))
    listener.subscribe('/clock', Clock, qos.reliable_qos(1000))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    log = tmp_path / 'fast.mcap'
    # settle:=false: from rest at t = 0, as the offline Simulation
    node = NodeProcess({'case': str(case_path), 'dt': DT, 'publish_rate_hz': 1 / (every * DT),
                        'realtime': False, 'max_sim_time': t_end, 'mcap_path': str(log),
                        'settle': False,
                        'start_delay_s': START_DELAY_S}, tmp_path / 'node.log')
    n_frames = round(t_end / (every * DT)) + 1          # frames at steps 0, 10, ..., 300
    t_end_ns = round(t_end * 1e9)

    def clock_stamps():
        return [messages.stamp_ns(m.clock) for _, m in listener.messages('/clock')]
    try:
        listener.wait_matched(30)
        listener.wait_for(lambda: _diag(listener).get('finished') == 'True', 40,
                          'the node to reach max_sim_time')
        # /clock is reliable: its last stamp is t_end, whatever the best-effort topics lost
        listener.wait_for(lambda: clock_stamps()[-1:] == [t_end_ns], 10,
                          lambda: f'the /clock stamp of t_end = {t_end} s (got '
                          f'{len(clock_stamps())} stamps, last {clock_stamps()[-3:]})')
    finally:
        assert node.stop() == 0, node.output()
    ref = _offline(case_path, t_end, every)
    assert len(ref) == n_frames
    # reliable /clock: every frame, 20 ms apart (START_DELAY_S lets discovery finish first)
    clock = clock_stamps()
    assert len(clock) == n_frames and np.allclose(np.diff(clock), every * DT * 1e9, rtol=0,
                                                  atol=1e3), clock
    probes = listener.messages('probes/mid/pressure')
    arrays = listener.messages('segments/right/flow')
    print(f'received {len(probes)} probe and {len(arrays)} array messages of {n_frames} frames')
    # best effort on localhost with a 1000-deep queue: 31 of 31 received in each of 14 runs
    # (load 2-7 on 2 cores); at least 90 % (3 of 31 lost), or the transport is at fault
    for topic, got in (('probes/mid/pressure', probes), ('segments/right/flow', arrays)):
        assert len(got) >= 0.9 * n_frames, f'{topic}: {len(got)} of {n_frames} frames received'
    # the same code on the same inputs: agreement to round-off (1e-12 relative, 1e-9 Pa /
    # 1e-18 m^3/s absolute) allows for a different BLAS summation order, nothing more
    for _, msg in probes:
        k = round(messages.stamp_ns(msg.header.stamp) * 1e-9 / DT)
        np.testing.assert_allclose(msg.fluid_pressure, ref[k][1]['mid'][0], rtol=1e-12,
                                   atol=1e-9)
    recorded = read_mcap(log)
    for t_ns, _, d in recorded['/segments/right/flow']:
        k = round(t_ns * 1e-9 / DT)
        np.testing.assert_allclose(d.data, ref[k][0]['right'][1], rtol=1e-12, atol=1e-18)
    assert len(recorded['/segments/right/flow']) == len(ref)
    # received arrays are recorded ones, in order (best effort may drop a few, never reorder)
    got = [np.asarray(m.data) for _, m in listener.messages('segments/right/flow')]
    rec = [np.asarray(d.data) for _, _, d in recorded['/segments/right/flow']]
    positions_in_log(got, rec)


def _swing(arrays, t_from, t_to):
    """Peak-to-trough of the segment-mean flow over simulated times [t_from, t_to)."""
    vals = [np.mean(d.data) for t_ns, _, d in arrays if t_from <= t_ns * 1e-9 < t_to]
    assert len(vals) > 10, f'too few samples in [{t_from}, {t_to})'
    return float(np.ptp(vals))


def test_new_waveform_changes_downstream_flow_within_a_beat(listener, case_path, tmp_path):
    """Judged on the MCAP log, whose times are simulated, so solver lag does not matter."""
    pub = listener.node.create_publisher(Float64MultiArray, 'inlet/waveform',
                                         qos.reliable_qos())
    log = tmp_path / 'wave.mcap'
    rate_factor = 2.0
    node = NodeProcess({'case': str(case_path), 'dt': DT, 'rate_factor': rate_factor,
                        'mcap_path': str(log), 'settle': False},   # t = 0 at the network stamp
                       tmp_path / 'node.log')
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    try:
        listener.wait_for(lambda: float(_diag(listener).get('sim_time', 0)) > 2.2, 40,
                          'two simulated beats')
        listener.wait_for(lambda: pub.get_subscription_count() > 0, 10, 'node subscription')
        pub.publish(messages.waveform_message(CASE_T, 2.0 * CASE_Q))
        listener.wait_for(lambda: 'inlet/waveform accepted' in node.output(), 10, 'acceptance')
        t_sent = float(_diag(listener)['sim_time'])
        listener.wait_for(lambda: float(_diag(listener)['sim_time']) > t_sent + 3.2, 40,
                          'three more beats')    # boundary + 2 periods is inside these
    finally:
        assert node.stop() == 0, node.output()
    rec = read_mcap(log)
    (t_in_ns, _, _), = rec['/inlet/waveform']
    period = 1.0                                   # the test case's cycle [s]
    epoch = rec['/network'][0][0]                   # stamp of simulated t = 0 [ns]

    def sim_ns(stamp):                             # stamp = epoch + t / rate_factor
        return round((stamp - epoch) * rate_factor)
    t_in = sim_ns(t_in_ns) * 1e-9
    boundary = np.ceil(t_in / period) * period     # adopted at the next beat boundary
    flow = [(sim_ns(t), r, d) for t, r, d in rec['/segments/left/flow']]
    before = _swing(flow, boundary - period, boundary)
    # the solver thread takes the message at its next step; one that arrives in the last
    # milliseconds of a beat is adopted at the boundary after, so look at both next beats
    after = max(_swing(flow, boundary, boundary + period),
                _swing(flow, boundary + period, boundary + 2 * period))
    # the first beat after adoption is driven by twice the inlet pulse, so the downstream flow
    # pulse (peak to trough, insensitive to the start-up drift of the mean) must be clearly
    # larger: 2x for a linear system, > 1.5x leaves margin for reflections and compliance
    assert after > 1.5 * before, (before, after)


def test_bad_inputs_rejected_and_counted_while_publishing_goes_on(listener, case_path,
                                                                   tmp_path):
    listener.subscribe('probes/mid/pressure', FluidPressure, qos.sensor_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    wave = listener.node.create_publisher(Float64MultiArray, 'inlet/waveform',
                                          qos.reliable_qos())
    flow = listener.node.create_publisher(Float64, 'inlet/flow', qos.reliable_qos())
    t = np.linspace(0.0, 1.0, 11)
    q = np.full(11, 1e-4)
    t_back = t.copy()
    t_back[5] = t_back[3]
    bad_waves = [messages.waveform_message(t, np.where(t > 0.5, np.nan, q)),        # NaN
                 messages.waveform_message(t_back, q),                             # not incr.
                 messages.waveform_message(t * 5.0, q),                            # 5 s period
                 messages.waveform_message(t, q * 100.0),                          # absurd
                 messages.node_array(q)]                                           # 1-D shape
    bad_flows = [float('nan'), float('inf'), 0.5]
    with NodeProcess({'case': str(case_path), 'dt': DT, 'inlet_timeout_s': 0.3},
                     tmp_path / 'node.log') as node:
        listener.wait_for(lambda: wave.get_subscription_count() > 0 and
                          flow.get_subscription_count() > 0, 30, 'node subscriptions')
        for msg in bad_waves:
            wave.publish(msg)
        for v in bad_flows:
            flow.publish(Float64(data=v))
        flow.publish(Float64(data=1.0e-4))   # one good sample: stream, then timeout

        def counted():
            d = _diag(listener)
            return d and int(d['rejected_messages']) == len(bad_waves) + len(bad_flows)
        listener.wait_for(counted, 10, 'rejections in diagnostics')
        n = len(listener.messages('probes/mid/pressure'))
        listener.wait_for(lambda: len(listener.messages('probes/mid/pressure')) > n + 20, 10,
                          'publishing to continue')
        listener.wait_for(lambda: 'timed out' in _diag(listener).get('inlet_source', ''), 5,
                          'inlet/flow timeout in diagnostics')
        results = listener.set_parameters('hemo_node', {'heart_rate_scale': 50.0})
        assert not results[0].successful and 'heart_rate_scale' in results[0].reason
        results = listener.set_parameters('hemo_node', {'dt': 1e-3})
        assert not results[0].successful       # read-only while running
        # 0.0 was inside the documented range, accepted, and then killed the solver thread
        results = listener.set_parameters('hemo_node', {'flow_scale': 0.0})
        assert not results[0].successful    # by the descriptor's range, rclpy's own words
        assert 'flow_scale out of range Min: 0.1' in results[0].reason
        desc, = listener.describe_parameters('hemo_node', ['flow_scale'])
        assert desc.description and not desc.read_only
        assert desc.floating_point_range[0].from_value == 0.1
        results = listener.set_parameters('hemo_node', {'resistance_scale': 1.5})
        assert results[0].successful
        n = len(listener.messages('probes/mid/pressure'))
        listener.wait_for(lambda: len(listener.messages('probes/mid/pressure')) > n + 20, 10,
                          'publishing to continue after the sets')
        out = node.output()
    d = _diag(listener)
    assert int(d['rejected_inlet_waveform']) == len(bad_waves)
    assert int(d['rejected_inlet_flow']) == len(bad_flows)
    for text in ('NaN', 'strictly increasing', 'period', 'plausible', 'layout needs 2 dims'):
        assert text in out, text
    assert int(d['divergences']) == 0


HOSTILE_ACTIONS = [
    '[' * 1100 + ']' * 1100,                              # killed the node: RecursionError
    'a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n'
    'c: [*b, *b, *b, *b, *b, *b, *b, *b, *b]\n',          # alias bomb: stalled publishing
    '{"inlet_waveform": "/etc/hostname"}',                # read a file, logged its content
    '{"inlet_waveform": "/dev/zero"}',                    # grew the node until MemoryError
    '{"resistance": 2.0, "pad": "' + 'x' * 100_000 + '"}',   # larger than a message may be
    b'\x00\x01\x00\x00' + struct.pack('<I', 3) + b'\xff\xfe\x00',   # not UTF-8 (raw CDR)
]


def test_hostile_scenario_actions_are_rejected_counted_and_publishing_goes_on(
        listener, case_path, tmp_path):
    listener.subscribe('probes/mid/pressure', FluidPressure, qos.sensor_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    pub = listener.node.create_publisher(String, 'scenario/action', qos.reliable_qos(100))
    with NodeProcess({'case': str(case_path), 'dt': DT}, tmp_path / 'node.log') as node:
        listener.wait_for(lambda: pub.get_subscription_count() > 0, 30, 'node subscription')
        for text in HOSTILE_ACTIONS:
            pub.publish(text if isinstance(text, bytes) else String(data=text))
        listener.wait_for(lambda: int(_diag(listener).get('rejected_scenario_action', 0))
                          == len(HOSTILE_ACTIONS), 15, 'every action rejected and counted')
        n = len(listener.messages('probes/mid/pressure'))
        listener.wait_for(lambda: len(listener.messages('probes/mid/pressure')) > n + 20, 10,
                          'publishing to go on')
        out = node.output()
    assert 'Traceback' not in out and 'RecursionError' not in out
    assert 'nested deeper than' in out    # the first one; the next are counted, throttled
    assert max(len(line) for line in out.splitlines()) < 2000


def test_a_flood_of_actions_is_each_applied_or_counted_as_dropped(listener, case_path, tmp_path):
    """1000 valid actions at 500/s: each received, and applied, rejected or counted dropped.

    Issue 26: at 1000/s about half vanished uncounted in the middleware. The node now takes
    every message from the subscription in batches (bench/bench_actions.py: 60 000 at
    1000/s, all received and applied, real-time factor 1.000).
    """
    listener.subscribe('probes/mid/pressure', FluidPressure, qos.sensor_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    pub = listener.node.create_publisher(String, 'scenario/action', qos.reliable_qos(2000))
    n, rate = 1000, 500.0
    with NodeProcess({'case': str(case_path), 'dt': DT}, tmp_path / 'node.log'):
        listener.wait_for(lambda: pub.get_subscription_count() > 0, 30, 'node subscription')
        t0 = time.monotonic()
        for k in range(n):
            pub.publish(String(data=('{"resistance": 1.01}', '{"resistance": 1.0}')[k % 2]))
            time.sleep(max(0.0, t0 + (k + 1) / rate - time.monotonic()))

        def counted():
            d = _diag(listener)
            return d and int(d['scenario_actions_received']) == n == sum(
                int(d[k]) for k in ('scenario_actions_applied', 'rejected_scenario_action',
                                    'dropped_scenario_action'))
        listener.wait_for(counted, 20, lambda: f'all {n} actions received and each applied, '
                          f'rejected or dropped: {_diag(listener)}')
        assert int(_diag(listener)['rejected_scenario_action']) == 0
        m = len(listener.messages('probes/mid/pressure'))
        listener.wait_for(lambda: len(listener.messages('probes/mid/pressure')) > m + 20, 10,
                          'publishing to go on')


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_signal_leaves_valid_mcap_with_every_received_message(listener, case_path, tmp_path,
                                                              sig):
    topics = ['segments/parent/pressure', 'segments/right/flow', 'probes/left_end/pressure']
    for topic in topics:
        listener.subscribe(topic, Float64MultiArray if 'segments' in topic else FluidPressure,
                           qos.sensor_qos(100), raw=True)
    log = tmp_path / 'run.mcap'
    node = NodeProcess({'case': str(case_path), 'dt': DT, 'mcap_path': str(log)},
                       tmp_path / 'node.log')
    listener.wait_for(lambda: len(listener.messages(topics[0])) > 50, 40, 'messages')
    flow = listener.node.create_publisher(Float64, 'inlet/flow', qos.reliable_qos())
    listener.wait_for(lambda: flow.get_subscription_count() > 0, 10, 'subscription')
    flow.publish(Float64(data=1.5e-4))
    listener.wait_for(lambda: len(listener.messages(topics[0])) > 80, 20, 'more messages')
    assert node.stop(sig) == 0, node.output()
    # the solver thread is stopped before the ROS context goes: no 'publishing failed' error
    assert '[ERROR]' not in node.output() and 'Traceback' not in node.output(), node.output()
    assert f'closed {log}' in node.output()
    recorded = read_mcap(log)
    for topic in topics:
        rx = [bytes(m) for _, m in listener.messages(topic)]
        rec = [raw for _, raw, _ in recorded['/' + topic]]       # logged resolved
        assert len(rec) >= len(rx) > 50
        # every received message is in the log, in order; compare decoded values (CDR padding
        # bytes are not defined) -- the node logs the very bytes it publishes
        idx = {raw: i for i, raw in enumerate(rec)}
        positions = [idx[r] for r in rx]
        assert positions == sorted(positions)
        msg_type = Float64MultiArray if 'segments' in topic else FluidPressure
        assert deserialize_message(rx[-1], msg_type) == \
            deserialize_message(rec[positions[-1]], msg_type)
    inputs = recorded['/inlet/flow']
    assert [d.data for _, _, d in inputs] == [1.5e-4]
    assert '/network' in recorded and '/diagnostics' in recorded


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_signal_while_stepping_flat_out_stops_the_solver_first(ros_domain_id, case_path,
                                                               tmp_path, sig):
    """realtime:=false at 500 Hz keeps the solver thread publishing all the time: before the
    fix, rclpy's handler shut the context down under it ('[ERROR] ... publishing failed:
    RCLError: ... context is invalid' on every one of 4 tries)."""
    log = tmp_path / 'run.mcap'
    node = NodeProcess({'case': str(case_path), 'dt': DT, 'realtime': False,
                        'publish_rate_hz': 500.0, 'mcap_path': str(log)}, tmp_path / 'node.log')
    wait_for_output(node, 'logging to', 60)
    time.sleep(2.0)
    assert node.stop(sig) == 0, node.output()
    out = node.output()
    assert '[ERROR]' not in out and 'Traceback' not in out, out
    with open(log, 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count > 1000


def test_divergence_is_reported_and_the_node_goes_on(listener, case_path, tmp_path):
    """A reversed waveform too strong for the vessel (-1e-3 m^3/s, ~9 m/s backwards in a
    6 mm artery) collapses the lumen; the node restores, reverts to the case inlet and
    keeps publishing."""
    listener.subscribe('segments/parent/pressure', Float64MultiArray, qos.sensor_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    pub = listener.node.create_publisher(Float64MultiArray, 'inlet/waveform',
                                         qos.reliable_qos())
    with NodeProcess({'case': str(case_path), 'dt': DT, 'rate_factor': 2.0},
                     tmp_path / 'node.log') as node:
        listener.wait_for(lambda: pub.get_subscription_count() > 0, 30, 'node subscription')
        pub.publish(messages.waveform_message(CASE_T, -10.0 * CASE_Q))
        listener.wait_for(lambda: int(_diag(listener).get('divergences', 0)) > 0, 20,
                          'a divergence in diagnostics')
        listener.wait_for(lambda: 'reverted' in _diag(listener).get('inlet_source', ''), 20,
                          'the inlet to be reverted')
        n = len(listener.messages('segments/parent/pressure'))
        listener.wait_for(lambda: len(listener.messages('segments/parent/pressure')) > n + 50,
                          20, 'publishing after recovery')
        assert node.proc.poll() is None
        out = node.output()
    assert 'solver diverged' in out and 'reverting to the last good inlet' in out
    for _, msg in listener.messages('segments/parent/pressure')[n:]:
        assert np.all(np.isfinite(msg.data))


@pytest.mark.parametrize('params, reason', [
    ({'heart_rate_scale': 9.0}, 'heart_rate_scale must be in [0.25, 4]'),
    ({'case': 'no_such_case.yaml'}, "case 'no_such_case.yaml' not found"),
    ({'probes': 'nowhere'}, "probes ['nowhere'] are not in the case"),
    ({'dt': 1}, 'decimal point'),
    ({'flow_scale': 0.0}, 'flow_scale must be in [0.1, 5]; got 0.0'),
    ({'mcap_path': '/dev/null'}, 'mcap_path /dev/null: exists and is not a regular file'),
    ({'mcap_path': '/proc/hemo.mcap'}, 'mcap_path /proc/hemo.mcap: cannot write in /proc'),
])
def test_invalid_start_parameters_exit_with_the_reason(ros_domain_id, case_path, tmp_path,
                                                        params, reason):
    node = NodeProcess({'case': str(case_path), **params}, tmp_path / 'node.log')
    node.proc.wait(30)
    assert node.stop() == 1
    assert reason in node.output() and 'Traceback' not in node.output()


def test_heart_rate_parameter_takes_effect_while_running(listener, case_path, tmp_path):
    """heart_rate_scale:=2.0 set at run time halves the beat period (from the next beat)."""
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos(100))
    with NodeProcess({'case': str(case_path), 'dt': DT, 'rate_factor': 2.0},
                     tmp_path / 'node.log') as node:
        listener.wait_for(lambda: float(_diag(listener).get('sim_time', 0)) > 1.2, 40,
                          'one simulated beat')
        results = listener.set_parameters('hemo_node', {'heart_rate_scale': 2.0})
        assert results[0].successful, results[0].reason
        t_set = float(_diag(listener)['sim_time'])
        listener.wait_for(lambda: float(_diag(listener)['sim_time']) > t_set + 6.0, 60,
                          'six simulated seconds')
        assert 'heart_rate_scale = 2 from the next beat' in node.output()
    diags = [diagnostics_values(m) for _, m in listener.messages('/diagnostics')]
    late = [(float(d['sim_time']), int(d['beats'])) for d in diags
            if float(d['sim_time']) > t_set + 2.0]      # past the switching beat
    (t0, b0), (t1, b1) = late[0], late[-1]
    # the case's period is 1 s, so 2 beats per simulated second after the change; +-1 beat of
    # counting granularity over the window
    assert abs((b1 - b0) - 2.0 * (t1 - t0)) <= 1.0, late


def test_wall_stress_topics_follow_the_laplace_law(listener, case_path, tmp_path):
    """`publish_wall_stress:=true` adds segments/<name>/hoop_stress = p R / h (thin wall)."""
    listener.subscribe('segments/parent/hoop_stress', Float64MultiArray, qos.sensor_qos(200))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    log = tmp_path / 'stress.mcap'
    params = {'case': str(case_path), 'dt': DT, 'realtime': False, 'max_sim_time': 0.2,
              'publish_wall_stress': True, 'mcap_path': str(log), 'start_delay_s': START_DELAY_S}
    with NodeProcess(params, tmp_path / 'node.log') as node:
        listener.wait_for(lambda: _diag(listener).get('finished') == 'True', 30,
                          'the node to reach max_sim_time')
        listener.wait_for(lambda: len(listener.messages('segments/parent/hoop_stress')) > 5,
                          10, 'hoop stress messages')
        out = node.output()
    last = listener.messages('segments/parent/hoop_stress')[-1][1]
    assert last.layout.dim[0].label == 'node', out
    # pair stress and pressure of the same frame by their stamp (the log time), from the log
    rec = read_mcap(log)
    stress = {t: np.asarray(d.data) for t, _, d in rec['/segments/parent/hoop_stress']}
    pressure = {t: np.asarray(d.data) for t, _, d in rec['/segments/parent/pressure']}
    assert len(stress) > 5 and stress.keys() == pressure.keys()
    positions_in_log([np.asarray(m.data) for _, m in
                      listener.messages('segments/parent/hoop_stress')], list(stress.values()))
    # the test case's parent: linear elastic, R_ref = 6 mm, h_ref = 1 mm, E = 0.4 MPa at
    # p_ref = 0; an incompressible wall keeps R h = R_ref h_ref, so sigma = p R^2 / (R_ref h_ref)
    R_ref, h_ref = 6.0e-3, 1.0e-3
    stiffness = 4.0e5 * h_ref / (R_ref * 0.75)
    worst = 0.0
    for t, p in pressure.items():
        R = R_ref * (1.0 + p / stiffness)
        expected = p * R ** 2 / (R_ref * h_ref)
        worst = max(worst, float(np.max(np.abs(stress[t] / expected - 1.0), initial=0.0,
                                        where=p != 0.0)))
        # R from p through the tube law: exact up to the Newton tolerance (1e-6 scaled
        # residual, the bound); measured 5.4e-9 at worst over the frames
        np.testing.assert_allclose(stress[t], expected, rtol=1e-6, atol=1e-9)
    print(f'hoop stress vs p R^2 / (R_ref h_ref): worst relative difference {worst:.2e}')
