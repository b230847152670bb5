"""foxglove_port: a real hemo_node serves its topics to a Foxglove WebSocket client.

The client (hemo_ros.ros.foxglove_client, on the ``websockets`` package) speaks the Foxglove
WebSocket protocol as the Foxglove app does; the payloads must be the bytes the node logs.
"""
import json
import socket

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('foxglove')
from rclpy.serialization import deserialize_message  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

from hemo_ros.io.mcap_log import message_definition  # noqa: E402
from hemo_ros.io.mcap_recover import read_mcap  # noqa: E402
from hemo_ros.ros.foxglove_client import collect  # noqa: E402

from ros_helpers import REPO, NodeProcess, wait_for_output, write_test_case  # noqa: E402

EXPECTED = {     # resolved names, as a ROS bridge advertises them
    **{f'/segments/{s}/{q}': 'std_msgs/msg/Float64MultiArray'
       for s in ('parent', 'left', 'right') for q in ('pressure', 'flow')},
    '/probes/mid/pressure': 'sensor_msgs/msg/FluidPressure',
    '/probes/left_end/pressure': 'sensor_msgs/msg/FluidPressure',
    '/network': 'std_msgs/msg/String',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}


def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_node_advertises_every_topic_with_ros2msg_schema_and_logged_cdr(ros_domain_id,
                                                                          tmp_path):
    port = _free_port()
    log = tmp_path / 'run.mcap'
    node = NodeProcess({'case': str(write_test_case(tmp_path)), 'dt': 2e-3,
                        'foxglove_port': port, 'mcap_path': str(log)}, tmp_path / 'node.log')
    try:
        wait_for_output(node, f'Foxglove at ws://127.0.0.1:{port}', 60)
        got = collect(f'ws://127.0.0.1:{port}', topics=['/probes/mid/pressure',
                                                         '/segments/parent/pressure', '/network'],
                      seconds=4.0)
    finally:
        assert node.stop() == 0, node.output()
    assert got.server.get('op') == 'serverInfo'
    for topic, type_name in EXPECTED.items():
        ch = got.channels[topic]
        assert (ch['encoding'], ch['schemaEncoding'], ch['schemaName']) == \
            ('cdr', 'ros2msg', type_name)
        assert ch['schema'] == message_definition(type_name)     # the schema the MCAP stores
    probes = got.messages['/probes/mid/pressure']
    assert len(probes) > 100                      # 50 Hz for ~4 s
    msg = deserialize_message(probes[-1][1], FluidPressure)
    assert 8e3 < msg.fluid_pressure < 25e3 and msg.header.frame_id == 'mid'
    arrays = [deserialize_message(d, Float64MultiArray)
              for _, d in got.messages['/segments/parent/pressure']]
    assert arrays and arrays[-1].layout.dim[0].label == 'node'
    # the latched network description reaches a client that connects later
    network = json.loads(deserialize_message(got.messages['/network'][0][1], String).data)
    assert 'segments' in json.dumps(network)
    # the same bytes, with the same log times, as the MCAP log holds
    found = read_mcap(log)
    logged = {(m.log_time, m.data) for m in found.messages
              if found.channels[m.channel_id].topic == '/probes/mid/pressure'}
    assert set(probes) <= logged
    # one topic table: the log's output channels are the ones the bridge advertised
    outputs = {c.topic for c in found.channels.values()} - {
        '/inlet/waveform', '/inlet/flow', '/scenario/action'}
    assert outputs == set(got.channels)



def test_shipped_layout_panels_show_the_default_node(ros_domain_id, tmp_path):
    """config/foxglove/hemo_node.json against the default node: every panel whose topics the
    node advertises gets messages and is drawn (the vitals panels once the node has them)."""
    from bench.foxglove_view import panels, render
    layout = json.loads((REPO / 'config' / 'foxglove' / 'hemo_node.json').read_text())
    port = _free_port()
    node = NodeProcess({'foxglove_port': port, 'case': 'default.yaml'}, tmp_path / 'node.log')
    try:
        wait_for_output(node, f'Foxglove at ws://127.0.0.1:{port}', 60)
        topics = sorted({t for p in panels(layout) for t in p.topics()})
        got = collect(f'ws://127.0.0.1:{port}', topics, seconds=4.0)
    finally:
        assert node.stop() == 0, node.output()
    used = render(layout, got, tmp_path / 'view.png')
    assert (tmp_path / 'view.png').stat().st_size > 10_000
    for panel in panels(layout):
        if any(t in got.channels for t in panel.topics()):
            assert used[panel.id] > 0, panel.id
    shown = {p.id for p in panels(layout) if used[p.id]}
    assert {'Plot!probes', 'Plot!segpressure', 'Plot!segflow',
            'DiagnosticSummary!solver'} <= shown
    # the index plots draw whole arrays: one value per node of the segment
    n_nodes = len(deserialize_message(got.messages['/segments/parent/pressure'][-1][1],
                                      Float64MultiArray).data)
    assert n_nodes > 2


def test_adult_layout_panels_show_the_default_node(ros_domain_id, tmp_path):
    """config/foxglove/adult.json against hemo_node's default (the adult with a heart): the
    arterial, heart-chamber, LV-volume and bedside-monitor panels get messages and are drawn."""
    from bench.foxglove_view import panels, render
    layout = json.loads((REPO / 'config' / 'foxglove' / 'adult.json').read_text())
    port = _free_port()
    node = NodeProcess({'foxglove_port': port}, tmp_path / 'node.log')
    try:
        wait_for_output(node, f'Foxglove at ws://127.0.0.1:{port}', 90)
        wait_for_output(node, 'patient live', 90)
        topics = sorted({t for p in panels(layout) for t in p.topics()})
        got = collect(f'ws://127.0.0.1:{port}', topics, seconds=4.0)
    finally:
        assert node.stop() == 0, node.output()
    used = render(layout, got, tmp_path / 'view.png')
    shown = {p.id for p in panels(layout) if used[p.id]}
    assert {'Plot!probes', 'Plot!heart', 'Plot!lvvolume', 'DiagnosticSummary!solver',
            'Plot!ecg', 'Plot!abp', 'Plot!pleth'} <= shown


def test_port_in_use_stops_the_node_with_the_reason(ros_domain_id, tmp_path):
    with socket.socket() as busy:
        busy.bind(('127.0.0.1', 0))
        busy.listen()
        port = busy.getsockname()[1]
        node = NodeProcess({'case': str(write_test_case(tmp_path)), 'foxglove_port': port},
                           tmp_path / 'node.log')
        node.proc.wait(60)
        assert node.stop() == 1
    out = node.output()
    assert f'foxglove_port {port} on 127.0.0.1' in out and 'choose a free port' in out, out
    assert 'Traceback' not in out
