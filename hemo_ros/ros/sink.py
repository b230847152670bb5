"""The one way out of hemo_node: every encoded message is published, logged and forwarded.

A :class:`Sink` takes messages for :class:`Channel` s (a publisher and the topic's resolved
name and type, from :mod:`hemo_ros.ros.topics`) and, for each, publishes the CDR bytes, writes
the same bytes to the MCAP log under the resolved name and forwards them to the Foxglove
bridge. Nothing else in the node publishes or writes the log.

A frame of the ADAN56 case is 154 segment arrays and 13 probe messages at once; sent in one
burst it takes longer than a 2.5 ms step, so the step that published it would finish after
its deadline. The solver thread therefore only queues a frame (:meth:`Sink.put`), as CDR
bytes or as zero-argument encoders returning them (e.g. ``functools.partial(cdr.node_array,
p)``, :mod:`hemo_ros.io.cdr`). Between steps, before sleeping until the next deadline, the
runner hands the slack to :meth:`Sink.send_until`, which encodes and sends queued messages
in order until the slack is used up: encoding and sending both run in the slack, not in a
step's own time. Each message keeps the stamp of its frame. If the queue holds more than
``max_backlog`` messages (the solver has no slack), :meth:`Sink.put` sends everything at once,
so nothing is lost or held for long. Low-rate messages (``network``, ``/diagnostics``, the
per-beat vitals) go out at once with :meth:`Sink.send`; accepted inputs are only logged
(:meth:`Sink.record`).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import time
from typing import Any, Callable, Iterable, Optional, Union

from rclpy.serialization import serialize_message

Payload = Union[bytes, Callable[[], bytes]]


@dataclass(frozen=True)
class Channel:
    """Where the messages of one topic go.

    Attributes
    ----------
    topic : str
        Resolved name, as the live graph shows it (``/bed7/probes/aorta_mid/pressure``).
    type_name : str
        ``pkg/msg/Type``.
    publisher : rclpy Publisher, optional
        None for an input (subscribed) topic: its messages are only logged.
    """

    topic: str
    type_name: str
    publisher: Any = None


class Sink:
    """Publishes, logs and forwards every message; queues frames for the solver's slack.

    Parameters
    ----------
    log : McapLogger, optional
        Every message is also written here (same bytes, its stamp as log time).
    bridge : FoxgloveBridge, optional
        Every published message is also forwarded here.
    max_backlog : int
        Queue length beyond which :meth:`put` sends the whole queue at once.
    """

    def __init__(self, log: Optional[Any] = None, bridge: Optional[Any] = None,
                 max_backlog: int = 2000) -> None:
        self._queue: deque = deque()
        self.log = log
        self.bridge = bridge
        self.max_backlog = int(max_backlog)
        self.sent = 0

    def __len__(self) -> int:
        return len(self._queue)

    def put(self, channel: Channel, data: Payload, t_ns: int) -> None:
        """Queue one message: CDR bytes or a callable returning them (encoded when sent).

        Sends the whole queue if it exceeds ``max_backlog``.
        """
        queue = self._queue
        queue.append((channel, data, t_ns))
        if len(queue) > self.max_backlog:
            self.flush()

    def put_all(self, messages: Iterable[tuple[Channel, Payload, int]]) -> None:
        """Queue (channel, data, t_ns) triples in order, as :meth:`put` does one."""
        queue = self._queue
        queue.extend(messages)
        if len(queue) > self.max_backlog:
            self.flush()

    def send_until(self, deadline: float) -> int:
        """Send queued messages while ``time.monotonic() < deadline``; returns how many."""
        count, queue, now, emit = 0, self._queue, time.monotonic, self._emit
        while queue and now() < deadline:
            emit(*queue.popleft())
            count += 1
        return count

    def flush(self) -> int:
        """Send everything queued; returns how many."""
        count, queue, emit = len(self._queue), self._queue, self._emit
        while queue:
            emit(*queue.popleft())
        return count

    def send(self, channel: Channel, message: Any, t_ns: int) -> None:
        """Send one message now (a ROS message object or CDR bytes), bypassing the queue."""
        data = message if isinstance(message, bytes) else serialize_message(message)
        self._emit(channel, data, t_ns)

    def record(self, channel: Channel, data: bytes, t_ns: int) -> None:
        """Log an accepted input message (CDR bytes); nothing is published or forwarded."""
        if self.log is not None:
            self.log.write(channel.topic, channel.type_name, data, t_ns)

    def _emit(self, channel: Channel, data: Payload, t_ns: int) -> None:
        if callable(data):
            data = data()
        channel.publisher.publish(data)
        log, bridge = self.log, self.bridge
        if log is not None:
            log.write(channel.topic, channel.type_name, data, t_ns)
        if bridge is not None:
            bridge.log(channel.topic, channel.type_name, data, t_ns)
        self.sent += 1
