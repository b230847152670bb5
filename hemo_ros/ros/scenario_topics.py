"""hemo_node's scenario: the ``scenario`` parameter and the ``scenario/action`` input.

A scenario file (``scenario`` parameter, checked against the case before the node starts)
and live actions (``scenario/action``, ``std_msgs/String``: one action as JSON or YAML, e.g.
``{"resistance": 2.0}``) are played by one
:class:`~hemo_ros.patient.scenario_player.ScenarioPlayer` in the solver thread, before every
step. A bad action is rejected in the executor thread with its reason logged and counted;
the simulation carries on. A message is data only: at most ``MAX_ACTION_BYTES``, JSON or
YAML without aliases, nested at most ``MAX_YAML_DEPTH`` deep, an ``inlet_waveform`` as an
inline table (the node never opens a file for a topic).
Every message the executor takes is accepted, rejected or, with ``MAX_PENDING`` accepted
actions still waiting for the solver thread, dropped, and counted in ``/diagnostics``; the
subscription holds ``SUBSCRIPTION_DEPTH`` messages (a publisher that sends faster than that
should use a reliable keep-all or deep history).
"""
from __future__ import annotations

from pathlib import Path
import threading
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
SUBSCRIPTION_DEPTH = 1000   # messages the middleware holds while the executor is busy
MAX_PENDING = 256           # accepted actions not yet taken by the solver thread; more: dropped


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
        self.accepted = self.rejected = self.failed = self.dropped = 0
        self._pending = 0
        self._record = record or (lambda topic, data: None)
        node.create_subscription(String, TOPIC, self._on_action,
                                 qos.reliable_qos(max(depth, SUBSCRIPTION_DEPTH)), raw=True)
        if value:
            node.get_logger().info(f'scenario {value}: {len(scenario.actions)} actions'
                                   + (', variability' if scenario.variability else '')
                                   + (', baroreflex' if scenario.baroreflex else ''))

    def _info(self, text: str) -> None:
        self.node.get_logger().info(f'scenario: {text}')

    def _before_step(self) -> None:
        """Solver thread: play the scenario; an error stops the scenario, not the solver.

        The scenario's times count from the first paced step, when the patient went live
        (after settling the model time is already several beats on).
        """
        if not self._started:
            self._started = True
            self.player.shift_times(self.model.t)
        try:
            self.player.before_step()
        except ValueError as exc:
            with self._lock:
                self.failed += 1
            self.node.get_logger().error(f'scenario step failed: {exc}',
                                         throttle_duration_sec=2.0)

    def _on_action(self, data: bytes) -> None:
        """Executor thread: parse and check one action, hand it to the solver thread."""
        try:
            if len(data) > MAX_MESSAGE_BYTES:
                raise ValueError(f'{TOPIC}: a {len(data)}-byte message, more than '
                                 f'{MAX_MESSAGE_BYTES}. Fix: send one action')
            action = parse_live_action(deserialize_message(data, String).data, self.model.case,
                                       TOPIC)
            self.player.check(action)
        except Exception as exc:  # noqa: BLE001 - any bad message is rejected and counted
            with self._lock:
                self.rejected += 1
                count = self.rejected
            text = str(exc) if isinstance(exc, ValueError) else f'{type(exc).__name__}: {exc}'
            self.node.get_logger().warning(f'{TOPIC} rejected ({count} so far): {text[:500]}',
                                           throttle_duration_sec=1.0)
            return
        with self._lock:
            full = self._pending >= MAX_PENDING
            if full:
                self.dropped += 1
                count = self.dropped
            else:
                self.accepted += 1
                self._pending += 1
        if full:
            self.node.get_logger().warning(
                f'{TOPIC} dropped ({count} so far): {MAX_PENDING} actions are waiting for the '
                'solver thread. Fix: send fewer actions (each applies from the next beat)',
                throttle_duration_sec=1.0)
            return
        self.runner.submit_call(lambda: self._push(action))
        self._record(TOPIC, data)
        self.node.get_logger().info(f'scenario: {TOPIC} accepted: {describe(action)}',
                                    throttle_duration_sec=1.0)

    def _push(self, action: Any) -> None:
        """Solver thread: hand an accepted action to the player."""
        with self._lock:
            self._pending -= 1
        self.player.push(action)

    def diagnostic_values(self) -> dict[str, Any]:
        """Counters for ``/diagnostics``."""
        with self._lock:
            return {'scenario_actions_applied': self.player.applied_actions,
                    'scenario_actions_accepted': self.accepted,
                    'rejected_scenario_action': self.rejected,
                    'dropped_scenario_action': self.dropped,
                    'scenario_step_errors': self.failed}
