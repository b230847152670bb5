"""Crash-safe MCAP logs: time-closed chunks, split files, reading and recovering unclosed files.

The end-to-end test SIGKILLs a real hemo_node subprocess logging to MCAP and reads what it left
with every project tool and, after ``hemo-sim recover``, with the standard readers.
"""
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip('rclpy')
from mcap.reader import make_reader  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402

from hemo_ros.cli import main as sim_main  # noqa: E402
from hemo_ros.io import cdr  # noqa: E402
from hemo_ros.io.mcap_log import McapLogger, split_path  # noqa: E402
from hemo_ros.io.mcap_recover import read_mcap, write_indexed  # noqa: E402
from hemo_ros.ros import messages, qos  # noqa: E402

from ros_helpers import REPO, Listener, NodeProcess, write_test_case  # noqa: E402

_FLUID = 'sensor_msgs/msg/FluidPressure'


def _write(log, k):
    log.write('probes/mid/pressure', _FLUID, cdr.fluid_pressure(1e4 + k, k * 10**7, 'mid'),
              k * 10**7)


def _standard_readers_count(path):
    """Messages seen by mcap's indexed reader (summary required) and by rosbags."""
    from rosbags.highlevel import AnyReader
    with open(path, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes
        n_mcap = len(list(reader.iter_messages()))
        assert summary.statistics.message_count == n_mcap
    with AnyReader([path]) as reader:
        n_rosbags = sum(1 for _ in reader.messages())
    return n_mcap, n_rosbags


def test_open_chunk_reaches_the_file_within_the_interval(tmp_path):
    """Without close(), a copy of the file taken 0.6 s after the last write holds every
    message (interval 0.25 s); an indexed reader sees nothing in it, read_mcap sees all."""
    path = tmp_path / 'live.mcap'
    log = McapLogger(path, chunk_interval_s=0.25)
    try:
        for k in range(300):
            _write(log, k)
        time.sleep(0.6)
        shutil.copy(path, tmp_path / 'copy.mcap')
    finally:
        log.close()
    found = read_mcap(tmp_path / 'copy.mcap')
    assert not found.complete and len(found.messages) == 300
    assert 'incomplete MCAP' in found.report() and 'recovered 300 messages' in found.report()
    values = [deserialize_message(m.data, FluidPressure).fluid_pressure for m in found.messages]
    assert values == [1e4 + k for k in range(300)]
    assert read_mcap(path).complete and len(read_mcap(path).messages) == 300


def test_truncated_file_recovers_every_complete_chunk(tmp_path):
    path = tmp_path / 'run.mcap'
    with McapLogger(path, chunk_size=2000, chunk_interval_s=0) as log:
        for k in range(500):
            _write(log, k)
    data = path.read_bytes()
    whole = read_mcap(path)
    assert whole.complete and len(whole.messages) == 500
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])            # half the file: chunks plus a torn one
    found = read_mcap(cut)
    assert not found.complete and 0 < len(found.messages) < 500
    assert found.end <= len(data) // 2 and f'of {len(data) // 2}' in found.report()
    # the recovered messages are the first ones written, unchanged
    assert [m.data for m in found.messages] == [m.data for m in whole.messages][
        :len(found.messages)]
    out = write_indexed(found, tmp_path / 'fixed.mcap')
    assert _standard_readers_count(out) == (len(found.messages),) * 2
    with pytest.raises(ValueError, match='not an MCAP'):
        (tmp_path / 'junk.mcap').write_bytes(b'hello')
        read_mcap(tmp_path / 'junk.mcap')


def test_split_by_duration_and_size_gives_complete_files(tmp_path):
    path = tmp_path / 'run.mcap'
    with McapLogger(path, max_duration_s=1.0) as log:         # log times 0 .. 2.99 s
        for k in range(300):
            _write(log, k)
    assert log.paths == [split_path(path, i) for i in range(3)]
    counts = [len(read_mcap(p).messages) for p in log.paths]
    assert counts == [100, 100, 100] and all(read_mcap(p).complete for p in log.paths)
    with McapLogger(tmp_path / 'big.mcap', max_size_bytes=20_000, chunk_size=4096) as log:
        for k in range(2000):
            _write(log, k)
    sizes = [p.stat().st_size for p in log.paths]
    assert len(log.paths) > 2
    # a file is cut at the first message after it reached the limit: one chunk over at most
    assert all(s < 20_000 + 3 * 4096 + 4000 for s in sizes)
    assert sum(len(read_mcap(p).messages) for p in log.paths) == 2000
    with pytest.raises(ValueError, match='max_size_bytes must be >= 0'):
        McapLogger(tmp_path / 'x.mcap', max_size_bytes=-1)


def _cli(*args, module='hemo_ros.cli', timeout=60):
    env = dict(os.environ, PYTHONPATH=str(REPO), PYTHONUNBUFFERED='1')
    return subprocess.run([sys.executable, '-m', module, *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_sigkill_of_a_logging_node_loses_at_most_the_last_second(ros_domain_id, tmp_path):
    """A real-time node logging to MCAP is SIGKILLed after about 6 s. The newest probe stamp
    a listener received just before the kill is at most mcap_chunk_interval_s (1 s) plus
    0.5 s (flush thread wake-up and a loaded 2-core machine) newer than the newest logged.
    Every tool reads the file and says it was recovered; hemo-sim recover makes it whole."""
    case = write_test_case(tmp_path)
    log = tmp_path / 'killed.mcap'
    listener = Listener()
    try:
        listener.subscribe('probes/mid/pressure', FluidPressure, qos.sensor_qos(100))
        node = NodeProcess({'case': str(case), 'dt': 2e-3, 'mcap_path': str(log)},
                           tmp_path / 'node.log')
        listener.wait_for(lambda: len(listener.messages('probes/mid/pressure')) > 300, 60,
                          'six seconds of probe messages')
        last_rx = messages.stamp_ns(listener.messages('probes/mid/pressure')[-1][1].header.stamp)
        assert node.stop(signal.SIGKILL) == -signal.SIGKILL
    finally:
        listener.close()
    found = read_mcap(log)
    assert not found.complete and len(found.messages) > 100
    probe = [m for m in found.messages
             if found.channels[m.channel_id].topic == '/probes/mid/pressure']
    lost_s = (last_rx - probe[-1].log_time) * 1e-9
    assert lost_s < 1.5, f'{lost_s:.2f} s of the log lost at SIGKILL'
    # every project reader copes and says what it recovered
    res = _cli('export', str(log), '--out-dir', str(tmp_path / 'export'))
    assert res.returncode == 0, res.stderr
    assert f'recovered {len(found.messages)} messages' in res.stderr
    assert (tmp_path / 'export' / 'probes__mid__pressure.csv').is_file()
    res = _cli('echo', str(log), '--topic', 'probes/mid/pressure', '-n', '2',
               module='hemo_ros.ros.tools')
    assert res.returncode == 0 and res.stdout.count('fluid_pressure:') == 2, res.stderr
    assert 'incomplete MCAP' in res.stderr and 'the readable data end at byte' in res.stderr
    from hemo_ros.ros.tools import read_ros2_log
    channels, msgs = read_ros2_log(str(log))
    assert len(msgs) == len(found.messages)
    # hemo-sim recover: a complete, indexed file that standard readers open
    out = tmp_path / 'recovered.mcap'
    assert sim_main(['recover', str(log), '-o', str(out)]) == 0
    assert _standard_readers_count(out) == (len(found.messages),) * 2
    assert read_mcap(out).complete


def test_node_splits_its_log_by_duration(ros_domain_id, tmp_path):
    """mcap_max_duration_s:=1.0 on a 3 s simulated run (realtime:=false, log time = simulated
    time): run_0.mcap, run_1.mcap, ... each complete, none spanning more than 1 s."""
    log = tmp_path / 'run.mcap'
    node = NodeProcess({'case': str(write_test_case(tmp_path)), 'dt': 2e-3, 'realtime': False,
                        'max_sim_time': 3.0, 'mcap_path': str(log),
                        'mcap_max_duration_s': 1.0}, tmp_path / 'node.log')
    try:
        from ros_helpers import wait_for_output
        wait_for_output(node, 'reached max_sim_time', 120)
    finally:
        assert node.stop(signal.SIGINT) == 0, node.output()
    parts = sorted(tmp_path.glob('run_*.mcap'), key=lambda p: int(p.stem.split('_')[1]))
    assert [p.name for p in parts] == [split_path(log, i).name for i in range(len(parts))]
    assert len(parts) >= 3 and not log.exists()
    found = [read_mcap(p) for p in parts]
    assert all(f.complete for f in found)
    for f in found[:-1]:
        times = [m.log_time for m in f.messages if f.channels[m.channel_id].topic != '/network']
        assert (max(times) - min(times)) * 1e-9 < 1.0
    # every file opens on its own: it carries the schemas and channels it uses
    assert all(_standard_readers_count(p)[0] == len(f.messages) for p, f in zip(parts, found))
