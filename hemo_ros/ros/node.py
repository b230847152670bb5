"""hemo_node: the live virtual patient.

Steps the :class:`~hemo_ros.patient.model.Model` of the case (``build_model``: the 1D network,
or the coupled model for a case with axisymmetric vessels) in its own thread
(:class:`~hemo_ros.ros.runner.SolverRunner`), publishes every segment's nodal pressure and flow,
stamped probe pressures, a latched ``network`` description and ``/diagnostics``, takes inlet
waveforms and streamed inlet flow, and logs everything it publishes or accepts to MCAP
(crash-safe: chunks flushed every ``mcap_chunk_interval_s``). With ``foxglove_port`` it also
serves every published topic, the same CDR bytes, to the Foxglove app over a WebSocket.

Topics: the rows of the table in :mod:`hemo_ros.ros.topics` (name, type, QoS, rate, units),
which also writes the table of docs/node.md. Per segment its nodal pressure and flow (and
wall stress, wall shear stress where asked or axisymmetric), per probe its stamped pressure
and per-beat systolic, diastolic and mean (velocity profiles on axisymmetric segments), the
per-beat vitals, a heart's blocks, the bedside monitor's waveforms, the latched ``network``
description, ``/diagnostics`` and ``/clock``; inputs ``inlet/waveform``, ``inlet/flow`` and
``scenario/action``. Names are declared relative (remappable); the log and the Foxglove server
carry the resolved names.

The path out is one way: the solver thread (:class:`~hemo_ros.ros.runner.SolverRunner`) hands
each frame, with the beats finished since the previous one, to :meth:`HemoNode._queue_frame`,
which queues its encoded messages in the node's one :class:`~hemo_ros.ros.sink.Sink`; the
runner gives the sink the slack between steps to publish, log and forward them.
"""
from __future__ import annotations

from functools import partial
import gc
import json
import math
from pathlib import Path
import re
import sys
import threading
import time
from typing import Any, Optional

import numpy as np
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64, Float64MultiArray, String

from hemo_ros.bedside.monitor import BedsideMonitor, finger_sites
from hemo_ros.io import cdr
from hemo_ros.io.mcap_log import McapLogger
from hemo_ros.io.messages import check_flow_sample, parse_waveform
from hemo_ros.io.paths import output_problem
from hemo_ros.io.state_cache import state_key
from hemo_ros.patient.vitals import pwv_pair
from hemo_ros.ros.messages import diagnostic_array, message_definition
from hemo_ros.ros.monitor_topics import MonitorTopics, respiration_rate
from hemo_ros.ros.parameters import PARAMETERS, SCALES, check_value, declare
from hemo_ros.ros.runner import Frame, Monitors, RunnerConfig, SolverRunner
from hemo_ros.ros.scenario_topics import ScenarioTopics
from hemo_ros.ros.settling import Settler, SettleReport
from hemo_ros.ros.sink import Sink
from hemo_ros.ros.topics import (
    BY_NAME,
    CLOCK,
    DIAGNOSTICS,
    FLOW,
    NETWORK,
    WAVEFORM,
    Items,
    TopicSet,
    topic_token,
)
from hemo_ros.ros.vitals_topics import VitalsTopics

__all__ = ['HemoNode', 'main', 'resolve_case', 'topic_token']

MONITOR_BUDGET = 2000.0   # segment-array messages per second a default node may emit [1/s]
OK, WARN, ERROR = 0, 1, 2   # diagnostic_msgs/DiagnosticStatus levels
EXIT_SOLVER_FAILED = 3      # exit status after the solver thread gave up (reported first)



def case_dirs() -> list[Path]:
    """Directories searched for case files: installed share dir, then the source tree."""
    dirs = []
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(Path(get_package_share_directory('hemo_ros')) / 'config' / 'cases')
    except Exception:  # noqa: BLE001 - not installed in an ament prefix
        pass
    dirs.append(Path(__file__).resolve().parents[2] / 'config' / 'cases')
    return dirs


#: The case of ``case:=''``: the resting adult with a heart, at the node's live step.
DEFAULT_CASE = 'adult_live.yaml'


def resolve_case(value: str) -> Path:
    """Path of a case file: '' is the shipped default; relative names also search case_dirs().

    Raises
    ------
    ValueError
        If no such file exists.
    """
    names = [value] if value else [DEFAULT_CASE, 'default.yaml']
    if value and Path(value).is_file():
        return Path(value).resolve()
    for d in case_dirs():
        for name in names:
            if (d / name).is_file():
                return (d / name).resolve()
    raise ValueError(f"case {value or '(default)'!r} not found; give a YAML path in parameter "
                     f"'case' (searched {[str(d) for d in case_dirs()]})")


class HemoNode(Node):
    """ROS 2 node running the blood-flow solver as a live virtual patient.

    Parameters are declared in ``__init__`` (see ``config/hemo_node.yaml``); ``case``, ``dt``,
    rates, ``realtime``, ``mcap_*``, ``foxglove_*``, ``probes``, ``qos_depth`` and ``settle``
    (run to the periodic state before publishing) are read-only after start;
    ``heart_rate_scale``, ``flow_scale``, ``resistance_scale`` (from the next beat),
    ``inlet_timeout_s`` and ``max_inlet_flow`` may be set while running.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('hemo_node', **kwargs)
        self._declare()
        self._rejected = {WAVEFORM.name: 0, FLOW.name: 0}
        self._warned: dict[tuple[str, str], tuple[float, int]] = {}
        self._lock = threading.Lock()
        self._build_simulation()
        self._log_file: Optional[McapLogger] = None
        self._foxglove: Optional[Any] = None
        self._make_topics()
        self._open_foxglove()       # first: a busy port stops the node before a log is opened
        self._open_log()
        self._sink = Sink(self._log_file, self._foxglove, max_backlog=3 * self._frame_messages())
        self._make_runner()
        self._make_subscriptions()
        self._scenario = ScenarioTopics(self, self.runner, int(self._p('qos_depth')),
                                        self._record_input)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._last_diag = (time.monotonic(), self.sim.t, 0.0)
        self._diag_timer = self.create_timer(1.0, self._publish_diagnostics)
        self._settler = Settler(self.sim, bool(self._p('settle')), self._go_live,
                                self._runner_log, self._divergence_error, state_key(
                                    self._case, self.sim.dt, {n: self._p(n) for n in SCALES}))
        self._settler.start()
        self.get_logger().info(
            f'case {self.case_path.name}: {len(self.sim.segment_names)} segments, '
            f'{len(self._probes)} probes, dt={self.sim.dt:g} s, '
            f'publish {self.publish_rate:g} Hz (segments {self.segment_rate:g} Hz), '
            f"{'real time' if self.realtime else 'as fast as possible, /clock'}"
            + (f', logging to {self._log_file.path}' if self._log_file else '')
            + (f', Foxglove at ws://{self._foxglove.host}:{self._foxglove.port}'
               if self._foxglove else ''))

    # ---- set-up -----------------------------------------------------------------------
    def _declare(self) -> None:
        """Every parameter of the table except ``scenario`` (ScenarioTopics declares it)."""
        for spec in PARAMETERS:
            if spec.name != 'scenario':
                declare(self, spec.name)
        self.realtime = bool(self._p('realtime'))

    def _p(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _build_simulation(self) -> None:
        from hemo_ros.case import load_case
        from hemo_ros.numerics.newton import SolverDivergence
        from hemo_ros.patient.model import build_model
        self.case_path = resolve_case(self._p('case'))
        case = self._case = load_case(self.case_path)
        self._divergence_error = SolverDivergence
        self._probe_vessel = {p.name: p.vessel for p in case.probes}
        self.sim = build_model(case)
        self._axi_vessels = list(self.sim.axisymmetric_segments)
        if self._p('dt') > 0.0:
            self.sim.dt = float(self._p('dt'))
        for name, kind in SCALES.items():
            problem = check_value(name, self._p(name), case)
            if problem:
                raise ValueError(problem)
            if self._p(name) != 1.0:
                getattr(self.sim, f'set_{kind}_scale')(float(self._p(name)))
        every = max(1, round(1.0 / (self._p('publish_rate_hz') * self.sim.dt)))
        self.publish_rate = 1.0 / (every * self.sim.dt)
        self._hoop = bool(self._p('publish_wall_stress')) and not self._axi_vessels
        arrays = (2 + self._hoop) * len(self.sim.segment_names) + len(self._axi_vessels) + sum(
            v in self._axi_vessels for v in self._probe_vessel.values())
        seg_rate = self._p('segment_rate_hz') or min(self.publish_rate, MONITOR_BUDGET / arrays)
        self._seg_every = max(1, round(self.publish_rate / seg_rate))
        self.segment_rate = self.publish_rate / self._seg_every
        self._config = RunnerConfig(realtime=self.realtime, publish_every=every,
                              fields_every=self._seg_every, nice=int(self._p('solver_nice')),
                              lead_s=float(self._p('pacing_lead_s')),
                              rate_factor=float(self._p('rate_factor')),
                              max_sim_time=float(self._p('max_sim_time')),
                              inlet_timeout_s=float(self._p('inlet_timeout_s')),
                              start_delay_s=float(self._p('start_delay_s')),
                              wall_stress=self._hoop,
                              case_waveform=None if not case.inlets else (
                                  np.asarray(case.inlets[0].t, float),
                                  np.asarray(case.inlets[0].values, float)))
        self._epoch_ns = time.time_ns() if self.realtime else 0
        self._frames = 0
        self.failure = ''        # set once /diagnostics reported a failed solver thread
        self._failure_reports = 0

    def _make_runner(self) -> None:
        """The solver thread: frames to :meth:`_queue_frame`, its slack to the sink."""
        self.runner = SolverRunner(self.sim, self._config, self._queue_frame, self._runner_log,
                                   divergence_error=self._divergence_error, sink=self._sink)

    def _make_topics(self) -> None:
        """Publishers and channels of every row of the topic table this node has."""
        wanted = [s.strip() for s in self._p('probes').split(',') if s.strip()]
        unknown = sorted(set(wanted) - set(self.sim.probe_names))
        if unknown:
            raise ValueError(f'probes {unknown} are not in the case; choose from '
                             f'{list(self.sim.probe_names)} or leave probes empty for all')
        self._probes = wanted or list(self.sim.probe_names)
        sites = self._monitor_sites()
        self._topics = TopicSet(self, self._items(sites), int(self._p('qos_depth')))
        each = self._topics.each
        self._pressure = each(BY_NAME['segments/{name}/pressure'])
        self._flow = each(BY_NAME['segments/{name}/flow'])
        self._wss = each(BY_NAME['segments/{name}/wall_shear_stress'])
        self._hoop_stress = each(BY_NAME['segments/{name}/hoop_stress'])
        self._probe_out = each(BY_NAME['probes/{name}/pressure'])
        self._profiles = each(BY_NAME['probes/{name}/velocity_profile'])
        self._block_p = each(BY_NAME['blocks/{name}/pressure'])
        self._block_v = each(BY_NAME['blocks/{name}/volume'])
        self._vitals = VitalsTopics(self._case, self._topics)
        self._monitor_topics = None if sites is None else MonitorTopics(self._topics, sites)
        self._sim_clock = self._topics.get(CLOCK)

    def _items(self, sites: Optional[tuple[str, str]]) -> Items:
        """What the rows of the topic table are made for, in this node."""
        circuit = getattr(self.sim, 'circuit', None)
        blocks = list(self.sim.block_probe_names) if circuit is not None else []
        on = {True: [''], False: []}
        return {'segment': list(self.sim.segment_names),
                'axisymmetric_segment': self._axi_vessels,
                'wall_stress_segment': list(self.sim.segment_names) if self._hoop else [],
                'probe': self._probes,
                'axisymmetric_probe': [n for n in self._probes
                                       if self._probe_vessel[n] in self._axi_vessels],
                'pulse_wave_velocity': on[bool(pwv_pair(self._case))],
                'heart': on[self._case.circulation is not None],
                'block': blocks, 'chamber': [n for n in blocks if n in circuit.chambers],
                'monitor': on[sites is not None], 'simulated_clock': on[not self.realtime]}

    def _monitor_sites(self) -> Optional[tuple[str, str]]:
        """ECG, arterial line and PPG sites, where the case has a radial probe and outlet."""
        if not self._p('bedside_monitor'):
            return None
        try:
            return finger_sites(self.sim)
        except (ValueError, AttributeError) as exc:
            self.get_logger().info(f'no bedside monitor topics: {exc}')
            return None

    def _open_log(self) -> None:
        path = self._p('mcap_path')
        if not path:
            return
        problem = output_problem(Path(path))
        if problem:
            raise ValueError(f"mcap_path {path}: {problem}. Fix: give parameter 'mcap_path' "
                             'a new or regular file in a writable folder')
        self._log_file = McapLogger(path, chunk_interval_s=self._p('mcap_chunk_interval_s'),
                                    max_duration_s=self._p('mcap_max_duration_s'),
                                    max_size_bytes=round(self._p('mcap_max_size_mb') * 1e6),
                                    definition=message_definition)
        self._topics.register(log=self._log_file)

    def _open_foxglove(self) -> None:
        """The Foxglove WebSocket server of parameter ``foxglove_port`` (0: none)."""
        if self._p('foxglove_port'):
            from hemo_ros.ros.foxglove_bridge import FoxgloveBridge
            self._foxglove = FoxgloveBridge(int(self._p('foxglove_port')),
                                            str(self._p('foxglove_host')),
                                            latched=(self._topics.get(NETWORK).topic,))
            self._topics.register(bridge=self._foxglove)   # every topic advertised from the start

    def _network_description(self) -> dict:
        desc = dict(self.sim.topology())
        desc.update({
            'case': str(self.case_path), 'dt': self.sim.dt, 'realtime': self.realtime,
            'publish_rate_hz': self.publish_rate, 'segment_rate_hz': self.segment_rate,
            'array_layout': "Float64MultiArray, one dim 'node', values ordered as 'z'",
            'topics': self._topics.description()})
        topics = desc['topics']
        for group in ('segments', 'probes', 'blocks', 'inputs', 'vitals'):
            topics.setdefault(group, {})
        topics['vitals'].setdefault('probes', {})
        topics['vitals'].update(self._vitals.description())
        if self._monitor_topics is not None:
            topics['monitor'].update(self._monitor_topics.description())
        if self._hoop_stress:
            desc['hoop_stress_layout'] = (
                "Float64MultiArray, one dim 'node', circumferential wall stress [Pa] at "
                "mid-wall (innermost layer of a layered wall), at the segment's 'z'")
        if self._wss:
            desc['wall_shear_stress_layout'] = (
                "Float64MultiArray, one dim 'node', values [Pa] at the segment's 'z', "
                'tau_w = -mu du/dr at r = R (positive for forward flow)')
            desc['velocity_profile_layout'] = (
                "Float64MultiArray 2 x N, dims 'channel' (size 2: row 0 r [m], row 1 u [m/s]) "
                "and 'sample' (N points from the axis r = 0 to the wall r = R)")
        return desc

    def _publish_network(self) -> None:
        msg = String(data=json.dumps(self._network_description()))
        self._sink.send(self._topics.get(NETWORK), msg, self._stamp_ns(self.sim.t))

    def _make_subscriptions(self) -> None:
        rel = self._topics.profiles[WAVEFORM.qos]
        self.create_subscription(Float64MultiArray, WAVEFORM.name, self._on_waveform, rel,
                                 raw=True)
        self.create_subscription(Float64, FLOW.name, self._on_flow, rel, raw=True)

    # ---- publishing (solver thread) ---------------------------------------------------
    def _stamp_ns(self, t: float) -> int:
        return self._epoch_ns + round(t * 1e9 / (self._p('rate_factor') if self.realtime else 1))

    def _frame_messages(self) -> int:
        """Messages in a frame that carries the segment arrays."""
        return (len(self._pressure) + len(self._flow) + len(self._hoop_stress) + len(self._wss)
                + len(self._profiles) + len(self._probe_out) + 1)

    def _queue_frame(self, frame: Frame) -> None:
        """Encode a frame's messages lazily (io.cdr) into the sink; sent in the slack."""
        t_ns, put = self._stamp_ns(frame.clock), self._sink.put
        if self._sim_clock is not None:
            put(self._sim_clock, cdr.clock(t_ns), t_ns)
        if self._frames % self._seg_every == 0:     # the runner filled the fields
            for name, (p, q) in frame.fields.items():
                put(self._pressure[name], partial(cdr.node_array, p), t_ns)
                put(self._flow[name], partial(cdr.node_array, q), t_ns)
            self._queue_axisymmetric(frame, t_ns)
            for name, channel in self._hoop_stress.items():
                put(channel, partial(cdr.node_array, frame.hoop_stress[name]), t_ns)
        for name, channel in self._probe_out.items():
            put(channel, partial(cdr.fluid_pressure, frame.probes[name][0], t_ns, name), t_ns)
        for name, channel in self._block_p.items():
            p, v = frame.blocks[name]
            put(channel, partial(cdr.fluid_pressure, p, t_ns, name), t_ns)
            if name in self._block_v:
                put(self._block_v[name], partial(cdr.float64, v), t_ns)
        offset = frame.clock - frame.t
        withheld = self._vitals.implausible
        self._vitals.publish(frame.beats, self._sink, self._stamp_ns, offset)
        if self._vitals.implausible > withheld:
            self._runner_log('warn', 'implausible beat, its vitals withheld: '
                             f'{self._vitals.last_problem}')
        if self._monitor_topics is not None:
            self._monitor_topics.publish(frame.bedside, self._sink,
                                         lambda t: self._stamp_ns(t + offset))
        self._frames += 1
        if not self.realtime:          # no pacing, no slack: send now
            self._sink.flush()

    def _queue_axisymmetric(self, frame: Frame, t_ns: int) -> None:
        """Wall shear stress and velocity profiles (at the segment-array rate)."""
        for name, channel in self._wss.items():
            wss = frame.axisymmetric[name]['wall_shear_stress']
            self._sink.put(channel, partial(cdr.node_array, wss), t_ns)
        for name, channel in self._profiles.items():
            r, u = frame.axisymmetric[self._probe_vessel[name]]['profiles'][name]
            self._sink.put(channel, partial(cdr.profile_array, r, u), t_ns)

    def _go_live(self, report: SettleReport) -> None:
        """Settled (settling thread): stamps from now, vitals from this beat, start pacing."""
        from hemo_ros.patient.vitals import BeatMonitor
        if self.realtime:
            self._epoch_ns = time.time_ns() - round(report.live_since_sim_time * 1e9
                                                    / self._p('rate_factor'))
        self._last_diag = (time.monotonic(), self.sim.t, 0.0)
        self._publish_network()                     # stamped at the first live sample
        bedside = None
        if self._monitor_topics is not None:
            rate = respiration_rate(self._scenario.player)
            bedside = BedsideMonitor(self.sim, self._monitor_topics.sites[0], rate)
            self._monitor_topics.respiration_rate = rate
        self.runner.start(Monitors(BeatMonitor(self.sim, self._case), bedside))

    def _runner_log(self, level: str, text: str) -> None:
        # rclpy ties a call site to one severity and one throttle: one call per kind, so the
        # per-step divergence messages do not hide the rare recovery ones
        logger = self.get_logger()
        if level == 'error' and 'diverged' in text:
            logger.error(text, throttle_duration_sec=1.0)
        elif level == 'error':
            logger.error(text, throttle_duration_sec=0.2)
        elif level == 'warn':
            logger.warning(text, throttle_duration_sec=2.0)
        else:
            logger.info(text)

    # ---- inputs (executor thread) -----------------------------------------------------
    def _input_time_ns(self) -> int:
        # inputs are logged on the outputs' time base (simulated time, offset to the wall clock
        # at start when realtime), so a log shows at which simulated time each input arrived
        return self._stamp_ns(self.sim.t)

    def _record_input(self, topic: str, data: bytes) -> None:
        """Log an accepted input message (CDR bytes) of ``topic`` (declared name)."""
        self._sink.record(self._topics.get(BY_NAME[topic]), data, self._input_time_ns())

    def _reject(self, topic: str, reason: str) -> None:
        """Count a rejected input; warn at most every 2 s per (topic, kind of problem)."""
        key = (topic, re.sub(r'[-+0-9.e]+', '#', reason))
        now = time.monotonic()
        with self._lock:
            self._rejected[topic] += 1
            count = self._rejected[topic]
            last, suppressed = self._warned.get(key, (-math.inf, 0))
            if now - last < 2.0:
                self._warned[key] = (last, suppressed + 1)
                return
            self._warned[key] = (now, 0)
        more = f' ({suppressed} similar suppressed)' if suppressed else ''
        self.get_logger().warning(f'{topic} rejected ({count} so far): {reason}{more}')

    def _on_waveform(self, data: bytes) -> None:
        if not self._case.inlets:
            self._reject(WAVEFORM.name, 'this case has a heart: it takes no inlet waveform '
                         '(act on it with scenario/action, e.g. {"contractility": 0.8})')
            return
        try:
            msg = deserialize_message(data, Float64MultiArray)
            t, q = parse_waveform(msg, self._p('max_inlet_flow'))
        except ValueError as exc:
            self._reject(WAVEFORM.name, str(exc))
            return
        self.runner.submit_waveform(t, q)
        self._record_input(WAVEFORM.name, data)
        self.get_logger().info(f'{WAVEFORM.name} accepted: {len(t)} samples, period '
                               f'{t[-1]:.3f} s, adopted at the next beat')

    def _on_flow(self, data: bytes) -> None:
        if not self._case.inlets:
            self._reject(FLOW.name, 'this case has a heart: it takes no inlet flow')
            return
        try:
            value = check_flow_sample(deserialize_message(data, Float64).data,
                                               self._p('max_inlet_flow'))
        except ValueError as exc:
            self._reject(FLOW.name, str(exc))
            return
        self.runner.submit_flow(value)
        self._record_input(FLOW.name, data)

    def _on_set_parameters(self, params: list) -> SetParametersResult:
        """Refuse a set unless every value passes the table's check (and the solver's rule)."""
        for param in params:
            problem = check_value(param.name, param.value, self._case)
            if problem:
                return SetParametersResult(successful=False, reason=problem)
        for param in params:
            if param.name in SCALES:
                self.runner.set_scale(SCALES[param.name], float(param.value))
                self.get_logger().info(f'{param.name} = {param.value:g} from the next beat')
        return SetParametersResult(successful=True)

    # ---- diagnostics (executor thread, 1 Hz) --------------------------------------------
    def _diagnostic_values(self) -> tuple[int, str, dict]:
        st = self.runner.stats()
        now = time.monotonic()
        wall0, sim0, busy0 = self._last_diag
        self._last_diag = (now, st.sim_time, st.busy_s)
        rtf = (st.sim_time - sim0) / max(now - wall0, 1e-9)
        with self._lock:
            rejected = dict(self._rejected)
        values = {
            'real_time_factor': rtf, 'sim_time': st.sim_time, 'steps': st.steps,
            'step_overruns': st.overruns, 'schedule_resyncs': st.resyncs,
            'newton_iterations': st.newton_last, 'newton_iterations_max': st.newton_max,
            'newton_iterations_mean': st.newton_total / max(st.steps, 1),
            'compute_s_per_sim_s': (st.busy_s - busy0) / max(st.sim_time - sim0, 1e-12),
            'rejected_messages': sum(rejected.values()) + st.rejected_waveforms,
            'rejected_inlet_waveform': rejected[WAVEFORM.name] + st.rejected_waveforms,
            'rejected_inlet_flow': rejected[FLOW.name],
            'inlet_source': st.inlet_source, 'divergences': st.divergences,
            'last_divergence': st.last_divergence or 'none', 'beats': st.beats,
            'publish_rate_hz': self.publish_rate, 'segment_rate_hz': self.segment_rate,
            'publish_errors': st.publish_errors, 'finished': st.finished,
            'inlet_reverts': st.extra.get('reverts', 0), 'rewinds': st.extra.get('rewinds', 0),
            **self._settler.diagnostic_values()}
        values.update(self._scenario.diagnostic_values())
        values.update(self._vitals.diagnostic_values())
        values['rejected_messages'] += (values['rejected_scenario_action']
                                        + values['dropped_scenario_action'])
        values.update(faults=st.faults, last_fault=st.last_fault or 'none',
                      failed=st.failed or self._settler.failed or 'no')
        return (*self._status(st, values), values)

    def _status(self, st: Any, values: dict) -> tuple[int, str]:
        """Level and message of a report: faults, settling, then what changed since the last."""
        level_text = self._fault_status(st)
        if level_text is not None:
            return level_text
        if not self._settler.report.live:
            return OK, self._settler.status()
        prev = getattr(self, '_prev_counts', (0, 0, 0, 0))
        counts = (st.divergences, st.overruns, values['rejected_messages'],
                  values['implausible_beats'])
        self._prev_counts = counts
        if counts[0] > prev[0] or st.publish_errors:
            return ERROR, 'solver diverged; restored last good state'
        if counts[3] > prev[3] or values['last_beat_implausible']:
            return WARN, ('implausible beat, its vitals withheld: '
                          f"{values['last_implausible_beat']}")
        if counts[1] > prev[1] or counts[2] > prev[2] or 'timed out' in st.inlet_source:
            return WARN, 'overruns, rejected input or inlet timeout'
        return OK, 'running' if not st.finished else 'finished'

    def _fault_status(self, st: Any) -> Optional[tuple[int, str]]:
        """ERROR and why, when the solver or settling thread failed, faulted or fell silent."""
        failed = st.failed or self._settler.failed
        prev_faults, prev_steps = getattr(self, '_prev_faults', (0, -1))
        self._prev_faults = (st.faults, st.steps)
        if failed:
            self.failure = failed
            return ERROR, f'solver stopped, publishing nothing: {failed}'
        if st.faults > prev_faults:
            return ERROR, (f'solver fault, nothing published until recovered (rewound to the '
                           f'last good beat): {st.last_fault}')
        if st.started and not st.finished and st.steps == prev_steps:
            return ERROR, 'solver thread silent: no step since the last report'
        return None

    def _publish_diagnostics(self) -> None:
        level, text, values = self._diagnostic_values()
        t_ns = self._stamp_ns(values['sim_time']) if not self.realtime else time.time_ns()
        msg = diagnostic_array(f'{self.get_fully_qualified_name()}: solver', level,
                                        text, values, t_ns)
        self._sink.send(self._topics.get(DIAGNOSTICS), msg, t_ns)
        if self.failure:
            self._failure_reports += 1

    def should_exit(self) -> bool:
        """True once a failed solver thread has been reported on /diagnostics twice."""
        return self._failure_reports >= 2

    def destroy_node(self) -> None:
        """Stop the settling and solver threads, then the Foxglove server and the MCAP log."""
        self._settler.stop()
        self.runner.stop()
        if self._foxglove is not None:
            self._foxglove.close()
        if self._log_file is not None:
            self._log_file.close()
            text = f'closed {self._log_file.path} ({self._log_file.message_count} messages)'
            if self.context.ok():
                self.get_logger().info(text)
            else:  # after SIGINT/SIGTERM /rosout is gone; say it on stderr
                print(f'[hemo_node] {text}', file=sys.stderr)
        super().destroy_node()


def main(args: Optional[list[str]] = None) -> int:
    """Console entry point ``hemo_node``; exit code 1 for an invalid parameter or case.

    A solver thread that gave up (:class:`~hemo_ros.ros.runner.RunnerConfig`
    ``max_consecutive_faults``) is reported as ERROR on ``/diagnostics`` twice, then the node
    exits with ``EXIT_SOLVER_FAILED`` (3).

    SIGINT and SIGTERM stop the solver thread and close the log before the ROS context is
    shut down (:mod:`hemo_ros.ros.shutdown`); the exit status is then 0.
    """
    from rclpy.signals import SignalHandlerOptions

    from hemo_ros.ros.shutdown import spin_until_signal
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node, code = None, 0
    try:
        node = HemoNode()
        # Modules, case and model live as long as the node: frozen, the garbage collector's
        # full collections (~30 ms pauses of the stepping, 130k objects) no longer traverse them.
        gc.freeze()
        spin_until_signal(node, done=node.should_exit)
        if node.failure:
            print(f'hemo_node: {node.failure}', file=sys.stderr)
            code = EXIT_SOLVER_FAILED
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:   # bad parameter or case file: say which, no traceback
        print(f'hemo_node: {exc}', file=sys.stderr)
        code = 1
    except InvalidParameterTypeException as exc:
        print(f'hemo_node: {exc}. Fix: give floats with a decimal point (2.0, not 2)',
              file=sys.stderr)
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
