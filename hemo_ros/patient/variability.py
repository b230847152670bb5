"""Seeded beat-to-beat variability: heart-rate variability and respiratory stroke volume.

RR intervals follow McSharry et al. 2003 (IEEE Trans. Biomed. Eng. 50:289, "A dynamical model
for generating synthetic electrocardiogram signals", section II): a tachogram whose power
spectrum is the sum of two Gaussians, Mayer waves at f1 = 0.1 Hz (LF) and respiratory sinus
arrhythmia at f2 = 0.25 Hz (HF), widths c1 = c2 = 0.01 Hz, with power ratio
LF/HF = sigma1^2 / sigma2^2. The series is built in the frequency domain (amplitudes the root
of the spectrum, phases uniform from a seeded generator), transformed back and scaled to the
requested SDNN. Respiration modulates the stroke volume sinusoidally at the breathing rate.
The same seed gives the same series.
"""
from __future__ import annotations

import numpy as np

LF_CENTRE, HF_CENTRE, WIDTH = 0.1, 0.25, 0.01   # [Hz], McSharry et al. 2003
LF_BAND, HF_BAND = (0.04, 0.15), (0.15, 0.4)     # standard bands [Hz] (Task Force 1996)
SAMPLE_RATE = 4.0                                # tachogram samples per second [Hz]
SAMPLES = 8192                                   # its length: the series repeats after 2048 s


def two_gaussian_spectrum(f: np.ndarray, lf_hf: float) -> np.ndarray:
    """McSharry's RR spectrum at frequencies ``f`` [Hz], unit total power (sigma1^2 + sigma2^2)."""
    s_lf, s_hf = lf_hf / (1.0 + lf_hf), 1.0 / (1.0 + lf_hf)
    norm = 1.0 / np.sqrt(2 * np.pi * WIDTH ** 2)
    return norm * (s_lf * np.exp(-0.5 * ((f - LF_CENTRE) / WIDTH) ** 2)
                   + s_hf * np.exp(-0.5 * ((f - HF_CENTRE) / WIDTH) ** 2))


class BeatVariability:
    """Relative RR interval and stroke volume of the beat starting at time t.

    Parameters
    ----------
    sdnn : float
        Standard deviation of the RR intervals [s] at the case's heart period ``period``.
    lf_hf : float
        LF/HF power ratio of the RR series [-].
    period : float
        The case's heart period [s].
    seed : int
        Seed of the phases (and of the breathing phase).
    respiration_rate : float
        Breathing frequency [Hz].
    stroke_volume_amplitude : float
        Relative amplitude of the respiratory stroke-volume modulation [-].
    """

    def __init__(self, sdnn: float, lf_hf: float, period: float, seed: int,
                 respiration_rate: float = HF_CENTRE, stroke_volume_amplitude: float = 0.0
                 ) -> None:
        rng = np.random.default_rng(seed)
        f = np.fft.rfftfreq(SAMPLES, 1.0 / SAMPLE_RATE)
        amp = np.sqrt(two_gaussian_spectrum(f, lf_hf))
        amp[0] = 0.0
        z = np.fft.irfft(amp * np.exp(2j * np.pi * rng.uniform(size=f.size)), SAMPLES)
        self.z = z / z.std()
        self.relative_sdnn = sdnn / period
        self.period = period
        self.resp = (respiration_rate, stroke_volume_amplitude, rng.uniform(0.0, 2 * np.pi))

    def rr_factor(self, t: float) -> float:
        """RR interval of the beat starting at ``t`` [s], relative to its mean [-]."""
        u = (t * SAMPLE_RATE) % SAMPLES
        i = int(u)
        z = self.z[i] + (u - i) * (self.z[(i + 1) % SAMPLES] - self.z[i])
        return max(1.0 + self.relative_sdnn * z, 0.2)

    def stroke_volume_factor(self, t: float) -> float:
        """Stroke volume of the beat starting at ``t`` [s], relative to its mean [-]."""
        rate, amplitude, phase = self.resp
        return 1.0 + amplitude * np.sin(2 * np.pi * rate * t + phase)

    def rr_series(self, beats: int) -> np.ndarray:
        """RR intervals [s] of ``beats`` successive beats from t = 0 at the case's period."""
        t, out = 0.0, np.empty(beats)
        for k in range(beats):
            out[k] = self.period * self.rr_factor(t)
            t += out[k]
        return out


def lf_hf_ratio(rr: np.ndarray, fs: float = 4.0) -> float:
    """LF/HF power ratio of an RR series [s], the standard way (Task Force 1996).

    The series against beat time is resampled at ``fs`` [Hz] by a cubic spline; the power of
    a Welch periodogram (256 s Hann segments) is summed over the LF and HF bands.
    """
    from scipy.interpolate import CubicSpline
    from scipy.signal import welch
    t = np.cumsum(rr)
    grid = np.arange(t[0], t[-1], 1.0 / fs)
    x = CubicSpline(t, rr)(grid)
    f, p = welch(x - x.mean(), fs=fs, nperseg=min(int(256 * fs), grid.size))
    lf = p[(f >= LF_BAND[0]) & (f < LF_BAND[1])].sum()
    hf = p[(f >= HF_BAND[0]) & (f < HF_BAND[1])].sum()
    return float(lf / hf)
