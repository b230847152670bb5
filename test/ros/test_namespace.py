"""A namespaced hemo_node logs every channel under the name the live graph shows (rosbag2's
convention), and the log readers (export, WFDB record, hemo-echo, hemo-replay's filter) find
their topics in such a log as in an old one of relative names. The same node describes every
parameter of its table through rcl_interfaces/srv/DescribeParameters."""
import time

import pytest

pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402

from hemo_ros.io.export import (  # noqa: E402
    export_mcap,
    node_namespace,
    relative_topic,
    same_topic,
)
from hemo_ros.io.mcap_recover import read_mcap  # noqa: E402
from hemo_ros.ros import qos  # noqa: E402
from hemo_ros.ros.parameters import PARAMETERS  # noqa: E402

from ros_helpers import Listener, NodeProcess, write_test_case  # noqa: E402

NS = '/bed7'
HIDDEN = {'/rosout', '/parameter_events'}


def _graph_topics(listener: Listener, timeout: float = 30.0) -> set[str]:
    """Names of the topics hemo_node in NS publishes or subscribes, as the graph shows them
    (once its network and scenario input are seen and the set holds for 0.5 s)."""
    node, last = listener.node, None
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            pubs = node.get_publisher_names_and_types_by_node('hemo_node', NS)
            subs = node.get_subscriber_names_and_types_by_node('hemo_node', NS)
        except Exception:  # noqa: BLE001 - node not discovered yet
            pubs = subs = []
        names = {n for n, _ in pubs + subs} - HIDDEN
        if names == last and {f'{NS}/network', f'{NS}/scenario/action'} <= names:
            return names
        last = names
        time.sleep(0.5)
    raise AssertionError(f'hemo_node not seen in {NS} after {timeout:g} s')


@pytest.fixture(scope='module')
def namespaced_log(tmp_path_factory, ros_domain_id):
    """(MCAP path, live topic names, {parameter: descriptor}) of the test case's node started
    with __ns:=/bed7."""
    tmp = tmp_path_factory.mktemp('bed7')
    log = tmp / 'bed7.mcap'
    listener = Listener()
    node = NodeProcess({'case': str(write_test_case(tmp)), 'dt': 2e-3, 'realtime': False,
                        'max_sim_time': 0.3, 'mcap_path': str(log)}, tmp / 'node.log',
                       extra_args=['--ros-args', '-r', f'__ns:={NS}'])
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    try:
        live = _graph_topics(listener)
        listener.wait_for(lambda: listener.messages('/diagnostics'), 30, '/diagnostics')
        names = [spec.name for spec in PARAMETERS]
        described = listener.describe_parameters(f'{NS[1:]}/hemo_node', names)
    finally:
        listener.close()
        code = node.stop()
    assert code == 0, node.output()
    return log, live, dict(zip(names, described))


def test_every_channel_has_the_name_the_live_graph_shows(namespaced_log):
    log, live, _ = namespaced_log
    found = read_mcap(log)
    channels = {c.topic for c in found.channels.values()}
    assert {f'{NS}/probes/mid/pressure', f'{NS}/network', f'{NS}/segments/parent/flow',
            f'{NS}/inlet/waveform', '/diagnostics', '/clock'} <= channels
    assert channels == live


def test_export_finds_the_topics_of_a_namespaced_log(namespaced_log, tmp_path):
    log, _, _ = namespaced_log
    names = {p.name for p in export_mcap(log, tmp_path)}
    assert {'network.json', 'probes__mid__pressure.csv', 'segments__parent__flow.csv',
            'diagnostics.csv', 'probes.png', 'segment_parent.png'} <= names


def test_names_of_old_and_new_logs():
    assert node_namespace(['/bed7/probes/mid/pressure', '/bed7/network']) == '/bed7/'
    assert node_namespace(['/network', '/diagnostics']) == '/'
    assert node_namespace(['network', 'probes/mid/pressure']) == ''      # an old log
    assert relative_topic('/bed7/probes/mid/pressure', '/bed7/') == 'probes/mid/pressure'
    assert relative_topic('/diagnostics', '/bed7/') == '/diagnostics'
    assert relative_topic('probes/mid/pressure', '') == 'probes/mid/pressure'
    assert same_topic('/bed7/probes/mid/pressure', 'probes/mid/pressure')
    assert same_topic('probes/mid/pressure', '/bed7/probes/mid/pressure')
    assert same_topic('/bed7/network', '/bed7/network')
    assert not same_topic('/bed7/network', '/bed8/network')
    assert not same_topic('/bed7/probes/mid/pressure', 'mid/pressure/x')


def test_every_parameter_is_described_with_its_range(namespaced_log):
    """What ``ros2 param describe`` shows: the table's description, range and read-only."""
    _, _, described = namespaced_log
    for spec in PARAMETERS:
        d = described[spec.name]
        assert d.description and (d.name, d.description, d.read_only) == (
            spec.name, spec.description, not spec.live), spec.name
        ranges = [(r.from_value, r.to_value) for r in (*d.floating_point_range,
                                                       *d.integer_range)]
        assert ranges == ([] if spec.lo is None else [(spec.lo, spec.hi)]), spec.name
