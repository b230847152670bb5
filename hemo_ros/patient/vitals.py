"""Per-beat vitals from probe waveforms: arterial pressures, heart rate, stroke volume, PWV.

What a bedside monitor reports once per beat, computed from one simulated beat's samples:
systolic, diastolic and mean pressure at every probe (max, min and time average over the
beat), heart rate 1/T, stroke volume (inlet flow integrated over the beat), cardiac output
SV/T, and pulse wave velocity between two probes from the feet of their pressure waves. With a
heart the stroke volume is the aortic valve's flow over the beat, and the heart's columns
(:data:`HEART_COLUMNS`) follow: ejection fraction (EDV - ESV) / EDV from the left ventricle's
largest and smallest volume, central venous (right-atrial) and pulmonary arterial pressure
averaged over the beat, and the blood volume at its end.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace
import heapq
from typing import Mapping, Optional, Sequence

import numpy as np

from hemo_ros.case import Case, Probe
from hemo_ros.patient.model import Model

SCALAR_COLUMNS = ('beat', 't_start', 't_end', 'heart_rate', 'stroke_volume', 'cardiac_output')
PRESSURE_KINDS = ('systolic', 'diastolic', 'mean')
HEART_COLUMNS = ('ejection_fraction', 'end_diastolic_volume', 'end_systolic_volume',
                 'central_venous_pressure', 'mean_pulmonary_artery_pressure', 'blood_volume')


@dataclass(frozen=True)
class BeatVitals:
    """Vitals of one beat (SI): times [s], heart rate [Hz], volumes [m^3], pressures [Pa]."""

    beat: int
    t_start: float
    t_end: float
    heart_rate: float
    stroke_volume: float
    cardiac_output: float
    systolic: dict[str, float] = field(default_factory=dict)
    diastolic: dict[str, float] = field(default_factory=dict)
    mean: dict[str, float] = field(default_factory=dict)
    pwv: Optional[float] = None         # [m/s]; None without a probe pair or a clear foot
    heart: dict[str, float] = field(default_factory=dict)   # HEART_COLUMNS, with a heart

    def row(self, probes: Sequence[str]) -> list[float]:
        """Values in the order of ``vitals_columns(probes, bool(self.heart))``."""
        out = [float(getattr(self, k)) for k in SCALAR_COLUMNS]
        out += [self.heart[k] for k in HEART_COLUMNS if self.heart]
        for name in probes:
            out += [self.systolic[name], self.diastolic[name], self.mean[name]]
        return out


def vitals_columns(probes: Sequence[str], heart: bool = False) -> list[str]:
    """CSV header: the scalar columns, the heart's, then ``<probe>/systolic, /diastolic, /mean``.

    The heart's columns (:data:`HEART_COLUMNS`) only with ``heart``.
    """
    return (list(SCALAR_COLUMNS) + list(HEART_COLUMNS if heart else ())
            + [f'{n}/{k}' for n in probes for k in PRESSURE_KINDS])


def heart_vitals(t: np.ndarray, t_end: float, heart: np.ndarray) -> dict[str, float]:
    """The :data:`HEART_COLUMNS` of one beat from samples (nt, 5) of ``heart_sample()``."""
    V = heart[:, 1]
    edv, esv = float(np.max(V)), float(np.min(V))
    return {'ejection_fraction': (edv - esv) / edv, 'end_diastolic_volume': edv,
            'end_systolic_volume': esv,
            'central_venous_pressure': beat_mean(t, heart[:, 2], t_end),
            'mean_pulmonary_artery_pressure': beat_mean(t, heart[:, 3], t_end),
            'blood_volume': float(heart[-1, 4])}


def beat_mean(t: np.ndarray, y: np.ndarray, t_end: float) -> float:
    """Time average of a sampled signal over [t[0], t_end] (each sample held to the next)."""
    widths = np.diff(np.append(t, t_end))
    return float(np.dot(widths, y) / (t_end - t[0]))


def wave_foot(t: np.ndarray, p: np.ndarray) -> Optional[float]:
    """Foot of a pressure wave [s] by intersecting tangents.

    The foot is where the tangent at the steepest upstroke meets the horizontal line through
    the lowest pressure before it (the standard foot-to-foot method, e.g. Chiu et al. 1991,
    Am. Heart J. 121:1460). Taking the minimum before the upstroke, not over the whole beat,
    keeps a site whose pressure still falls at the end of the beat window (its upstroke
    begins just after the inlet's beat starts) from taking that end as its foot. None when
    the beat has no rising upstroke.
    """
    slope = np.gradient(p, t)
    k = int(np.argmax(slope))
    if slope[k] <= 0.0:
        return None
    p_min = float(np.min(p[:k + 1]))
    return float(t[k] - (p[k] - p_min) / slope[k])


def foot_to_foot_pwv(t: np.ndarray, p_near: np.ndarray, p_far: np.ndarray,
                     distance: float) -> Optional[float]:
    """Pulse wave velocity [m/s]: path ``distance`` [m] over the delay between wave feet."""
    feet = wave_foot(t, p_near), wave_foot(t, p_far)
    if feet[0] is None or feet[1] is None or feet[1] <= feet[0]:
        return None
    return distance / (feet[1] - feet[0])


def beat_vitals(beat: int, t: np.ndarray, t_end: float, pressures: Mapping[str, np.ndarray],
                inlet_flow: np.ndarray,
                pwv_pair: Optional[tuple[str, str, float]] = None,
                t_start: Optional[float] = None,
                heart: Optional[np.ndarray] = None) -> BeatVitals:
    """Vitals of one beat sampled at times ``t`` [s] (absolute), ending at ``t_end``.

    ``pressures`` maps probe names to pressure samples [Pa]; ``inlet_flow`` is the total
    inflow [m^3/s] at the same times; ``pwv_pair`` is (near probe, far probe, path length [m]).
    ``t_start`` is the beat's start [s] when it is not the first sample's time (a beat clock
    whose boundaries fall between time steps); the heart rate is 1 / (t_end - t_start).
    ``heart``: samples (nt, 5) of the model's ``heart_sample()`` for :func:`heart_vitals`
    (its first column, the aortic valve flow, is then ``inlet_flow``).
    """
    t = np.asarray(t, dtype=float)
    t_start = float(t[0]) if t_start is None else float(t_start)
    period = t_end - t_start
    sv = beat_mean(t, np.asarray(inlet_flow, dtype=float), t_end) * (t_end - float(t[0]))
    pwv = None
    if pwv_pair is not None:
        near, far, length = pwv_pair
        pwv = foot_to_foot_pwv(t, np.asarray(pressures[near]), np.asarray(pressures[far]), length)
    return BeatVitals(
        beat=beat, t_start=t_start, t_end=float(t_end), heart_rate=1.0 / period,
        stroke_volume=sv, cardiac_output=sv / period,
        systolic={n: float(np.max(p)) for n, p in pressures.items()},
        diastolic={n: float(np.min(p)) for n, p in pressures.items()},
        mean={n: beat_mean(t, np.asarray(p, dtype=float), t_end) for n, p in pressures.items()},
        pwv=pwv, heart={} if heart is None else heart_vitals(t, t_end, heart))


class BeatTracker:
    """Collects samples during a beat and gives its vitals when the beat ends.

    Feed ``add`` once per time step (before stepping) and ``end_beat`` at the time the next
    beat starts; the driver that knows the beat boundaries (the inlet clock) calls it.
    """

    def __init__(self, probes: Sequence[str],
                 pwv_pair: Optional[tuple[str, str, float]] = None) -> None:
        self.probes = tuple(probes)
        self.pwv_pair = pwv_pair
        self.beat = 0
        self._t: list[float] = []
        self._p: list[list[float]] = []
        self._q: list[float] = []
        self._h: list[Sequence[float]] = []

    def add(self, t: float, probe_pressures: Sequence[float], inlet_flow: float,
            heart: Optional[Sequence[float]] = None) -> None:
        """One sample: time [s], pressures in probe order [Pa], total inflow [m^3/s].

        ``heart``: the model's ``heart_sample()`` where it has a heart.
        """
        self._t.append(float(t))
        self._p.append([float(v) for v in probe_pressures])
        self._q.append(float(inlet_flow))
        if heart is not None:
            self._h.append(heart)

    def end_beat(self, t_end: float, t_start: Optional[float] = None) -> Optional[BeatVitals]:
        """Close the beat at ``t_end`` [s]; None if it holds fewer than 3 samples.

        ``t_start`` [s]: the beat's start by the beat clock (default: its first sample).
        """
        if len(self._t) < 3:
            self.clear()
            return None
        P = np.array(self._p).reshape(len(self._t), len(self.probes))
        out = beat_vitals(self.beat, np.array(self._t), t_end,
                          {n: P[:, k] for k, n in enumerate(self.probes)},
                          np.array(self._q), self.pwv_pair, t_start,
                          np.array(self._h) if self._h else None)
        self.beat += 1
        self.clear()
        return out

    def truncate(self, t: float) -> None:
        """Drop the samples taken after time ``t`` [s] (the model was rewound to ``t``)."""
        keep = int(np.searchsorted(np.array(self._t), t + 1e-12, side='right'))
        del self._t[keep:], self._p[keep:], self._q[keep:], self._h[keep:]

    def clear(self) -> None:
        """Drop the samples of the current beat (new lists: a shallow copy keeps the old)."""
        self._t, self._p, self._q, self._h = [], [], [], []


def path_length(case: Case, near: str, far: str) -> float:
    """Distance [m] along the vessels between two probes of ``case`` (shortest path)."""
    probes = {p.name: p for p in case.probes}
    vessels = {v.name: v for v in case.vessels}
    a, b = probes[near], probes[far]
    if a.vessel == b.vessel:
        return abs(a.at - b.at) * vessels[a.vessel].length
    start = _distances_from(case, a.vessel, a.at)
    vb = vessels[b.vessel]
    return min(start[vb.source] + b.at * vb.length, start[vb.target] + (1 - b.at) * vb.length)


def _distances_from(case: Case, vessel: str, at: float) -> dict[str, float]:
    """Shortest distances [m] from a point on ``vessel`` to every network node (Dijkstra)."""
    edges: dict[str, list[tuple[str, float]]] = {}
    for v in case.vessels:
        edges.setdefault(v.source, []).append((v.target, v.length))
        edges.setdefault(v.target, []).append((v.source, v.length))
    own = next(v for v in case.vessels if v.name == vessel)
    dist = {n: np.inf for n in edges}
    heap = [(at * own.length, own.source), ((1 - at) * own.length, own.target)]
    while heap:
        d, node = heapq.heappop(heap)
        if d >= dist[node]:
            continue
        dist[node] = d
        for nxt, w in edges[node]:
            if d + w < dist[nxt]:
                heapq.heappush(heap, (d + w, nxt))
    return dist


#: Window [s] of the Savitzky-Golay derivative the augmentation index searches for shoulders:
#: it smooths the ripples simulated slopes carry (10-20 ms apart in the shipped networks, from
#: the piecewise inflow tables and reflections) and keeps the bend at the end of the first
#: upstroke (over 100 ms long in them). Measured on the demo cohort: with 10 ms a ripple on
#: the upstroke is taken for the shoulder (AIx near 95 %).
SHOULDER_WINDOW = 0.04


def smooth_slope(t: np.ndarray, p: np.ndarray, window: Optional[float] = None) -> np.ndarray:
    """dp/dt of uniformly sampled, periodic ``p`` [Pa/s]: quadratic Savitzky-Golay filter.

    ``window`` [s] defaults to ``SHOULDER_WINDOW``.
    """
    from scipy.signal import savgol_filter
    dt = float(np.median(np.diff(t)))
    n = max(5, int(round((window or SHOULDER_WINDOW) / dt)) | 1)
    if n >= p.size:
        return np.gradient(p, t)
    return savgol_filter(p, n, 2, deriv=1, delta=dt, mode='wrap')


def augmentation_index(t: np.ndarray, p: np.ndarray,
                       systole_end: Optional[float] = None) -> Optional[float]:
    """Augmentation index [%] of one central pressure beat: 100 AP / PP.

    AP, the augmentation pressure, is the systolic peak minus the pressure at the first
    systolic shoulder when the shoulder comes first (Murgo's type A/B waves, AP > 0), or the
    late systolic shoulder minus the peak when the peak comes first (type C, AP < 0); PP is
    the pulse pressure, peak minus minimum (Murgo et al. 1980, Circulation 62:105; the
    definition Charlton et al. 2019, Am. J. Physiol. Heart Circ. Physiol. 317:H1062 use for
    the Pulse Wave DataBase). A shoulder is where the upstroke slows (a local minimum of
    dp/dt before the peak) or the downstroke pauses (a local maximum of dp/dt after it);
    where the slope changes sign there (two separate peaks), the other peak is taken.
    Searched from the steepest upstroke to ``systole_end`` [s] (default: the whole beat), on
    the smoothed slope (:func:`smooth_slope`); ``t`` uniform, the beat starting in diastole.
    None when the beat has no upstroke or no shoulder in that window.
    """
    t, p = np.asarray(t, dtype=float), np.asarray(p, dtype=float)
    i_min = int(np.argmin(p))
    d1 = smooth_slope(t, p)
    stop = t.size if systole_end is None else int(np.searchsorted(t, systole_end))
    if stop <= i_min + 2:
        return None
    i_pk = i_min + int(np.argmax(p[i_min:stop]))
    if i_pk == i_min:
        return None
    i_up = first_upstroke(d1, i_min, i_pk)
    pp = p[i_pk] - p[i_min]
    early = _shoulder(d1, p, i_up, i_pk, slowing=True)
    if early is not None:
        return 100.0 * (p[i_pk] - early) / pp
    late = _shoulder(d1, p, i_pk, stop, slowing=False)
    return None if late is None else 100.0 * (late - p[i_pk]) / pp


def first_upstroke(d1: np.ndarray, lo: int, hi: int) -> int:
    """Index of the first upstroke's steepest point in samples lo..hi.

    The first local maximum of the slope ``d1`` once it reaches half its largest value
    there: a later, steeper rise of a reflected wave is not the first upstroke.
    """
    seg = d1[lo:hi + 1]
    k = int(np.argmax(seg >= 0.5 * seg.max()))
    while k + 1 < seg.size and seg[k + 1] > seg[k]:
        k += 1
    return lo + k


def _shoulder(d1: np.ndarray, p: np.ndarray, lo: int, hi: int, slowing: bool) -> Optional[float]:
    """Pressure at the first shoulder in samples lo..hi-1, or None.

    ``slowing``: before the peak, a local minimum of dp/dt; if dp/dt is negative there the
    wave has an earlier separate peak, whose pressure is returned. Otherwise, after the
    peak, a local maximum of dp/dt; if positive there, the next separate peak.
    """
    s = d1[lo:hi] if slowing else -d1[lo:hi]
    inner = np.flatnonzero((s[1:-1] < s[:-2]) & (s[1:-1] <= s[2:])) + 1
    if inner.size == 0:
        return None
    k = lo + int(inner[0])
    if (d1[k] > 0.0) == slowing:
        return float(p[k])
    return float(p[lo:k + 1].max()) if slowing else float(p[k:hi].max())


def inlet_distance(case: Case, probe: str) -> float:
    """Distance [m] along the vessels to ``probe`` from the first inlet or valve-fed root."""
    root = Probe('__inlet__', root_vessel(case), 0.0)
    return path_length(replace(case, probes=case.probes + (root,)), root.name, probe)


def root_vessel(case: Case) -> str:
    """The vessel the blood enters by: the first inlet's, or the one a heart valve feeds."""
    if case.inlets:
        return case.inlets[0].vessel
    names = {v.name for v in case.vessels}
    return next(v.downstream for v in case.circulation.valves if v.downstream in names)


def pwv_pair(case: Case) -> Optional[tuple[str, str, float]]:
    """(near probe, far probe, path length [m]) of the case's ``pwv_probes``, or None.

    The path length is the difference of the probes' distances from the inlet: the extra way
    the wave travels to the far probe. That is the length between them when one lies
    downstream of the other, and less for sites on different branches (carotid-femoral, as
    measured clinically), whose waves both start at the aortic root.
    """
    if not case.pwv_probes:
        return None
    near, far = case.pwv_probes
    d_near, d_far = inlet_distance(case, near), inlet_distance(case, far)
    if d_far <= d_near:           # the far foot would never come after the near one
        raise ValueError(
            f'{case.source_path or case.name}: pwv_probes: {far!r} ({d_far:.3g} m from the '
            f'inlet) is not farther from the inlet than {near!r} ({d_near:.3g} m), so no pulse '
            f'wave velocity could be measured. Fix: list the probe nearer the heart first: '
            f'[{far}, {near}]')
    return near, far, d_far - d_near


def total_inflow(model: Model, case: Case) -> float:
    """Sum of the flows [m^3/s] at the proximal node of every inlet vessel of ``model``."""
    return float(sum(model.segment_fields(i.vessel)[1][0] for i in case.inlets))


class BeatMonitor:
    """Per-beat vitals of a running model, beats delimited by the model's own beat clock.

    Call :meth:`after_step` after every successful ``model.step()`` and
    :meth:`after_restore` after ``model.restore_state``; finished beats collect in a queue
    (:meth:`pop`). A beat is closed when ``model.beat_index`` advances, at the clock's beat
    start (``model.clocks[0].beat_start``), so beats of varying length (heart-rate changes,
    variability) are delimited where the model put them. The samples of a beat are the states
    at its time steps, from its first step on; a beat the monitor joined part-way gives no
    vitals. While the inlet is streamed (``set_inlet_override``) the clock does not advance
    and no beat ends.
    """

    def __init__(self, model: Model, case: Case) -> None:
        self.model = model
        self.case = case
        self.probes = tuple(model.probe_names)
        self.tracker = BeatTracker(self.probes, pwv_pair(case))
        self.heart_sample = getattr(model, 'heart_sample', lambda: None)
        self.heart = self.heart_sample() is not None
        self._done: list[BeatVitals] = []
        self._previous: Optional[tuple] = None     # (beat, t_start, tracker) of the last beat
        self.restart()

    def _beat_start(self) -> float:
        return float(self.model.clocks[0].beat_start)

    def _sample(self) -> None:
        pv = self.model.probe_values()
        heart = self.heart_sample()
        self.tracker.add(self.model.t, [pv[n][0] for n in self.probes],
                         total_inflow(self.model, self.case) if heart is None else heart[0],
                         heart)

    def restart(self) -> None:
        """Start afresh from the model's current state (a beat is valid if this is its start)."""
        self.tracker.clear()
        self._beat = self.model.beat_index
        start = self._beat_start()
        at_start = self.model.t - start < (1.0 - 1e-6) * self.model.dt
        self._t_start: Optional[float] = start if at_start else None
        self._sample()

    def after_step(self) -> None:
        """Record the new state; close the beat if the model's beat clock started a new one."""
        if self.model.beat_index != self._beat:
            start = self._beat_start()
            self._previous = (self._beat, self._t_start, copy.copy(self.tracker))
            if self._t_start is not None:
                self.tracker.beat = self._beat
                done = self.tracker.end_beat(start, self._t_start)
                if done is not None:
                    self._done.append(done)
            self.tracker.clear()
            self._beat, self._t_start = self.model.beat_index, start
        self._sample()

    def after_restore(self) -> None:
        """The model went back in time: forget the samples and beats after its new time.

        A rewind into the previous beat takes up that beat's samples again, so the beat is
        reported once, when it ends again; further back, the monitor starts afresh.
        """
        t = self.model.t
        self._done = [v for v in self._done if v.t_end <= t + 1e-12]
        previous = self._previous
        if self.model.beat_index != self._beat and previous is not None \
                and previous[0] == self.model.beat_index:
            self._beat, self._t_start, self.tracker = previous
            self._previous = None
        if self.model.beat_index == self._beat:
            self.tracker.truncate(t)
        else:
            self.restart()

    def pop(self) -> list[BeatVitals]:
        """The beats finished since the last call, oldest first."""
        out, self._done = self._done, []
        return out
