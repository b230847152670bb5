"""The node's one way out (hemo_ros/ros/sink.py) and the Foxglove bridge, without a node."""
import math
import threading
import time

import pytest

pytest.importorskip('rclpy')
from rclpy.serialization import serialize_message  # noqa: E402
from std_msgs.msg import Float64, String  # noqa: E402

from hemo_ros.io import cdr  # noqa: E402
from hemo_ros.io.mcap_log import McapLogger  # noqa: E402
from hemo_ros.io.mcap_recover import read_mcap  # noqa: E402
from hemo_ros.ros.sink import Channel, Sink  # noqa: E402

FLOAT = 'std_msgs/msg/Float64'


class _Publisher:
    def __init__(self):
        self.sent = []

    def publish(self, data):
        self.sent.append(data)


class _Bridge:
    def __init__(self):
        self.sent = []

    def log(self, topic, type_name, data, t_ns):
        self.sent.append((topic, type_name, data, t_ns))


def _channel(topic='/bed7/vitals/heart_rate'):
    return Channel(topic, FLOAT, _Publisher())


def test_queued_messages_are_encoded_when_sent_and_go_to_all_three_in_order(tmp_path):
    log_path = tmp_path / 'sink.mcap'
    bridge, channel = _Bridge(), _channel()
    encoded = []

    def encoder(value):
        encoded.append(value)
        return cdr.float64(value)

    with McapLogger(log_path) as log:
        sink = Sink(log, bridge)
        for k in range(3):
            sink.put(channel, lambda k=k: encoder(float(k)), 10 + k)
        assert len(sink) == 3 and encoded == [] and channel.publisher.sent == []
        assert sink.flush() == 3
    expected = [cdr.float64(float(k)) for k in range(3)]
    assert encoded == [0.0, 1.0, 2.0] and channel.publisher.sent == expected
    assert bridge.sent == [('/bed7/vitals/heart_rate', FLOAT, d, 10 + k)
                           for k, d in enumerate(expected)]
    found = read_mcap(log_path)
    assert [(found.channels[m.channel_id].topic, m.log_time, m.data) for m in found.messages] \
        == [('/bed7/vitals/heart_rate', 10 + k, d) for k, d in enumerate(expected)]
    assert sink.sent == 3 and len(sink) == 0


def test_send_until_stops_at_the_deadline_and_a_backlog_goes_at_once():
    sink, channel = Sink(max_backlog=5), _channel()
    for k in range(4):
        sink.put(channel, cdr.float64(k), k)
    assert sink.send_until(time.monotonic() - 1.0) == 0 and len(sink) == 4
    assert sink.send_until(math.inf) == 4
    for k in range(6):                  # the sixth exceeds max_backlog: all six go out
        sink.put(channel, cdr.float64(k), k)
    assert len(sink) == 0 and len(channel.publisher.sent) == 10


def test_put_all_queues_in_order_and_a_backlog_goes_at_once():
    sink, channel = Sink(max_backlog=5), _channel()
    sink.put_all([(channel, cdr.float64(k), k) for k in range(3)])
    assert len(sink) == 3 and sink.send_until(math.inf) == 3
    sink.put_all([(channel, lambda k=k: cdr.float64(k), k) for k in range(6)])
    assert len(sink) == 0
    assert channel.publisher.sent == [cdr.float64(k) for k in (*range(3), *range(6))]


def test_per_item_publishers_have_no_event_handlers_the_node_wide_ones_keep_them():
    import rclpy

    from hemo_ros.ros.topics import BY_NAME, NETWORK, TopicSet
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('hemo_sink_test', context=context)
        topics = TopicSet(node, {'segment': ['aorta'], 'probe': ['radial']}, 10)
        per_item = [topics.get(BY_NAME['segments/{name}/pressure'], 'aorta'),
                    topics.get(BY_NAME['probes/{name}/pressure'], 'radial')]
        assert [len(c.publisher.event_handlers) for c in per_item] == [0, 0]
        assert len(topics.get(NETWORK).publisher.event_handlers) > 0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_send_serialises_a_message_once_and_record_only_logs(tmp_path):
    bridge, out = _Bridge(), Channel('/bed7/network', 'std_msgs/msg/String', _Publisher())
    inlet = Channel('/bed7/inlet/flow', FLOAT)            # an input: no publisher
    with McapLogger(tmp_path / 'x.mcap') as log:
        sink = Sink(log, bridge)
        sink.send(out, String(data='{}'), 5)
        sink.record(inlet, serialize_message(Float64(data=1e-4)), 6)
    assert out.publisher.sent == [serialize_message(String(data='{}'))]
    assert [b[0] for b in bridge.sent] == ['/bed7/network']        # inputs are not forwarded
    found = read_mcap(tmp_path / 'x.mcap')
    assert sorted(found.channels[m.channel_id].topic for m in found.messages) == [
        '/bed7/inlet/flow', '/bed7/network']


# ---- the Foxglove bridge ----------------------------------------------------------------
foxglove = pytest.importorskip('foxglove')


def _collect_later(url, topics, seconds, got):
    from hemo_ros.ros.foxglove_client import collect
    got.append(collect(url, topics, seconds))


def test_bridge_advertises_forwards_the_bytes_and_resends_the_latched_topic():
    from hemo_ros.io.mcap_log import message_definition
    from hemo_ros.ros.foxglove_bridge import FoxgloveBridge
    bridge = FoxgloveBridge(0, latched=('/bed7/network',))
    try:
        bridge.add_channel('/bed7/vitals/heart_rate', FLOAT)
        latched = serialize_message(String(data='{"segments": []}'))
        bridge.log('/bed7/network', 'std_msgs/msg/String', latched, 7)   # before any client
        assert bridge.topics == ['/bed7/network', '/bed7/vitals/heart_rate']
        got: list = []
        client = threading.Thread(target=_collect_later, args=(
            f'ws://127.0.0.1:{bridge.port}', None, 3.0, got))
        client.start()
        sent, k = [], 0
        while client.is_alive():           # until the client is done, whenever it subscribed
            sent.append((100 + k, cdr.float64(1.0 + k)))
            bridge.log('/bed7/vitals/heart_rate', FLOAT, sent[-1][1], sent[-1][0])
            k += 1
            time.sleep(0.02)
    finally:
        bridge.close()
        bridge.close()                                     # idempotent
    received = got[0]
    ch = received.channels['/bed7/vitals/heart_rate']
    assert (ch['encoding'], ch['schemaEncoding'], ch['schemaName']) == ('cdr', 'ros2msg', FLOAT)
    assert ch['schema'] == message_definition(FLOAT)
    assert received.messages['/bed7/network'] == [(7, latched)]
    heart_rate = received.messages['/bed7/vitals/heart_rate']      # the same bytes and times
    assert heart_rate and heart_rate == sent[sent.index(heart_rate[0]):][:len(heart_rate)]


def test_bridge_on_a_busy_port_says_how_to_fix_it():
    import socket

    from hemo_ros.ros.foxglove_bridge import FoxgloveBridge
    with socket.socket() as busy:
        busy.bind(('127.0.0.1', 0))
        busy.listen()
        with pytest.raises(ValueError, match='choose a free port'):
            FoxgloveBridge(busy.getsockname()[1])
