"""hemo_node's scenario: the ``scenario`` parameter and the ``scenario/action`` input.

A scenario file (``scenario`` parameter, checked against the case before the node starts)
and live actions (``scenario/action``, ``std_msgs/String``: one action as JSON or YAML, e.g.
``{"resistance": 2.0}``) are played by one
:class:`~hemo_ros.patient.scenario_player.ScenarioPlayer` in the solver thread, before every
step. A message is data only: at most ``MAX_ACTION_BYTES``, JSON or YAML without aliases,
nested at most ``MAX_YAML_DEPTH`` deep, an ``inlet_waveform`` as an inline table (the node
never opens a file for a topic).

The executor's callback only counts a message and queues its bytes, so the node takes
1000 actions a second from the middleware (``bench/bench_actions.py``); the solver thread
parses and checks at most ``PARSE_PER_STEP`` of them before each step. Every message the
node receives is applied, rejected (reason logged and counted; the simulation carries on)
or, with ``MAX_PENDING`` messages or ``MAX_PENDING_BYTES`` waiting, dropped and counted,
all on ``/diagnostics``. The subscription holds ``SUBSCRIPTION_DEPTH`` messages (reliable);
a publisher sending faster than the node takes them should keep a deep history as well.
"""
from __future__ import annotations

from collections import deque
from pathlib import Path
import re
import threading
import time
from typing import Any, Callable, Optional

from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from hemo_ros.patient.scenario import (
    MAX_ACTION_BYTES,
    Scenario,
    describe,
    load_scenario,
    parse_live_action,
)
from hemo_ros.patient.scenario_player import ScenarioPlayer
from hemo_ros.ros import qos
from hemo_ros.ros.parameters import declare
from hemo_ros.ros.runner import SolverRunner
from hemo_ros.ros.topics import ACTION

TOPIC = ACTION.name
MAX_MESSAGE_BYTES = MAX_ACTION_BYTES + 64   # serialized: the string and its CDR header
SUBSCRIPTION_DEPTH = 4000   # messages the middleware holds while the executor is busy
MAX_PENDING = 4000          # received messages not yet taken by the solver thread; more: dropped
MAX_PENDING_BYTES = 4_000_000   # ... or this many bytes of them
BATCH_PAUSE_S = 0.01        # the executor's pause after taking the waiting messages [s]
PARSE_PER_STEP = 8          # messages the solver thread parses before one step


def resolve_scenario(value: str) -> Path:
    """Path of a scenario file: as given, else in the source tree's config/scenarios."""
    path = Path(value)
    if path.is_file():
        return path.resolve()
    shipped = Path(__file__).resolve().parents[2] / 'config' / 'scenarios' / value
    if shipped.is_file():
        return shipped
    raise ValueError(f"scenario {value!r} not found; give a YAML path in parameter 'scenario' "
                     '(or the name of a file in config/scenarios)')


class ScenarioTopics:
    """Declares ``scenario``, subscribes ``scenario/action`` and plays both on ``runner``."""

    def __init__(self, node: Any, runner: SolverRunner, depth: int = 10,
                 record: Optional[Callable[[str, bytes], None]] = None) -> None:
        value = declare(node, 'scenario')
        self.node, self.runner, self.model = node, runner, runner.sim
        scenario = (load_scenario(resolve_scenario(value), self.model.case) if value
                    else Scenario())
        self.player = ScenarioPlayer(scenario, self.model, self._info)
        runner.step_hooks.append(self._before_step)
        self._started = False
        self._lock = threading.Lock()
        self.received = self.accepted = self.rejected = self.failed = self.dropped = 0
        self._inbox: deque[bytes] = deque()
        self._inbox_bytes = 0
        self._logged: dict[tuple[str, str], tuple[float, float]] = {}
        self._record = record or (lambda topic, data: None)
        self._subscription = node.create_subscription(
            String, TOPIC, self._on_action, qos.reliable_qos(max(depth, SUBSCRIPTION_DEPTH)),
            raw=True)
        if value:
            node.get_logger().info(f'scenario {value}: {len(scenario.actions)} actions'
                                   + (', variability' if scenario.variability else '')
                                   + (', baroreflex' if scenario.baroreflex else ''))

    def _log(self, level: str, text: str, every_s: float, burst: int = 1) -> None:
        """Log ``text`` at most every ``every_s`` seconds per kind of line, after ``burst``.

        A token bucket per kind (the level and the text up to its first digit, e.g.
        ``scenario: t = `` or ``scenario/action rejected (``): ``burst`` lines at once, then
        one per ``every_s``. Throttled here, not by rclpy: its throttle finds the call site
        through ``inspect`` on every call, which at 1000 actions a second costs the solver
        thread its pace.
        """
        key = (level, re.split(r'\d', text, maxsplit=1)[0])
        now = time.monotonic()
        tokens, last = self._logged.get(key, (float(burst), now))
        tokens = min(float(burst), tokens + (now - last) / every_s)
        if tokens < 1.0:
            self._logged[key] = (tokens, now)
            return
        self._logged[key] = (tokens - 1.0, now)
        logger = self.node.get_logger()     # rclpy: one severity per call site
        if level == 'info':
            logger.info(text)
        elif level == 'warning':
            logger.warning(text)
        else:
            logger.error(text)

    def _info(self, text: str) -> None:
        # at most 20 lines a second: a flood of live actions must not flood /rosout
        self._log('info', f'scenario: {text}', 0.05, burst=20)

    def _before_step(self) -> None:
        """Solver thread: take queued actions, play the scenario; an error stops the scenario.

        The scenario's times count from the first paced step, when the patient went live
        (after settling the model time is already several beats on).
        """
        if not self._started:
            self._started = True
            self.player.shift_times(self.model.t)
        self._take_actions()
        try:
            self.player.before_step()
        except ValueError as exc:
            with self._lock:
                self.failed += 1
            self._log('error', f'scenario step failed: {exc}', 2.0)

    def _on_action(self, data: bytes) -> None:
        """Executor thread: queue this message and every other one the middleware holds.

        One wake-up of the executor costs more than a message (its wait set is rebuilt), so
        the callback takes all waiting messages at once and then pauses ``BATCH_PAUSE_S``
        to let the next ones gather: 1000 messages a second cost the executor a few
        wake-ups, not 1000.
        """
        batch = [data]
        handle = self._subscription.handle
        with handle:
            while len(batch) < MAX_PENDING:
                taken = handle.take_message(String, True)
                if taken is None:
                    break
                batch.append(taken[0])
        self._queue(batch)
        time.sleep(BATCH_PAUSE_S)

    def _queue(self, batch: list[bytes]) -> None:
        """Count received messages and queue their bytes; with the queue full, drop, count."""
        with self._lock:
            self.received += len(batch)
            dropped = 0
            for data in batch:
                if (len(self._inbox) < MAX_PENDING
                        and self._inbox_bytes + len(data) <= MAX_PENDING_BYTES):
                    self._inbox.append(data)
                    self._inbox_bytes += len(data)
                else:
                    dropped += 1
            self.dropped += dropped
            count = self.dropped
        if dropped:
            self._log('warning', f'{TOPIC} dropped ({count} so far): the queue for the solver '
                      f'thread is full ({MAX_PENDING} messages or {MAX_PENDING_BYTES} bytes). '
                      'Fix: send fewer actions (each applies from the next beat)', 1.0)

    def _take_actions(self) -> None:
        """Solver thread: parse, check and play at most ``PARSE_PER_STEP`` queued messages."""
        with self._lock:
            batch = [self._inbox.popleft()
                     for _ in range(min(PARSE_PER_STEP, len(self._inbox)))]
            self._inbox_bytes -= sum(map(len, batch))
        for data in batch:
            try:
                action = self._parse(data)
            except Exception as exc:  # noqa: BLE001 - any bad message is rejected and counted
                self._rejected(exc)
                continue
            with self._lock:
                self.accepted += 1
            self.player.push(action)
            self._record(TOPIC, data)
            self._log('info', f'scenario: {TOPIC} accepted: {describe(action)}', 1.0)

    def _parse(self, data: bytes) -> Any:
        """The action of one serialized message; ValueError (or any error) if it is bad."""
        if len(data) > MAX_MESSAGE_BYTES:
            raise ValueError(f'{TOPIC}: a {len(data)}-byte message, more than '
                             f'{MAX_MESSAGE_BYTES}. Fix: send one action')
        action = parse_live_action(deserialize_message(data, String).data, self.model.case,
                                   TOPIC)
        self.player.check(action)
        return action

    def _rejected(self, exc: Exception) -> None:
        with self._lock:
            self.rejected += 1
            count = self.rejected
        text = str(exc) if isinstance(exc, ValueError) else f'{type(exc).__name__}: {exc}'
        self._log('warning', f'{TOPIC} rejected ({count} so far): {text[:500]}', 1.0)

    def diagnostic_values(self) -> dict[str, Any]:
        """Counters for ``/diagnostics``."""
        with self._lock:
            return {'scenario_actions_received': self.received,
                    'scenario_actions_waiting': len(self._inbox),
                    'scenario_actions_applied': self.player.applied_actions,
                    'scenario_actions_accepted': self.accepted,
                    'rejected_scenario_action': self.rejected,
                    'dropped_scenario_action': self.dropped,
                    'scenario_step_errors': self.failed}
