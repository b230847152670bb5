"""The solver thread of hemo_node: paces a Model, applies inputs, survives divergence.

:class:`SolverRunner` owns the :class:`~hemo_ros.patient.model.Model` and is the only
code that touches it once started. Other threads (the ROS executor) hand it commands through
thread-safe methods; every ``publish_every`` steps it builds a :class:`Frame` and calls the
``publish`` callback *from the solver thread*. Publishing there (rather than handing frames to
an executor timer) keeps each published sample exactly on its simulated time, adds no copy or
queue latency, and makes the cost of publishing visible in the step budget and the overrun
count; with the GIL a second publishing thread would not run in parallel anyway.

The path is one way: the runner hands each frame, with the beats finished since the previous
one (:class:`Monitors`), to ``publish`` (the node encodes it and queues the messages in its
:class:`~hemo_ros.ros.sink.Sink`), and gives the slack before the next deadlines to the
sink's ``send_until``, so a large frame does not make its step late. The runner never calls
back into the node for anything else.

Pacing (``realtime``): step k is due at ``anchor + k dt / rate_factor`` on ``time.monotonic``.
Steps run back to back until the last one finished ``lead_s`` or more ahead of its deadline;
then the thread sends what is queued and sleeps until it is only ``lead_s / 2`` ahead, a
cushion against being woken late (e.g. while another thread holds the GIL, up to the 5 ms
switch interval). The steps of such a burst run with warm caches: on a virtual machine a step
started straight after a sleep costs 1.3-5x one that follows another (``bench/bench_wakeup.py``
on the 2-vCPU KVM development machine). Outputs are published as computed, so a sample leaves
at most ``lead_s`` before its time stamp. A step finishing after its deadline is an overrun and
the following steps run without sleeping until the schedule is met again (catch-up). If the
lag exceeds ``max_lag_s`` the schedule is re-anchored and a resync counted. Nothing here
imports rclpy.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
import os
import threading
import time
from typing import Any, Callable, Optional, Protocol

import numpy as np

IDLE_MARGIN_S = 1e-4    # slack kept back from the sink before a step's deadline [s]


class Slack(Protocol):
    """What the runner hands its slack to (:class:`~hemo_ros.ros.sink.Sink`)."""

    def send_until(self, deadline: float) -> int:
        """Send queued messages until ``time.monotonic()`` reaches ``deadline``."""


@dataclass(frozen=True)
class Monitors:
    """Step observers whose results ride on every frame (both optional).

    Attributes
    ----------
    beats : BeatMonitor, optional
        Its ``pop()`` (beats finished since the last frame) goes into :attr:`Frame.beats`.
    bedside : BedsideMonitor, optional
        Its ``pop()`` (samples and beats due) goes into :attr:`Frame.bedside`.

    Each gets ``after_step()`` after every successful step and ``after_restore()`` after
    every rewind, from the solver thread.
    """

    beats: Any = None
    bedside: Any = None

    def observers(self) -> list[Any]:
        """The monitors that are set."""
        return [m for m in (self.beats, self.bedside) if m is not None]


@dataclass(frozen=True)
class RunnerConfig:
    """Settings of the solver thread.

    Attributes
    ----------
    realtime : bool
        Pace to the wall clock (True) or run as fast as possible (False).
    publish_every : int
        Publish a frame every this many steps (>= 1).
    rate_factor : float
        Simulated seconds per wall second when ``realtime`` (1 = real time).
    max_sim_time : float
        Stop after this many simulated seconds from :meth:`SolverRunner.start` [s]; 0 runs
        until stopped.
    inlet_timeout_s : float
        Wall time without an ``inlet/flow`` sample after which the waveform is used again [s].
    max_lag_s : float
        Lag behind the schedule beyond which the schedule is re-anchored [s].
    max_consecutive_divergences : int
        After this many divergences that restore the same snapshot (no publish interval
        completed in between), the case's own inlet and unit scales are restored.
    max_consecutive_faults : int
        Any other exception in the solver thread (a failing command, hook, observer or step)
        is a fault: the thread reverts to the last good inlet and unit scales and rewinds to
        the start of the last good beat. After this many faults without a whole good beat in
        between it gives up: ``RunnerStats.failed`` says why and the thread ends.
    start_delay_s : float
        Wall time to wait before the first step, e.g. for subscribers to be discovered [s].
    case_waveform : tuple of ndarray, optional
        ``(t, values)`` of the case's own inlet cycle: the fallback inlet after repeated
        divergence until a submitted waveform has completed a beat without diverging.
    wall_stress : bool
        Add every segment's circumferential wall stress to the frames (1D segments).
    nice : int
        Nice value of the solver thread, -20 (most favoured) to 19; 0 leaves it unchanged.
        On a busy machine a favoured solver thread is woken on time: below 0 needs root or
        CAP_SYS_NICE (Linux; refused elsewhere with a warning, the run carries on).
    fields_every : int
        Segment fields (and wall stress, axisymmetric outputs) go into every this many frames
        only, counted from the first; the others carry empty dicts (a node publishing segment
        arrays at a fraction of the probe rate saves copying them).
    lead_s : float
        How far ahead of its deadline a finished step must be before the thread sleeps [s],
        until it is ``lead_s / 2`` ahead: steps run in bursts of about ``lead_s / 2`` of
        simulated time (0: sleep after every step until its deadline).
    """

    realtime: bool = True
    publish_every: int = 20
    rate_factor: float = 1.0
    max_sim_time: float = 0.0
    inlet_timeout_s: float = 0.5
    max_lag_s: float = 0.5
    max_consecutive_divergences: int = 3
    max_consecutive_faults: int = 3
    start_delay_s: float = 0.0
    case_waveform: Optional[tuple] = None
    wall_stress: bool = False
    nice: int = 0
    fields_every: int = 1
    lead_s: float = 0.0


@dataclass
class Frame:
    """One published sample.

    ``t`` is the simulation's time [s]; ``clock`` [s] is the monotonic time to stamp it with:
    equal to ``t`` unless a rewind after repeated divergence moved the simulation back, in
    which case ``clock - t`` is the total rewound time.
    """

    t: float
    step: int
    fields: dict[str, tuple[np.ndarray, np.ndarray]]   # segment -> (p [Pa], q [m^3/s])
    probes: dict[str, tuple[float, float, float]]      # probe -> (p, q, A)
    new_beat: bool = False
    clock: float = 0.0
    # axisymmetric vessels (Model.axisymmetric_outputs): vessel ->
    # {'z', 'wall_shear_stress' [Pa], 'profiles': {probe: (r [m], u [m/s])}}
    axisymmetric: dict[str, dict[str, Any]] = field(default_factory=dict)
    hoop_stress: dict[str, np.ndarray] = field(default_factory=dict)   # segment -> [Pa]
    # 0D blocks of a heart (Model.block_values): chamber -> (p [Pa], V [m^3]),
    # compartment -> (p [Pa], q [m^3/s])
    blocks: dict[str, tuple[float, float]] = field(default_factory=dict)
    beats: list[Any] = field(default_factory=list)   # BeatVitals finished since the last frame
    bedside: Any = None                               # MonitorChunk due since the last frame


@dataclass
class RunnerStats:
    """Counters of the solver thread (copied out under the lock by :meth:`SolverRunner.stats`)."""

    steps: int = 0
    sim_time: float = 0.0
    busy_s: float = 0.0                 # wall time spent stepping and publishing [s]
    overruns: int = 0
    resyncs: int = 0
    newton_last: int = 0
    newton_max: int = 0                 # since the previous stats() call
    newton_total: int = 0
    divergences: int = 0
    last_divergence: str = ''
    rejected_waveforms: int = 0
    inlet_source: str = 'waveform'
    beats: int = 0
    publish_errors: int = 0
    finished: bool = False
    started: bool = False               # past start_delay_s: stepping
    faults: int = 0                     # exceptions other than a divergence, recovered or not
    last_fault: str = ''
    failed: str = ''                    # why the thread gave up ('' while it has not)
    extra: dict[str, Any] = field(default_factory=dict)


class SolverRunner:
    """Run a Model in a background thread (see the module docstring).

    Parameters
    ----------
    sim : Model
        The simulation; owned by the runner's thread after :meth:`start`.
    config : RunnerConfig
        Pacing and fallback settings.
    publish : callable(Frame)
        Called from the solver thread every ``config.publish_every`` steps (and once at t = 0).
    log : callable(level: str, text: str), optional
        Logging hook ('info', 'warn', 'error'); throttling is the caller's job.
    divergence_error : type
        Exception class that signals a diverged step (``SolverDivergence``).
    sink : Slack, optional
        When ``realtime``, its ``send_until`` gets the slack after a step that finished early,
        up to the ``time.monotonic`` deadline of the next step less ``IDLE_MARGIN_S``; its
        time counts as busy. At the end it gets ``send_until(inf)``: nothing stays queued.
    """

    def __init__(self, sim: Any, config: RunnerConfig, publish: Callable[[Frame], None],
                 log: Optional[Callable[[str, str], None]] = None,
                 divergence_error: type = RuntimeError, sink: Optional[Slack] = None) -> None:
        if config.publish_every < 1 or config.fields_every < 1:
            raise ValueError('publish_every and fields_every must be >= 1')
        self.sim = sim
        self.config = config
        self._publish = publish
        self._log = log or (lambda level, text: None)
        self._divergence_error = divergence_error
        self._sink = sink
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._commands: list[tuple[str, Any]] = []
        self._stats = RunnerStats()
        self._thread: Optional[threading.Thread] = None
        self._stream_rx: Optional[float] = None     # monotonic time of the last inlet/flow
        self._stream_value: Optional[float] = None
        self._good: Any = None
        self._good_stream: Optional[float] = None
        self._step = 0
        self._frames = 0                         # frames emitted
        self._consecutive_div = 0
        self._consecutive_faults = 0
        # inlet waveform bookkeeping: 'good' has completed a beat without divergence;
        # 'trial' was submitted and is pending or in its first beats
        self._wf_good = config.case_waveform
        self._wf_trial: Optional[tuple] = None
        self._wf_trial_beats = 0
        self._bridge: Optional[tuple] = None     # waveform driven through the override
        self._t_beat = 0.0                       # simulated time of the last beat start [s]
        self._beat_good: Any = None              # snapshot at a beat start on a good inlet
        self._rewound = 0.0                      # simulated time undone by rewinds [s]
        self._t0 = 0.0                           # model time at start() [s]
        self._monitors = Monitors()
        self._observers: list[Any] = []
        self.step_hooks: list[Callable[[], None]] = []   # called before every step (solver thread)

    # ---- commands, callable from any thread -------------------------------------------
    def submit_waveform(self, t: np.ndarray, q: np.ndarray) -> None:
        """Queue a new inlet cycle (t [s] from 0 to the period, q [m^3/s])."""
        self._queue('waveform', (np.asarray(t, float), np.asarray(q, float)))

    def submit_flow(self, q: float) -> None:
        """Queue a streamed inlet-flow sample [m^3/s] (held until the next one or timeout)."""
        self._queue('flow', (float(q), time.monotonic()))

    def set_scale(self, kind: str, value: float) -> None:
        """Queue a scale; ``kind`` is 'heart_rate', 'flow' or 'resistance'."""
        if kind not in ('heart_rate', 'flow', 'resistance'):
            raise ValueError(f"scale kind must be 'heart_rate', 'flow' or 'resistance', "
                             f"not {kind!r}")
        self._queue('scale', (kind, float(value)))

    def submit_call(self, fn: Callable[[], None]) -> None:
        """Queue ``fn()`` to run in the solver thread between two steps."""
        self._queue('call', fn)

    def _queue(self, kind: str, payload: Any) -> None:
        with self._lock:
            self._commands.append((kind, payload))

    def stats(self) -> RunnerStats:
        """Copy of the counters; resets the per-report Newton maximum."""
        with self._lock:
            names = self._stats.__dataclass_fields__
            s = RunnerStats(**{k: getattr(self._stats, k) for k in names})
            s.extra = dict(self._stats.extra)
            self._stats.newton_max = 0
            return s

    # ---- thread control ---------------------------------------------------------------
    def start(self, monitors: Monitors = Monitors()) -> None:
        """Start the solver thread; ``monitors`` follow every step from now on."""
        self._monitors = monitors
        self._observers = monitors.observers()
        self._beat_good = (self.sim.save_state(), self.sim.t, self._step)
        self._t0 = self._stats.sim_time = self.sim.t
        self._thread = threading.Thread(target=self._run, name='hemo_solver', daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        """Ask the thread to stop and wait for it (at most ``timeout`` seconds)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    @property
    def running(self) -> bool:
        """True while the solver thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    # ---- the solver thread ------------------------------------------------------------
    def _set_priority(self) -> None:
        """Apply ``config.nice`` to this (the solver) thread."""
        try:
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), self.config.nice)
        except (OSError, AttributeError) as exc:
            self._log('warn', f'solver thread nice {self.config.nice} refused ({exc}); '
                              'running at the default priority')

    def _run(self) -> None:
        try:
            if self.config.nice:
                self._set_priority()
            if self._stop.wait(self.config.start_delay_s):
                return
            with self._lock:
                self._stats.started = True
            self._emit(new_beat=False)
            self._loop()
        except Exception as exc:  # noqa: BLE001 - supervised: reported, the thread ends
            self._give_up(f'{type(exc).__name__}: {exc}')
        finally:
            if self._sink is not None:
                self._sink.send_until(math.inf)     # what is still queued goes out
            with self._lock:
                self._stats.finished = True

    def _loop(self) -> None:
        cfg = self.config
        dt_wall = self.sim.dt / cfg.rate_factor
        anchor, anchor_step = time.monotonic(), self._step
        while not self._stop.is_set():
            if cfg.max_sim_time > 0 and \
                    self.sim.t - self._t0 >= cfg.max_sim_time - 0.5 * self.sim.dt:
                self._log('info', f'reached max_sim_time = {cfg.max_sim_time:g} s')
                return
            t_start = time.monotonic()
            try:
                self._one_step(t_start)
            except Exception as exc:  # noqa: BLE001 - supervised: counted, rewound or ends
                if not self._fault(exc):
                    return
            t_end = time.monotonic()
            with self._lock:
                self._stats.busy_s += t_end - t_start
            if not cfg.realtime:
                continue
            deadline = anchor + (self._step - anchor_step) * dt_wall
            if t_end > deadline:
                with self._lock:
                    self._stats.overruns += 1
                if t_end - deadline > cfg.max_lag_s:
                    anchor, anchor_step = t_end, self._step
                    with self._lock:
                        self._stats.resyncs += 1
                    self._log('warn', f'solver fell {t_end - deadline:.3f} s behind real time; '
                                      'schedule re-anchored')
            elif deadline - t_end >= cfg.lead_s:
                self._use_slack(deadline - 0.5 * cfg.lead_s)

    def _one_step(self, now: float) -> None:
        """Commands, step hooks, one step and, when due, a frame."""
        self._apply_commands(now)
        for hook in self.step_hooks:
            hook()
        new_beat = self._advance()
        if new_beat is not None and self._step % self.config.publish_every == 0:
            self._emit(new_beat)

    def _fault(self, exc: Exception) -> bool:
        """An exception in the solver thread: rewind to the last good beat; False: give up."""
        self._consecutive_faults += 1
        reason = f't={self.sim.t:.4f} s: {type(exc).__name__}: {exc}'
        with self._lock:
            self._stats.faults += 1
            self._stats.last_fault = reason
        self._log('error', f'solver fault ({reason}); no output until recovered')
        if self._consecutive_faults > self.config.max_consecutive_faults:
            self._give_up(f'{self._consecutive_faults} faults in a row, last {reason}')
            return False
        try:
            self._revert_inlet()
            self._rewind('solver fault')
        except Exception as again:  # noqa: BLE001 - recovery itself failed
            self._give_up(f'recovery from {reason} failed: {type(again).__name__}: {again}')
            return False
        return True

    def _give_up(self, reason: str) -> None:
        """End the thread: ``failed`` carries the reason (the node reports ERROR and exits)."""
        with self._lock:
            self._stats.failed = reason
        self._log('error', f'solver thread stopped: {reason}')

    def _use_slack(self, deadline: float) -> None:
        """Give the slack before ``deadline`` to the sink, then sleep until it."""
        if self._sink is not None:
            t0 = time.monotonic()
            self._sink.send_until(deadline - IDLE_MARGIN_S)
            t1 = time.monotonic()
            with self._lock:
                self._stats.busy_s += t1 - t0
        self._stop.wait(max(0.0, deadline - time.monotonic()))

    def _advance(self) -> Optional[bool]:
        """One step; True when a new beat started, None if it diverged (state restored)."""
        try:
            info = self.sim.step()
        except self._divergence_error as exc:
            self._recover(exc)
            return None
        self._step += 1
        for observer in self._observers:
            observer.after_step()
        if info.new_beat:
            self._on_new_beat()
        elif self._bridge is not None:
            self._drive_bridge()
        with self._lock:
            st = self._stats
            st.steps += 1
            st.sim_time = self.sim.t
            st.newton_last = int(info.newton_iterations)
            st.newton_max = max(st.newton_max, st.newton_last)
            st.newton_total += st.newton_last
            st.beats = int(self.sim.beat_index)
        return bool(info.new_beat)

    def _on_new_beat(self) -> None:
        self._t_beat = self.sim.t
        if self._wf_trial is None and self._stream_value is None and self._bridge is None \
                and self._consecutive_div == 0:
            self._beat_good = (self.sim.save_state(), self.sim.t, self._step)
            self._consecutive_faults = 0        # a whole beat without a fault
        if self._bridge is not None:           # reverted waveform adopted now: stop bridging
            self._bridge = None
            self.sim.set_inlet_override(self._stream_value)
        if self._wf_trial is not None:
            self._wf_trial_beats += 1
            if self._wf_trial_beats >= 2:       # adopted at beat 1, completed at beat 2
                self._wf_good, self._wf_trial = self._wf_trial, None

    def _drive_bridge(self) -> None:
        """Stream the fallback waveform through the override until it is adopted."""
        t, q = self._bridge
        phase = (self.sim.t - self._t_beat) % t[-1]
        self.sim.set_inlet_override(float(np.interp(phase, t, q)))

    def _recover(self, exc: Exception) -> None:
        """Restore the last good state and inlet after a diverged step."""
        self._consecutive_div += 1
        self._wf_trial_beats = 0
        with self._lock:
            self._stats.divergences += 1
            self._stats.last_divergence = f't={self.sim.t:.4f} s: {exc}'
        self._log('error', f'solver diverged ({exc}); restoring the last good state '
                           f'(t = {self._good[1]:.4f} s) and inlet')
        state, _, self._step = self._good
        self.sim.restore_state(state)
        self._restored()
        self.sim.set_inlet_override(self._good_stream)
        self._stream_value = self._good_stream
        n = self.config.max_consecutive_divergences
        if self._consecutive_div == n:
            self._revert_inlet()
        elif self._consecutive_div >= 2 * n and self._beat_good is not None:
            self._rewind('divergence persists on the reverted inlet')

    def _rewind(self, why: str) -> None:
        """Go back to the start of the last beat run on a good inlet (stamps stay monotonic)."""
        state, t_beat, step = self._beat_good
        self._log('error', f'{why}: rewinding to the beat that started at t = {t_beat:.4f} s')
        self._rewound += self.sim.t - t_beat
        self.sim.restore_state(state)
        self._restored()
        self._step, self._t_beat = step, t_beat
        self._good = (state, t_beat, step)
        self._bridge = None
        self.sim.set_inlet_override(None)
        self._consecutive_div = 0
        with self._lock:
            self._stats.extra['rewinds'] = self._stats.extra.get('rewinds', 0) + 1

    def _restored(self) -> None:
        for observer in self._observers:
            observer.after_restore()

    def _revert_inlet(self) -> None:
        """Last good waveform (bridged through the override until the next beat), unit scales."""
        self._log('error', 'repeated divergence: reverting to the last good inlet waveform '
                           'and unit scales')
        self._stream_value, self._stream_rx, self._wf_trial = None, None, None
        for setter in ('set_heart_rate_scale', 'set_flow_scale', 'set_resistance_scale'):
            getattr(self.sim, setter)(1.0)
        with self._lock:
            self._stats.extra['reverts'] = self._stats.extra.get('reverts', 0) + 1
        if self._wf_good is not None:
            self.sim.set_inlet_waveform(*self._wf_good)
            self._bridge = self._wf_good
            self._drive_bridge()
        else:
            self.sim.set_inlet_override(None)
        self._set_source('waveform (reverted after divergence)')

    def _emit(self, new_beat: bool) -> None:
        sim = self.sim
        fields, axi, hoop = {}, {}, {}
        if self._frames % self.config.fields_every == 0:
            for name in sim.segment_names:
                p, q, _ = sim.segment_fields(name)
                fields[name] = (p, q)
            axi = sim.axisymmetric_outputs()
            hoop = ({name: sim.segment_wall_stress(name) for name in sim.segment_names}
                    if self.config.wall_stress else {})
        self._frames += 1
        frame = Frame(t=sim.t, step=self._step, fields=fields, probes=sim.probe_values(),
                      new_beat=new_beat, clock=sim.t + self._rewound, axisymmetric=axi,
                      hoop_stress=hoop,
                      blocks=sim.block_values() if getattr(sim, 'circuit', None) else {},
                      beats=[] if self._monitors.beats is None else self._monitors.beats.pop(),
                      bedside=None if self._monitors.bedside is None
                      else self._monitors.bedside.pop())
        self._good = (sim.save_state(), sim.t, self._step)
        self._good_stream = self._stream_value
        self._consecutive_div = 0      # a new good snapshot: divergences counted afresh
        try:
            self._publish(frame)
        except Exception as exc:  # noqa: BLE001 - a failing publisher must not stop the solver
            with self._lock:
                self._stats.publish_errors += 1
            self._log('error', f'publishing failed: {type(exc).__name__}: {exc}')

    def _set_source(self, source: str) -> None:
        with self._lock:
            self._stats.inlet_source = source

    def _apply_commands(self, now: float) -> None:
        with self._lock:
            commands, self._commands = self._commands, []
        failed: Optional[Exception] = None
        for kind, payload in commands:
            try:
                self._apply_command(kind, payload)
            except Exception as exc:  # noqa: BLE001 - the others still apply; then a fault
                failed = failed or exc
        if self._stream_rx is not None and now - self._stream_rx > self.config.inlet_timeout_s:
            self.sim.set_inlet_override(None)
            self._log('warn', f'no inlet/flow sample for {self.config.inlet_timeout_s:g} s; '
                              'falling back to the inlet waveform')
            self._stream_rx, self._stream_value = None, None
            self._set_source('waveform (inlet/flow timed out)')
        if failed is not None:
            raise failed

    def _apply_command(self, kind: str, payload: Any) -> None:
        """One queued command (see :meth:`_queue`)."""
        if kind == 'flow':
            self._stream_value, self._stream_rx = payload
            self.sim.set_inlet_override(self._stream_value)
            self._set_source('inlet/flow stream')
        elif kind == 'waveform':
            self._apply_waveform(*payload)
        elif kind == 'call':
            payload()
        else:
            name, value = payload
            getattr(self.sim, f'set_{name}_scale')(value)

    def _apply_waveform(self, t: np.ndarray, q: np.ndarray) -> None:
        try:
            self.sim.set_inlet_waveform(t, q)
        except ValueError as exc:
            with self._lock:
                self._stats.rejected_waveforms += 1
            self._log('warn', f'inlet/waveform rejected by the solver: {exc}')
            return
        self._wf_trial, self._wf_trial_beats = (t, q), 0
        with self._lock:
            self._stats.extra['waveform_period'] = float(t[-1])
        if self._stream_value is None:
            self._set_source('waveform (inlet/waveform)')
