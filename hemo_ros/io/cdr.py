"""CDR bytes of hemo_node's high-rate messages, built with numpy (no rclpy needed).

A publisher sends these bytes as they are (``Publisher.publish`` accepts serialised data) and
the MCAP log stores the same bytes, so one encoding serves both. The output is byte for byte
what ``rclpy.serialization.serialize_message`` gives for the same message (checked in
``test/io/test_cdr.py``), at a fraction of its cost: the fixed part of each message (layout,
string lengths, padding) is computed once per shape and cached, so a message is one prefix
and one ``tobytes`` of the values.

Encoding (OMG DDS-XTypes 1.3 section 7.4.3 "Extended CDR", version 1 plain CDR, as Fast DDS
writes it for ROS 2): a 4-byte encapsulation header ``00 01 00 00`` (CDR, little endian),
then the fields in declaration order, each primitive aligned to its own size counted from
the end of the header; a string is a uint32 length including the terminating NUL, the bytes
and the NUL; a sequence is a uint32 element count followed by the elements.

Messages: ``std_msgs/msg/Float64MultiArray`` (:func:`float64_multi_array`,
:func:`node_array`, :func:`profile_array`), ``sensor_msgs/msg/FluidPressure``
(:func:`fluid_pressure`) and ``rosgraph_msgs/msg/Clock`` (:func:`clock`).
"""
from __future__ import annotations

from functools import lru_cache
import struct
from typing import Sequence

import numpy as np

ENCAPSULATION = b'\x00\x01\x00\x00'    # CDR_LE, options 0
_F8 = np.dtype('<f8')
_STAMP = struct.Struct('<iI')          # builtin_interfaces/Time: sec, nanosec
_TWO_DOUBLES = struct.Struct('<dd')
_DOUBLE = struct.Struct('<d')
_JOINT_TAIL = struct.Struct('<dII')    # one position, empty velocity and effort


def _pad(offset: int, align: int) -> bytes:
    """Zero bytes bringing ``offset`` (from the end of the header) to a multiple of ``align``."""
    return b'\x00' * (-offset % align)


def _string(text: str) -> bytes:
    """CDR string body: uint32 length including NUL, UTF-8 bytes, NUL (caller aligns to 4)."""
    raw = text.encode('utf-8') + b'\x00'
    return struct.pack('<I', len(raw)) + raw


@lru_cache(maxsize=1024)
def _array_prefix(dims: tuple[tuple[str, int, int], ...], data_offset: int, n: int) -> bytes:
    """Everything of a Float64MultiArray before its doubles (with the header)."""
    body = struct.pack('<I', len(dims))
    for label, size, stride in dims:
        body += _pad(len(body), 4) + _string(label)
        body += _pad(len(body), 4) + struct.pack('<II', size, stride)
    body += _pad(len(body), 4) + struct.pack('<I', data_offset)
    body += _pad(len(body), 4) + struct.pack('<I', n)
    if n:
        body += _pad(len(body), 8)
    return ENCAPSULATION + body


def float64_multi_array(dims: Sequence[tuple[str, int, int]], data: np.ndarray,
                        data_offset: int = 0) -> bytes:
    """CDR of a ``std_msgs/msg/Float64MultiArray``.

    Parameters
    ----------
    dims : sequence of (label, size, stride)
        The ``layout.dim`` entries.
    data : ndarray
        The values (any shape; flattened in C order, converted to float64).
    data_offset : int
        ``layout.data_offset``.
    """
    values = np.ascontiguousarray(data, dtype=_F8).reshape(-1)
    key = tuple((str(label), int(size), int(stride)) for label, size, stride in dims)
    return _array_prefix(key, int(data_offset), values.shape[0]) + values.tobytes()


def node_array(values: np.ndarray) -> bytes:
    """CDR of :func:`hemo_ros.io.messages.node_array`: one dim ``node`` (size = stride = n).

    Parameters
    ----------
    values : ndarray, shape (n,)
        Pressure [Pa] or flow [m^3/s] at a segment's nodes.
    """
    values = np.ascontiguousarray(values, dtype=_F8)
    n = values.shape[0]
    return _array_prefix((('node', n, n),), 0, n) + values.tobytes()


def profile_array(r: np.ndarray, u: np.ndarray) -> bytes:
    """CDR of :func:`hemo_ros.io.messages.profile_array` (2 x N, dims ``channel``, ``sample``).

    Parameters
    ----------
    r, u : ndarray, shape (N,)
        Radii from the axis to the wall [m] and axial velocity there [m/s].
    """
    n = len(r)
    return float64_multi_array((('channel', 2, 2 * n), ('sample', n, n)), np.stack([r, u]))


def _split_ns(time_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of integer nanoseconds, as ``messages.stamp``."""
    sec, nanosec = divmod(int(time_ns), 1_000_000_000)
    return sec, nanosec


@lru_cache(maxsize=1024)
def _frame_id_part(frame_id: str) -> bytes:
    """Header.frame_id after the stamp (offset 8), padded so the next double is aligned."""
    part = _string(frame_id)
    return part + _pad(8 + len(part), 8)


def fluid_pressure(p: float, time_ns: int, frame_id: str, variance: float = 0.0) -> bytes:
    """CDR of :func:`hemo_ros.io.messages.fluid_pressure` (pressure [Pa], stamp [ns])."""
    return (ENCAPSULATION + _STAMP.pack(*_split_ns(time_ns)) + _frame_id_part(frame_id)
            + _TWO_DOUBLES.pack(float(p), float(variance)))


def float64(value: float) -> bytes:
    """CDR of a ``std_msgs/msg/Float64``."""
    return ENCAPSULATION + _DOUBLE.pack(float(value))


def clock(time_ns: int) -> bytes:
    """CDR of a ``rosgraph_msgs/msg/Clock`` at ``time_ns`` [ns]."""
    return ENCAPSULATION + _STAMP.pack(*_split_ns(time_ns))


@lru_cache(maxsize=64)
def _joint_state_middle(name: str) -> bytes:
    """JointState after the header's stamp: frame_id '', name [name], position count 1."""
    part = _string('')
    for chunk in (struct.pack('<I', 1), _string(name), struct.pack('<I', 1)):
        part += _pad(8 + len(part), 4) + chunk        # offsets count from the stamp (8 bytes)
    return part + _pad(8 + len(part), 8)


def joint_state(value: float, time_ns: int, name: str) -> bytes:
    """CDR of a ``sensor_msgs/msg/JointState`` holding one channel ``name`` = ``value``.

    Header stamp ``time_ns`` [ns], empty frame_id; position [value], no velocity or effort.
    """
    return (ENCAPSULATION + _STAMP.pack(*_split_ns(time_ns)) + _joint_state_middle(name)
            + _JOINT_TAIL.pack(float(value), 0, 0))


def header(time_ns: int, frame_id: str) -> bytes:
    """CDR of a ``std_msgs/msg/Header`` (stamp [ns], frame_id)."""
    return ENCAPSULATION + _STAMP.pack(*_split_ns(time_ns)) + _string(frame_id)
