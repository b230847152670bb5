"""Beat-to-beat variability (McSharry-type RR series) and the simplified Ursino baroreflex."""
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import load_case
from hemo_ros.patient.baroreflex import DELAYS, TAU_R, Baroreflex
from hemo_ros.patient.model import build_model
from hemo_ros.patient.scenario import scenario_from_dict
from hemo_ros.patient.scenario_player import beat_averages, run_scenario
from hemo_ros.patient.variability import BeatVariability, lf_hf_ratio
from hemo_ros.units import MMHG

DEFAULT = Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'default.yaml'


@pytest.mark.parametrize('seed', [1, 2, 3, 4])
@pytest.mark.parametrize('lf_hf', [0.5, 1.5, 4.0])
def test_rr_series_has_the_requested_sdnn_and_lf_hf(seed, lf_hf):
    """1860 beats at T = 1.1 s (the generator's whole 2048 s period).

    Measured over these 12 cases: SDNN 0.0495-0.0499 s for 0.05 (-1 %: the beats sample the
    tachogram unevenly); LF/HF 0.88-1.15 x the request. The spread is the Welch estimate's
    (256 s segments: ~8 per run) and the seed's phases, the same at every ratio.
    """
    rr = BeatVariability(0.05, lf_hf, 1.1, seed).rr_series(1860)
    assert rr.mean() == pytest.approx(1.1, rel=0.01)
    assert rr.std() == pytest.approx(0.05, rel=0.03)
    assert lf_hf_ratio(rr) == pytest.approx(lf_hf, rel=0.25)


def _variable_run(seed):
    case = load_case(DEFAULT)
    scenario = scenario_from_dict({'variability': {'seed': seed, 'sdnn': 0.06, 'lf_hf': 1.0,
                                                   'stroke_volume_amplitude': 0.1}}, case)
    run = run_scenario(build_model(case), scenario, 15.0)
    return run, beat_averages(run)


def test_same_seed_same_run_other_seed_other_run():
    (a, (_, Ta, ma)), (b, (_, Tb, mb)), (c, (_, Tc, _)) = (_variable_run(s) for s in (5, 5, 6))
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(Ta, Tb)
    assert Ta.size != Tc.size or not np.array_equal(Ta, Tc)
    assert np.ptp(Ta[1:]) > 0.02                # beats differ (steps of 5 ms)
    # stroke volume: inflow per beat varies with breathing (+-10 %)
    volume = ma[1:, 0, 1] * Ta[1:]
    assert np.ptp(volume) / volume.mean() > 0.05


def test_baroreflex_time_constant_and_direction():
    """A 20 mmHg pressure drop: heart period and resistance move with Ursino's lags and
    delays (Ursino 1998 Table 2: the resistance 2 s late, then a 6 s lag)."""
    set_point = 12.0e3
    reflex = Baroreflex(set_point)
    assert reflex.heart_period_factor == 1.0 and reflex.resistance_factor == 1.0
    dt, t, R, T = 0.01, [0.0], [1.0], [1.0]
    for k in range(12000):                      # 120 s: 20 time constants
        reflex.update(set_point - 20.0 * MMHG, dt)
        t.append((k + 1) * dt)
        R.append(reflex.resistance_factor)
        T.append(reflex.heart_period_factor)
    t, R, T = map(np.array, (t, R, T))
    assert R[-1] > 1.05 and T[-1] < 0.9          # vasoconstriction, tachycardia
    # the resistance: nothing for its delay, then a first-order lag: 1 - 1/e of its change
    # TAU_R = 6 s after that
    frac = (R - 1.0) / (R[-1] - 1.0)
    assert np.all(frac[t < DELAYS[2] - dt] == 0.0)
    assert np.interp(1 - np.exp(-1), frac, t) == pytest.approx(DELAYS[2] + TAU_R, rel=1e-3)
    # heart period: vagal (0.2 s late, 1.5 s lag) then sympathetic (2 s late, 2 s lag)
    frac_T = (T - 1.0) / (T[-1] - 1.0)
    assert 1.7 < np.interp(1 - np.exp(-1), frac_T, t) < 4.0


def test_haemorrhage_raises_the_heart_rate_through_the_baroreflex():
    """2 ml/s drawn from the aorta from t = 12 s: with the reflex the heart rate rises."""
    case = load_case(DEFAULT)
    actions = [{'at': 12.0, 'hemorrhage': {'vessel': 'parent', 'rate': 2.0e-6}}]
    out = {}
    for reflex in (False, True):
        doc = {'actions': actions}
        if reflex:
            doc['baroreflex'] = {'probe': 'aorta_mid', 'engage_at': 9.0}
        run = run_scenario(build_model(case), scenario_from_dict(doc, case), 30.0)
        starts, periods, means = beat_averages(run)
        before = (starts > 9.0) & (starts < 12.0)
        out[reflex] = (1.0 / periods[before].mean(), 1.0 / periods[-3:].mean(),
                       means[before, 0, 0].mean(), means[-1, 0, 0])
    hr0, hr1, p0, p1 = out[True]
    assert hr1 > 1.05 * hr0                      # measured +13 %
    assert out[False][1] == pytest.approx(out[False][0])     # no reflex: rate unchanged
    drop = {r: 1.0 - v[3] / v[2] for r, v in out.items()}
    assert drop[True] < 0.8 * drop[False]        # the reflex defends it: measured 6 % vs 25 %
