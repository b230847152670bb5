"""Boileau et al. (2015) benchmark 2, common carotid: 1D solution vs the 3D FSI reference.

Reference: B3D_commoncarotid.txt (Xiao, Alastruey & Figueroa 2014 3D model, midpoint, one
cycle, columns t [s], P [kPa], Q [ml/s]). Acceptance (issue 2): pressure RMS error <= 2 %
of its mean and flow RMS error <= 5 % of its peak after the best time shift within
+-0.1 s. Measured with the shipped case: 0.265 % and 0.337 % at a 56 ms shift (0.267 % /
0.343 % at dt = 5 ms; the published 1D finite-volume solution scores 0.28 % / 0.29 % in the
same metric). The tighter regression bounds (0.3 % / 0.4 %, 12-17 % above those figures)
protect that accuracy, so a solver change that alters the answer fails.
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import Profile, load_case
from hemo_ros.oned.simulation import Simulation
from hemo_ros.patient.runner import run_periodic
from hemo_ros.validation import rms_errors

from cases1d import reference_file

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'


@pytest.fixture(scope='module')
def carotid_reference():
    ref = np.loadtxt(reference_file('boileau2015_cca/B3D_commoncarotid.txt'))
    return ref[:, 0], ref[:, 1] * 1e3, ref[:, 2] * 1e-6


def _midpoint_errors(case, reference):
    """Errors at the midpoint, and the last beat's (t, p, q) there."""
    res = run_periodic(Simulation(case), tol=1e-4, cycles=25)
    assert res.converged
    k = res.probe_names.index('mid')
    v = res.last.values[:, k]
    err = rms_errors(res.last.t, v[:, 0], v[:, 1], *reference, period=1.1)
    return err, (res.last.t, v[:, 0], v[:, 1])


def _assert_shift(err):
    """The lag of the 3D waveforms behind ours: 56 ms measured at dt = 1 and 5 ms and for
    both profiles. The search only spans +-0.1 s, so only a pin can fail: +-3 ms (three
    steps of its 1 ms grid) catches a shifted inlet or a beat-timing error. (A 10 % error
    of the wave speed moves the 9.5 ms transit to the midpoint by 1 ms only: the speed is
    pinned by test_physics_1d.)"""
    assert 0.053 <= err.shift <= 0.059, f'shift {1e3 * err.shift:.0f} ms'


def test_carotid_midpoint_matches_3d_reference(carotid_reference):
    err, _ = _midpoint_errors(load_case(CASES / 'common_carotid.yaml'), carotid_reference)
    print(f'carotid vs 3D: pressure {100 * err.pressure:.3f} %, flow {100 * err.flow:.3f} %, '
          f'shift {1e3 * err.shift:.0f} ms')
    assert err.pressure <= 0.02 and err.flow <= 0.05            # issue 2 acceptance
    assert err.pressure <= 0.003 and err.flow <= 0.004          # regression of what we reach
    _assert_shift(err)


def test_carotid_accuracy_holds_at_five_millisecond_steps(carotid_reference):
    """The ROS node may step at 5 ms: the benchmark accuracy must survive it."""
    case = load_case(CASES / 'common_carotid.yaml')
    case = dataclasses.replace(case, solver=dataclasses.replace(case.solver, dt=5e-3))
    err, _ = _midpoint_errors(case, carotid_reference)
    print(f'carotid at 5 ms: pressure {100 * err.pressure:.3f} %, flow {100 * err.flow:.3f} %, '
          f'shift {1e3 * err.shift:.0f} ms')
    assert err.pressure <= 0.003 and err.flow <= 0.004
    _assert_shift(err)


def test_profile_choice_changes_the_carotid_waveform(carotid_reference):
    """gamma = 9 (flatter profile) vs the benchmark's Poiseuille profile: both within the
    acceptance bounds, but measurably different (the thesis' question).

    Measured: gamma 9 scores p 0.55 % / q 0.36 % against the 3D reference (gamma 2: 0.26 %
    / 0.34 %); the two midpoint waveforms differ by RMS 0.59 % of the mean pressure and 0.14 %
    of the peak flow, against a periodicity tolerance of 1e-4. "Measurably different" is
    half the measured difference, 20x and more that tolerance.
    """
    case = load_case(CASES / 'common_carotid.yaml')
    vessel = dataclasses.replace(case.vessels[0], profile=Profile('polynomial', 9.0))
    err9, (t9, p9, q9) = _midpoint_errors(dataclasses.replace(case, vessels=(vessel,)),
                                          carotid_reference)
    err2, (t2, p2, q2) = _midpoint_errors(case, carotid_reference)
    assert err9.pressure <= 0.02 and err9.flow <= 0.05
    assert err9.pressure <= 0.006 and err9.flow <= 0.004        # regression of what we reach
    _assert_shift(err9)
    # the same steps: sample times agree but for the sum of dt (1e-13 s after a few beats)
    np.testing.assert_allclose(t9, t2, rtol=1e-7, atol=1e-9)
    dp = np.sqrt(np.mean((p9 - p2) ** 2)) / np.mean(p2)
    dq = np.sqrt(np.mean((q9 - q2) ** 2)) / np.max(np.abs(q2))
    print(f'gamma 9 vs 2: p {100 * dp:.3f} %, q {100 * dq:.3f} %; vs 3D p '
          f'{100 * err9.pressure:.3f} %, q {100 * err9.flow:.3f} %')
    assert dp > 3e-3 and dq > 7e-4
