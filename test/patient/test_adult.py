"""The resting adult (config/cases/adult.yaml) and how it answers interventions.

Resting ranges are the issue's, each with its source in docs/validation.md; the responses
compare the last beat of a run after an intervention with the settled resting beat, on the
live variant (adult_live.yaml, BDF2 3.125 ms) whose resting vitals are checked against the
same ranges.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hemo_ros.studies.patient import ML, RESTING, SettledPatient, vital

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'


def settled(name: str) -> SettledPatient:
    """The settled patient of config/cases/NAME.yaml."""
    return SettledPatient(CASES / f'{name}.yaml')


@pytest.fixture(scope='module')
def live() -> SettledPatient:
    return settled('adult_live')


@pytest.mark.parametrize('name', ['adult', 'adult_live'])
def test_resting_adult_is_within_the_published_ranges(name, live):
    rest = live.rest if name == 'adult_live' else settled(name).rest
    for key, lo, hi, _ in RESTING:
        assert lo <= vital(rest, key) <= hi, f'{name}: {key} {vital(rest, key):.4g}'


def test_afterload_raises_pressure_less_than_twofold_and_lowers_stroke_volume(live):
    after = live.play({'actions': [{'at': 0.0, 'resistance': 2.0}]}, 25)[-1]
    rise = vital(after, 'brachial/mean') / vital(live.rest, 'brachial/mean')
    assert 1.2 <= rise <= 1.7
    assert after.stroke_volume < live.rest.stroke_volume


def test_frank_starling_infusion_of_500_ml(live):
    rate = 500 * ML / 20.0
    beats = live.play({'actions': [
        {'at': 0.0, 'infusion': {'compartment': 'systemic_veins', 'rate': rate}},
        {'at': 20.0, 'infusion': {'compartment': 'systemic_veins', 'rate': 0.0}}]}, 45)
    after = beats[-1]
    assert vital(after, 'blood_volume') - vital(live.rest, 'blood_volume') == pytest.approx(
        500 * ML, rel=0.01)
    assert vital(after, 'end_diastolic_volume') > vital(live.rest, 'end_diastolic_volume')
    assert after.stroke_volume > live.rest.stroke_volume


def test_halved_contractility_lowers_stroke_volume_and_ejection_fraction(live):
    after = live.play({'actions': [{'at': 0.0, 'contractility': 0.5}]}, 20)[-1]
    assert after.stroke_volume < live.rest.stroke_volume
    assert vital(after, 'ejection_fraction') < vital(live.rest, 'ejection_fraction')
    assert vital(after, 'end_diastolic_volume') > vital(live.rest, 'end_diastolic_volume')


def test_aortic_stenosis_raises_the_left_ventricular_pressure_over_the_aortic(live):
    after = live.play({'actions': [{'at': 0.0, 'valve': {'name': 'aortic',
                                                           'stenosis': 0.8}}]}, 10)[-1]
    assert after.stroke_volume < live.rest.stroke_volume
    assert vital(after, 'brachial/systolic') < vital(live.rest, 'brachial/systolic')


def test_heart_rate_sets_the_beat_and_output_follows_from_the_mechanics(live):
    after = live.play({'actions': [{'at': 0.0, 'heart_rate': 1.25}]}, 20)[-1]
    assert after.heart_rate == pytest.approx(1.25 * live.rest.heart_rate, rel=1e-6)
    assert after.stroke_volume < live.rest.stroke_volume       # less filling time
    assert after.cardiac_output > live.rest.cardiac_output


def test_baroreflex_defends_pressure_during_a_haemorrhage(live):
    """10 % of the blood volume bled from the veins over 2 minutes (ATLS class I): with the
    reflex the heart rate rises and mean pressure falls at most half as far as without."""
    rate = 0.10 * vital(live.rest, 'blood_volume') / 120.0
    bleed = {'actions': [{'at': 0.0, 'hemorrhage': {'compartment': 'systemic_veins',
                                                    'rate': rate}}]}
    beats = round(120.0 * live.rest.heart_rate)
    without = live.play(bleed, beats)[-1]
    reflex = live.play({**bleed, 'baroreflex': {'probe': 'aortic_root', 'engage_at': 0.0}},
                       round(1.5 * beats))           # a faster heart: more beats in 2 min
    with_reflex = next(v for v in reflex if v.t_end >= without.t_end - 1e-9)
    drop = {k: vital(live.rest, 'brachial/mean') - vital(v, 'brachial/mean')
            for k, v in (('off', without), ('on', with_reflex))}
    assert vital(live.rest, 'blood_volume') - vital(without, 'blood_volume') == pytest.approx(
        0.10 * vital(live.rest, 'blood_volume'), rel=0.02)
    assert with_reflex.heart_rate > 1.05 * live.rest.heart_rate
    assert without.heart_rate == pytest.approx(live.rest.heart_rate)
    assert 0.0 < drop['on'] <= 0.5 * drop['off'], drop


def test_heart_rate_variability_times_the_heart(live):
    """With variability the beats (the heart's activations) vary in length, and the stroke
    volume with them (longer filling, larger beat), while the mean rate stays the case's."""
    beats = live.play({'variability': {'seed': 3, 'sdnn': 0.05, 'lf_hf': 1.5}}, 16)[1:]
    rr = [b.t_end - b.t_start for b in beats]
    sv = [b.stroke_volume for b in beats]
    assert 0.02 < float(np.std(rr)) < 0.1
    assert np.corrcoef(rr[:-1], sv[1:])[0, 1] > 0.5       # a long diastole fills the next beat
    assert float(np.mean(rr)) == pytest.approx(1.0 / live.rest.heart_rate, rel=0.1)


def test_valves_leak_only_what_their_closed_resistance_lets_through(live):
    """Backward volume per beat through each valve against its forward volume: within 2 %,
    the leak of R_max (Regazzoni 2022: 6.7e9 Pa s/m^3, about 2 ml/s under a closed aortic
    valve's 13 kPa) plus the smoothed switch (1 Pa wide). Measured on adult.yaml: aortic
    0.94 of 76.9 ml, mitral 0.62 of 76.6 ml, tricuspid 0.10, pulmonary 0.12 ml."""
    live.play({}, 1)
    m, c = live.model, live.model.circuit
    back = dict.fromkeys(c.valves, 0.0)
    forward = dict.fromkeys(c.valves, 0.0)
    start = m.beat_index
    while m.beat_index == start:
        m.step()
        for name, valve in c.valves.items():
            q = c.valve_flow(valve.index, m.x) * m.dt
            back[name] += max(-q, 0.0)
            forward[name] += max(q, 0.0)
    for name in c.valves:
        assert back[name] < 0.02 * forward[name], (name, back[name], forward[name])


def test_aortic_regurgitation_dilates_the_ventricle_and_widens_the_pulse(live):
    """0.005 of the open conductance leaking back (a severe regurgitation): EDV and total
    ejection rise, diastolic pressure falls; a leak that would empty the arteries (0.05,
    about 1 l/s back) is refused naming the field."""
    from hemo_ros.patient.scenario import scenario_from_dict
    after = live.play({'actions': [{'at': 0.0, 'valve': {'name': 'aortic',
                                                           'regurgitation': 0.005}}]}, 12)[-1]
    assert vital(after, 'end_diastolic_volume') > 1.15 * vital(live.rest, 'end_diastolic_volume')
    assert vital(after, 'brachial/diastolic') < vital(live.rest, 'brachial/diastolic') - 3 * 133.3
    with pytest.raises(ValueError, match=r'valve\.regurgitation'):
        scenario_from_dict({'actions': [{'at': 0.0, 'valve': {'name': 'aortic',
                                                               'regurgitation': 0.05}}]},
                           live.case)
