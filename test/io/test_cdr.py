"""hemo_ros.io.cdr against rclpy's serialiser, on many sizes, values and strings."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure
from std_msgs.msg import Float64MultiArray

from hemo_ros.io import cdr
from hemo_ros.ros import messages


def assert_same_bytes(ours: bytes, theirs: bytes) -> None:
    """Equal length and equal bytes, except alignment padding.

    rclpy (Fast CDR) leaves padding bytes uninitialised: the same message serialised twice can
    carry different garbage there (seen: b'_:', b'dl_' after the label 'node'). Ours are
    zero, so a byte may differ only where ours is zero; the hand-written layout of
    test_node_array_known_bytes pins where the padding is.
    """
    assert len(ours) == len(theirs)
    diff = [i for i in range(len(ours)) if ours[i] != theirs[i]]
    assert all(ours[i] == 0 for i in diff), f'non-padding bytes differ at {diff}'


@pytest.mark.parametrize('n', [0, 1, 2, 3, 4, 7, 8, 9, 16, 31, 100, 1001])
def test_node_array_equals_rclpy(n):
    rng = np.random.default_rng(n)
    for values in (rng.normal(1.2e4, 3e3, n), rng.normal(0.0, 1e-4, n),
                   np.array([np.inf, -np.inf, np.nan, 0.0, -0.0, 5e-324, 1.7e308] * n)[:n]):
        ours = cdr.node_array(values)
        assert_same_bytes(ours, serialize_message(messages.node_array(values)))
        back = deserialize_message(ours, Float64MultiArray)
        assert [(d.label, d.size, d.stride) for d in back.layout.dim] == [('node', n, n)]
        np.testing.assert_array_equal(np.asarray(back.data), values)


def test_node_array_known_bytes():
    """The layout written out by hand from the CDR rules, zero padding included."""
    expected = bytes.fromhex(
        '00010000' '01000000' '05000000' '6e6f6465' '00000000'   # header, 1 dim, 'node\0' pad
        '02000000' '02000000' '00000000' '02000000'              # size, stride, offset, n
        '000000000000f03f' '0000000000000040')                   # 1.0, 2.0
    assert cdr.node_array(np.array([1.0, 2.0])) == expected


def test_node_array_converts_dtype_and_layout():
    ints = np.arange(5)
    assert cdr.node_array(ints) == cdr.node_array(ints.astype(float))
    strided = np.arange(10.0)[::2]
    assert cdr.node_array(strided) == cdr.node_array(strided.copy())


@pytest.mark.parametrize('labels', [('channel', 'sample'), ('', ''), ('a', 'abcd'),
                                    ('abcdefg', 'x' * 9)])
@pytest.mark.parametrize('n', [1, 2, 5, 64])
def test_two_row_arrays_equal_rclpy(labels, n):
    rng = np.random.default_rng(n)
    r, u = rng.random(n), rng.normal(size=n)
    msg = messages.profile_array(r, u)
    for dim, label in zip(msg.layout.dim, labels):
        dim.label = label
    msg.layout.data_offset = 3
    dims = [(d.label, d.size, d.stride) for d in msg.layout.dim]
    ours = cdr.float64_multi_array(dims, np.stack([r, u]), data_offset=3)
    assert_same_bytes(ours, serialize_message(msg))
    back = deserialize_message(ours, Float64MultiArray)
    assert back.layout.data_offset == 3
    np.testing.assert_array_equal(np.asarray(back.data), np.concatenate([r, u]))


@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'abcd', 'mid', 'aortic_arch_I_mid',
                                      'x' * 13, 'posterior_interosseous_R_mid', 'ü-probe'])
@pytest.mark.parametrize('t_ns', [0, 5, 999_999_999, 1_000_000_000, 1_797_422_348_775_548_617])
def test_fluid_pressure_equals_rclpy(frame_id, t_ns):
    for p in (12345.678, -1.0e-3, 0.0, 2.0e5):
        ours = cdr.fluid_pressure(p, t_ns, frame_id)
        assert_same_bytes(ours, serialize_message(messages.fluid_pressure(p, t_ns, frame_id)))
        back = deserialize_message(ours, FluidPressure)
        assert (back.fluid_pressure, back.variance, back.header.frame_id) == (p, 0.0, frame_id)
        assert messages.stamp_ns(back.header.stamp) == t_ns


@pytest.mark.parametrize('t_ns', [0, 1, 1_234_567_891_234, 2**31 * 1_000_000_000 - 1])
def test_clock_equals_rclpy(t_ns):
    assert cdr.clock(t_ns) == serialize_message(Clock(clock=messages.stamp(t_ns)))


def test_profile_array_equals_rclpy():
    r, u = np.linspace(0.0, 3e-3, 9), np.linspace(0.5, 0.0, 9) ** 2
    ours = cdr.profile_array(r, u)
    assert_same_bytes(ours, serialize_message(messages.profile_array(r, u)))
    back = deserialize_message(ours, Float64MultiArray)
    assert [(d.label, d.size, d.stride) for d in back.layout.dim] == [('channel', 2, 18),
                                                                       ('sample', 9, 9)]
