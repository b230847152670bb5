"""Boileau et al. (2015) common carotid on the axisymmetric model, against the 3D reference.

Reads ../shared/reference/boileau2015_cca in place (third-party data, never copied) and
skips when it is absent. The errors use Boileau's metrics after the best time shift within
+-0.1 s (hemo_ros.validation.rms_errors), as the 1D validation does: every 1D-type model fed
this inlet lags the 3D FSI waveforms by ~56 ms.

Two runs: the benchmark vessel of hemo_ros.axisym.carotid (6 cycles at 2 ms, 8 graded
radial elements, the Womersley-accurate resolution of test_axisym.py; ~3 s), and the study of
hemo_ros.studies.profiles_axisym on the shipped case config/cases/common_carotid.yaml (1D flat,
parabolic, gamma 9 and the axisymmetric model, each run to a periodic state; ~25 s).
"""
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.axisym.carotid import (
    LENGTH,
    PERIOD,
    RADIUS,
    carotid_vessel,
    fundamental_phase_lead,
    run_cycles,
)
from hemo_ros.axisym.womersley import WomersleyPressureDriven
from hemo_ros.case import load_case
from hemo_ros.studies.profiles_axisym import compare_profiles_with_axisym, plot_profile_comparison
from hemo_ros.validation import rms_errors

from cases1d import reference_file

ROOT = Path(__file__).resolve().parents[2]
MU = 4.0e-3


def _reference():
    b3d = np.loadtxt(reference_file('boileau2015_cca/B3D_commoncarotid.txt'))
    return b3d[:, 0], b3d[:, 1] * 1e3, b3d[:, 2] * 1e-6


@pytest.fixture(scope='module')
def carotid():
    ref = _reference()
    t_in, q_in = np.loadtxt(reference_file('boileau2015_cca/openBF_cca_inlet.dat')).T
    out = run_cycles(carotid_vessel(t_in, q_in, n_r=8, n_z=8, dt=2e-3), 6, LENGTH / 2)
    fv = np.loadtxt(reference_file('boileau2015_cca/FV_carotid.dat'))
    fv = fv[-int(round(PERIOD / 1e-3)):]
    tf = fv[:, 0] % PERIOD
    order = np.argsort(tf)
    return out, ref, (tf[order], fv[order, 1] * 1e3, fv[order, 2] * 1e-6)


@pytest.fixture(scope='module')
def study():
    ref = _reference()
    case = load_case(ROOT / 'config' / 'cases' / 'common_carotid.yaml')
    cmp = compare_profiles_with_axisym(case, 'mid', n_r=8, n_z=8, dt_axisym=2e-3, tol=1e-4,
                                       reference=ref)
    print('\n' + cmp.table())
    return cmp, ref


def test_carotid_midpoint_pressure_and_flow(carotid):
    out, (t3, p3, q3), (tf, pf, qf) = carotid
    ours = rms_errors(out['t'], out['p'], out['q'], t3, p3, q3, period=PERIOD)
    fv = rms_errors(tf, pf, qf, t3, p3, q3, period=PERIOD)
    print(f'\naxisym vs 3D: p {100 * ours.pressure:.3f} %, q {100 * ours.flow:.3f} %, shift '
          f'{1e3 * ours.shift:.0f} ms; Boileau FV: p {100 * fv.pressure:.3f} %, q '
          f'{100 * fv.flow:.3f} %')
    # measured 0.244 % / 0.209 % at a 56 ms shift; Boileau's published 1D finite-volume
    # solution scores 0.28 % / 0.29 % in the same metric: "at least as close" is asserted
    # directly, plus the 1D validation's regression bounds (0.4 % / 0.5 %)
    assert ours.pressure <= fv.pressure and ours.flow <= fv.flow
    assert ours.pressure <= 4e-3 and ours.flow <= 5e-3
    assert 0.03 <= ours.shift <= 0.08    # the same lag of the 3D waveforms as for the 1D models
    # against the 1D FV solution itself (same inputs; carotid alpha ~ 3.7, so the profile
    # barely changes the section averages): measured 0.10 % for both, unshifted
    vs_fv = rms_errors(out['t'], out['p'], out['q'], tf, pf, qf, period=PERIOD, max_shift=0.0)
    assert vs_fv.pressure < 5e-3 and vs_fv.flow < 1e-2
    assert np.mean(out['p']) == pytest.approx(np.mean(p3), rel=5e-3)


def test_carotid_wall_shear_stress_leads_flow_and_hoop_stress_dominates(carotid):
    out = carotid[0]
    lead = np.degrees(fundamental_phase_lead(out['wss'], out['q']))
    rigid = WomersleyPressureDriven(RADIUS, 1060.0, MU, 2 * np.pi / PERIOD, 1.0)
    ts = np.linspace(0.0, PERIOD, 1100, endpoint=False)
    lead_rigid = np.degrees(fundamental_phase_lead(
        np.array([rigid.wall_shear_stress(t) for t in ts]), np.array([rigid.flow(t) for t in ts])))
    ratio = out['hoop'] / np.abs(out['wss'])
    print(f'\nWSS leads flow by {lead:.1f} deg (rigid Womersley {lead_rigid:.1f} deg); '
          f'sigma_tt / tau_w min {ratio.min():.3g}, mean {ratio.mean():.3g}')
    # the thesis' phase difference: WSS leads flow. Rigid-tube Womersley at alpha = 3.7
    # gives 24 deg for the fundamental; the compliant carotid midpoint measured 35 deg
    assert 20.0 < lead_rigid < 30.0
    assert 10.0 < lead < 60.0
    # sigma_tt = p R / h ~ 1.4e5 Pa against tau_w ~ 1 Pa: measured ratio min 4.3e4, mean 1.5e5
    assert np.min(ratio) > 1e4


@pytest.mark.slow
def test_axisymmetric_at_least_as_close_to_3d_as_the_1d_profiles(study):
    cmp, _ = study
    ax = cmp.axisym_reference
    one_d = {d.label: d.reference for d in cmp.differences}
    # the benchmark's own 1D profile is parabolic (openBF_cca.yaml); measured (shipped case,
    # 256-point inlet table) axisymmetric 0.251 % / 0.253 %, 1D parabolic 0.265 % / 0.338 %
    assert ax.pressure <= one_d['parabolic'].pressure
    assert ax.flow <= one_d['parabolic'].flow
    assert ax.pressure <= 4e-3 and ax.flow <= 5e-3


@pytest.mark.slow
def test_1d_profile_differences_from_axisymmetric(study, tmp_path):
    cmp, ref = study
    d = {x.label: x for x in cmp.differences}
    ax = cmp.signals['axisymmetric']
    # alpha ~ 3.7: the computed profile stays close to a parabola, so the parabolic and flat
    # (Stokes-layer friction) 1D variants give nearly the same section averages: measured
    # RMS differences 0.07 % (p) and 0.10-0.12 % (q); bound 0.3 %
    for label in ('parabolic', 'flat'):
        assert d[label].rms_p < 3e-3 and d[label].rms_q < 3e-3
    # gamma = 9 has 11/4 of the Poiseuille friction K_R = 22 pi nu: a larger pressure drop,
    # so a higher midpoint pressure (measured +0.83 mmHg at the peak, 0.59 % RMS)
    assert d['gamma9'].rms_p > 2.0 * d['parabolic'].rms_p
    assert np.mean(cmp.signals['gamma9']['p']) > np.mean(ax['p'])
    # cycle-mean wall shear stress: the mean flow has the Poiseuille profile in the
    # axisymmetric model (the steady harmonic), so its mean WSS matches 4 mu q_mean/(pi R^3)
    # of the parabolic 1D variant to the nonlinear (convective, wall-motion) corrections:
    # bound 3 %; gamma 9 over-predicts it by (gamma + 2)/4 = 2.75
    w_ax, w_par = np.mean(ax['wss']), np.mean(cmp.signals['parabolic']['wss'])
    assert w_par == pytest.approx(w_ax, rel=3e-2)
    assert np.mean(cmp.signals['gamma9']['wss']) / w_par == pytest.approx(2.75, rel=1e-2)
    # the quasi-steady 1D wall shear stress misses the Womersley phase lead and the
    # systolic peak: the axisymmetric peak is higher (measured 3.0 vs 2.1 Pa)
    assert np.max(ax['wss']) > 1.2 * np.max(cmp.signals['parabolic']['wss'])
    png = plot_profile_comparison(cmp, tmp_path / 'cmp.png', reference=ref)
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
