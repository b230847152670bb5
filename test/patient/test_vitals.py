"""Per-beat vitals against analytic waveforms, path lengths on a network, case checks."""
from pathlib import Path
import re

import numpy as np
import pytest

from hemo_ros.case import case_from_dict, load_case
from hemo_ros.case.dump import case_to_dict
from hemo_ros.patient.vitals import (
    BeatTracker,
    beat_vitals,
    path_length,
    pwv_pair,
    vitals_columns,
    wave_foot,
)

DEFAULT = Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'default.yaml'
T = 0.8          # [s]
DT = 1e-3


def ramp_wave(t: np.ndarray, foot: float, p0: float = 1.0e4, slope: float = 2.0e5) -> np.ndarray:
    """Flat at p0 until ``foot`` [s], then a linear upstroke to a plateau 4 kPa higher."""
    return p0 + np.clip(slope * (t - foot), 0.0, 4.0e3)


def test_vitals_of_a_sine_beat_are_its_extremes_mean_and_integral():
    t = np.arange(0.0, T, DT) + 3.2              # a beat that starts at 3.2 s
    p = 1.2e4 + 2.0e3 * np.sin(2 * np.pi * t / T)
    q = 8.0e-5 * (1 + np.sin(2 * np.pi * t / T))
    v = beat_vitals(4, t, t[0] + T, {'a': p}, q)
    assert v.heart_rate == pytest.approx(1 / T, rel=1e-12)
    assert v.systolic['a'] == pytest.approx(1.4e4, rel=1e-5)
    assert v.diastolic['a'] == pytest.approx(1.0e4, rel=1e-5)
    # the held-sample mean of a whole sine period is exact
    assert v.mean['a'] == pytest.approx(1.2e4, rel=1e-12)
    assert v.stroke_volume == pytest.approx(8.0e-5 * T, rel=1e-12)
    assert v.cardiac_output == pytest.approx(8.0e-5, rel=1e-12)
    assert v.row(['a'])[:3] == [4.0, t[0], t[0] + T]


def test_foot_by_intersecting_tangents_and_pwv():
    t = np.arange(0.0, T, DT)
    assert wave_foot(t, ramp_wave(t, 0.1005)) == pytest.approx(0.1005, abs=1e-9)
    near, far = ramp_wave(t, 0.1005), ramp_wave(t, 0.1255)    # 25 ms later
    v = beat_vitals(0, t, T, {'n': near, 'f': far}, np.zeros_like(t), ('n', 'f', 0.2))
    assert v.pwv == pytest.approx(0.2 / 0.025, rel=1e-6)
    assert wave_foot(t, np.linspace(2.0, 1.0, t.size)) is None     # no upstroke


def test_tracker_gives_one_beat_at_each_boundary():
    tracker = BeatTracker(['a'])
    out = []
    for k in range(3 * 800):
        t = k * DT
        if k and k % 800 == 0:
            out.append(tracker.end_beat(t))
        tracker.add(t, [1e4 + 1e3 * np.cos(2 * np.pi * t / T)], 1e-4)
    assert [v.beat for v in out] == [0, 1]
    assert [v.t_start for v in out] == pytest.approx([0.0, 0.8])
    assert out[1].stroke_volume == pytest.approx(1e-4 * T, rel=1e-9)
    assert out[1].systolic['a'] == pytest.approx(1.1e4)


def test_columns_name_each_probe_quantity():
    assert vitals_columns(['x']) == ['beat', 't_start', 't_end', 'heart_rate', 'stroke_volume',
                                     'cardiac_output', 'x/systolic', 'x/diastolic', 'x/mean']


def test_path_length_runs_along_the_network():
    case = load_case(DEFAULT)     # parent 8.6 cm, d1 8.5 cm
    assert path_length(case, 'aorta_mid', 'iliac_mid') == pytest.approx(0.043 + 0.0425)
    assert path_length(case, 'aorta_mid', 'junction') == pytest.approx(0.043)
    data = case_to_dict(case)
    data['probes'].append({'name': 'right_iliac', 'vessel': 'd2', 'at': 1.0})
    data['pwv_probes'] = ['iliac_mid', 'right_iliac']             # d1 -> junction -> d2
    pair = pwv_pair(case_from_dict(data))
    # the extra way from the inlet: 8.5 cm to d2's end less 4.25 cm to d1's midpoint
    assert pair == ('iliac_mid', 'right_iliac', pytest.approx(0.085 - 0.0425))


@pytest.mark.parametrize('value, problem', [(['aorta_mid'], 'two different probe names'),
                                            (['aorta_mid', 'nowhere'], "unknown probe 'nowhere'")])
def test_bad_pwv_probes_are_refused_naming_the_field(value, problem):
    data = case_to_dict(load_case(DEFAULT))
    data['pwv_probes'] = value
    with pytest.raises(ValueError, match='pwv_probes') as err:
        case_from_dict(data)
    assert problem in str(err.value)


def test_reversed_pwv_probes_are_refused_not_dropped():
    """Issue 26: [iliac_mid, aorta_mid] gave no PWV, silently."""
    data = case_to_dict(load_case(DEFAULT))
    data['pwv_probes'] = ['iliac_mid', 'aorta_mid']
    with pytest.raises(ValueError, match='pwv_probes') as err:
        pwv_pair(case_from_dict(data))
    assert 'not farther from the inlet' in str(err.value)
    assert 'Fix: list the probe nearer the heart first: [aorta_mid, iliac_mid]' in str(err.value)


# ---- on the solver: offline runs, beat clock, rewinds ------------------------------------

def _held_mean(t: np.ndarray, y: np.ndarray, period: float) -> float:
    """Time average of samples held to the next one over [0, period] (independent of vitals)."""
    return float(np.sum(np.diff(np.append(t, period)) * y) / period)


def _check_row_is_the_beat(row: dict, cols: list, data: np.ndarray, period: float) -> None:
    """A vitals CSV row against the probe CSV of the same beat (t from the beat start)."""
    t = data[:, 0]
    assert row['t_end'] - row['t_start'] == pytest.approx(period, rel=1e-9)
    assert row['heart_rate'] == pytest.approx(1 / period, rel=1e-9)
    inflow = data[:, cols.index('inflow/q')]
    assert row['stroke_volume'] == pytest.approx(_held_mean(t, inflow, period) * period,
                                                 rel=1e-8)
    assert row['cardiac_output'] == pytest.approx(row['stroke_volume'] / period, rel=1e-9)
    for name in ('aorta_mid', 'junction', 'iliac_mid', 'inflow'):
        p = data[:, cols.index(f'{name}/p')]
        # both files print 10 significant digits: max/min exact, the mean to round-off
        assert row[f'{name}/systolic'] == pytest.approx(p.max(), rel=1e-12)
        assert row[f'{name}/diastolic'] == pytest.approx(p.min(), rel=1e-12)
        assert row[f'{name}/mean'] == pytest.approx(_held_mean(t, p, period), rel=1e-9)


def test_cli_vitals_rows_are_the_beats_of_the_probe_csv(tmp_path, capsys):
    """`run --vitals`: one row per beat, each the max/min/mean of that beat's waveform.

    The beats of one run to periodicity are checked against the last-beat CSVs of runs of
    exactly 1 and 2 beats (the same deterministic steps) and its own last-beat CSV.
    """
    from hemo_ros.cli import main, read_cycle_csv
    probe = ['--probe', 'inflow=parent@0.0']       # the inlet node: its q is the inflow
    vit = tmp_path / 'vitals.csv'
    assert main(['run', str(DEFAULT), *probe, '--out', str(tmp_path / 'last.csv'),
                 '--vitals', str(vit)]) == 0
    err = capsys.readouterr().err
    cycles = int(re.search(r'periodic after (\d+) beats', err).group(1))
    assert f'wrote {vit} ({cycles} beats)' in err and 'PWV' in err
    cols, rows = read_cycle_csv(vit)
    probes = ['aorta_mid', 'junction', 'iliac_mid', 'inflow']
    assert cols == vitals_columns(probes)
    assert rows.shape == (cycles, len(cols))
    np.testing.assert_array_equal(rows[:, 0], np.arange(cycles))
    period = 1.1                                   # the default case's inflow period [s]
    np.testing.assert_allclose(rows[:, 1], period * np.arange(cycles), atol=1e-9)
    for k, csv in ((0, 'b1.csv'), (1, 'b2.csv'), (cycles - 1, 'last.csv')):
        if csv != 'last.csv':
            assert main(['run', str(DEFAULT), *probe, '--cycles', str(k + 1),
                         '--out', str(tmp_path / csv)]) == 0
        pcols, data = read_cycle_csv(tmp_path / csv)
        _check_row_is_the_beat(dict(zip(cols, rows[k])), pcols, data, period)
    # the start-up transient the node now skips: beat 0 peaks higher than the settled beat
    # (measured 147 vs 129 mmHg at aorta_mid)
    assert rows[0, cols.index('aorta_mid/systolic')] > 1.1 * rows[-1, cols.index(
        'aorta_mid/systolic')]


def _run_monitor(sim, case, steps, diverge_at=()):
    """Step ``sim`` with a BeatMonitor as hemo_node does: vitals taken every 30 steps (a
    publish), a divergence at a step in ``diverge_at`` rewinds to the last publish."""
    from hemo_ros.patient.vitals import BeatMonitor
    monitor, out, k = BeatMonitor(sim, case), [], 0
    pending, saved = set(diverge_at), (sim.save_state(), 0)
    while k < steps:
        if k in pending:
            pending.discard(k)
            sim.restore_state(saved[0])
            monitor.after_restore()
            k = saved[1]
            continue
        sim.step()
        monitor.after_step()
        k += 1
        if k % 30 == 0:
            out += monitor.pop()
            saved = (sim.save_state(), k)
    return out


def _assert_same_beats(a, b, rel):
    assert [(v.beat, v.t_start, v.t_end) for v in a] == [(v.beat, v.t_start, v.t_end) for v in b]
    for va, vb in zip(a, b):
        for name in va.systolic:
            assert (va.systolic[name], va.diastolic[name], va.mean[name]) == pytest.approx(
                (vb.systolic[name], vb.diastolic[name], vb.mean[name]), rel=rel)
        assert va.stroke_volume == pytest.approx(vb.stroke_volume, rel=rel)


def test_monitor_follows_the_beat_clock_and_survives_a_rewind():
    """Beats end where the model's clock puts them (a heart-rate change shortens them), and
    rewinds (as after a diverged step) across a beat end or within a beat change no vitals."""
    from hemo_ros.patient.model import build_model
    case = load_case(DEFAULT)
    runs = []
    for diverge_at in ((), (230, 400)):           # beat 0 ends at step 220, beat 1 at 396
        sim = build_model(case)
        sim.set_heart_rate_scale(1.25)             # from the next beat: T = 1.1 / 1.25 s
        runs.append(_run_monitor(sim, case, 600, diverge_at))
    plain, rewound = runs
    assert [v.beat for v in plain] == [0, 1, 2]
    assert [v.t_end - v.t_start for v in plain] == pytest.approx([1.1, 0.88, 0.88], rel=1e-9)
    assert plain[1].heart_rate == pytest.approx(1.25 / 1.1, rel=1e-9)
    # a restored model steps again to within Newton's tolerance (the modified-Newton tangent
    # it reuses differs): the beats agree to 1e-6 (measured: 1e-9)
    _assert_same_beats(rewound, plain, rel=1e-6)


def test_foot_to_foot_pwv_is_the_wave_speed_away_from_reflections():
    """Validation: on a long uniform vessel, between probes whose feet no outlet reflection
    reaches (1 m common carotid, probes at 0.1 and 0.4 m: the echo from the outlet comes
    ~0.2 s later), the foot-to-foot PWV of the model's periodic beat is the local wave speed
    c = sqrt(A/rho dp/dA) of its tube law at the foot.

    The wall is the Boileau et al. (2015) carotid's: E = 700 kPa, h = 0.3 mm, R = 3 mm at
    p_ref = 10.9 kPa, nu = 0.5, so p = p_ref + K (sqrt(A/A_ref) - 1) with K = E h / (R (1 -
    nu^2)) and c^2 = K sqrt(A/A_ref) / (2 rho). Measured: 6.74 m/s against c = 6.72 m/s at the
    near probe's foot; 3 % allows for what moves the front besides c (it rides on the
    diastolic flow, u = 0.13 m/s, and slows where the pressure falls along the vessel). The
    shipped short cases read 20 % high instead (reflections near the outlets, docs/node.md).
    """
    import dataclasses

    from hemo_ros.case import Probe
    from hemo_ros.patient.model import build_model
    from hemo_ros.patient.runner import run_periodic
    from hemo_ros.patient.vitals import BeatMonitor
    case = load_case(DEFAULT.with_name('common_carotid.yaml'))
    vessel = dataclasses.replace(case.vessels[0], length=1.0, elements=80)
    case = dataclasses.replace(case, vessels=(vessel,), probes=(
        Probe('near', 'cca', 0.1), Probe('far', 'cca', 0.4)), pwv_probes=('near', 'far'))
    sim = build_model(case)
    monitor = BeatMonitor(sim, case)
    result = run_periodic(sim, observer=monitor)
    beat = monitor.pop()[-1]
    assert result.converged and beat.pwv is not None
    rec = result.last
    t, p, area = rec.t, rec.values[:, 0, 0], rec.values[:, 0, 2]
    foot = int(np.argmin(p[:int(np.argmax(np.gradient(p, t))) + 1]))
    stiffness = 7.0e5 * 3.0e-4 / (3.0e-3 * 0.75)
    c = np.sqrt(stiffness * np.sqrt(area[foot] / (np.pi * 3.0e-3 ** 2)) / (2 * 1060.0))
    print(f"PWV {beat.pwv:.3f} m/s, c {c:.3f} m/s")
    assert beat.pwv == pytest.approx(c, rel=0.03)
