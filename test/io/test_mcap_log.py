"""McapLogger: files follow rosbag2's conventions and read back identically with two readers."""
import numpy as np
import pytest

pytest.importorskip('rclpy')
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402, F401
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import Float64, String  # noqa: E402

import hemo_ros.io.mcap_log as mcap_log  # noqa: E402
from hemo_ros.io.mcap_log import McapLogger, message_definition  # noqa: E402
from hemo_ros.ros import messages  # noqa: E402


def _sample_messages():
    """(topic, type, message, log_time_ns) covering every type the node writes."""
    rng = np.random.default_rng(4)
    out = []
    for k in range(5):
        t_ns = 1_000_000_000 + k * 20_000_000
        out.append(('segments/aorta/pressure', 'std_msgs/msg/Float64MultiArray',
                    messages.node_array(1.0e4 + rng.normal(size=17)), t_ns))
        out.append(('probes/mid/pressure', 'sensor_msgs/msg/FluidPressure',
                    messages.fluid_pressure(1.2e4 + k, t_ns, 'mid'), t_ns))
        out.append(('inlet/flow', 'std_msgs/msg/Float64', Float64(data=1e-4 * k), t_ns))
        out.append(('/clock', 'rosgraph_msgs/msg/Clock', Clock(clock=messages.stamp(t_ns)), t_ns))
    out.append(('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                messages.diagnostic_array('hemo_node: solver', 1, 'overruns',
                                          {'real_time_factor': 0.98, 'overruns': 3}, 2 * 10**9),
                2 * 10**9))
    out.append(('network', 'std_msgs/msg/String', String(data='{"segments": []}'), 10**9))
    out.append(('inlet/waveform', 'std_msgs/msg/Float64MultiArray',
                messages.waveform_message(np.linspace(0, 1, 5), np.full(5, 1e-4)), 10**9))
    return out


def read_decoded(path):
    """[(schema, channel, message, decoded)] via mcap_ros2's decoder."""
    with open(path, 'rb') as f:
        return list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())


def _write(path, items, definition=message_definition):
    with McapLogger(path, serialize=serialize_message, definition=definition) as log:
        for topic, type_name, msg, t_ns in items:
            log.write(topic, type_name, msg, t_ns)


def test_definition_concatenates_dependencies_like_rosbag2():
    text = message_definition('sensor_msgs/msg/FluidPressure')
    sections = text.split('=' * 80 + '\n')
    assert 'float64 variance' in sections[0] and 'MSG:' not in sections[0]
    assert [s.splitlines()[0] for s in sections[1:]] == ['MSG: std_msgs/Header',
                                                         'MSG: builtin_interfaces/Time']


def test_file_header_schemas_and_channels(tmp_path):
    path = tmp_path / 'run.mcap'
    _write(path, _sample_messages())
    with open(path, 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
    names = {s.name for s in summary.schemas.values()}
    assert names == {'std_msgs/msg/Float64MultiArray', 'sensor_msgs/msg/FluidPressure',
                     'std_msgs/msg/Float64', 'rosgraph_msgs/msg/Clock',
                     'diagnostic_msgs/msg/DiagnosticArray', 'std_msgs/msg/String'}
    assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
    assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
    assert all('offered_qos_profiles' in c.metadata for c in summary.channels.values())


def test_mcap_ros2_reader_returns_written_bytes_and_values(tmp_path):
    path = tmp_path / 'run.mcap'
    items = _sample_messages()
    _write(path, items)
    got = read_decoded(path)
    assert len(got) == len(items)
    by_key = {(c.topic, m.log_time): (s, m, d) for s, c, m, d in got}
    for topic, type_name, msg, t_ns in items:
        schema, raw, decoded = by_key[(topic, t_ns)]
        assert schema.name == type_name
        # the CDR on disk decodes, with rclpy, to the message written (the bytes themselves
        # differ between two serialisations only in uninitialised CDR padding)
        assert deserialize_message(raw.data, type(msg)) == msg
        if type_name == 'std_msgs/msg/Float64MultiArray':
            np.testing.assert_array_equal(decoded.data, np.asarray(msg.data))
            assert [d.label for d in decoded.layout.dim] == [d.label for d in msg.layout.dim]
        elif type_name == 'sensor_msgs/msg/FluidPressure':
            assert decoded.fluid_pressure == msg.fluid_pressure
            assert decoded.header.stamp.nanosec == msg.header.stamp.nanosec
        elif type_name == 'diagnostic_msgs/msg/DiagnosticArray':
            assert [(kv.key, kv.value) for kv in decoded.status[0].values] == \
                [(kv.key, kv.value) for kv in msg.status[0].values]


def test_rosbags_anyreader_decodes_identically(tmp_path):
    from rosbags.highlevel import AnyReader
    path = tmp_path / 'run.mcap'
    items = _sample_messages()
    _write(path, items)
    with AnyReader([path]) as reader:
        decoded = [(c.topic, t, reader.deserialize(raw, c.msgtype), raw)
                   for c, t, raw in reader.messages()]
    assert len(decoded) == len(items)
    lookup = {(topic, t): (msg, type_name) for topic, type_name, msg, t in items}
    for topic, t, rmsg, raw in decoded:
        msg, type_name = lookup[(topic, t)]
        # round trip through rclpy equals the original message
        assert deserialize_message(raw, type(msg)) == msg
        if type_name == 'std_msgs/msg/Float64MultiArray':
            np.testing.assert_array_equal(rmsg.data, np.asarray(msg.data))
            assert rmsg.layout.dim[0].label == msg.layout.dim[0].label
        elif type_name == 'std_msgs/msg/Float64':
            assert rmsg.data == msg.data
        elif type_name == 'rosgraph_msgs/msg/Clock':
            assert (rmsg.clock.sec, rmsg.clock.nanosec) == (msg.clock.sec, msg.clock.nanosec)


def test_introspection_fallback_definitions_decode(tmp_path, monkeypatch):
    """Without shipped .msg files io/ says which file is missing; the definitions the ROS side
    rebuilds from introspection still decode."""
    monkeypatch.setattr(mcap_log, '_share_dirs', lambda pkg: [])
    with pytest.raises(ValueError, match='no KeyValue.msg|no DiagnosticArray.msg'):
        message_definition('diagnostic_msgs/msg/DiagnosticArray')
    text = messages.message_definition('diagnostic_msgs/msg/DiagnosticArray')
    assert 'MSG: diagnostic_msgs/KeyValue' in text and 'byte level' in text
    path = tmp_path / 'fallback.mcap'
    items = _sample_messages()
    _write(path, items, messages.message_definition)
    got = read_decoded(path)
    diag = [d for s, c, m, d in got if c.topic == '/diagnostics'][0]
    assert diag.status[0].values[1].value == '3'


def test_dict_messages_and_closed_logger(tmp_path):
    path = tmp_path / 'dict.mcap'
    log = McapLogger(path)
    log.write('inlet/flow', 'std_msgs/msg/Float64', {'data': 2.5e-4}, 5)
    log.close()
    log.close()  # idempotent
    with pytest.raises(ValueError, match='closed'):
        log.write('inlet/flow', 'std_msgs/msg/Float64', {'data': 1.0}, 6)
    ((_, _, m, _),) = read_decoded(path)
    assert deserialize_message(m.data, Float64) == Float64(data=2.5e-4)


def test_dependencies_are_read_from_the_msg_text():
    text = ('# a comment\nstd_msgs/Header header  # stamped\nint32 LIMIT=3\n'
            'Point[<=4] points\ngeometry_msgs/msg/Vector3 v\nstring<=8[] names\n'
            'float64[3] xyz\nHeader legacy\n')
    assert mcap_log._dependencies('pkg', text) == ['std_msgs/Header', 'pkg/Point',
                                                   'geometry_msgs/Vector3']


def test_objects_need_a_serializer(tmp_path):
    with McapLogger(tmp_path / 'x.mcap') as log:
        with pytest.raises(TypeError, match='serialize='):
            log.write('a', 'std_msgs/msg/Float64', Float64(data=1.0), 1)
        log.write('a', 'std_msgs/msg/Float64', serialize_message(Float64(data=1.0)), 1)


def test_type_mismatch_and_bad_names(tmp_path):
    with McapLogger(tmp_path / 'x.mcap', serialize=serialize_message) as log:
        log.write('a', 'std_msgs/msg/Float64', Float64(data=1.0), 1)
        with pytest.raises(ValueError, match='logged as'):
            log.write('a', 'std_msgs/msg/String', String(data='x'), 2)
        with pytest.raises(ValueError, match='pkg/msg/Type'):
            log.write('b', 'Float64', Float64(data=1.0), 3)
