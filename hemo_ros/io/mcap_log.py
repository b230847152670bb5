"""MCAP logging in rosbag2's conventions.

:class:`McapLogger` writes a ``.mcap`` file with profile ``ros2``, one ``ros2msg`` schema per
message type, named ``pkg/msg/Type`` and holding the concatenated ``.msg`` definition (the root
type first, then every dependency after a line of 80 ``=`` and a ``MSG: pkg/Type`` header, the
format of rosbag2's ``rosbag2_storage_mcap`` message-definition cache), and ``cdr`` messages.
Files written here open in Foxglove, PlotJuggler, ``ros2 bag play``, ``mcap_ros2.reader`` and
``rosbags``.

Messages are given either as CDR bytes (exactly what went on the wire), as a plain ``dict``
(encoded with ``mcap_ros2``'s CDR encoder) or, with a ``serialize`` function (the ROS side
passes ``rclpy.serialization.serialize_message``), as a message object. Nothing here imports
ROS: schemas come from the installed ``.msg`` files (``share/<pkg>/msg`` under
``AMENT_PREFIX_PATH`` and the Python prefix); :mod:`hemo_ros.ros.messages` adds the fallback
for types installed without them. Topics are stored as given: the node gives resolved names
(``/bed7/probes/aorta_mid/pressure``), as rosbag2 records them.

References
----------
MCAP specification and the ``ros2`` profile: https://mcap.dev/spec and
https://mcap.dev/spec/registry (profile ``ros2``, schema encoding ``ros2msg``).
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path
import re
import sys
import threading
from typing import Any, Callable, Optional, Union

from mcap.writer import CompressionType, Writer

SEPARATOR = '=' * 80
#: Field types of ``.msg`` files that are no message of their own.
PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring'))
# Default QoS recorded as channel metadata, in rosbag2 Jazzy's YAML layout.
_QOS_TEMPLATE = (
    '- history: keep_last\n  depth: {depth}\n  reliability: {reliability}\n'
    '  durability: {durability}\n  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n'
    '  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: automatic\n'
    '  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n'
    '  avoid_ros_namespace_conventions: false\n'
)


def split_type_name(type_name: str) -> tuple[str, str]:
    """Split ``pkg/msg/Type`` or ``pkg/Type`` into ``(pkg, Type)``.

    Raises
    ------
    ValueError
        If ``type_name`` has another form.
    """
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"message type {type_name!r} must be 'pkg/msg/Type', "
                     "e.g. 'std_msgs/msg/Float64'")


def _share_dirs(pkg: str) -> list[Path]:
    """Candidate ``share/<pkg>`` directories: ``AMENT_PREFIX_PATH`` entries, Python prefix."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    return [Path(p) / 'share' / pkg for p in (*prefixes, sys.prefix)]


def _dependencies(pkg: str, text: str) -> list[str]:
    """``pkg/Type`` of the message fields of a ``.msg`` text, in field order (no constants)."""
    deps = []
    for line in text.splitlines():
        words = line.split('#', 1)[0].split()
        if len(words) < 2:
            continue
        base = re.sub(r'(\[[^\]]*\]|<=\d+)+$', '', words[0])
        if base in PRIMITIVE_TYPES or '=' in words[1]:
            continue
        dep = ('std_msgs/Header' if base == 'Header' else
               '/'.join(base.split('/')[::2]) if base.count('/') == 2 else
               base if '/' in base else f'{pkg}/{base}')
        if dep not in deps:
            deps.append(dep)
    return deps


def _own_definition(pkg: str, name: str,
                    own: Optional[Callable[[str, str], str]] = None) -> str:
    """The ``.msg`` text of one type: the installed file, else ``own(pkg, name)``.

    Raises
    ------
    ValueError
        If no file is installed and there is no ``own``.
    """
    dirs = _share_dirs(pkg)
    for share in dirs:
        path = share / 'msg' / f'{name}.msg'
        if path.is_file():
            return path.read_text()
    if own is not None:
        return own(pkg, name)
    raise ValueError(f"no definition of message type '{pkg}/msg/{name}': no {name}.msg in "
                     f'{[str(d / "msg") for d in dirs]}')


def message_definition(type_name: str, own: Optional[Callable[[str, str], str]] = None) -> str:
    """Concatenated ``.msg`` definition of a type and all its dependencies (rosbag2 format).

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``, e.g. ``'std_msgs/msg/Float64MultiArray'``.
    own : callable(pkg, Type) -> str, optional
        The ``.msg`` text of a type whose file is not installed (else ValueError).

    Returns
    -------
    str
        The root definition followed, for each transitive dependency in depth-first order of
        first use, by ``'=' * 80``, ``MSG: pkg/Type`` and that type's definition.
    """
    pkg, name = split_type_name(type_name)
    texts = {f'{pkg}/{name}': _own_definition(pkg, name, own)}
    order: list[str] = []
    stack = list(reversed(_dependencies(pkg, texts[f'{pkg}/{name}'])))
    while stack:
        dep = stack.pop()
        if dep in order:
            continue
        order.append(dep)
        dpkg, dname = split_type_name(dep)
        texts[dep] = _own_definition(dpkg, dname, own)
        stack.extend(reversed(_dependencies(dpkg, texts[dep])))
    text = texts[f'{pkg}/{name}'].rstrip('\n') + '\n'
    for dep in order:
        text += f'{SEPARATOR}\nMSG: {dep}\n' + texts[dep].rstrip('\n') + '\n'
    return text


def qos_metadata(depth: int = 10, reliable: bool = True, transient_local: bool = False) -> str:
    """``offered_qos_profiles`` channel metadata in rosbag2 Jazzy's YAML form."""
    return _QOS_TEMPLATE.format(depth=int(depth),
                                reliability='reliable' if reliable else 'best_effort',
                                durability='transient_local' if transient_local else 'volatile')


def split_path(path: Path, index: int) -> Path:
    """Path of file ``index`` of a split log: ``run.mcap`` -> ``run_0.mcap`` (rosbag2 naming)."""
    return path.with_name(f'{path.stem}_{index}{path.suffix or ".mcap"}')


class McapLogger:
    """Thread-safe, crash-safe writer of ROS 2 messages to MCAP files (rosbag2 conventions).

    A chunk is closed and flushed to the operating system when it reaches ``chunk_size`` bytes
    and at the latest every ``chunk_interval_s`` seconds (a background thread), so a hard kill
    (SIGKILL, power loss) loses at most the last interval; the file then has no summary and is
    read back by :mod:`hemo_ros.io.mcap_recover`.

    Parameters
    ----------
    path : str or Path
        Output file, conventionally ``*.mcap``; parent directories are created. When splitting,
        the files are ``<stem>_0.mcap``, ``<stem>_1.mcap``, ... (as rosbag2 names them).
    chunk_size : int
        Bytes per MCAP chunk [B]. Larger chunks compress better.
    compression : str
        ``'lz4'`` (default if the ``lz4`` package is available) or ``'none'``.
    chunk_interval_s : float
        Longest time a written message stays in memory before its chunk is flushed [s]
        (0 = only by size).
    max_duration_s : float
        Start a new file when the current one spans this much log time [s] (0 = never).
    max_size_bytes : int
        Start a new file when the current one reaches this size [B] (0 = never).
    serialize : callable(message) -> bytes, optional
        Encoder of message objects (``rclpy.serialization.serialize_message``); without it
        :meth:`write` takes CDR bytes and dicts only.
    definition : callable(type name) -> str
        The schema text of a type (default :func:`message_definition`).

    Examples
    --------
    >>> with McapLogger('run.mcap') as log:                       # doctest: +SKIP
    ...     log.write('probes/mid/pressure', 'sensor_msgs/msg/FluidPressure', msg, t_ns)
    """

    def __init__(self, path: Union[str, Path], chunk_size: int = 256 * 1024,
                 compression: Optional[str] = None, chunk_interval_s: float = 1.0,
                 max_duration_s: float = 0.0, max_size_bytes: int = 0,
                 serialize: Optional[Callable[[Any], bytes]] = None,
                 definition: Callable[[str], str] = message_definition) -> None:
        self.path = Path(path)
        self._serialize, self._definition = serialize, definition
        if compression is None:
            compression = 'lz4' if importlib.util.find_spec('lz4') else 'none'
        kinds = {'lz4': CompressionType.LZ4, 'none': CompressionType.NONE}
        if compression not in kinds:
            raise ValueError(f"compression must be one of {sorted(kinds)}, got {compression!r}")
        limits = (('chunk_interval_s', chunk_interval_s), ('max_duration_s', max_duration_s),
                  ('max_size_bytes', max_size_bytes))
        for name, value in limits:
            if not value >= 0:
                raise ValueError(f'{name} must be >= 0 (0: off), got {value!r}')
        self._compression, self._chunk_size = kinds[compression], chunk_size
        self._max_duration_ns = int(max_duration_s * 1e9)
        self._max_size = int(max_size_bytes)
        self._split = bool(self._max_duration_ns or self._max_size)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.paths: list[Path] = []
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._channel_qos: dict[str, str] = {}
        self._encoders: dict[str, Any] = {}
        self._sequence: dict[str, int] = {}
        self._lock = threading.Lock()
        self.closed = False
        self.message_count = 0
        self._open_file()
        self._stop = threading.Event()
        self._flusher = None
        if chunk_interval_s > 0:
            self._flusher = threading.Thread(target=self._flush_every, args=(chunk_interval_s,),
                                             name='mcap_flush', daemon=True)
            self._flusher.start()

    def __enter__(self) -> 'McapLogger':
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _open_file(self) -> None:
        """Start the next file (the only one unless splitting); channels are re-registered."""
        path = split_path(self.path, len(self.paths)) if self._split else self.path
        self.paths.append(path)
        self._file = open(path, 'wb')
        self._writer = Writer(self._file, chunk_size=self._chunk_size,
                              compression=self._compression)
        self._writer.start(profile='ros2', library='hemo_ros')
        self._file.flush()          # a reader sees an MCAP file from the start
        self._file_start_ns: Optional[int] = None
        known = [(topic, type_name) for topic, (_, type_name) in self._channels.items()]
        self._schemas, self._channels = {}, {}
        for topic, type_name in known:
            self._channel(topic, type_name, self._channel_qos[topic])

    def _maybe_split(self, log_time_ns: int) -> None:
        if not self._split:
            return
        if self._file_start_ns is None:
            self._file_start_ns = log_time_ns
        too_long = self._max_duration_ns and log_time_ns - self._file_start_ns >= \
            self._max_duration_ns
        too_big = self._max_size and self._file.tell() >= self._max_size
        if too_long or too_big:
            self._finish_file()
            self._open_file()
            self._file_start_ns = log_time_ns

    def _finish_file(self) -> None:
        try:
            self._writer.finish()
        finally:
            self._file.close()

    def _flush_every(self, interval: float) -> None:
        while not self._stop.wait(interval):
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and hand everything written so far to the operating system."""
        with self._lock:
            if not self.closed:
                self._writer.flush()

    def _schema_id(self, type_name: str) -> int:
        if type_name not in self._schemas:
            text = self._definition(type_name)
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding='ros2msg', data=text.encode())
        return self._schemas[type_name]

    def add_channel(self, topic: str, type_name: str, qos: Optional[str] = None) -> int:
        """Register ``topic`` with its type (and optional QoS YAML); returns the channel id.

        Raises
        ------
        ValueError
            If the topic is already registered with another type.
        """
        pkg, name = split_type_name(type_name)
        type_name = f'{pkg}/msg/{name}'
        with self._lock:
            return self._channel(topic, type_name, qos)

    def _channel(self, topic: str, type_name: str, qos: Optional[str] = None) -> int:
        if topic in self._channels:
            cid, known = self._channels[topic]
            if known != type_name:
                raise ValueError(f'topic {topic!r} is logged as {known}, not {type_name}')
            return cid
        qos = qos if qos is not None else qos_metadata()
        cid = self._writer.register_channel(
            topic=topic, message_encoding='cdr', schema_id=self._schema_id(type_name),
            metadata={'offered_qos_profiles': qos})
        self._channels[topic] = (cid, type_name)
        self._channel_qos[topic] = qos
        self._sequence.setdefault(topic, 0)
        return cid

    def _encode(self, type_name: str, message: Any) -> bytes:
        if isinstance(message, (bytes, bytearray, memoryview)):
            return bytes(message)
        if isinstance(message, dict):
            if type_name not in self._encoders:
                from mcap_ros2._dynamic import serialize_dynamic
                pkg, name = split_type_name(type_name)
                self._encoders[type_name] = serialize_dynamic(
                    f'{pkg}/{name}', self._definition(type_name))[f'{pkg}/{name}']
            return self._encoders[type_name](message)
        if self._serialize is None:
            raise TypeError(f'{type(message).__name__} for {type_name}: give CDR bytes or a '
                            'dict, or a McapLogger with serialize= (the ROS serialiser)')
        return self._serialize(message)

    def write(self, topic: str, type_name: str, message: Any, log_time_ns: int,
              publish_time_ns: Optional[int] = None) -> None:
        """Append one message.

        Parameters
        ----------
        topic : str
            Topic name as published (relative names are stored as given).
        type_name : str
            ``pkg/msg/Type``.
        message : bytes, dict or ROS message
            CDR bytes, a dict of field values, or a message object (with ``serialize``).
        log_time_ns : int
            Receive/log time [ns] (wall or simulated clock, as the caller decides).
        publish_time_ns : int, optional
            Publish time [ns]; defaults to ``log_time_ns``.
        """
        pkg, name = split_type_name(type_name)
        type_name = f'{pkg}/msg/{name}'
        data = self._encode(type_name, message)
        with self._lock:
            if self.closed:
                raise ValueError(f'McapLogger for {self.path} is closed; '
                                 'write() needs an open log')
            self._maybe_split(int(log_time_ns))
            cid = self._channel(topic, type_name)
            self._writer.add_message(
                channel_id=cid, log_time=int(log_time_ns),
                publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
                data=data, sequence=self._sequence[topic])
            self._sequence[topic] += 1
            self.message_count += 1

    def close(self) -> None:
        """Write the summary and close the file (idempotent)."""
        self._stop.set()
        with self._lock:
            if self.closed:
                return
            self.closed = True
            self._finish_file()
        if self._flusher is not None and self._flusher is not threading.current_thread():
            self._flusher.join()
