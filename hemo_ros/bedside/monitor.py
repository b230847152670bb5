"""A bedside monitor on a running model: ECG lead II, radial arterial line and finger PPG.

:class:`BedsideMonitor` follows the model step by step (``after_step`` / ``after_restore``,
the observer contract of :mod:`hemo_ros.patient.runner`) and hands out, on :meth:`pop`, the
samples due since the last call at the rates a monitor records them: the ECG at 500 Hz, the
arterial line (``ABP``) and the PPG (``PLETH``) at 125 Hz as MIMIC's ICU records hold them,
with each beat's R peak and pulse arrival time (R peak to the PPG foot). Signals sampled
between two steps are interpolated linearly in time; a sample is final once handed out.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any, Optional, Sequence

import numpy as np

from hemo_ros.bedside.ecg import BeatPhase, Ecgsyn
from hemo_ros.bedside.ppg import pleth, pulse_foot

ECG_RATE = 500.0          # [Hz]
ARTERIAL_RATE = 125.0     # [Hz] ABP, PLETH and the probe channels
ABP_PROBE = 'radial'      # the case probe read as the arterial line
HISTORY = 4.0             # [s] of PLETH kept for the foot search
MAX_CHUNKS = 64           # pops whose PPG samples may wait unjoined for the foot search


@dataclass
class Sampled:
    """New samples of one signal: times t [s] and values (SI: V, Pa, 1, m^3/s)."""

    t: np.ndarray
    values: np.ndarray


@dataclass
class MonitorChunk:
    """What :meth:`BedsideMonitor.pop` returns: samples per signal and the beats finished."""

    signals: dict[str, Sampled]
    r_peaks: list[float] = field(default_factory=list)            # [s]
    #: per beat (R [s], pulse arrival time [s], pulse transit time [s] or None)
    pulse_arrival: list[tuple[float, float, Optional[float]]] = field(default_factory=list)


def finger_sites(model: Any, abp_probe: str = ABP_PROBE) -> tuple[str, str]:
    """(arterial-line probe, PPG outlet vessel) of ``model``, checked; ValueError if absent."""
    if not hasattr(model, 'outlet_compliance'):
        raise ValueError('bedside monitor: needs the 1D network model (this case couples an '
                         'axisymmetric vessel); run the case without axisymmetric vessels')
    if abp_probe not in model.probe_names:
        raise ValueError(f'bedside monitor: the case has no probe {abp_probe!r}, which the '
                         'arterial line reads. Fix: add a probe named radial at the finger '
                         "side of the arm, e.g. {name: radial, vessel: radial_R, at: 0.9}")
    vessel = model.probe_vessel(abp_probe)
    model.outlet_compliance(vessel)        # raises with a fix if there is no Windkessel
    return abp_probe, vessel


class _Channel:
    """Uniform samples at ``rate`` [Hz] of a quantity known at the model's steps."""

    def __init__(self, rate: float, t0: float) -> None:
        self.rate = rate
        self.next = math.ceil(t0 * rate - 1e-6)     # index of the next sample

    def due(self, t_now: float) -> np.ndarray:
        """Times of the samples up to ``t_now`` [s] not handed out yet."""
        last = math.floor(t_now * self.rate + 1e-6)
        t = np.arange(self.next, last + 1) / self.rate
        self.next = max(self.next, last + 1)
        return t


class BedsideMonitor:
    """Samples ECG II, ABP and PLETH (and the probes ``extra``' p and q) of a running model.

    ``respiration_rate`` [Hz], where the model breathes (variability), sets the ECG's
    baseline wander and is reported as the respiratory rate.
    """

    def __init__(self, model: Any, abp_probe: str = ABP_PROBE,
                 respiration_rate: Optional[float] = None, extra: Sequence[str] = ()) -> None:
        self.model = model
        self.abp_probe, self.ppg_vessel = finger_sites(model, abp_probe)
        self.compliance = model.outlet_compliance(self.ppg_vessel)
        self.respiration_rate = respiration_rate
        self.extra = tuple(extra)
        self.phase = BeatPhase()
        self.ecg = Ecgsyn(ECG_RATE, model.period, respiration_rate or 0.0)
        t0 = model.t
        self.channels = {'II': _Channel(ECG_RATE, t0), 'ABP': _Channel(ARTERIAL_RATE, t0)}
        self._steps: list[tuple[float, ...]] = []
        # per pop: PPG times, PPG, (t, inflow) rows of its steps, and that pop's cut
        # t_now - HISTORY; joined only when a beat's foot is searched (_history)
        self._chunks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = [
            (np.zeros(0), np.zeros(0), np.zeros((0, 2)))]
        self._cuts: list[float] = [-math.inf]
        self._pending_pat: list[tuple[float, float]] = []     # (R, RR) awaiting the foot
        self._r_out = 0
        self._beat = model.beat_index
        self._add_beat()
        first = self.channels['II'].next / ECG_RATE
        self.ecg.prime(float(self.phase.at(np.array([first - 1.0 / ECG_RATE]))[0]),
                       model.period)
        self.after_step()

    def _add_beat(self) -> None:
        clock = self.model.clocks[0]
        self.phase.add_beat(clock.beat_start, clock.period, self.model.ventricular_onset())
        self._pending_pat.append((self.phase.r_peaks[-1], clock.period))

    def after_step(self) -> None:
        """Record the model's new state (a new beat registers its R peak)."""
        m = self.model
        if m.beat_index != self._beat:
            self._beat = m.beat_index
            self._add_beat()
        pv = m.probe_values()
        row = (m.t, pv[self.abp_probe][0], m.outlet_volume(self.ppg_vessel),
               m.arterial_inflow())
        if self.extra:
            row += tuple(v for n in self.extra for v in pv[n][:2])
        self._steps.append(row)

    def after_restore(self) -> None:
        """The model went back in time: forget the steps and beats after its new time."""
        t = self.model.t
        self._steps = [s for s in self._steps if s[0] <= t + 1e-12]
        self.phase.forget_after(t)
        self._pending_pat = [b for b in self._pending_pat if b[0] <= t]
        self._r_out = min(self._r_out, len(self.phase.r_peaks))
        self._beat = self.model.beat_index
        self.after_step()

    def pop(self) -> MonitorChunk:
        """Samples due up to the model's time, new R peaks and pulse arrival times."""
        steps = np.array(self._steps)
        self._steps = self._steps[-1:]
        t_now = float(steps[-1, 0])
        t_ecg = self.channels['II'].due(t_now)
        t_art = self.channels['ABP'].due(t_now)
        signals = {'II': Sampled(t_ecg, 1e-3 * self.ecg.samples(t_ecg, self.phase))}

        def at(col: int) -> np.ndarray:
            return np.interp(t_art, steps[:, 0], steps[:, col])
        signals['ABP'] = Sampled(t_art, at(1))
        signals['PLETH'] = Sampled(t_art, pleth(at(2), self.compliance))
        for k, name in enumerate(self.extra):
            signals[f'{name}/p'] = Sampled(t_art, at(4 + 2 * k))
            signals[f'{name}/q'] = Sampled(t_art, at(5 + 2 * k))
        chunk = MonitorChunk(signals, [r for r in self.phase.r_peaks[self._r_out:]
                                       if r <= t_now])
        self._r_out += len(chunk.r_peaks)
        chunk.pulse_arrival = self._arrivals(signals['PLETH'], steps[:-1, [0, 3]], t_now)
        return chunk

    def _history(self, new: Sampled, inflow: np.ndarray,
                 t_now: float) -> Optional[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """PPG (t, y) and (t, inflow) rows of the last HISTORY [s] and this pop's new ones.

        None while no pending beat is complete: the pops' chunks then wait unjoined (up to
        MAX_CHUNKS of them), which keeps the same samples as joining and cutting at every pop.
        """
        self._chunks.append((new.t, new.values, inflow))
        self._cuts.append(t_now - HISTORY)
        if len(self._chunks) < MAX_CHUNKS and \
                all(r + rr > t_now for r, rr in self._pending_pat):
            return None
        t, y, flow = self._joined()
        cut = self._cuts[-1]
        keep = t >= cut
        self._chunks, self._cuts = [(t[keep], y[keep], flow[flow[:, 0] >= cut])], [-math.inf]
        return t, y, flow

    def _joined(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The chunks joined, each cut at the latest cut of the pops after it (not the last)."""
        cuts, cut = [-math.inf], -math.inf
        for c in self._cuts[-2::-1]:
            cut = max(cut, c)
            cuts.append(cut)
        cuts.reverse()
        t, y, flow = (np.concatenate([chunk[i] for chunk in self._chunks]) for i in range(3))
        keep = t >= np.repeat(cuts, [chunk[0].size for chunk in self._chunks])
        flow_keep = flow[:, 0] >= np.repeat(cuts, [len(chunk[2]) for chunk in self._chunks])
        return t[keep], y[keep], flow[flow_keep]

    def _arrivals(self, new: Sampled, inflow: np.ndarray,
                  t_now: float) -> list[tuple[float, float, Optional[float]]]:
        """(R, arrival, transit time) of the beats whose PPG upstroke is now complete.

        Arrival: R peak to the PPG foot. Transit: the foot of the flow into the arteries
        (the aortic valve opening; the pre-ejection period after R) to the PPG foot.
        """
        history = self._history(new, inflow, t_now)
        if history is None:
            return []
        t, y, flow = history
        out, waiting = [], []
        for r, rr in self._pending_pat:
            if r + rr > t_now:
                waiting.append((r, rr))
                continue
            sel = (t >= r) & (t <= r + rr)
            foot = pulse_foot(t[sel], y[sel])
            if foot is None:
                continue
            f = flow[(flow[:, 0] >= r) & (flow[:, 0] <= foot)]
            opening = pulse_foot(f[:, 0], f[:, 1])
            out.append((r, foot - r, None if opening is None else foot - opening))
        self._pending_pat = waiting
        return out
