"""Lead II of the ECG from the dynamical model of McSharry et al. 2003, timed by the heart.

McSharry, Clifford, Tarassenko and Smith 2003 (IEEE Trans. Biomed. Eng. 50:289, "A dynamical
model for generating synthetic electrocardiogram signals", ECGSYN): a point turns on a limit
cycle, one turn per RR interval, and the ECG z is pushed up or down as the point's angle theta
passes the P, Q, R, S and T events:

    dz/dt = -sum_i a_i dtheta_i exp(-dtheta_i^2 / (2 b_i^2)) - (z - z0(t)),

with the paper's Table 1 angles theta_i, amplitudes a_i and widths b_i, their heart-rate
scaling (widths by sqrt(HR / 60), the P, Q, S and T angles by HR / 60 to the power 1/4 or
1/2 as in the authors' ECGSYN code), and z0 a baseline wander of amplitude 0.005 at the
respiratory frequency. The output is scaled to the paper's -0.4 .. 1.2 mV range once, on a
reference beat at the case's heart rate, so that amplitudes then move with the physiology.

The angle is not free-running: theta = 0 (the R peak) falls exactly at each beat's
ventricular activation onset, which the heart model reports (:class:`BeatPhase`).
"""
from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

ANGLES = np.array([-np.pi / 3, -np.pi / 12, 0.0, np.pi / 12, np.pi / 2])   # P Q R S T [rad]
AMPLITUDES = np.array([1.2, -5.0, 30.0, -7.5, 0.75])
WIDTHS = np.array([0.25, 0.1, 0.1, 0.1, 0.4])                               # [rad]
RANGE_MV = (-0.4, 1.2)          # [mV] the paper's output range
WANDER = 0.005                  # baseline wander amplitude [model units]
TWO_PI = 2.0 * np.pi
SHORT = 256                     # samples up to which Ecgsyn integrates without lfilter


class BeatPhase:
    """Unwrapped limit-cycle angle Theta(t), 2 pi k at the k-th R peak, piecewise linear.

    Each beat is registered when it starts (:meth:`add_beat`) with its start B, its length
    T and its R-peak delay s (ventricular activation onset after B). Between R_k and the next
    beat's start the angle heads for the estimate B_k + T_k + s_k; from that start on it heads
    for the true R_{k+1} = B_{k+1} + s_{k+1}, so it is continuous, causal and exact at every R.
    """

    def __init__(self) -> None:
        self.t: list[float] = []        # knot times [s]
        self.theta: list[float] = []    # unwrapped angle at the knots [rad]
        self.r_peaks: list[float] = []  # R-peak times [s]
        self._aim = (0.0, 0.0)          # (time, angle) the last segment heads for
        self._arrays: tuple[np.ndarray, ...] | None = None   # knots as arrays (_knots)

    def add_beat(self, start: float, period: float, onset: float) -> None:
        """Register the beat starting at ``start`` [s], ``period`` [s] long, R at start + onset."""
        r = start + onset
        if self.r_peaks and r <= self.r_peaks[-1]:
            return                                   # the same beat again (after a rewind)
        k = len(self.r_peaks)
        if k == 0:
            self.t, self.theta = [r - period], [-TWO_PI]
        else:
            self._knot(start, self.at(np.array([start]))[0])
        self._knot(r, TWO_PI * k)
        self.r_peaks.append(r)
        self._aim = (start + period + onset, TWO_PI * (k + 1))
        self._arrays = None

    def _knot(self, t: float, theta: float) -> None:
        if t > self.t[-1]:
            self.t.append(t)
            self.theta.append(theta)
            self._arrays = None

    def _knots(self) -> tuple[np.ndarray, ...]:
        """Knot times and angles; times with the aim appended and the slopes between (cached)."""
        if self._arrays is None:
            t, theta = np.array(self.t), np.array(self.theta)
            knots_t, knots_th = np.append(t, self._aim[0]), np.append(theta, self._aim[1])
            self._arrays = (t, theta, knots_t, np.diff(knots_th) / np.diff(knots_t))
        return self._arrays

    def at(self, t: np.ndarray) -> np.ndarray:
        """Theta [rad] at times ``t`` [s] (beyond the last R: on towards the next estimate)."""
        t_end, th_end = self.t[-1], self.theta[-1]
        slope = (self._aim[1] - th_end) / (self._aim[0] - t_end)
        knots_t, knots_th = self._knots()[:2]
        return np.where(t <= t_end, np.interp(t, knots_t, knots_th),
                        th_end + slope * (t - t_end))

    def rate(self, t: np.ndarray) -> np.ndarray:
        """Angular speed dTheta/dt [rad/s] at times ``t`` (the local 2 pi / RR)."""
        knots_t, slopes = self._knots()[2:]
        i = np.searchsorted(knots_t, t, side='right') - 1
        return slopes[np.minimum(np.maximum(i, 0), slopes.size - 1)]

    def forget_after(self, t: float) -> None:
        """Drop the beats whose R peak is after ``t`` [s] (the model went back in time)."""
        while self.r_peaks and self.r_peaks[-1] > t:
            self.r_peaks.pop()
            while len(self.t) > 1 and self.t[-1] > t:
                self.t.pop()
                self.theta.pop()
        self._arrays = None


def event_shape(omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Event angles and widths [rad] at angular speed ``omega`` [rad/s] (rows: samples)."""
    hr_factor = np.sqrt(omega / TWO_PI)                    # sqrt(HR / 60 per min)
    root = np.sqrt(hr_factor)
    scale = np.empty((hr_factor.size, ANGLES.size))
    scale[:, 0], scale[:, 1], scale[:, 2], scale[:, 3], scale[:, 4] = (
        root, hr_factor, 1.0, hr_factor, root)
    return ANGLES * scale, WIDTHS * hr_factor[:, None]


def forcing(theta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """-sum_i a_i dtheta_i exp(-dtheta_i^2 / 2 b_i^2) at angles ``theta`` [rad]."""
    angles, widths = event_shape(omega)
    d = np.remainder(theta[:, None] - angles + np.pi, TWO_PI) - np.pi
    return -np.sum(AMPLITUDES * d * np.exp(-0.5 * (d / widths) ** 2), axis=1)


class Ecgsyn:
    """McSharry's z equation integrated on the output grid, in mV.

    Trapezoidal in the forcing, exact in the unit relaxation: z_{n+1} = e^-h z_n
    + h/2 (g_{n+1} + e^-h g_n), g = forcing + z0, with h = 1 / ``fs``.
    """

    def __init__(self, fs: float, period: float, respiration_rate: float = 0.0) -> None:
        self.fs, self.respiration_rate = float(fs), float(respiration_rate)
        h = 1.0 / self.fs
        decay = np.exp(-h)
        self._b, self._a = np.array([h / 2, h / 2 * decay]), np.array([1.0, -decay])
        self._coefficients = (float(self._b[0]), float(self._b[1]), float(self._a[1]))
        self._zi = np.zeros(1)
        last = self._steady(0.0, period)[-int(round(period * self.fs)):]
        self.offset = float(last.min())                  # z at -0.4 mV
        self.gain = (RANGE_MV[1] - RANGE_MV[0]) / float(np.ptp(last))     # mV per unit z
        self._zi = np.zeros(1)

    def _steady(self, theta: float, period: float, beats: int = 10) -> np.ndarray:
        """Values of z over ``beats`` steady beats of ``period`` [s] up to angle ``theta``."""
        n = int(round(beats * period * self.fs))
        th = theta - TWO_PI * (np.arange(n, 0, -1) / (period * self.fs))
        self._zi = np.zeros(1)
        return self._integrate(forcing(th, np.full(n, TWO_PI / period)))

    def _integrate(self, g: np.ndarray) -> np.ndarray:
        """Values of z at the samples of forcing ``g``, continuing from the previous call.

        A frame's few samples run the filter's recurrence in Python (lfilter's transposed
        direct form, the same operations in the same order: the same doubles) without
        lfilter's call overhead.
        """
        if g.size > SHORT:
            z, self._zi = lfilter(self._b, self._a, g, zi=self._zi)
            return z
        b0, b1, a1 = self._coefficients
        state, out = float(self._zi[0]), []
        for x in g.tolist():
            y = b0 * x + state
            state = b1 * x - a1 * y
            out.append(y)
        self._zi = np.array([state])
        return np.array(out)

    def prime(self, theta: float, period: float) -> None:
        """Start as if steady beats of ``period`` [s] had led up to angle ``theta`` [rad].

        So the first samples carry no start-up transient of the z equation.
        """
        self._steady(theta, period)

    def samples(self, t: np.ndarray, phase: BeatPhase) -> np.ndarray:
        """ECG [mV] at the consecutive sample times ``t`` [s] (continuing the last call)."""
        if t.size == 0:
            return np.zeros(0)
        g = forcing(phase.at(t), phase.rate(t))
        if self.respiration_rate > 0.0:
            g = g + WANDER * np.sin(TWO_PI * self.respiration_rate * t)
        z = self._integrate(g)
        return RANGE_MV[0] + (z - self.offset) * self.gain
