"""Cohort designs, physical modifiers, the augmentation index, subject statuses, the table.

No Dask here: the subject task is called directly (test_cohort_dask.py runs cohorts).
"""
import dataclasses
import os
from pathlib import Path
import socket
import subprocess
import sys

import numpy as np
import pytest

from hemo_ros.blocks.waveforms import PeriodicWaveform
from hemo_ros.case import load_case
from hemo_ros.cohort.design import design_from_dict, load_design
from hemo_ros.cohort.indices import pwv
from hemo_ros.cohort.modifiers import (
    diameter,
    ejection_interval,
    ejection_time,
    heart_rate,
    resistance,
    stiffness,
    stroke_volume,
)
from hemo_ros.cohort.run import check_manifest, finished_rows
from hemo_ros.cohort.subject import claim, claim_path, release, run_subject, simulate
from hemo_ros.cohort.table import SubjectTable, table_columns
from hemo_ros.cohort.waveforms import read_waveforms
from hemo_ros.patient.vitals import augmentation_index, inlet_distance

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / 'config' / 'cases'
DEMO = ROOT / 'config' / 'cohorts' / 'demo.yaml'
BASE = load_case(CASES / 'aorta_arm.yaml')


def volume(inlet) -> float:
    """Net inflow per beat [m^3] of an inlet, as the solver interpolates its table."""
    return inlet.scale * PeriodicWaveform(np.array(inlet.t), np.array(inlet.values),
                                          inlet.period).mean * inlet.period


def design(parameters, **extra):
    data = {'base_case': 'aorta_arm.yaml', 'central_probe': 'aortic_root',
            'parameters': parameters, **extra}
    return design_from_dict(data, 'test.yaml', CASES)


# ---- modifiers ------------------------------------------------------------------------
def test_heart_rate_shortens_diastole_and_keeps_ejection_and_volume():
    inlet = BASE.inlets[0]
    new = heart_rate(BASE, 1.2).inlets[0]
    assert new.period == pytest.approx(inlet.period / 1.2, rel=1e-12)
    assert ejection_interval(new) == pytest.approx(ejection_interval(inlet), abs=1e-12)
    assert volume(new) == pytest.approx(volume(inlet), rel=1e-12)


def test_ejection_time_stretches_systole_at_the_same_period_and_volume():
    inlet = BASE.inlets[0]
    start, end = ejection_interval(inlet)
    new = ejection_time(BASE, 1.1).inlets[0]
    assert new.period == inlet.period
    assert ejection_interval(new) == pytest.approx((start, start + 1.1 * (end - start)))
    assert volume(new) == pytest.approx(volume(inlet), rel=1e-12)
    assert volume(stroke_volume(BASE, 1.15).inlets[0]) == pytest.approx(1.15 * volume(inlet))


def test_resistance_scales_the_total_and_keeps_r1():
    for old, new in zip(BASE.outlets, resistance(BASE, 1.25).outlets):
        assert new.R1 == old.R1 and new.C == old.C
        assert new.R1 + new.R2 == pytest.approx(1.25 * (old.R1 + old.R2), rel=1e-12)


def test_stiffness_and_diameter_act_on_the_selected_vessels():
    stiff = stiffness(BASE, 1.6, ['carotid'])
    for old, new in zip(BASE.vessels, stiff.vessels):
        assert new.wall.E == pytest.approx(old.wall.E * (1.6 if old.name == 'carotid' else 1))
    wide = diameter(BASE, 1.08, ['*_aorta'])
    for old, new in zip(BASE.vessels, wide.vessels):
        f = 1.08 if old.name.endswith('_aorta') else 1.0
        assert new.radius_distal == pytest.approx(f * old.radius_distal)
        # h / R kept: the Moens-Korteweg wave speed does not change with the diameter
        assert new.wall.thickness / new.radius_distal == pytest.approx(
            old.wall.thickness / old.radius_distal)


# ---- designs --------------------------------------------------------------------------
def test_demo_design_is_a_27_subject_factorial_with_stiffness():
    d = load_design(DEMO)
    subjects = d.subjects()
    assert len(subjects) == 27 and len({s.id for s in subjects}) == 27
    assert any(p.modifier == 'stiffness' for p in d.parameters)
    assert subjects[0].factors == {'stiffness': 0.6, 'resistance': 0.8, 'hr': 0.85}
    assert load_design(DEMO).fingerprint() == d.fingerprint()      # stable across loads


def test_latin_hypercube_is_seeded_and_stratified():
    spec = {'stiffness': {'modifier': 'stiffness', 'range': [0.6, 1.6]},
            'resistance': {'modifier': 'resistance', 'range': [0.8, 1.25]}}
    a = design(spec, sampling='latin_hypercube', subjects=10, seed=3)
    b = design(spec, sampling='latin_hypercube', subjects=10, seed=3)
    pts = np.array([[s.factors[k] for k in spec] for s in a.subjects()])
    assert pts.tolist() == [[s.factors[k] for k in spec] for s in b.subjects()]
    for j, (lo, hi) in enumerate([(0.6, 1.6), (0.8, 1.25)]):       # one point per stratum
        assert sorted(np.floor((pts[:, j] - lo) / (hi - lo) * 10).astype(int)) == list(range(10))


@pytest.mark.parametrize('parameters, extra, field', [
    ({'x': {'modifier': 'stiffnes', 'levels': [1.0]}}, {}, 'parameters.x.modifier'),
    ({'x': {'modifier': 'stiffness', 'levels': [1.0, -2]}}, {}, 'parameters.x.levels'),
    ({'x': {'modifier': 'stiffness', 'range': [0.5, 2]}}, {}, 'parameters.x'),
    ({'pwv': {'modifier': 'stiffness', 'levels': [1.0]}}, {}, 'parameters.pwv'),
    ({'x': {'modifier': 'heart_rate', 'levels': [1.0], 'vessels': ['radial']}}, {},
     'parameters.x.vessels'),
    ({'x': {'modifier': 'stiffness', 'levels': [1.0], 'vessels': ['nowhere*']}}, {},
     'parameters.x.vessels'),
    ({'x': {'modifier': 'stiffness', 'levels': [1.0]}}, {'central_probe': 'aorta'},
     'central_probe'),
    ({'x': {'modifier': 'stiffness', 'range': [0.5, 2]}}, {'sampling': 'latin_hypercube'},
     'subjects'),
    ({'x': {'modifier': 'stiffness', 'levels': [1.0]}}, {'samplng': 'factorial'}, 'samplng'),
    # issue 26: 10 parameters x 10 levels (MemoryError) and a hypercube of 1e9 subjects
    ({f'x{k}': {'modifier': 'stiffness', 'levels': [0.9 + 0.02 * j for j in range(10)]}
      for k in range(10)}, {}, 'parameters'),
    ({'x': {'modifier': 'stiffness', 'range': [0.5, 2]}},
     {'sampling': 'latin_hypercube', 'subjects': 10**9}, 'subjects'),
])
def test_bad_designs_are_refused_naming_the_field(parameters, extra, field):
    with pytest.raises(ValueError, match='Fix:') as err:
        design(parameters, **extra)
    assert f'test.yaml: {field}' in str(err.value)


def test_a_level_outside_the_plausible_range_is_refused_before_the_run():
    with pytest.raises(ValueError, match=r'parameters.s: factor 0.01 gives an invalid case'):
        design({'s': {'modifier': 'stiffness', 'levels': [1.0, 0.01]}})


# ---- augmentation index ---------------------------------------------------------------
def two_waves(early: float, late: float) -> tuple[np.ndarray, np.ndarray]:
    """A beat of two separate Gaussian pressure waves [Pa]; its minimum at 0.05 s."""
    t = np.arange(0.0, 1.0, 1e-3)
    g = lambda c: np.exp(-0.5 * ((t - c) / 0.03) ** 2)    # noqa: E731
    return t, 1.0e4 + 100.0 * (t - 0.05) ** 2 + early * g(0.2) + late * g(0.4)


def test_augmentation_index_of_a_late_and_an_early_peak():
    # Separate waves (each < 1e-9 of its peak at the other's peak): P1 and P2 are the two
    # peaks, so AIx = 100 (P2 - P1) / PP, positive for a late peak (Murgo type A, here about
    # +25 %), negative for an early one (type C, about -25 %).
    for early, late in ((3.0e3, 4.0e3), (4.0e3, 3.0e3)):
        t, p = two_waves(early, late)
        p1, p2 = p[(t > 0.1) & (t < 0.3)].max(), p[(t > 0.3) & (t < 0.5)].max()
        want = 100.0 * (p2 - p1) / (p.max() - p.min())
        assert abs(want) == pytest.approx(25.0, abs=0.5)
        assert augmentation_index(t, p) == pytest.approx(want, abs=1e-9)
    # A window that ends before the second wave leaves no shoulder to find
    assert augmentation_index(*two_waves(4.0e3, 3.0e3), systole_end=0.3) is None


def test_augmentation_index_at_a_shoulder():
    # Overlapping waves give one peak and a shoulder on its upstroke (dp/dt has a local
    # minimum above 0): a late peak, so 0 < AIx, and P1 lies above the first wave's height.
    t = np.arange(0.0, 1.0, 1e-3)
    p = 1.0e4 + 100.0 * (t - 0.05) ** 2 + 3.0e3 * np.exp(-0.5 * ((t - 0.2) / 0.04) ** 2) \
        + 4.0e3 * np.exp(-0.5 * ((t - 0.32) / 0.04) ** 2)
    pp = p.max() - p.min()
    aix = augmentation_index(t, p)
    assert aix is not None and 0.0 < aix < 100.0 * (p.max() - 1.3e4) / pp


def test_pwv_between_branches_uses_the_extra_path_from_the_inlet():
    # carotid and femoral both fed from the aortic root: the femoral wave travels
    # d(root, femoral) - d(root, carotid) further, whatever the path between the two sites
    case = dataclasses.replace(BASE, pwv_probes=('carotid', 'femoral'))
    lengths = {v.name: v.length for v in case.vessels}
    d_carotid = lengths['ascending_aorta'] + lengths['brachiocephalic'] + 0.5 * lengths['carotid']
    d_femoral = sum(lengths[n] for n in ('ascending_aorta', 'thoracic_aorta', 'abdominal_aorta',
                                         'iliac_R'))
    assert inlet_distance(case, 'carotid') == pytest.approx(d_carotid, rel=1e-12)
    assert inlet_distance(case, 'femoral') == pytest.approx(d_femoral, rel=1e-12)
    t = np.arange(0.0, 1.0, 1e-3)

    def wave(foot):          # linear upstroke from 10 kPa at the foot, falling after 0.5 s
        return 1.0e4 + np.clip(2.0e5 * (t - foot), 0.0, 4.0e3) * (t < 0.5) \
            + 4.0e3 * np.clip(1.0 - (t - 0.5) / 0.3, 0.0, 1.0) * (t >= 0.5)

    p = {'carotid': wave(0.1205), 'femoral': wave(0.1605)}          # 40 ms later
    assert pwv(case, t, 1.0, p) == pytest.approx((d_femoral - d_carotid) / 0.04, rel=1e-6)


# ---- subjects -------------------------------------------------------------------------
def test_subject_row_and_waveform_file(tmp_path):
    d = design({'s': {'modifier': 'stiffness', 'levels': [1.0]}})
    s = d.subjects()[0]
    row = run_subject(d, s, str(tmp_path))
    assert row['status'] == 'ok' and row['subject'] == 'S0000' and row['s'] == 1.0
    t, waves = read_waveforms(tmp_path / 'waveforms' / 'S0000.h5')
    assert set(waves) == {p.name for p in BASE.probes}
    assert waves['radial']['p'].max() == pytest.approx(row['radial/systolic'], rel=1e-12)
    assert row['cardiac_output'] == pytest.approx(row['stroke_volume'] * row['heart_rate'])
    assert 2.0 < row['pwv'] < 10.0 and np.isfinite(row['augmentation_index'])
    assert t[0] == 0.0 and t[-1] < 1.0


@pytest.mark.parametrize('solver, status, reason', [
    ({'max_newton': 1, 'newton_tol': 1e-12}, 'diverged', 'Newton did not converge'),
    ({'cycles': 2, 'periodic_tol': 1e-9}, 'not_periodic', 'not periodic after 2 beats'),
])
def test_failed_subjects_get_a_status_and_a_reason(solver, status, reason):
    d = design({'s': {'modifier': 'stiffness', 'levels': [1.0]}}, solver=solver)
    row, _ = simulate(d, d.subjects()[0])
    assert row['status'] == status and reason in row['reason']
    assert 'pwv' not in row


def test_an_invalid_combination_is_a_status_not_an_error():
    d = design({'hr': {'modifier': 'heart_rate', 'levels': [1.8]},
                'lvet': {'modifier': 'ejection_time', 'levels': [1.3]}})
    row, _ = simulate(d, d.subjects()[0])
    assert row['status'] == 'invalid' and 'diastole' in row['reason']


def test_a_claimed_or_finished_subject_is_not_computed_again(tmp_path):
    d = design({'s': {'modifier': 'stiffness', 'levels': [1.0]}})
    s = d.subjects()[0]
    path = tmp_path / 'waveforms' / f'{s.id}.h5'
    path.parent.mkdir()
    claim_path(path).write_text(f'{socket.gethostname()}:{os.getpid()}')   # a live owner
    assert not claim(path)
    claim_path(path).write_text(f'{socket.gethostname()}:{dead_pid()}')    # a killed one
    assert claim(path)
    release(path)
    first = run_subject(d, s, str(tmp_path))
    again = run_subject(d, s, str(tmp_path))          # the file exists: read back
    assert again['compute_seconds'] == 0.0 and again['radial/mean'] == first['radial/mean']
    assert len((tmp_path / 'computed.log').read_text().splitlines()) == 1
    assert not claim_path(path).exists()


def dead_pid() -> int:
    """The pid of a process that has exited."""
    p = subprocess.Popen([sys.executable, '-c', 'pass'])
    p.wait()
    return p.pid


# ---- table and resume -----------------------------------------------------------------
def test_resume_takes_rows_from_the_table_and_from_finished_files(tmp_path):
    d = design({'s': {'modifier': 'stroke_volume', 'levels': [0.9, 1.0, 1.1]}})
    check_manifest(tmp_path, d)
    table = SubjectTable(tmp_path / 'subjects.csv', table_columns(d))
    table.start([])
    first = run_subject(d, d.subjects()[0], str(tmp_path))
    table.append(first)
    run_subject(d, d.subjects()[1], str(tmp_path))     # file written, row never appended
    with table.path.open('a') as f:
        f.write('S0002,ok,,9,1.1,12')                   # a row cut off by a kill
    done = finished_rows(d, tmp_path, table)
    assert sorted(done) == ['S0000', 'S0001']
    assert done['S0000'] == table.cells(first)
    other = dataclasses.replace(d, parameters=d.parameters[:0])
    with pytest.raises(ValueError, match='another design'):
        check_manifest(tmp_path, other)


# ---- command line ---------------------------------------------------------------------
def test_cohort_command_refuses_bad_input_before_running(tmp_path, capsys):
    from hemo_ros.cli import main
    bad = tmp_path / 'bad.yaml'
    bad.write_text(DEMO.read_text().replace('modifier: stiffness', 'modifier: stifness')
                   .replace('../cases/', f'{CASES}/'))
    assert main(['cohort', str(bad), '--out', str(tmp_path / 'out')]) == 1
    assert "parameters.stiffness.modifier: unknown modifier 'stifness'" in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()
    assert main(['cohort', str(DEMO), '--out', str(tmp_path / 'o2'), '--workers', '2',
                 '--scheduler', 'tcp://127.0.0.1:1']) == 1
    assert '--workers applies to the local cluster' in capsys.readouterr().err


def test_heart_modifiers_act_on_the_heart_of_the_adult():
    """heart_rate retimes the heart (period / f, activations x sqrt(1 / f)); contractility
    scales E_act; stroke_volume, which scales a prescribed inflow, is refused."""
    from pathlib import Path

    from hemo_ros.case import load_case
    from hemo_ros.cohort.modifiers import MODIFIERS, subject_case
    adult = load_case(Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'adult.yaml')
    faster = subject_case(adult, {'hr': ('heart_rate', 1.25, ('*',))})
    lv0 = next(c for c in adult.circulation.chambers if c.name == 'LV')
    lv1 = next(c for c in faster.circulation.chambers if c.name == 'LV')
    assert faster.circulation.period == pytest.approx(adult.circulation.period / 1.25)
    assert lv1.activation.tau1 == pytest.approx(lv0.activation.tau1 / 1.25 ** 0.5)
    weaker = subject_case(adult, {'c': ('contractility', 0.8, ('*',))})
    assert next(c for c in weaker.circulation.chambers if c.name == 'LV').E_act == \
        pytest.approx(0.8 * lv0.E_act)
    with pytest.raises(ValueError, match='has a heart'):
        MODIFIERS['stroke_volume'](adult, 1.1)


def test_a_cohort_of_the_adult_with_a_heart_gives_every_index():
    """With a heart there is no inflow table: the ejection and the stroke volume come from
    the flow at the central probe (the aortic root), and a higher afterload ejects less."""
    from pathlib import Path

    from hemo_ros.cohort.design import design_from_dict
    from hemo_ros.cohort.subject import simulate
    cases = Path(__file__).resolve().parents[2] / 'config' / 'cases'
    design = design_from_dict({'base_case': 'adult_live.yaml', 'central_probe': 'aortic_root',
                               'parameters': {'r': {'modifier': 'resistance',
                                                    'levels': [0.8, 1.25]}}},
                              'heart.yaml', cases)
    rows = [simulate(design, s)[0] for s in design.subjects()]
    assert [r['status'] for r in rows] == ['ok', 'ok'], rows
    low, high = rows
    assert 60e-6 < high['stroke_volume'] < low['stroke_volume'] < 100e-6   # [m^3]
    assert high['aortic_root/mean'] > low['aortic_root/mean']
    for r in rows:
        assert np.isfinite(r['augmentation_index']) and 3.0 < r['pwv'] < 15.0
        assert r['cardiac_output'] == pytest.approx(r['stroke_volume'] * r['heart_rate'])
