"""`hemo-sim` end to end: run, plot, import, and refusal of bad input."""
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import load_case
from hemo_ros.cli import main, read_cycle_csv

from cases1d import reference_file

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'


def test_run_writes_last_cycle_csv_and_plot(tmp_path, capsys):
    out = tmp_path / 'cca.csv'
    code = main(['run', str(CASES / 'common_carotid.yaml'), '--cycles', '2', '--dt', '5e-3',
                 '--probe', 'q3=cca@0.75', '--out', str(out)])
    assert code == 0
    cols, data = read_cycle_csv(out)
    assert cols[0] == 't'
    assert {'mid/p', 'mid/q', 'mid/A', 'q3/p', 'q3/q', 'q3/A'} <= set(cols)
    assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(1.1 - 5e-3)
    p = data[:, cols.index('mid/p')]
    assert 8e3 < p.min() < p.max() < 25e3                     # Pa, physiological
    assert 'cycle 2 of' in capsys.readouterr().err
    png = tmp_path / 'cca.png'
    assert main(['plot', str(out), '-o', str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_malformed_case_is_refused_before_running(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    text = (CASES / 'common_carotid.yaml').read_text().replace('radius: 3.0e-3', 'radius: 3.0')
    bad.write_text(text)
    (tmp_path / 'data').symlink_to(CASES / 'data')
    out = tmp_path / 'never.csv'
    assert main(['run', str(bad), '--out', str(out)]) == 1
    err = capsys.readouterr().err
    assert 'radius' in err and 'vessels[0]' in err
    assert not out.exists()


def test_bad_probe_is_refused(tmp_path, capsys):
    assert main(['run', str(CASES / 'common_carotid.yaml'), '--probe', 'x=aorta@0.5',
                 '--out', str(tmp_path / 'x.csv')]) == 1
    assert "no vessel 'aorta'" in capsys.readouterr().err


def test_import_openbf_cli_round_trip(tmp_path):
    src = reference_file('boileau2015_cca/openBF_cca.yaml')
    out = tmp_path / 'cca.yaml'
    assert main(['import-openbf', str(src), '--inlet',
                 str(src.with_name('openBF_cca_inlet.dat')), '-o', str(out)]) == 0
    case = load_case(out)
    assert case.vessels[0].length == pytest.approx(0.126)
    assert case.outlets[0].R1 == pytest.approx(2.4875e8)
    assert np.isclose(case.inlets[0].period, 1.1, rtol=1e-3)


def test_axisymmetric_run_writes_wall_shear_stress_and_profiles(tmp_path):
    out = tmp_path / 'axi.csv'
    assert main(['run', str(CASES / 'common_carotid.yaml'), '--model', 'axisymmetric',
                 '--cycles', '1', '--dt', '4e-3', '--n-r', '4', '--out', str(out)]) == 0
    cols, data = read_cycle_csv(out)
    assert 'mid/wss' in cols and 'mid/p' in cols
    wss = data[:, cols.index('mid/wss')]
    assert 0.1 < wss.max() < 20.0                       # Pa: the carotid WSS range
    png = tmp_path / 'axi.png'
    assert main(['profiles-plot', str(out) + '.profiles.npz', '-o', str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_wall_stress_columns_follow_laplace_law(tmp_path):
    out = tmp_path / 'cca.csv'
    assert main(['run', str(CASES / 'common_carotid.yaml'), '--cycles', '1', '--dt', '5e-3',
                 '--wall-stress', '--out', str(out)]) == 0
    cols, data = read_cycle_csv(out)
    p, A = data[:, cols.index('mid/p')], data[:, cols.index('mid/A')]
    stt = data[:, cols.index('mid/sigma_tt')]
    R = np.sqrt(A / np.pi)
    h = 3e-4 * 3e-3 / R                      # incompressible wall thins as it stretches
    np.testing.assert_allclose(stt, p * R / h, rtol=1e-9)
    assert np.all(data[:, cols.index("mid/sigma_rr")] < 0)     # compressive: -p/2


def test_run_network_with_an_axisymmetric_vessel(tmp_path):
    """`model: axisymmetric` on one vessel of a network runs the coupled model."""
    text = (CASES / 'aortic_bifurcation.yaml').read_text()
    text = text.replace('  - name: parent\n', '  - name: parent\n    model: axisymmetric\n'
                        '    radial_elements: 4\n', 1)
    case = tmp_path / 'ibif_axi.yaml'
    case.write_text(text)
    (tmp_path / 'data').symlink_to(CASES / 'data')
    assert load_case(case).vessels[0].model == 'axisymmetric'
    out = tmp_path / 'ibif.csv'
    assert main(['run', str(case), '--cycles', '1', '--dt', '5e-3', '--out', str(out)]) == 0
    cols, data = read_cycle_csv(out)
    p = data[:, cols.index('aorta_mid/p')]
    assert 8e3 < p.min() < p.max() < 25e3


def test_beat_cap_before_periodicity_writes_the_last_beat_says_where_and_exits_3(tmp_path,
                                                                                 capsys):
    """A computed run is never thrown away: at the case's cap (2 beats) the last beat is
    written as a plain CSV, stderr names the probe and quantity still changing, status 3."""
    text = (CASES / 'common_carotid.yaml').read_text().replace('cycles: 20', 'cycles: 2')
    case = tmp_path / 'short.yaml'
    case.write_text(text)
    (tmp_path / 'data').symlink_to(CASES / 'data')
    out = tmp_path / 'short.csv'
    assert main(['run', str(case), '--dt', '5e-3', '--out', str(out)]) == 3
    err = capsys.readouterr().err
    assert "NOT periodic: stopped at the case's cap of 2 beats" in err
    assert "still changing: probe '" in err and 'changed by' in err
    assert f'Wrote the last beat to {out} anyway' in err
    lines = out.read_text().splitlines()
    assert lines[0].startswith('t,') and not any(line.startswith('#') for line in lines)
    cols, data = read_cycle_csv(out)
    assert data.shape[0] > 100 and np.all(np.isfinite(data))   # one beat at 5 ms steps
    # --cycles N: the beats asked for, said as such (not 'NOT periodic'), status 0
    assert main(['run', str(case), '--dt', '5e-3', '--cycles', '2', '--out', str(out)]) == 0
    err = capsys.readouterr().err
    assert 'ran the 2 beats asked for (--cycles)' in err and 'NOT periodic' not in err


def _exit_and_err(argv, capsys):
    """Exit status and stderr of ``hemo-sim argv`` (argparse errors exit 2)."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


CCA = str(CASES / 'common_carotid.yaml')


@pytest.mark.parametrize('extra, code, words', [
    (['--cycles', '0'], 2, '--cycles: 0 is outside 1..'),          # AttributeError after a run
    (['--cycles', '-1'], 2, '--cycles: -1 is outside'),
    (['--dt', 'inf'], 2, '--dt: inf must be a finite time > 0 s'),
    (['--dt', '1e-12'], 1, 'at least 1e-06 s'),                    # hung with no output
    (['--dt', '2.0'], 1, 'steps per beat'),                        # 1-3 rows per beat, exit 0
    (['--model', 'axisymmetric', '--n-r', '100000'], 2, '--n-r: 100000 is outside 1..64'),
    (['--probe', 'a,b=cca@0.3'], 1, 'comma'),                       # CSV header wider than rows
    (['--probe', 'mid=cca@0.3'], 1, "already has a probe 'mid'"),   # silently moved 'mid'
    (['--scenario', CCA, '--duration', 'inf'], 2, '--duration: inf must be a finite time'),
    # a memory estimate before allocating: 1e12 rows of samples, 64 x 20000 elements (82 GB)
    (['--scenario', CCA, '--duration', '1e9'], 1, 'GB, more than the'),
    (['--model', 'axisymmetric', '--n-r', '64', '--n-z', '20000'], 1, 'x --n-r: needs about'),
])
def test_run_refuses_bad_arguments_before_computing(tmp_path, capsys, extra, code, words):
    out = tmp_path / 'never.csv'
    got, err = _exit_and_err(['run', CCA, '--out', str(out), *extra], capsys)
    assert got == code and words in err, err
    assert 'Traceback' not in err and 'cycle 1 of' not in err and not out.exists()


@pytest.mark.parametrize('how', ['case', 'same', 'symlink', 'device', 'unwritable'])
def test_run_refuses_unsafe_outputs_before_computing(tmp_path, capsys, how):
    case = tmp_path / 'cca.yaml'
    case.write_text(Path(CCA).read_text().replace('data/', f'{CASES / "data"}/'))
    before = case.read_text()
    target = tmp_path / 'target.csv'
    target.write_text('keep me')
    (tmp_path / 'link.csv').symlink_to(target)
    out, vitals = {'case': (case, None), 'same': (tmp_path / 'f.csv', tmp_path / 'f.csv'),
                   'symlink': (tmp_path / 'link.csv', None),
                   'device': (Path('/dev/null'), None),
                   'unwritable': (Path('/proc/hemo_x.csv'), None)}[how]
    argv = ['run', str(case), '--out', str(out)] + (['--vitals', str(vitals)] if vitals else [])
    code, err = _exit_and_err(argv, capsys)
    words = {'case': 'is the input', 'same': 'also given to --out', 'symlink': 'symbolic link',
             'device': 'not a regular file', 'unwritable': 'cannot write in /proc'}[how]
    assert code == 1 and words in err and 'Fix:' in err, err
    assert 'cycle 1 of' not in err                    # refused before the run
    assert case.read_text() == before and target.read_text() == 'keep me'
    assert Path('/dev/null').is_char_device()


def test_plot_of_a_header_only_csv_says_so(tmp_path, capsys):
    csv = tmp_path / 'empty.csv'
    csv.write_text('t,mid/p,mid/q,mid/A\n')
    code, err = _exit_and_err(['plot', str(csv)], capsys)
    assert code == 1 and 'no data rows' in err and str(csv) in err


@pytest.mark.parametrize('argv', [['export', 'x.mcap', '--out-dir', 'file.txt'],
                                  ['cohort', 'design.yaml', '--out', 'file.txt']])
def test_export_and_cohort_onto_an_existing_file_are_refused(tmp_path, capsys, argv,
                                                             monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path('file.txt').write_text('keep me')
    code, err = _exit_and_err(argv, capsys)
    assert code == 1 and 'file.txt: exists and is not a folder' in err, err
    assert Path('file.txt').read_text() == 'keep me'


def test_recover_onto_its_input_is_refused(tmp_path, capsys):
    log = tmp_path / 'run.mcap'
    log.write_bytes(b'x')
    code, err = _exit_and_err(['recover', str(log), '-o', str(log)], capsys)
    assert code == 1 and 'is the input' in err and log.read_bytes() == b'x'


def test_a_scenario_that_diverges_late_writes_what_it_computed(tmp_path, capsys):
    """Issue 26: a haemorrhage larger than the inflow diverges at 3.3 s; the 2.2 s of whole
    beats before the beat that diverged are written (CSV and vitals), exit status 2."""
    (tmp_path / 's.yaml').write_text(
        'actions:\n  - {at: 3, hemorrhage: {vessel: parent, rate: 1.9e-3}}\n')
    out, vitals = tmp_path / 'o.csv', tmp_path / 'v.csv'
    code, err = _exit_and_err(['run', str(CASES / 'default.yaml'), '--scenario',
                               str(tmp_path / 's.yaml'), '--duration', '8', '--out', str(out),
                               '--vitals', str(vitals)], capsys)
    assert code == 2 and 'PARTIAL' in err and 'diverged' in err, err
    cols, data = read_cycle_csv(out)
    assert data[-1, 0] == pytest.approx(2.2, abs=1e-9) and data[0, 0] == 0.0
    assert len(vitals.read_text().splitlines()) == 3          # header and two whole beats


def test_plots_have_no_offset_axes():
    """A steady signal (8.78411567 +- 1e-10) is labelled as it is, not as '1e-10 + 8.784...'."""
    from hemo_ros.plotting import plt
    fig, ax = plt.subplots()
    ax.plot([0.0, 1.0, 2.0], 8.78411567 + np.array([0.0, 1e-10, -1e-10]))
    fig.canvas.draw()
    assert ax.yaxis.get_major_formatter().get_offset() == ''
    plt.close(fig)


def test_a_periodic_run_that_diverges_writes_its_last_whole_beat(tmp_path, capsys,
                                                                   monkeypatch):
    """Issue 26: a run to periodicity whose step diverges in beat 3 writes beat 2 (the last
    whole one) and the vitals of the beats done, marked partial, exit status 2; a run that
    diverges in its first beat writes nothing and says so."""
    from hemo_ros.numerics.newton import SolverDivergence
    from hemo_ros.oned.simulation import Simulation
    step, calls = Simulation.step, [0]
    steps_per_beat = 220                        # default.yaml: 1.1 s at 5 ms

    def diverging(self, limit):
        calls[0] += 1
        if calls[0] > limit:
            raise SolverDivergence('forced by the test', self.t + self.dt, 'parent', 0.0,
                                   'momentum equation')
        return step(self)
    monkeypatch.setattr(Simulation, 'step', lambda self: diverging(self, 2.5 * steps_per_beat))
    out, vitals = tmp_path / 'o.csv', tmp_path / 'v.csv'
    code, err = _exit_and_err(['run', str(CASES / 'default.yaml'), '--out', str(out),
                               '--vitals', str(vitals), '--dt', '5e-3'], capsys)
    assert code == 2 and 'PARTIAL' in err and 'beat 2' in err, err
    cols, data = read_cycle_csv(out)
    assert data[-1, 0] == pytest.approx(1.1, abs=6e-3) and data[0, 0] == 0.0
    assert len(vitals.read_text().splitlines()) == 3          # header and two whole beats
    calls[0] = 0
    monkeypatch.setattr(Simulation, 'step', lambda self: diverging(self, 10))
    code, err = _exit_and_err(['run', str(CASES / 'default.yaml'), '--out',
                               str(tmp_path / 'p.csv')], capsys)
    assert code == 2 and 'nothing written' in err and not (tmp_path / 'p.csv').exists()
