"""The periodic inlet waveform: no overshoot, exact mean, C1 across the beat boundary."""
import numpy as np
from numpy.testing import assert_allclose
import pytest

from hemo_ros.blocks.waveforms import PeriodicWaveform

COARSE_T = np.array([0.0, 0.1, 0.3, 0.45, 1.0])
COARSE_Q = np.array([2.5e-6, 1.0e-4, 2.5e-5, 0.0, 2.5e-6])


def test_coarse_table_does_not_overshoot():
    """A periodic cubic spline through this table dips to -87 ml/s; ours stays in range."""
    w = PeriodicWaveform(COARSE_T, COARSE_Q, 1.0)
    v = np.array([w.at_phase(p) for p in np.linspace(0.0, 1.0, 2001)])
    assert v.min() >= 0.0 and v.max() <= 1.0e-4 * (1 + 1e-12)
    assert_allclose(v.mean(), w.mean, rtol=1e-3)


def test_interpolates_samples_and_is_continuous_across_the_period():
    t = np.linspace(0.0, 1.1, 100, endpoint=False)
    q = 5e-6 + 3e-6 * np.sin(2 * np.pi * t / 1.1) ** 3
    w = PeriodicWaveform(t, q, 1.1)
    assert_allclose([w.at_phase(x / 1.1) for x in t], q, rtol=1e-12, atol=1e-20)
    eps = 1e-7
    left = (w.at_phase(1 - eps) - w.at_phase(1 - 2 * eps)) / eps
    right = (w.at_phase(eps) - w.at_phase(0.0)) / eps
    assert abs(w.at_phase(1 - 1e-12) - w.at_phase(0.0)) < 1e-15
    assert left == pytest.approx(right, rel=1e-3, abs=1e-12)
    exact_mean = 5e-6                      # sin^3 integrates to zero over a period
    assert_allclose(w.mean, exact_mean, rtol=1e-4)


def test_periodic_pchip_equals_scipy_on_repeated_cycles():
    """The waveform's own PCHIP pieces are scipy's PchipInterpolator of three cycles."""
    from scipy.interpolate import PchipInterpolator
    rng = np.random.default_rng(7)
    t = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 0.8, 28))])
    v = np.abs(np.sin(6.0 * t)) + 0.1 * rng.random(t.size)
    v[5:9] = 0.2                                     # a flat stretch: zero slopes
    wf = PeriodicWaveform(t, v, 0.9)
    ph, vv = np.append(t, 0.9) / 0.9, np.append(v, v[0])
    ref = PchipInterpolator(np.concatenate([ph[:-1] - 1.0, ph[:-1], ph + 1.0]),
                            np.concatenate([vv[:-1], vv[:-1], vv]))
    phase = rng.random(2000)
    got = np.array([wf.at_phase(p) for p in phase])
    np.testing.assert_allclose(got, ref(phase), rtol=0, atol=1e-14 * np.abs(v).max())
    assert wf.mean == pytest.approx(float(ref.integrate(0.0, 1.0)), rel=1e-14)
