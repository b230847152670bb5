"""Boundary models: the periodic inlet waveform and the outlet parameters."""
from __future__ import annotations

import bisect

import numpy as np

BLEND_FRACTION = 0.1   # share of a beat over which a new waveform is blended in


def validate_waveform(t: np.ndarray, values: np.ndarray, name: str = 'waveform',
                      max_abs: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Check one cycle (t from 0, strictly increasing, finite) and return float arrays.

    Raises ValueError naming ``name`` and the problem.
    """
    t = np.asarray(t, dtype=float).ravel()
    values = np.asarray(values, dtype=float).ravel()
    if t.shape != values.shape:
        raise ValueError(f'{name}: t and values differ in length ({t.size} vs {values.size})')
    if t.size < 4:
        raise ValueError(f'{name}: needs at least 4 samples, got {t.size}')
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(values))):
        raise ValueError(f'{name}: contains NaN or inf')
    if abs(t[0]) > 1e-12:
        raise ValueError(f'{name}: first time must be 0, got {t[0]:g} s')
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f'{name}: times must be strictly increasing')
    if np.max(np.abs(values)) > max_abs:
        raise ValueError(f'{name}: |value| {np.max(np.abs(values)):.3g} exceeds the limit '
                         f'{max_abs:.3g}; check the units (SI)')
    return t, values


def pchip_pieces(x: np.ndarray, y: np.ndarray) -> tuple[list[float], list[list[float]]]:
    """Breakpoints and cubic coefficients (c3, c2, c1, c0 per piece) of the periodic PCHIP.

    ``x`` from 0 to 1 with ``y[-1] == y[0]``; the slopes are Fritsch & Carlson's (1980)
    weighted harmonic means of the neighbouring secants (zero at a local extremum or flat
    stretch), the secants wrapping around the cycle, as in scipy's PchipInterpolator of the
    data repeated over neighbouring cycles. Piece i is c3 h^3 + c2 h^2 + c1 h + c0 with
    h = phase - x[i].
    """
    hk = np.diff(x)
    mk = np.diff(y) / hk
    hp, mp = np.roll(hk, 1), np.roll(mk, 1)          # the secants before each point
    w1, w2 = 2.0 * hk + hp, hk + 2.0 * hp
    flat = (np.sign(mk) != np.sign(mp)) | (mk == 0.0) | (mp == 0.0)
    with np.errstate(divide='ignore', invalid='ignore'):
        d = np.where(flat, 0.0, (w1 + w2) / (w1 / mp + w2 / mk))
    d = np.append(d, d[0])
    t = (d[:-1] + d[1:] - 2.0 * mk) / hk
    coef = np.stack([t / hk, (mk - d[:-1]) / hk - t, d[:-1], y[:-1]], axis=1)
    return x.tolist(), coef.tolist()


class PeriodicWaveform:
    """One cycle of a periodic signal, interpolated in the beat phase without overshoot.

    A shape-preserving piecewise-cubic Hermite interpolant (PCHIP, Fritsch & Carlson 1980,
    SIAM J. Numer. Anal. 17:238) of the data repeated over three cycles: C1, periodic, and
    never outside the range of neighbouring samples. A periodic cubic spline through a
    coarse table can swing far negative between samples (seen: -87 ml/s from a table whose
    smallest value is 0), which would change the mean flow.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times within the cycle [s], t[0] = 0.
    values : ndarray, shape (n,)
        Samples (flow [m^3/s] or mean velocity [m/s]).
    period : float
        Cycle length [s]; if t[-1] < period the first sample closes the cycle.
    """

    def __init__(self, t: np.ndarray, values: np.ndarray, period: float) -> None:
        t, values = validate_waveform(t, values)
        if not period > 0.0 or period < t[-1] - 1e-12:
            raise ValueError(f'period {period:g} s must be positive and at least the last '
                             f'time {t[-1]:g} s')
        if period - t[-1] > 1e-9 * period:
            t, values = np.append(t, period), np.append(values, values[0])
        else:
            values = values.copy()
            values[-1] = values[0]
        self.period = float(period)
        self._breaks, self._coef = pchip_pieces(t / period, values)
        h = np.diff(self._breaks)
        c = np.array(self._coef)
        self.mean = float(np.sum(((c[:, 0] * h / 4 + c[:, 1] / 3) * h + c[:, 2] / 2) * h * h
                                 + c[:, 3] * h))

    def at_phase(self, phase: float) -> float:
        """Value at beat phase ``phase`` in [0, 1): a bisection and a Horner sum."""
        phase %= 1.0
        i = min(max(bisect.bisect_right(self._breaks, phase) - 1, 0), len(self._coef) - 1)
        c3, c2, c1, c0 = self._coef[i]
        h = phase - self._breaks[i]
        return ((c3 * h + c2) * h + c1) * h + c0


class BeatClocked:
    """The Model contract's period and beat count, from the model's first beat clock.

    For a model whose beat is kept by ``self.clocks[0]`` (a :class:`BeatClock`).
    """

    clocks: list

    @property
    def period(self) -> float:
        """Current cardiac period [s]."""
        return self.clocks[0].period

    @property
    def beat_index(self) -> int:
        """Number of completed beats."""
        return self.clocks[0].beat_index


class BeatClock:
    """Inlet signal over successive beats; changes are adopted at beat boundaries.

    Heart-rate scale f shortens the period to T/f; flow scale multiplies the amplitude.
    A new waveform is blended in over the first ``BLEND_FRACTION`` of its beat so the
    flow has no jump.
    """

    def __init__(self, waveform: PeriodicWaveform, scale: float = 1.0) -> None:
        self.waveform = waveform
        self.scale = scale
        self.rate_scale = 1.0
        self.beat_start = 0.0
        self.beat_index = 0
        self.offset = 0.0          # value jump being blended out [same unit as values]
        self.pending: dict = {}
        self.override: float | None = None

    def snapshot(self) -> 'BeatClock':
        """Independent copy (the waveforms themselves are immutable and shared)."""
        other = object.__new__(BeatClock)
        other.__dict__.update(self.__dict__)
        other.pending = dict(self.pending)
        return other

    @property
    def period(self) -> float:
        """Current beat length [s]."""
        return self.waveform.period / self.rate_scale

    def set_override(self, value: float | None, t: float, max_abs: float) -> None:
        """Stream ``value`` instead of the waveform from time ``t`` [s].

        None goes back to the waveform, re-phased so the beat in progress continues;
        |value| must not exceed ``max_abs``.
        """
        if value is not None and not (np.isfinite(value) and abs(value) <= max_abs):
            raise ValueError(f'inlet flow {value!r} must be finite and at most '
                             f'{max_abs:g} m^3/s in magnitude')
        if value is None and self.override is not None:
            self.beat_start = t - (t - self.beat_start) % self.period
        self.override = None if value is None else float(value)

    def advance_to(self, t: float) -> bool:
        """Move the beat clock to time ``t`` [s]; return True if a new beat began."""
        new_beat = False
        while t >= self.beat_start + self.period - 1e-9:
            old_end = self.value_in_beat(1.0)
            self.beat_start += self.period
            self.beat_index += 1
            self._adopt_pending()
            self.offset = old_end - self.scale * self.waveform.at_phase(0.0)
            new_beat = True
        return new_beat

    def _adopt_pending(self) -> None:
        for key, value in self.pending.items():
            setattr(self, key, value)
        self.pending = {}

    def value_in_beat(self, phase: float) -> float:
        """Signal at beat phase ``phase`` of the current beat, blend included."""
        v = self.scale * self.waveform.at_phase(phase)
        if self.offset and phase < BLEND_FRACTION:
            v += self.offset * 0.5 * (1.0 + np.cos(np.pi * phase / BLEND_FRACTION))
        return v

    def value(self, t: float) -> float:
        """Inlet value at time ``t`` [s] (within or after the current beat)."""
        if self.override is not None:
            return self.override
        self.advance_to(t)
        return self.value_in_beat((t - self.beat_start) / self.period)
