"""Plays a :class:`~hemo_ros.patient.scenario.Scenario` on a running model, step by step.

Call :meth:`ScenarioPlayer.before_step` before every ``model.step()``. Each action sets a
*channel* (heart rate, stroke volume, the resistance of one outlet, the stiffness of one
vessel, a haemorrhage, a stenosis, the inlet waveform) to a target from its time ``at``:

* without ``ramp``, from the next beat: the heart rate, stroke volume and waveform through the
  model's own next-beat setters (at the end of the beat in progress), the others when the
  model next starts a beat (at once when the model stands at a beat start, e.g. t = 0);
* with ``ramp``, linearly from the current value at ``at`` to the target at ``at + ramp``:
  resistance, stiffness, haemorrhage and stenosis every step, heart rate and stroke volume at
  every beat start (their unit of change).

Variability and the baroreflex multiply the heart rate, stroke volume and resistance factors
of each beat; with a heart the reflex also sets both sides' contractility and moves the
systemic veins' unstressed volume (:mod:`hemo_ros.patient.baroreflex`). Heart actions
(infusion, contractility, valve, a haemorrhage from a compartment) act on the model's
circulation. Live actions (:meth:`push`) start at the model's current time.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from hemo_ros.numerics.newton import SolverDivergence
from hemo_ros.oned.interventions import Interventions
from hemo_ros.oned.lesions import Stenosis
from hemo_ros.patient.baroreflex import Baroreflex
from hemo_ros.patient.model import Model
from hemo_ros.patient.scenario import HEART_ACTIONS, Action, Scenario, describe
from hemo_ros.patient.variability import BeatVariability

BEAT_CHANNELS = ('heart_rate', 'stroke_volume')
EPS = 1e-9


@dataclass
class Channel:
    """One controlled quantity: value before the change, target, change start and ramp [s]."""

    start_value: float
    target: float
    t0: float = 0.0
    ramp: float = 0.0

    def value(self, t: float) -> float:
        """Value at time ``t`` [s] (the target after ``t0`` without a ramp)."""
        if t < self.t0 - EPS:
            return self.start_value
        if self.ramp <= 0.0 or t >= self.t0 + self.ramp:
            return self.target
        return self.start_value + (self.target - self.start_value) * (t - self.t0) / self.ramp

    def ramping(self, t: float) -> bool:
        """True while a ramp is under way at ``t``."""
        return self.ramp > 0.0 and self.t0 - EPS <= t <= self.t0 + self.ramp + EPS


class ScenarioPlayer:
    """Applies a scenario's actions, variability and baroreflex to ``model``.

    ``log(text)`` is called for every action as it takes effect.
    """

    def __init__(self, scenario: Scenario, model: Model,
                 log: Optional[Callable[[str], None]] = None) -> None:
        self.model = model
        self.t_offset = 0.0                  # model time of the scenario's t = 0 [s]
        self.queue: list[Action] = list(scenario.actions)
        self.channels: dict[tuple, Channel] = {}
        self.stenoses: dict[tuple, Stenosis] = {}
        self._interventions: Optional[Interventions] = None
        self._log = log or (lambda text: None)
        self._applied: dict[tuple, float] = {}
        self.applied_actions = 0
        self.beat_means: list[tuple[float, float]] = []   # (beat end [s], mean [Pa]) at the probe
        self.beat_starts: list[float] = []                # every beat start seen [s]
        self._acc = [0.0, 0.0]
        self.variability = None
        v = scenario.variability
        if v is not None:
            period = model.period
            self.variability = BeatVariability(v.sdnn, v.lf_hf, period, v.seed,
                                               v.respiration_rate, v.stroke_volume_amplitude)
        self.baro_settings = scenario.baroreflex
        self.baroreflex: Optional[Baroreflex] = None
        if self.baro_settings is not None and self.baro_settings.set_point is not None:
            self._engage(self.baro_settings.set_point)
        self._check_model(scenario.actions)

    # ------------------------------------------------------------------ inputs
    def _check_model(self, actions: tuple[Action, ...]) -> None:
        for a in actions:
            self.check(a)

    def check(self, action: Action) -> None:
        """Raise ValueError if this model cannot play ``action`` (1D-only, heart actions)."""
        heart = getattr(self.model, 'circuit', None) is not None
        on_vessel = action.kind in ('hemorrhage', 'infusion') and action.value.vessel
        if action.kind in ('stiffness', 'stenosis') or on_vessel:
            self.interventions      # raises on a model without the 1D residual terms
        if (action.kind in HEART_ACTIONS and not on_vessel) and not heart:
            raise ValueError(f'{action.kind} needs a case with a heart (circulation). Fix: '
                             'use e.g. config/cases/adult.yaml')
        if action.kind == 'stroke_volume' and heart:
            raise ValueError('stroke_volume scales a prescribed inflow; this case has a heart. '
                             'Fix: use contractility (or an infusion) instead')
        if action.kind == 'resistance' and action.value.outlets \
                and not hasattr(self.model, 'resistance_scales'):
            raise ValueError('resistance on some outlets needs a 1D network model (this case '
                             'has axisymmetric vessels). Fix: give one factor for all outlets')

    @property
    def interventions(self) -> Interventions:
        """Stenoses, haemorrhages, stiffness of the model (1D networks only)."""
        if self._interventions is None:
            self._interventions = Interventions(self.model)
        return self._interventions

    def push(self, action: Action) -> None:
        """Queue a live action: from the model's current time (``at`` if it has one)."""
        self.check(action)
        at = self.model.t if action.at is None else max(action.at + self.t_offset, self.model.t)
        self.queue.append(Action(action.kind, action.value, at, action.ramp))
        self.queue.sort(key=lambda a: a.at)

    def shift_times(self, offset: float) -> None:
        """Delay every queued action, and later pushed ones, by ``offset`` [s]."""
        self.t_offset += offset
        self.queue = [Action(a.kind, a.value, None if a.at is None else a.at + offset, a.ramp)
                      for a in self.queue]

    # ---------------------------------------------------------------- stepping
    def before_step(self) -> None:
        """Start due actions and apply what changes before the next step of the model."""
        m = self.model
        t_next = m.t + m.dt
        clock = m.clocks[0]
        t_beat = clock.beat_start + clock.period
        crossing = t_next >= t_beat - EPS
        self._record(m)
        while self.queue and self.queue[0].at <= t_next + EPS:
            self._start(self.queue.pop(0))
        if crossing:
            self._on_beat(t_beat)
        at_start = abs(m.t - clock.beat_start) < EPS     # e.g. t = 0: this beat is the next
        for key, ch in self.channels.items():
            if key[0] in BEAT_CHANNELS:
                continue
            if at_start:
                self._apply(key, ch.value(m.t))
            elif crossing or ch.ramping(t_next):
                self._apply(key, ch.value(t_beat if crossing else t_next))

    def _start(self, a: Action) -> None:
        """Turn an action into channel targets from its time on."""
        for key, target in self._targets(a):
            if key[0] == 'inlet_waveform':
                self.model.set_inlet_waveform(np.array(target.t), np.array(target.values),
                                              period=target.period)
                continue
            old = self.channels.get(key)
            start = old.value(a.at) if old is not None else self._initial(key)
            self.channels[key] = Channel(start, target, a.at, a.ramp)
        self.applied_actions += 1
        self._log(f't = {a.at:.3f} s: {describe(a)}')

    def _targets(self, a: Action) -> list[tuple[tuple, Any]]:
        v = a.value
        if a.kind in BEAT_CHANNELS:
            return [((a.kind,), float(v))]
        if a.kind == 'resistance':
            outlets = v.outlets or tuple(self.model.case.outlets[k].vessel
                                         for k in range(len(self.model.case.outlets))
                                         if self.model.case.outlets[k].kind
                                         in ('windkessel3', 'resistance'))
            return [(('resistance', o), v.factor) for o in outlets]
        if a.kind == 'stiffness':
            names = [v.vessel] if v.vessel else [x.name for x in self.model.case.vessels]
            return [(('stiffness', n), v.factor) for n in names]
        if a.kind in ('hemorrhage', 'infusion'):
            return [((a.kind, v.site), v.rate)]
        if a.kind == 'contractility':
            return [(('contractility', side), v.factor) for side in
                    ([v.side] if v.side else ['left', 'right'])]
        if a.kind == 'valve':
            return [(('valve_stenosis', v.name), v.stenosis),
                    (('valve_regurgitation', v.name), v.regurgitation)]
        if a.kind == 'stenosis':
            key = ('stenosis', v.vessel, v.at, v.length)
            self.stenoses[key] = v
            return [(key, v.area_reduction)]
        return [(('inlet_waveform',), v)]

    @staticmethod
    def _initial(key: tuple) -> float:
        zero = ('hemorrhage', 'infusion', 'stenosis', 'valve_stenosis', 'valve_regurgitation')
        return 0.0 if key[0] in zero else 1.0

    def _apply(self, key: tuple, value: float) -> None:
        """Set one continuous channel on the model (only when it changed)."""
        kind = key[0]
        if kind == 'resistance' and self.baroreflex is not None:
            value *= self.baroreflex.resistance_factor
        if kind == 'contractility' and self.baroreflex is not None:
            value *= self.baroreflex.contractility_factor(key[1])
        if self._applied.get(key) == value:
            return
        self._applied[key] = value
        if kind == 'resistance' and hasattr(self.model, 'resistance_scales'):
            self.model.set_resistance_scale(value, [key[1]])
            self.model.apply_pending_changes()
        elif kind == 'resistance':         # a coupled model: one factor, from its next beat
            self.model.set_resistance_scale(value)
        elif kind == 'stiffness':
            self.interventions.set_stiffness(value, key[1])
        elif kind in ('hemorrhage', 'infusion'):
            self._set_sink(key[1])
        elif kind == 'contractility':
            self.model.circuit.set_contractility(value, key[1])
        elif kind in ('valve_stenosis', 'valve_regurgitation'):
            lesion = (self._applied.get((k, key[1]), 0.0)
                      for k in ('valve_stenosis', 'valve_regurgitation'))
            self.model.circuit.set_valve(key[1], *lesion)
        elif kind == 'stenosis':
            st = self.stenoses[key]
            self.interventions.set_stenosis(Stenosis(st.vessel, st.at, st.length, value))

    def _set_sink(self, site: str) -> None:
        """Net volume drawn at a vessel or compartment [m^3/s]: haemorrhage - infusion."""
        net = (self._applied.get(('hemorrhage', site), 0.0)
               - self._applied.get(('infusion', site), 0.0))
        circuit = getattr(self.model, 'circuit', None)
        if circuit is not None and site in circuit.compartments:
            circuit.set_sink(site, net)
        else:
            self.interventions.set_hemorrhage(site, net)

    # ------------------------------------------------------------- beat changes
    def _record(self, m: Model) -> None:
        """Accumulate the baroreflex probe's pressure over the step about to be taken."""
        if self.baro_settings is not None:
            p = m.probe_values()[self.baro_settings.probe][0]
            self._acc[0] += p * m.dt
            self._acc[1] += m.dt

    def _engage(self, set_point: float) -> None:
        s = self.baro_settings
        self.baroreflex = Baroreflex(set_point, s.heart_period_gain, s.resistance_gain)
        self._log(f'baroreflex engaged at probe {s.probe!r}, set point {set_point:.1f} Pa')
        keys = [('resistance', o.vessel) for o in self.model.case.outlets
                if o.kind in ('windkessel3', 'resistance')]
        if getattr(self.model, 'circuit', None) is not None:
            keys += [('contractility', 'left'), ('contractility', 'right')]
        for key in keys:
            if key not in self.channels:
                self.channels[key] = Channel(1.0, 1.0)

    def _on_beat(self, t_beat: float) -> None:
        """At a beat boundary: baroreflex update, then this beat's heart rate and volume."""
        self.beat_starts.append(t_beat)
        if self._acc[1] > 0.0:
            mean = self._acc[0] / self._acc[1]
            self.beat_means.append((t_beat, mean))
            if self.baroreflex is not None:
                self.baroreflex.update(mean, self._acc[1])
            elif self.baro_settings is not None and t_beat >= self.baro_settings.engage_at:
                self._engage(mean)
        self._acc = [0.0, 0.0]
        hr = self._beat_value('heart_rate', t_beat)
        sv = self._beat_value('stroke_volume', t_beat)
        if self.variability is not None:
            hr /= self.variability.rr_factor(t_beat)
            sv *= self.variability.stroke_volume_factor(t_beat)
        if self.baroreflex is not None:
            hr /= self.baroreflex.heart_period_factor
            circuit = getattr(self.model, 'circuit', None)
            if circuit is not None and circuit.spec.drain:
                circuit.shift_unstressed(circuit.spec.drain,
                                         self.baroreflex.venous_volume_shift, self.model.period)
        # the inlet cycle is compressed to the new period: its amplitude x hr keeps the
        # stroke volume at sv x the case's
        for key, value, setter in ((('heart_rate',), hr, 'set_heart_rate_scale'),
                                   (('stroke_volume',), sv * hr, 'set_flow_scale')):
            if self._applied.get(key, 1.0) != value:
                self._applied[key] = value
                getattr(self.model, setter)(value)

    def _beat_value(self, kind: str, t: float) -> float:
        ch = self.channels.get((kind,))
        return ch.value(t) if ch is not None else 1.0


@dataclass
class ScenarioRun:
    """Probe samples of a whole run from t = 0: t (nt,) [s], values (nt, nprobes, 3) (p, q, A)."""

    t: np.ndarray
    values: np.ndarray
    probe_names: tuple[str, ...]
    beats: int
    newton_iterations: float
    player: ScenarioPlayer
    diverged: str = ''        # why the run stopped early ('' when it ran to the end)


def run_scenario(model: Model, scenario: Scenario, duration: float,
                 log: Optional[Callable[[str], None]] = None,
                 progress: Optional[Callable[[float], None]] = None,
                 on_sample: Optional[Callable[[Model], None]] = None,
                 keep_partial: bool = False) -> ScenarioRun:
    """Step ``model`` from its current state for ``duration`` [s], playing ``scenario``.

    Every step's probe values are kept (from the first sample on, no waiting for
    periodicity); ``on_sample(model)`` is called at each of those samples (e.g. to feed a
    per-beat vitals tracker) and ``progress(t)`` at every beat start. A diverging step raises
    the model's ``SolverDivergence``; with ``keep_partial`` it ends the run instead: the
    samples up to the start of the beat it was in are returned, with ``diverged`` saying why
    (nothing computed is lost).
    """
    player = ScenarioPlayer(scenario, model, log)
    names = model.probe_names
    t_end = model.t + duration
    ts, vals, its = [], [], []
    while True:
        pv = model.probe_values()
        ts.append(model.t)
        vals.append([pv[n] for n in names])
        if on_sample is not None:
            on_sample(model)
        if model.t >= t_end - 0.5 * model.dt:
            break
        try:
            player.before_step()
            info = model.step()
        except SolverDivergence as exc:
            if not keep_partial:
                raise
            return _partial(ScenarioRun(np.array(ts), np.array(vals), names,
                                        int(model.beat_index), _mean(its), player, str(exc)))
        its.append(info.newton_iterations)
        if info.new_beat and progress is not None:
            progress(model.t)
    return ScenarioRun(np.array(ts), np.array(vals), names, int(model.beat_index), _mean(its),
                       player)


def _mean(values: list) -> float:
    return float(np.mean(values)) if values else 0.0


def _partial(run: ScenarioRun) -> ScenarioRun:
    """``run`` cut at the start of the beat that diverged (whole good beats only)."""
    starts = [b for b in run.player.beat_starts if b <= run.t[-1] + EPS]
    if not starts:
        return dataclasses.replace(run, t=run.t[:1], values=run.values[:1], beats=0)
    keep = run.t <= starts[-1] + EPS
    return dataclasses.replace(run, t=run.t[keep], values=run.values[keep],
                               beats=len(starts))


def beat_averages(run: ScenarioRun) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Whole beats of a run: start times and periods [s] (nbeats,), mean probe values.

    The means (nbeats, nprobes, 3) hold each sample over its step.
    """
    edges = np.concatenate([[run.t[0]], run.player.beat_starts])
    edges = edges[edges <= run.t[-1] + EPS]
    widths = np.diff(np.append(run.t, run.t[-1]))
    means = []
    for a, b in zip(edges[:-1], edges[1:]):
        m = (run.t >= a - EPS) & (run.t < b - EPS)
        means.append(np.tensordot(widths[m], run.values[m], axes=1) / widths[m].sum())
    return edges[:-1], np.diff(edges), np.array(means)
