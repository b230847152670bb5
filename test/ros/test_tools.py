"""hemo-replay, hemo-echo, hemo-topics, hemo-hz as real processes; export_mcap to CSV/PNG."""
import csv
import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip('rclpy')
from rclpy.serialization import serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import String  # noqa: E402
import yaml  # noqa: E402

from hemo_ros.io.export import export_mcap  # noqa: E402
from hemo_ros.io.mcap_log import McapLogger  # noqa: E402
from hemo_ros.ros import (
    messages,  # noqa: E402
    qos,  # noqa: E402
)

from ros_helpers import REPO, Listener, NodeProcess  # noqa: E402

PERIOD_NS = 20_000_000       # recorded spacing: 50 Hz
N = 60


def _recording(path):
    """A log like hemo_node's: arrays and probes at 50 Hz, network, diagnostics, an input."""
    rng = np.random.default_rng(7)
    arrays = [1.0e4 + 100 * rng.normal(size=9) for _ in range(N)]
    t0 = 5 * 10**9
    with McapLogger(path, serialize=serialize_message) as log:   # an old log: relative names
        log.add_channel('segments/a/pressure', 'std_msgs/msg/Float64MultiArray',
                        qos.qos_yaml(qos.sensor_qos()))
        log.add_channel('probes/m/pressure', 'sensor_msgs/msg/FluidPressure',
                        qos.qos_yaml(qos.sensor_qos()))
        log.add_channel('network', 'std_msgs/msg/String', qos.qos_yaml(qos.latched_qos()))
        log.write('network', 'std_msgs/msg/String',
                  String(data=json.dumps({'segments': [{'name': 'a'}]})), t0)
        for k, a in enumerate(arrays):
            t = t0 + k * PERIOD_NS
            log.write('segments/a/pressure', 'std_msgs/msg/Float64MultiArray',
                      messages.node_array(a), t)
            log.write('probes/m/pressure', 'sensor_msgs/msg/FluidPressure',
                      messages.fluid_pressure(a[4], t, 'm'), t)
        log.write('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                  messages.diagnostic_array('hemo_node: solver', 0, 'running',
                                            {'real_time_factor': 1.0, 'overruns': 0}, t0), t0)
        log.write('inlet/waveform', 'std_msgs/msg/Float64MultiArray',
                  messages.waveform_message(np.array([0.0, 0.5, 1.0]),
                                            np.array([1e-5, 2e-4, 1e-5])), t0 + PERIOD_NS)
    return arrays, t0


def _tool(*args, timeout=30):
    env = dict(os.environ, PYTHONPATH=str(REPO), PYTHONUNBUFFERED='1')
    return subprocess.run([sys.executable, '-m', 'hemo_ros.ros.tools', *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_export_writes_csv_equal_to_the_log_and_png_plots(tmp_path):
    arrays, _ = _recording(tmp_path / 'rec.mcap')
    files = export_mcap(tmp_path / 'rec.mcap', tmp_path / 'out')
    names = {f.name for f in files}
    assert {'segments__a__pressure.csv', 'probes__m__pressure.csv', 'network.json',
            'diagnostics.csv', 'inlet__waveform.csv', 'probes.png', 'segment_a.png'} <= names
    with open(tmp_path / 'out' / 'segments__a__pressure.csv') as f:
        rows = list(csv.reader(f))
    assert rows[0] == ['t'] + [f'node_{i}' for i in range(9)]
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(table[:, 1:], np.array(arrays), rtol=1e-15)
    # times are seconds since the first message (the network, at the first sample's time)
    np.testing.assert_allclose(table[:, 0], np.arange(N) * PERIOD_NS * 1e-9, atol=1e-12)
    with open(tmp_path / 'out' / 'inlet__waveform.csv') as f:
        wave = np.array(list(csv.reader(f))[1:], dtype=float)
    np.testing.assert_allclose(wave[:, 3], [1e-5, 2e-4, 1e-5])
    for png in ('probes.png', 'segment_a.png'):
        assert (tmp_path / 'out' / png).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_export_of_a_time_window_keeps_only_its_rows_and_reports_progress(tmp_path,
                                                                         monkeypatch):
    from hemo_ros.io import export
    arrays, _ = _recording(tmp_path / 'rec.mcap')
    monkeypatch.setattr(export, 'PROGRESS_EVERY', 10)
    lines = []
    export_mcap(tmp_path / 'rec.mcap', tmp_path / 'out', window=(0.21, 0.51),
                progress=lines.append)
    with open(tmp_path / 'out' / 'probes__m__pressure.csv') as f:
        table = np.array(list(csv.reader(f))[1:], dtype=float)
    np.testing.assert_allclose(table[:, 0], np.arange(11, 26) * PERIOD_NS * 1e-9, atol=1e-12)
    np.testing.assert_allclose(table[:, 1], [a[4] for a in arrays[11:26]], rtol=1e-15)
    assert lines and lines[0].startswith('decoded 10 of ')
    assert (tmp_path / 'out' / 'network.json').is_file()     # the description is always kept
    with pytest.raises(ValueError, match='no messages from 5 to 6 s'):
        export_mcap(tmp_path / 'rec.mcap', tmp_path / 'none', window=(5.0, 6.0))


@pytest.mark.parametrize('window,text', [(['--start', '1', '--end', '0.5'], 'start < end'),
                                         (['--start', 'nan'], 'start < end')])
def test_export_refuses_a_bad_window_before_reading(tmp_path, capsys, window, text):
    from hemo_ros.cli import main
    _recording(tmp_path / 'rec.mcap')
    assert main(['export', str(tmp_path / 'rec.mcap'), '--out-dir', str(tmp_path / 'o'),
                 *window]) == 1
    assert text in capsys.readouterr().err and not (tmp_path / 'o').exists()


def test_cli_export_prints_progress_and_writes_the_window(tmp_path, capsys):
    from hemo_ros.cli import main
    _recording(tmp_path / 'rec.mcap')
    assert main(['export', str(tmp_path / 'rec.mcap'), '--out-dir', str(tmp_path / 'o'),
                 '--end', '0.1']) == 0
    err = capsys.readouterr().err
    assert 'messages read from' in err and 'wrote' in err
    with open(tmp_path / 'o' / 'segments__a__pressure.csv') as f:
        assert len(list(csv.reader(f))) == 1 + 6       # t = 0, 0.02, ..., 0.1


def test_a_steady_vitals_axis_has_no_offset_and_a_span_of_two_percent():
    """Issue 26: a steady patient's heart rate read 1e-10+8.78411567 on vitals.png."""
    from hemo_ros.io.export import _steady_axis
    from hemo_ros.plotting import plt
    fig, (steady, varying) = plt.subplots(2, 1)
    steady.plot([0.0, 1.0, 2.0], [8.78411567, 8.78411567 + 1e-10, 8.78411567 + 2e-10])
    varying.plot([0.0, 1.0], [60.0, 80.0])
    for ax in (steady, varying):
        _steady_axis(ax)
    fig.canvas.draw()
    lo, hi = steady.get_ylim()
    assert hi - lo == pytest.approx(0.02 * 8.78411567, rel=1e-6)
    assert steady.yaxis.get_major_formatter().get_offset() == ''
    assert varying.get_ylim()[1] - varying.get_ylim()[0] > 20.0     # real changes: autoscaled
    plt.close(fig)


def test_export_refuses_an_empty_log(tmp_path):
    McapLogger(tmp_path / 'empty.mcap').close()
    with pytest.raises(ValueError, match='no messages'):
        export_mcap(tmp_path / 'empty.mcap', tmp_path / 'out')


def test_replay_reproduces_recorded_messages_on_schedule(ros_domain_id, tmp_path):
    arrays, t0 = _recording(tmp_path / 'rec.mcap')
    listener = Listener()
    try:
        listener.subscribe('probes/m/pressure', FluidPressure, qos.sensor_qos(200))
        listener.subscribe('/clock', Clock, qos.reliable_qos(200))
        rate = 2.0
        replay = NodeProcess({}, tmp_path / 'replay.log', module='hemo_ros.ros.tools',
                             extra_args=['replay', str(tmp_path / 'rec.mcap'), '--rate',
                                         str(rate), '--clock', '--wait-subscribers',
                                         '--delay', '20'])
        try:
            listener.wait_for(lambda: len(listener.messages('probes/m/pressure')) >= N * 0.9,
                              30, 'replayed probe messages')
            # late joiner: the latched network is replayed transient local
            listener.subscribe('network', String, qos.latched_qos())
            listener.wait_for(lambda: listener.messages('network'), 5, 'latched network')
            replay.proc.wait(20)
        finally:
            assert replay.stop() == 0, replay.output()
        got = listener.messages('probes/m/pressure')
        expected = {messages.stamp_ns(messages.stamp(t0 + k * PERIOD_NS)): a[4]
                    for k, a in enumerate(arrays)}
        for _, msg in got:       # each replayed message equals the recorded one
            assert msg.fluid_pressure == expected[messages.stamp_ns(msg.header.stamp)]
        stamps = [messages.stamp_ns(m.header.stamp) for _, m in got]
        assert stamps == sorted(stamps)
        # schedule: receive-time spacing follows the recorded 20 ms / rate; +-25 % allows for
        # scheduling noise on a shared machine. (Arrival times, not stamps: the replay keeps
        # the recorded stamps, so its wall-clock pacing shows only in when messages arrive;
        # the median ignores the odd late delivery.)
        rx = np.array([t for t, _ in got])
        spacing = np.median(np.diff(rx))
        assert spacing == pytest.approx(PERIOD_NS * 1e-9 / rate, rel=0.25)
        clock = [messages.stamp_ns(m.clock) for _, m in listener.messages('/clock')]
        assert clock[0] == t0 and set(stamps) <= set(clock)
        assert json.loads(listener.messages('network')[0][1].data)['segments'][0]['name'] == 'a'
    finally:
        listener.close()


def test_echo_topics_and_hz_on_a_looping_replay(ros_domain_id, tmp_path):
    arrays, _ = _recording(tmp_path / 'rec.mcap')
    replay = NodeProcess({}, tmp_path / 'replay.log', module='hemo_ros.ros.tools',
                         extra_args=['replay', str(tmp_path / 'rec.mcap'), '--loop',
                                     '--delay', '0.5'])
    try:
        end = time.monotonic() + 30
        while 'hemo-replay:' not in replay.output() and time.monotonic() < end:
            time.sleep(0.1)     # publishers exist once the replay announces itself
        assert 'hemo-replay:' in replay.output(), \
            f'replay did not announce itself within 30 s:\n{replay.output()}'
        topics = _tool('topics', '-t', '--wait', '4.0')
        assert '/segments/a/pressure [std_msgs/msg/Float64MultiArray]' in topics.stdout
        assert '/probes/m/pressure [sensor_msgs/msg/FluidPressure]' in topics.stdout
        echo = _tool('echo', 'segments/a/pressure', '-n', '2', '--timeout', '20')
        assert echo.returncode == 0, echo.stderr
        docs = [d for d in yaml.safe_load_all(echo.stdout) if d]
        assert len(docs) == 2
        assert docs[0]['layout']['dim'][0]['label'] == 'node'
        assert any(np.array_equal(docs[0]['data'], a) for a in arrays)
        latched = _tool('echo', 'network', '--once', '--timeout', '20')
        assert latched.returncode == 0, latched.stderr
        network = json.loads(yaml.safe_load(latched.stdout.split('---')[0])['data'])
        assert network == {'segments': [{'name': 'a'}]}          # the recorded description
        hz = _tool('hz', 'probes/m/pressure', '--duration', '4', '--window', '2')
        rates = [float(m) for m in re.findall(r'average rate: ([0-9.]+) Hz', hz.stdout)]
        # recorded at 50 Hz, replayed at rate 1 (the loop restart adds one short gap)
        assert rates and rates[-1] == pytest.approx(50.0, rel=0.2), hz.stdout
        missing = _tool('echo', 'no/such/topic', '--wait', '1')
        assert missing.returncode == 1 and 'not found' in missing.stderr
    finally:
        replay.stop()


def test_topics_echo_hz_with_default_waits_find_a_node_that_just_started(ros_domain_id,
                                                                          tmp_path):
    """Each tool is run with its defaults right after hemo_node says it is up: they wait
    until discovery has settled, not a fixed time (1.5 s listed only /parameter_events and
    /rosout in the issue)."""
    from ros_helpers import wait_for_output, write_test_case
    case = write_test_case(tmp_path)
    node = NodeProcess({'case': str(case), 'dt': 2e-3}, tmp_path / 'node.log')
    try:
        wait_for_output(node, 'case test_bifurcation.yaml', 60)
        t0 = time.monotonic()
        topics = _tool('topics')
        took = time.monotonic() - t0
        listed = set(topics.stdout.split())
        expected = {f'/segments/{s}/{q}' for s in ('parent', 'left', 'right')
                    for q in ('pressure', 'flow')} | {'/probes/mid/pressure', '/network',
                                                      '/diagnostics'}
        assert expected <= listed, topics.stdout
        assert took < 15.0            # bounded: 10 s of discovery at most, plus start-up
        echo = _tool('echo', 'probes/mid/pressure', '--once', '--timeout', '20')
        assert echo.returncode == 0 and 'fluid_pressure:' in echo.stdout, echo.stderr
        hz = _tool('hz', 'probes/mid/pressure', '--duration', '3', '--window', '2')
        rates = [float(m) for m in re.findall(r'average rate: ([0-9.]+) Hz', hz.stdout)]
        assert rates and rates[-1] == pytest.approx(50.0, rel=0.2), hz.stdout
    finally:
        assert node.stop() == 0


def test_tools_module_usage_message():
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, '-m', 'hemo_ros.ros.tools'], env=env,
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and '{replay,echo,topics,hz}' in r.stderr, r.stderr


@pytest.mark.parametrize('args, words', [
    (['replay', 'missing.mcap', '--delay', '0'], 'No such file'),
    (['replay', 'not_mcap.mcap', '--delay', '0'], 'not an MCAP file'),
    (['echo', 'no such/topic', '--wait', '0.1'], 'not a valid ROS topic name'),
    (['hz', '/bad//name', '--wait', '0.1'], 'not a valid ROS topic name'),
    (['echo', 'not_mcap.mcap'], 'not an MCAP file'),
])
def test_tools_refuse_bad_input_with_a_message(ros_domain_id, tmp_path, args, words):
    (tmp_path / 'not_mcap.mcap').write_text('hello')
    args = [str(tmp_path / a) if a.endswith('.mcap') else a for a in args]
    r = _tool(*args)
    assert r.returncode == 1 and words in r.stderr, r.stderr
    assert 'Traceback' not in r.stderr


def test_echo_of_a_log_without_the_topic_says_which_topics_it_has(tmp_path):
    path = tmp_path / 'run.mcap'
    _recording(path)
    r = _tool('echo', str(path), '--topic', '/nowhere')
    assert r.returncode == 1 and 'no message to print' in r.stderr and '/nowhere' in r.stderr
