"""Plausibility bands: an implausible state is reported, not passed on as normal numbers."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hemo_ros.cli import main
from hemo_ros.patient.plausibility import PRESSURE, PWV, beat_problems, record_problems
from hemo_ros.patient.vitals import BeatVitals
from hemo_ros.units import MMHG

DEFAULT = Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'default.yaml'


def _beat(**kw) -> BeatVitals:
    base = dict(beat=3, t_start=0.0, t_end=1.1, heart_rate=1.0, stroke_volume=70e-6,
                cardiac_output=7e-5, systolic={'a': 120 * MMHG}, diastolic={'a': 80 * MMHG},
                mean={'a': 95 * MMHG}, pwv=8.0)
    return BeatVitals(**{**base, **kw})


def test_a_resting_beat_is_plausible_and_each_band_is_checked():
    assert beat_problems(_beat()) == []
    assert beat_problems(_beat(stroke_volume=-1e-6)) == [
        'beat 3: mean inflow per beat (stroke volume) -1 ml below the plausible minimum 0 ml']
    assert beat_problems(_beat(pwv=55.0)) == [
        'beat 3: pulse wave velocity 55 m/s outside the plausible 1..30 m/s']
    # 3218 mmHg (stroke_volume 10 at heart_rate 4 in issue 26) and its diastolic: one message
    high = beat_problems(_beat(systolic={'a': 3218 * MMHG}))
    assert high == ["beat 3, probe 'a': arterial pressure 3218 mmHg outside the plausible "
                    '-10..350 mmHg']
    assert PRESSURE.problem('x', 349 * MMHG) == '' and PWV.problem('x', 1.0) == ''


def test_samples_outside_the_band_or_nan_are_named_by_probe():
    t = np.linspace(0.0, 1.0, 50)
    ok = 100 * MMHG + 20 * MMHG * np.sin(2 * math.pi * t)
    values = np.stack([np.stack([ok, ok, ok], axis=1)] * 3, axis=1)     # (nt, 3 probes, 3)
    values[:, 1, 0] -= 150 * MMHG
    values[7, 2, 0] = np.nan
    problems = record_problems(values, ('fine', 'low', 'broken'))
    assert len(problems) == 2
    assert problems[0].startswith("probe 'low': arterial pressure -69.9")
    assert problems[1].startswith("probe 'broken': arterial pressure nan mmHg")


def test_a_haemorrhage_larger_than_the_inflow_exits_implausible(tmp_path, capsys):
    """Issue 26: a bleed larger than the inflow gave negative pressures with exit status 0."""
    scenario = tmp_path / 'bleed.yaml'
    scenario.write_text('actions:\n  - {at: 1.0, hemorrhage: {vessel: parent, rate: 1.2e-5}}\n')
    out, vitals = tmp_path / 'bleed.csv', tmp_path / 'vitals.csv'
    code = main(['run', str(DEFAULT), '--scenario', str(scenario), '--duration', '12',
                 '--out', str(out), '--vitals', str(vitals)])
    err = capsys.readouterr().err
    assert code == 4, err
    assert 'IMPLAUSIBLE' in err and "probe 'aorta_mid': arterial pressure -7" in err
    assert out.exists() and vitals.exists()        # written, and said to be implausible


def test_a_resting_run_is_not_flagged(tmp_path, capsys):
    assert main(['run', str(DEFAULT), '--cycles', '2', '--out', str(tmp_path / 'r.csv')]) == 0
    assert 'IMPLAUSIBLE' not in capsys.readouterr().err
