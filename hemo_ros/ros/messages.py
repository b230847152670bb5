"""hemo_node's standard ROS 2 messages: built as objects, their types and definitions.

The ROS side of what :mod:`hemo_ros.io` does without ROS: message objects for the layouts of
:mod:`hemo_ros.io.messages` (the node itself sends the CDR bytes of :mod:`hemo_ros.io.cdr`,
equal to what ``rclpy.serialization`` makes of these), the Python class of a type name, and
the ``.msg`` definition of a type, rebuilt from the class when no ``.msg`` file is installed.
"""
from __future__ import annotations

import importlib
import re
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from sensor_msgs.msg import FluidPressure
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from hemo_ros.io import mcap_log
from hemo_ros.io.mcap_log import split_type_name

_PRIMITIVES = {
    'boolean': 'bool', 'octet': 'byte', 'char': 'char', 'float': 'float32', 'double': 'float64',
    'int8': 'int8', 'uint8': 'uint8', 'int16': 'int16', 'uint16': 'uint16', 'int32': 'int32',
    'uint32': 'uint32', 'int64': 'int64', 'uint64': 'uint64', 'string': 'string',
    'wstring': 'wstring',
}


def stamp(time_ns: int) -> Time:
    """``builtin_interfaces/Time`` from integer nanoseconds."""
    return Time(sec=int(time_ns // 1_000_000_000), nanosec=int(time_ns % 1_000_000_000))


def stamp_ns(t: Time) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def node_array(values: np.ndarray) -> Float64MultiArray:
    """Float64MultiArray of one value per mesh node, dim labelled ``node``.

    Parameters
    ----------
    values : ndarray, shape (nnodes,)
        Pressure [Pa] or flow [m^3/s] along a segment.
    """
    n = int(values.shape[0])
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='node', size=n, stride=n)]
    msg.data = np.asarray(values, dtype=np.float64)
    return msg


def profile_array(r: np.ndarray, u: np.ndarray) -> Float64MultiArray:
    """2 x N velocity-profile message (dims ``channel`` = [r, u], ``sample``).

    Parameters
    ----------
    r : ndarray, shape (N,)
        Radii from the axis to the wall [m].
    u : ndarray, shape (N,)
        Axial velocity at those radii [m/s].
    """
    return _two_rows(r, u)


def waveform_message(t: np.ndarray, q: np.ndarray) -> Float64MultiArray:
    """2 x N inlet-waveform message (dims ``channel`` = [t, q], ``sample``).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times within one cycle [s], from 0 to the period.
    q : ndarray, shape (N,)
        Inlet flow [m^3/s].
    """
    return _two_rows(t, q)


def _two_rows(a: np.ndarray, b: np.ndarray) -> Float64MultiArray:
    n = len(a)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='channel', size=2, stride=2 * n),
                      MultiArrayDimension(label='sample', size=n, stride=n)]
    msg.data = np.concatenate([np.asarray(a, float), np.asarray(b, float)])
    return msg


def fluid_pressure(p: float, time_ns: int, frame_id: str) -> FluidPressure:
    """Stamped probe pressure [Pa] (variance 0: simulated, noise free)."""
    msg = FluidPressure(fluid_pressure=float(p), variance=0.0)
    msg.header.stamp = stamp(time_ns)
    msg.header.frame_id = frame_id
    return msg


def diagnostic_array(name: str, level: int, message: str, values: dict,
                     time_ns: int) -> DiagnosticArray:
    """One-status DiagnosticArray; ``values`` become KeyValue strings (floats as %.6g).

    ``level`` is DiagnosticStatus.OK / WARN / ERROR.
    """
    def fmt(v):
        return f'{v:.6g}' if isinstance(v, float) else str(v)
    status = DiagnosticStatus(level=bytes([level]), name=name, message=message,
                              hardware_id='hemo_ros',
                              values=[KeyValue(key=k, value=fmt(v)) for k, v in values.items()])
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = stamp(time_ns)
    return msg


def message_class(type_name: str) -> type:
    """Import the Python class of a ROS 2 message, e.g. ``'std_msgs/msg/Float64'``."""
    pkg, name = split_type_name(type_name)
    try:
        return getattr(importlib.import_module(f'{pkg}.msg'), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f'message type {type_name!r} is not installed: {exc}') from None


def type_name_of(msg: Any) -> str:
    """``pkg/msg/Type`` of a ROS 2 message object."""
    pkg = type(msg).__module__.split('.')[0]
    return f'{pkg}/msg/{type(msg).__name__}'


def _field_type_to_msg(ros_type: str) -> str:
    """Convert an introspection type (``sequence<double>``, ``pkg/Type``) to ``.msg`` syntax."""
    m = re.fullmatch(r'sequence<(.+?)(?:, (\d+))?>', ros_type)
    if m:
        inner = _field_type_to_msg(m.group(1))
        return f'{inner}[<={m.group(2)}]' if m.group(2) else f'{inner}[]'
    m = re.fullmatch(r'(.+)\[(\d+)\]', ros_type)
    if m:
        return f'{_field_type_to_msg(m.group(1))}[{m.group(2)}]'
    m = re.fullmatch(r'(w?string)<(\d+)>', ros_type)
    if m:
        return f'{m.group(1)}<={m.group(2)}'
    return _PRIMITIVES.get(ros_type, ros_type)


def introspected_definition(pkg: str, name: str) -> str:
    """The ``.msg`` text of one type rebuilt from its class's fields (no shipped file)."""
    cls = message_class(f'{pkg}/msg/{name}')
    return ''.join(f'{_field_type_to_msg(t)} {f}\n'
                   for f, t in cls.get_fields_and_field_types().items())


def message_definition(type_name: str) -> str:
    """Concatenated ``.msg`` definition (rosbag2 format), of installed types without files too.

    :func:`hemo_ros.io.mcap_log.message_definition` with the ``.msg`` text of a type whose file
    is not installed rebuilt from its class (:func:`introspected_definition`).
    """
    return mcap_log.message_definition(type_name, own=introspected_definition)
