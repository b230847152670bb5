"""Helpers for the ROS tests: a small case, a node in a subprocess, an in-process listener."""
from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time
from typing import Any, Callable, Optional

import numpy as np

REPO = Path(__file__).resolve().parents[1]

# A three-segment bifurcation, small enough to step ~2x faster than real time at dt = 2 ms on
# one shared core. Numbers are plausible for a large artery (radius 6 mm, E = 0.4 MPa, h = 1 mm,
# WK3 outlets giving ~10-12 kPa), not a validated patient: the tests check plumbing, not physics.
TEST_CASE = """\
name: test_bifurcation
description: "hemo_ros ROS-test bifurcation (not a validated patient)"
blood: {density: 1060.0, viscosity: 4.0e-3, model: newtonian}
solver: {dt: 2.0e-3}
wall_defaults: {type: linear_elastic, E: 4.0e+5, thickness: 1.0e-3, poisson: 0.5}
vessels:
  - {name: parent, source: 1, target: 2, length: 0.1, radius: 6.0e-3, elements: 6}
  - {name: left, source: 2, target: 3, length: 0.08, radius: 4.0e-3, elements: 4}
  - {name: right, source: 2, target: 4, length: 0.08, radius: 4.0e-3, elements: 4}
inlets:
  - vessel: parent
    type: flow
    period: 1.0
    table: [[0.0, 2.5e-6], [0.1, 1.0e-4], [0.3, 2.5e-5], [0.45, 0.0], [1.0, 2.5e-6]]
outlets:
  - {vessel: left, type: windkessel3, R1: 1.0e+8, C: 5.0e-10, R2: 1.5e+9}
  - {vessel: right, type: windkessel3, R1: 1.0e+8, C: 5.0e-10, R2: 1.5e+9}
probes:
  - {name: mid, vessel: parent, at: 0.5}
  - {name: left_end, vessel: left, at: 1.0}
"""


# start_delay_s of nodes whose every frame a test must hear (realtime:=false runs the whole
# case in well under a second). Here the listener matches a new node's publishers about 2 s
# after the node is up; with the machine at load 2.5 (2 cores) the node's writers matched
# after a 2 s delay in 3 of 8 runs, and the listener heard nothing. 5 s covers that.
START_DELAY_S = 5.0

CASE_T = np.array([0.0, 0.1, 0.3, 0.45, 1.0])              # inlet table of TEST_CASE [s]
CASE_Q = np.array([2.5e-6, 1.0e-4, 2.5e-5, 0.0, 2.5e-6])   # [m^3/s]


def write_test_case(directory: Path) -> Path:
    """Write TEST_CASE to ``directory/test_bifurcation.yaml`` and return its path."""
    path = Path(directory) / 'test_bifurcation.yaml'
    path.write_text(TEST_CASE)
    return path


def _format(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return repr(value) if isinstance(value, float) else str(value)


class NodeProcess:
    """``python -m hemo_ros.ros.node --ros-args -p ...`` in a subprocess (env inherited).

    Output goes to ``log_path``; :meth:`stop` sends a signal and returns the exit code.
    """

    def __init__(self, params: dict, log_path: Path, module: str = 'hemo_ros.ros.node',
                 extra_args: Optional[list[str]] = None) -> None:
        cmd = [sys.executable, '-m', module, *(extra_args or [])]
        if params:
            cmd.append('--ros-args')
            for k, v in params.items():
                cmd += ['-p', f'{k}:={_format(v)}']
        env = dict(os.environ)
        env['PYTHONPATH'] = os.pathsep.join([str(REPO), env.get('PYTHONPATH', '')])
        env['PYTHONUNBUFFERED'] = '1'
        self.log_path = Path(log_path)
        self._log = open(self.log_path, 'wb')
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT, env=env)

    def output(self) -> str:
        """Everything the process printed so far."""
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors='replace')

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 15.0) -> int:
        """Send ``sig``, wait for exit (kill after ``timeout`` s) and return the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()
        return self.proc.returncode

    def __enter__(self) -> 'NodeProcess':
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop()


def wait_for_output(node: NodeProcess, text: str, timeout: float) -> None:
    """Wait until ``node`` has printed ``text``; AssertionError with its output otherwise."""
    end = time.monotonic() + timeout
    while text not in node.output():
        if time.monotonic() > end or node.proc.poll() is not None:
            raise AssertionError(f'{text!r} not printed within {timeout:g} s:\n{node.output()}')
        time.sleep(0.05)


class Listener:
    """An rclpy node in this process, spinning in a background thread on a private context.

    ``subscribe(topic, type, qos)`` records ``(monotonic receive time, message)`` in
    ``self.received[topic]``; ``raw=True`` stores the CDR bytes instead.
    """

    def __init__(self, name: str = 'hemo_test_listener') -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received: dict[str, list] = {}
        self.subscriptions: dict[str, Any] = {}
        self.lock = threading.Lock()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # noqa: BLE001 - context shut down while spinning
                if not self.context.ok():
                    return
                raise

    def subscribe(self, topic: str, msg_type: type, qos: Any, raw: bool = False) -> None:
        with self.lock:
            self.received.setdefault(topic, [])

        def callback(msg: Any) -> None:
            with self.lock:
                self.received[topic].append((time.monotonic(), msg))
        self.subscriptions[topic] = self.node.create_subscription(msg_type, topic, callback,
                                                                 qos, raw=raw)

    def wait_matched(self, timeout: float) -> float:
        """Wait until every subscription has matched a publisher; the seconds it took.

        Nodes started with ``start_delay_s`` publish nothing before that delay: a test that
        must see every frame waits here first and fails, naming the topics, if discovery
        has not finished in ``timeout`` seconds.
        """
        t0 = time.monotonic()
        self.wait_for(lambda: all(s.get_publisher_count() for s in self.subscriptions.values()),
                      timeout, lambda: 'publishers of ' + ', '.join(
                          t for t, s in self.subscriptions.items() if not s.get_publisher_count()))
        return time.monotonic() - t0

    def messages(self, topic: str) -> list:
        with self.lock:
            return list(self.received.get(topic, []))

    def wait_for(self, predicate: Callable[[], bool], timeout: float,
                 what: str | Callable[[], str] = 'condition') -> None:
        """Poll ``predicate`` every 20 ms; AssertionError after ``timeout`` seconds.

        ``what`` names the condition in the error; a callable is evaluated at the failure,
        so the message can show what was received instead.
        """
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return
            time.sleep(0.02)
        raise AssertionError(f'timed out after {timeout:g} s waiting for '
                             f'{what() if callable(what) else what}')

    def call(self, srv_type: type, service: str, request: Any, timeout: float = 10.0) -> Any:
        """Call ``service`` and wait for its response (AssertionError after ``timeout`` s)."""
        client = self.node.create_client(srv_type, service)
        if not client.wait_for_service(timeout_sec=timeout):
            raise AssertionError(f'{service} not available')
        future = client.call_async(request)
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            time.sleep(0.02)
        assert future.done(), f'{service} call timed out'
        return future.result()

    def set_parameters(self, target: str, values: dict, timeout: float = 10.0) -> list:
        """Call ``/<target>/set_parameters``; returns the SetParametersResult list."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        req = SetParameters.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        return list(self.call(SetParameters, f'/{target}/set_parameters', req,
                              timeout).results)

    def describe_parameters(self, target: str, names: list[str],
                            timeout: float = 10.0) -> list:
        """Call ``/<target>/describe_parameters``; the ParameterDescriptor list."""
        from rcl_interfaces.srv import DescribeParameters
        return list(self.call(DescribeParameters, f'/{target}/describe_parameters',
                              DescribeParameters.Request(names=names), timeout).descriptors)

    def close(self) -> None:
        self.node.destroy_node()
        self.context.try_shutdown()
        self._thread.join(2.0)


def read_mcap(path: Path) -> dict[str, list]:
    """{topic: [(log_time_ns, raw bytes, decoded)]} of an MCAP file (mcap_ros2 decoder).

    The node logs every message it publishes with its stamp as log time, so a log pairs
    the topics of one frame exactly, where best-effort subscriptions may drop some.
    """
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out: dict[str, list] = {}
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_summary() is not None     # summary written: file was closed
        for _, ch, m, d in reader.iter_decoded_messages(log_time_order=True):
            out.setdefault(ch.topic, []).append((m.log_time, m.data, d))
    return out


def positions_in_log(received: list, recorded: list) -> list[int]:
    """Index in ``recorded`` of each of ``received`` (arrays), asserting they come in order.

    Best effort may drop messages but never reorders or alters them: every received array is
    a logged one, and their positions increase.
    """
    pos, start = [], 0
    for k, g in enumerate(received):
        i = next((i for i in range(start, len(recorded)) if np.array_equal(g, recorded[i])),
                 None)
        assert i is not None, f'received message {k} is not in the log after position {start}'
        pos.append(i)
        start = i + 1
    return pos


def diagnostics_values(msg: Any) -> dict[str, str]:
    """KeyValue pairs of the first status of a DiagnosticArray."""
    return {kv.key: kv.value for kv in msg.status[0].values}


class FakeDivergence(RuntimeError):
    """Stand-in for SolverDivergence in the runner unit tests."""


class FakeSimulation:
    """Tiny test double of the Model protocol (hemo_ros.patient.model) for the runner tests.

    One segment whose nodal flow equals the inlet flow and pressure equals 1e4 * flow; the
    inlet is a constant ``q0`` (or the override). ``diverge_at`` lists step indices that raise
    FakeDivergence once each; a beat starts every ``beat_steps`` steps.
    """

    def __init__(self, dt: float = 1e-3, q0: float = 1e-4, diverge_at: tuple = (),
                 beat_steps: int = 100) -> None:
        self.beat_steps = beat_steps
        self.dt, self.t, self.q0 = dt, 0.0, q0
        self.override: Optional[float] = None
        self.steps = 0
        self.diverge_at = set(diverge_at)
        self.scales: dict[str, float] = {}
        self.waveforms: list = []
        self.segment_names, self.probe_names = ('seg',), ('p',)
        self._q = q0
        self.beat_index = 0
        self.restored = 0
        self.axisymmetric_segments: tuple[str, ...] = ()

    def step(self) -> Any:
        from types import SimpleNamespace
        if self.steps in self.diverge_at:
            self.diverge_at.discard(self.steps)
            raise FakeDivergence(f'forced divergence at step {self.steps}')
        self.steps += 1
        self.t = self.steps * self.dt
        self._q = self.q0 if self.override is None else self.override
        return SimpleNamespace(newton_iterations=2, residual=0.0,
                               new_beat=self.steps % self.beat_steps == 0)

    def segment_fields(self, name: str) -> tuple:
        q = np.full(3, self._q)
        return 1e4 * q, q, np.full(3, 1e-5)

    def probe_values(self) -> dict:
        return {'p': (1e4 * self._q, self._q, 1e-5)}

    def axisymmetric_outputs(self) -> dict:
        return {}

    def save_state(self) -> Any:
        return (self.steps, self.t, self._q)

    def restore_state(self, state: Any) -> None:
        self.steps, self.t, self._q = state
        self.restored += 1

    def set_inlet_override(self, value: Optional[float], inlet: int = 0) -> None:
        self.override = value

    def set_inlet_waveform(self, t: np.ndarray, values: np.ndarray, inlet: int = 0) -> None:
        if np.any(values < 0):
            raise ValueError('values: negative flow not accepted by the fake')
        self.waveforms.append((t, values))

    def set_heart_rate_scale(self, f: float) -> None:
        self.scales['heart_rate'] = f

    def set_flow_scale(self, f: float) -> None:
        self.scales['flow'] = f

    def set_resistance_scale(self, f: float) -> None:
        self.scales['resistance'] = f
