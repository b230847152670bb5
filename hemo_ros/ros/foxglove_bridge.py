"""Live Foxglove view of a node's topics: a Foxglove WebSocket server, no ROS bridge needed.

:class:`FoxgloveBridge` starts the ``foxglove-sdk`` WebSocket server (subprotocol
``foxglove.sdk.v1``) and advertises one channel per topic with message encoding ``cdr`` and
the topic's ``ros2msg`` schema (the same concatenated ``.msg`` text the MCAP log stores), then
forwards the very CDR bytes the node publishes and logs. The Foxglove app connects to
``ws://HOST:PORT`` ("Open connection" -> "Foxglove WebSocket") and decodes them itself.

The SDK does not serialise ROS messages: callers pass ``rclpy.serialization`` bytes. Channels
are advertised with :meth:`FoxgloveBridge.add_channel` (the node does so for every publisher
at start-up) or else on a topic's first message; the latest message of each topic listed in
``latched`` (the ``network`` description) is sent again whenever a client subscribes, as a
transient-local publisher would.

Protocol: https://github.com/foxglove/ws-protocol (advertise, subscribe, binary message data).
"""
from __future__ import annotations

import threading
from typing import Any, Optional

import foxglove

from hemo_ros.io.mcap_log import split_type_name
from hemo_ros.ros.messages import message_definition


class _Listener(foxglove.ServerListener):
    """Re-sends a latched topic's last message to a client that subscribes to it."""

    def __init__(self, bridge: 'FoxgloveBridge') -> None:
        self._bridge = bridge

    def on_subscribe(self, client: Any, channel: Any) -> None:  # noqa: D102 - SDK callback
        self._bridge.resend_latched(channel.topic)


class FoxgloveBridge:
    """Foxglove WebSocket server forwarding CDR messages (thread-safe).

    Parameters
    ----------
    port : int
        TCP port (0 picks a free one; :attr:`port` then says which).
    host : str
        Address to listen on; ``'127.0.0.1'`` keeps it on this machine, ``'0.0.0.0'`` opens it
        to the network.
    name : str
        Server name shown in the Foxglove app.
    latched : tuple of str
        Topics (as logged, resolved names) whose last message is re-sent to each new
        subscriber.

    Raises
    ------
    ValueError
        If the server cannot listen there (port in use, bad address).
    """

    def __init__(self, port: int, host: str = '127.0.0.1', name: str = 'hemo_node',
                 latched: tuple[str, ...] = ('/network',)) -> None:
        self._context = foxglove.Context()
        self._channels: dict[str, Any] = {}
        self._latched = {topic: None for topic in latched}
        self._lock = threading.Lock()
        try:
            self._server = foxglove.start_server(name=name, host=host, port=port,
                                                 context=self._context,
                                                 server_listener=_Listener(self))
        except RuntimeError as exc:     # FoxgloveError: port in use, bad address
            raise ValueError(f'foxglove_port {port} on {host}: {exc}. Fix: choose a free port '
                             '(foxglove_port:=0 turns the server off)') from None
        self.port: int = self._server.port
        self.host = host

    def _channel(self, topic: str, type_name: str) -> Any:
        if topic not in self._channels:
            pkg, name = split_type_name(type_name)
            schema = foxglove.Schema(name=f'{pkg}/msg/{name}', encoding='ros2msg',
                                     data=message_definition(type_name).encode())
            self._channels[topic] = foxglove.Channel(topic, schema=schema,
                                                     message_encoding='cdr',
                                                     context=self._context)
        return self._channels[topic]

    def add_channel(self, topic: str, type_name: str) -> None:
        """Advertise ``topic`` now (before its first message), e.g. for every publisher."""
        with self._lock:
            self._channel(topic, type_name)

    def log(self, topic: str, type_name: str, data: bytes, log_time_ns: int) -> None:
        """Send one message (CDR bytes) with its log time [ns] to subscribed clients."""
        with self._lock:
            channel = self._channel(topic, type_name)
            if topic in self._latched:
                self._latched[topic] = (data, log_time_ns)
        channel.log(data, log_time=int(log_time_ns))

    def resend_latched(self, topic: str) -> None:
        """Send the last message of a latched topic again (a client just subscribed)."""
        with self._lock:
            last: Optional[tuple[bytes, int]] = self._latched.get(topic)
            channel = self._channels.get(topic)
        if last is not None and channel is not None:
            channel.log(last[0], log_time=last[1])

    @property
    def topics(self) -> list[str]:
        """Topics advertised so far."""
        with self._lock:
            return sorted(self._channels)

    def close(self) -> None:
        """Stop the server (idempotent)."""
        if self._server is not None:
            self._server.stop()
            self._server = None
