"""The demo cohort on Dask: a local cluster, and a hand-started scheduler and workers.

The demo (config/cohorts/demo.yaml, 27 subjects on aorta_arm) runs once on a local cluster
(two worker processes, the fixture) and once through ``hemo-sim cohort --scheduler`` on a
``dask scheduler`` + ``dask worker`` started here as subprocesses on free ports; that run is
killed part-way and started again. Both must give the same table, every subject once, and the
relations physiology expects must hold on it.
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from hemo_ros.cohort.analysis import load_cohort, relations
from hemo_ros.cohort.design import design_from_dict, load_design
from hemo_ros.cohort.run import run_cohort

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / 'config' / 'cohorts' / 'demo.yaml'
BIN = Path(sys.executable).parent


@pytest.fixture(scope='module')
def local_demo(tmp_path_factory):
    """The demo cohort run on a local cluster of 2 workers: (directory, run summary)."""
    out = tmp_path_factory.mktemp('cohort') / 'local'
    summary = run_cohort(load_design(DEMO), out, workers=2, log=lambda _: None)
    return out, summary


def grouped(columns: dict, by: str, others: list[str], value: str):
    """For every combination of the ``others`` parameters: ``value`` in order of ``by``."""
    keys = np.stack([columns[k] for k in others], axis=1)
    for combo in {tuple(row) for row in keys}:
        pick = np.all(keys == combo, axis=1)
        order = np.argsort(columns[by][pick])
        yield combo, columns[value][pick][order]


def test_demo_cohort_every_subject_ok_once(local_demo):
    out, summary = local_demo
    assert summary.total == 27 and summary.computed == 27 and summary.statuses == {'ok': 27}
    ids = [line.split(',')[0] for line in (out / 'subjects.csv').read_text().splitlines()[1:]]
    assert ids == sorted(set(ids)) and len(ids) == 27
    assert len(list((out / 'waveforms').glob('*.h5'))) == 27
    assert len((out / 'computed.log').read_text().splitlines()) == 27


def test_pwv_rises_with_wall_stiffness(local_demo):
    c = load_cohort(local_demo[0])
    assert relations(c)['pwv_vs_stiffness'] > 0.8          # the bar; measured 0.94
    for combo, pwv in grouped(c.columns, 'stiffness', ['resistance', 'hr'], 'pwv'):
        assert np.all(np.diff(pwv) > 0), combo


def test_pulse_pressure_is_amplified_from_the_aortic_root_to_the_brachial(local_demo):
    c = load_cohort(local_demo[0])
    ratio = c.columns['brachial/pulse_pressure'] / c.columns['aortic_root/pulse_pressure']
    assert np.all(ratio > 1.0)           # measured 1.05 (stiffest) .. 1.29 (most compliant)
    assert relations(c)['pp_amplification'] == pytest.approx(np.median(ratio))
    # amplification falls as the arteries stiffen
    for combo, r in grouped({**c.columns, 'r': ratio}, 'stiffness', ['resistance', 'hr'], 'r'):
        assert np.all(np.diff(r) < 0), combo


def test_mean_pressure_follows_resistance(local_demo):
    c = load_cohort(local_demo[0])
    assert relations(c)['map_vs_resistance'] > 0.5    # measured 0.84 (heart rate varies too)
    for combo, m in grouped(c.columns, 'resistance', ['stiffness', 'hr'], 'aortic_root/mean'):
        assert np.all(np.diff(m) > 0), combo


def test_heart_rate_keeps_stroke_volume(local_demo):
    c = load_cohort(local_demo[0])
    # the heart-rate modifier shortens diastole and restores the volume per beat: SV the
    # same at every level (to round-off), CO = SV x HR
    np.testing.assert_allclose(c.columns['stroke_volume'], c.columns['stroke_volume'][0],
                               rtol=1e-9)
    np.testing.assert_allclose(c.columns['cardiac_output'],
                               c.columns['stroke_volume'] * c.columns['heart_rate'], rtol=1e-12)
    np.testing.assert_allclose(c.columns['heart_rate'], c.columns['hr'] * 1.0, rtol=1e-9)


def test_the_cohort_goes_on_past_a_failed_subject(tmp_path):
    # hr x 1.8 with ejection x 1.3 leaves no diastole: that subject alone is 'invalid'
    design = design_from_dict({
        'base_case': '../cases/aorta_arm.yaml', 'central_probe': 'aortic_root',
        'parameters': {'hr': {'modifier': 'heart_rate', 'levels': [1.0, 1.8]},
                       'lvet': {'modifier': 'ejection_time', 'levels': [1.0, 1.3]}}},
        'mixed.yaml', DEMO.parent)
    summary = run_cohort(design, tmp_path, workers=1, log=lambda _: None)
    assert summary.total == 4 and summary.statuses.get('invalid') == 1
    rows = (tmp_path / 'subjects.csv').read_text().splitlines()[1:]
    assert [r.split(',')[1] for r in rows].count('ok') == 3
    assert 'diastole' in next(r for r in rows if ',invalid,' in r)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.fixture
def hand_started_cluster(tmp_path):
    """`dask scheduler` and `dask worker` (2 processes, 1 thread each) on this machine."""
    port = free_port()
    address = f'tcp://127.0.0.1:{port}'
    log = (tmp_path / 'dask.log').open('w')
    procs = [subprocess.Popen([str(BIN / 'dask'), 'scheduler', '--host', '127.0.0.1',
                               '--port', str(port), '--no-dashboard'],
                              stdout=log, stderr=subprocess.STDOUT)]
    procs.append(subprocess.Popen([str(BIN / 'dask'), 'worker', address, '--nworkers', '2',
                                   '--nthreads', '1', '--no-dashboard'],
                                  stdout=log, stderr=subprocess.STDOUT))
    yield address
    for p in reversed(procs):
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=3)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    log.close()


def rows_on_disk(path: Path) -> int:
    if not path.exists():
        return 0
    lines = path.read_text().split('\n')
    return max(len(lines) - 2, 0)          # header, and the last (empty or partial) line


@pytest.mark.slow
def test_hand_started_cluster_resumes_after_a_kill_and_gives_the_same_table(
        local_demo, hand_started_cluster, tmp_path):
    out = tmp_path / 'remote'
    cmd = [str(BIN / 'hemo-sim'), 'cohort', str(DEMO), '--out', str(out),
           '--scheduler', hand_started_cluster]
    first = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while rows_on_disk(out / 'subjects.csv') < 6 and time.monotonic() < deadline:
        assert first.poll() is None, 'the cohort ended before it could be killed'
        time.sleep(0.2)
    first.kill()
    first.wait()
    before = rows_on_disk(out / 'subjects.csv')
    assert 6 <= before < 27
    second = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stderr
    resumed = int(second.stderr.split(' already done')[0].rsplit(', ', 1)[1])
    assert resumed >= before                  # rows kept, plus subjects whose files finished
    assert f'({27 - resumed} computed now, {resumed} before)' in second.stderr
    assert 'left' in second.stderr            # progress with the time-left estimate
    # every subject computed exactly once over both runs (the tasks that were running on the
    # workers when the command was killed finish there; the restart waits for them and takes
    # their rows from their files) ...
    computed = Counter(line.split()[0] for line in (out / 'computed.log').read_text().split('\n')
                       if line)
    assert sorted(computed) == [f'S{k:04d}' for k in range(27)]
    assert set(computed.values()) == {1}
    # ... and the same table as the local cluster's, to the bit
    assert (out / 'subjects.csv').read_text() == (local_demo[0] / 'subjects.csv').read_text()


def test_bad_scheduler_address_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr('hemo_ros.cohort.run.CONNECT_TIMEOUT', '2s')
    with pytest.raises(ValueError, match='--scheduler tcp://127.0.0.1:.*cannot connect'):
        run_cohort(load_design(DEMO), tmp_path, scheduler=f'tcp://127.0.0.1:{free_port()}',
                   log=lambda _: None)
    assert not (tmp_path / 'waveforms').exists()


def test_cohort_plot_draws_the_demo(local_demo, tmp_path):
    from matplotlib.image import imread

    from hemo_ros.cohort.plot import plot_cohort
    png = plot_cohort(local_demo[0], tmp_path / 'demo.png')
    assert imread(png).shape[:2] == (750, 1300)         # 2 x 3 panels, 13 x 7.5 in at 100 dpi
    with pytest.raises(ValueError, match='not a cohort directory'):
        plot_cohort(tmp_path)
