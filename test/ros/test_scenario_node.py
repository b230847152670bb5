"""Scenarios in hemo_node: two patients side by side, live actions closing the loop."""
import json
import time

import numpy as np
import pytest

pytest.importorskip('rclpy')
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from hemo_ros.ros import qos  # noqa: E402

from ros_helpers import REPO, Listener, NodeProcess, read_mcap  # noqa: E402

RATE = 2.0           # simulated seconds per wall second of both nodes
PERIOD = 1.1         # heart period of both cases [s]
BEDS = {'bed1': ('default.yaml', 'aorta_mid'), 'bed2': ('common_carotid.yaml', 'mid')}


@pytest.fixture
def listener(ros_domain_id):
    node = Listener()
    yield node
    node.close()


def start_bed(name, tmp_path, **params):
    case, _ = BEDS[name]
    return NodeProcess({'case': str(REPO / 'config' / 'cases' / case), 'rate_factor': RATE,
                        **params}, tmp_path / f'{name}.log',
                       extra_args=['--ros-args', '-r', f'__ns:=/{name}'])


def stamps_and_pressures(listener, topic):
    msgs = listener.messages(topic)
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in msgs])
    return t, np.array([m.fluid_pressure for _, m in msgs])


def beat_mean(t, p, t_end):
    """Mean pressure over the whole beat (in simulated time) ending at stamp ``t_end``.

    Stamps advance 1 / RATE s per simulated second; a window of one period averages a
    periodic signal the same from any phase, so it need not start at a beat.
    """
    m = (t > t_end - PERIOD / RATE) & (t <= t_end)
    assert m.sum() > 20, f'only {m.sum()} samples in the beat before {t_end}'
    return float(np.mean(p[m]))


@pytest.mark.slow
def test_two_beds_resistance_action_on_bed1_only(listener, tmp_path):
    """{"resistance": 2.0} on /bed1/scenario/action: bed1's mean +>= 20 % in 10 s, bed2 same."""
    topics = {b: f'/{b}/probes/{probe}/pressure' for b, (_, probe) in BEDS.items()}
    for topic in topics.values():
        listener.subscribe(topic, FluidPressure, qos.sensor_qos(200))
    pub = listener.node.create_publisher(String, '/bed1/scenario/action', qos.reliable_qos())
    log = tmp_path / 'bed1.mcap'
    beds = {b: start_bed(b, tmp_path, **({'mcap_path': str(log)} if b == 'bed1' else {}))
            for b in BEDS}
    try:
        listener.wait_matched(60)
        listener.wait_for(lambda: pub.get_subscription_count() > 0, 30, 'bed1 subscription')

        def span(b):
            t, _ = stamps_and_pressures(listener, topics[b])
            return (t[-1] - t[0]) * RATE if t.size > 1 else 0.0
        # settle: bed1's mean drifts < 0.5 % per beat after 12 s from rest; bed2 converged
        listener.wait_for(lambda: min(span(b) for b in BEDS) > 12.0, 60, '12 simulated s')
        pub.publish(String(data='{"resistance": "double"}'))      # refused, counted
        pub.publish(String(data=json.dumps({'resistance': 2.0})))
        listener.wait_for(lambda: 'scenario/action accepted' in beds['bed1'].output(), 10,
                          'bed1 accepting the action')
        t_sent = {b: stamps_and_pressures(listener, topics[b])[0][-1] for b in BEDS}
        listener.wait_for(lambda: all(stamps_and_pressures(listener, topics[b])[0][-1]
                                      > t_sent[b] + 10.5 / RATE for b in BEDS), 60,
                          '10 simulated s after the action')
    finally:
        codes = {b: node.stop() for b, node in beds.items()}
    assert codes == {'bed1': 0, 'bed2': 0}, {b: n.output() for b, n in beds.items()}
    assert 'scenario/action rejected (1 so far)' in beds['bed1'].output()
    assert 'scenario/action accepted' not in beds['bed2'].output()
    logged = read_mcap(log)['/bed1/scenario/action']       # the accepted input only
    assert [json.loads(d.data) for _, _, d in logged] == [{'resistance': 2.0}]
    change = {}
    for b in BEDS:
        t, p = stamps_and_pressures(listener, topics[b])
        before = beat_mean(t, p, t_sent[b])
        after = beat_mean(t, p, t_sent[b] + 10.0 / RATE)
        change[b] = after / before - 1.0
    # bed1: resistance x2 from the next beat; measured +83 % after 10 s (bed2: 2e-13)
    assert change['bed1'] >= 0.20, change
    # bed2 untouched: its beat means agree to the sampling of a best-effort topic (< 1 %)
    assert abs(change['bed2']) < 0.01, change


def test_bad_scenario_file_stops_the_node_naming_the_field(ros_domain_id, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('actions:\n  - {at: 5, stenosis: {vessel: d9, at: 0.5, length: 0.02, '
                   'area_reduction: 0.5}}\n')
    node = start_bed('bed1', tmp_path, scenario=str(bad))
    code = node.proc.wait(60)
    node.stop()
    assert code == 1, node.output()
    assert 'actions[0].stenosis.vessel' in node.output() and "'d9'" in node.output()


def test_scenario_parameter_plays_like_the_offline_run(ros_domain_id, tmp_path):
    """A scenario file in the node (realtime:=false): the logged probe pressures equal the
    offline run_scenario of the same case and scenario, to round-off."""
    from hemo_ros.case import load_case
    from hemo_ros.patient.model import build_model
    from hemo_ros.patient.scenario import load_scenario
    from hemo_ros.patient.scenario_player import run_scenario
    scenario = tmp_path / 's.yaml'
    scenario.write_text('actions:\n  - {at: 1.0, resistance: 2.0}\n'
                        '  - {at: 1.5, stenosis: {vessel: d1, at: 0.5, length: 0.02, '
                        'area_reduction: 0.9}, ramp: 1.0}\n'
                        '  - {at: 2.0, hemorrhage: {vessel: parent, rate: 1.0e-6}}\n'
                        'variability: {seed: 3, sdnn: 0.05, stroke_volume_amplitude: 0.05}\n')
    log, t_end = tmp_path / 'run.mcap', 4.0
    node = start_bed('bed1', tmp_path, realtime=False, max_sim_time=t_end, scenario=str(scenario),
                     mcap_path=str(log), settle=False)   # live from rest, as offline
    try:
        for _ in range(1200):                # the node idles once max_sim_time is reached
            if 'reached max_sim_time' in node.output() or node.proc.poll() is not None:
                break
            time.sleep(0.1)
    finally:
        assert node.stop() == 0, node.output()
    assert 'reached max_sim_time' in node.output(), node.output()
    case = load_case(REPO / 'config' / 'cases' / 'default.yaml')
    run = run_scenario(build_model(case), load_scenario(scenario, case), t_end)
    k = run.probe_names.index('aorta_mid')
    rec = read_mcap(log)['/bed1/probes/aorta_mid/pressure']
    assert len(rec) > 150
    for t_ns, _, msg in rec:
        i = round(t_ns * 1e-9 / 0.005)
        np.testing.assert_allclose(msg.fluid_pressure, run.values[i, k, 0], rtol=1e-12)
    assert 'scenario: t = 2.000 s: hemorrhage' in node.output()


@pytest.mark.slow
def test_map_controller_closes_the_loop_on_a_haemorrhage(listener, tmp_path):
    """examples.map_controller, a device under test, holds bed1's mean pressure through a
    2 ml/s haemorrhage from t = 8 s by sending resistance actions on scenario/action.

    Open loop the same bleed lowers the beat mean from 12.7 to 9.5 kPa by t = 30 s
    (test_haemorrhage_raises_the_heart_rate_through_the_baroreflex, no reflex).
    """
    rate, target = 4.0, 12.7e3
    scenario = tmp_path / 'bleed.yaml'
    scenario.write_text('actions:\n  - {at: 8.0, hemorrhage: {vessel: parent, rate: 2.0e-6}}\n')
    topic = '/bed1/probes/aorta_mid/pressure'
    listener.subscribe(topic, FluidPressure, qos.sensor_qos(400))
    bed = start_bed('bed1', tmp_path, rate_factor=rate, scenario=str(scenario))
    controller = NodeProcess({'target_pa': target, 'rate_factor': rate},
                             tmp_path / 'controller.log', module='examples.map_controller',
                             extra_args=['--ros-args', '-r', '__ns:=/bed1'])

    def sim_span():
        t, _ = stamps_and_pressures(listener, topic)
        return (t[-1] - t[0]) * rate if t.size > 1 else 0.0
    try:
        listener.wait_matched(60)
        listener.wait_for(lambda: sim_span() > 40.0, 90, '40 simulated s')
    finally:
        codes = (controller.stop(), bed.stop())
    assert codes == (0, 0), (controller.output(), bed.output())
    assert 'scenario/action accepted: resistance' in bed.output()
    t, p = stamps_and_pressures(listener, topic)
    m = t > t[-1] - PERIOD / rate
    # measured: 12.68 kPa over the last beat (offline, the same loop: 12.69 kPa at 39 s)
    assert np.mean(p[m]) == pytest.approx(target, rel=0.03)
    factors = [float(line.rsplit('x', 1)[1]) for line in controller.output().splitlines()
               if 'resistance x' in line]
    assert factors and factors[-1] > 1.2            # it raised the resistance (offline 1.34)
