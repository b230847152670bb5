"""A minimal Foxglove WebSocket client: what the Foxglove app receives from ``foxglove_port``.

Used by the tests and by ``python -m bench.foxglove_view`` to look at a node's live
Foxglove stream without the app. It speaks the Foxglove WebSocket protocol
(https://github.com/foxglove/ws-protocol): the server sends ``serverInfo`` and ``advertise``
(JSON text frames); the client sends ``subscribe`` with its own subscription ids; messages
then arrive as binary frames ``[opcode 0x01][subscription id u32][log time u64 ns][payload]``,
little-endian, the payload being the channel's CDR bytes.
"""
from __future__ import annotations

import asyncio
from dataclasses import dataclass, field
import json
import struct
import time
from typing import Optional, Sequence

SUBPROTOCOL = 'foxglove.sdk.v1'
_MESSAGE_DATA = 0x01
_HEAD = struct.Struct('<BIQ')


@dataclass
class Received:
    """What a client saw: advertised channels by topic, and messages per subscribed topic.

    ``channels[topic]`` is the advertise entry (``id``, ``topic``, ``encoding``,
    ``schemaName``, ``schemaEncoding``, ``schema``); ``messages[topic]`` the
    ``(log_time_ns, payload bytes)`` in arrival order.
    """

    server: dict = field(default_factory=dict)
    channels: dict[str, dict] = field(default_factory=dict)
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)


async def _collect(url: str, topics: Optional[Sequence[str]], seconds: float) -> Received:
    import websockets
    got = Received()
    subscribed: dict[int, str] = {}
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        end = time.monotonic() + seconds
        while (now := time.monotonic()) < end:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=max(end - now, 0.01))
            except asyncio.TimeoutError:
                break
            if isinstance(frame, str):
                op = json.loads(frame)
                if op.get('op') == 'serverInfo':
                    got.server = op
                elif op.get('op') == 'advertise':
                    new = []
                    for ch in op['channels']:
                        got.channels[ch['topic']] = ch
                        if topics is None or ch['topic'] in topics:
                            sid = len(subscribed) + 1
                            subscribed[sid] = ch['topic']
                            new.append({'id': sid, 'channelId': ch['id']})
                    if new:
                        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': new}))
            elif frame and frame[0] == _MESSAGE_DATA:
                _, sid, log_time = _HEAD.unpack_from(frame)
                if sid in subscribed:
                    got.messages.setdefault(subscribed[sid], []).append(
                        (log_time, bytes(frame[_HEAD.size:])))
    return got


def collect(url: str, topics: Optional[Sequence[str]] = None,
            seconds: float = 3.0) -> Received:
    """Connect to ``url`` (``ws://host:port``), subscribe and record for ``seconds`` [s].

    ``topics``: the topics to subscribe to (None: every advertised one).
    """
    return asyncio.run(_collect(url, topics, seconds))
