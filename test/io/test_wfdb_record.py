"""hemo_ros.io.wfdb_record, checked independently by reading its files with wfdb-python."""
from datetime import datetime

import numpy as np
import pytest

from hemo_ros.io.wfdb_record import WfdbSignal, choose_encoding, quantisation, write_record

wfdb = pytest.importorskip('wfdb')

DURATION = 20.0
FS_ECG, FS_LOW = 500.0, 125.0
# Irregular RR 0.7-1.1 s and one 2.4-s pause (1200 samples at 500 Hz > 1023: needs SKIP);
# the beats are off the sample grid by 0.3 ms.
RR = [0.85, 0.72, 1.05, 0.93, 0.78, 1.1, 2.4, 0.88, 0.7, 0.97, 1.02, 0.81, 0.9, 0.75, 1.08,
      0.95, 0.74, 1.0, 0.86]
BEATS = 0.3003 + np.concatenate([[0.0], np.cumsum(RR)])
START = datetime(2024, 3, 5, 14, 7, 9)


def _gaussians(t, waves):
    """Sum over beats of Gaussians (amplitude, offset from the beat [s], width [s])."""
    out = np.zeros_like(t)
    for b in BEATS:
        for amp, dt, sd in waves:
            out += amp * np.exp(-0.5 * ((t - b - dt) / sd) ** 2)
    return out


def _signals():
    t_ecg = np.arange(int(DURATION * FS_ECG)) / FS_ECG
    t = np.arange(int(DURATION * FS_LOW)) / FS_LOW
    ecg = _gaussians(t_ecg, [(0.12, -0.2, 0.025), (-0.15, -0.03, 0.008), (1.25, 0.0, 0.01),
                             (-0.42, 0.03, 0.01), (0.3, 0.25, 0.04)])
    pulse = _gaussians(t, [(1.0, 0.15, 0.06), (0.35, 0.4, 0.08)])
    abp = 75.0 + 45.0 * pulse / pulse.max()
    pleth = 1.5 * pulse / pulse.max()
    pleth[700:740] = np.nan                       # sensor dropout: invalid samples
    flow = _gaussians(t, [(505.0, 0.12, 0.04)]) - 15.0 * _gaussians(t, [(1.0, 0.3, 0.03)])
    return [WfdbSignal('II', 'mV', FS_ECG, ecg, 0.001),
            WfdbSignal('ABP', 'mmHg', FS_LOW, abp, 0.01),
            WfdbSignal('PLETH', 'NU', FS_LOW, pleth, 0.001),
            WfdbSignal('aortic_root/q', 'mL/s', FS_LOW, flow, 0.001)]


@pytest.fixture(scope='module')
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp('wfdb') / 'new_dir'
    hea = write_record(out, 'sim_001', _signals(), beats=BEATS,
                       comments=['hemo_ros test record', 'age: 45'], start=START)
    return out, hea


def test_files_and_no_leftovers(written):
    out, hea = written
    assert hea == out / 'sim_001.hea'
    assert sorted(p.name for p in out.iterdir()) == [
        'sim_001.atr', 'sim_001.hea', 'sim_001_0.dat', 'sim_001_1.dat', 'sim_001_2.dat',
        'sim_001_3.dat']


def test_encodings():
    enc = [choose_encoding(s) for s in _signals()]
    assert [(e.fmt, e.gain, e.baseline) for e in enc] == [
        (16, 500.0, 0), (16, 50.0, 0), (16, 500.0, 0), (32, 500.0, 0)]
    for s, e in zip(_signals(), enc):
        assert quantisation(s) == e.quantisation == 0.5 / e.gain <= s.resolution


def test_rdrecord_reads_back_signals(written):
    _, hea = written
    rec = wfdb.rdrecord(str(hea.with_suffix('')), smooth_frames=False)
    sigs = _signals()
    assert rec.sig_name == [s.name for s in sigs]
    assert rec.units == [s.units for s in sigs]
    assert rec.fs == FS_LOW and rec.sig_len == DURATION * FS_LOW
    assert [rec.fs * spf for spf in rec.samps_per_frame] == [s.fs for s in sigs]
    assert rec.fmt == ['16', '16', '16', '32']
    assert rec.base_datetime == START
    assert rec.comments == ['hemo_ros test record', 'age: 45']
    for s, got in zip(sigs, rec.e_p_signal):
        assert got.shape == s.values.shape
        nan = np.isnan(s.values)
        assert np.array_equal(np.isnan(got), nan), s.name
        err = np.abs(got[~nan] - s.values[~nan]).max()
        assert err <= s.resolution, s.name
        assert err <= quantisation(s) + 1e-12, s.name


def test_checksums_and_initial_values(written):
    _, hea = written
    rec = wfdb.rdrecord(str(hea.with_suffix('')), smooth_frames=False, physical=False)
    for d, checksum, init in zip(rec.e_d_signal, rec.checksum, rec.init_value):
        assert (int(d.astype(np.int64).sum()) - checksum) % 65536 == 0
        assert -32768 <= checksum <= 32767
        assert init == d[0]


def test_rdann_high_resolution_beats(written):
    _, hea = written
    ann = wfdb.rdann(str(hea.with_suffix('')), 'atr')
    assert ann.fs == 500
    assert set(ann.symbol) == {'N'} and len(ann.symbol) == len(BEATS)
    assert np.diff(ann.sample).max() > 1023          # the pause went through SKIP
    assert np.abs(ann.sample / ann.fs - BEATS).max() <= 0.5 / FS_ECG + 1e-12


def _with(sig, **changes):
    fields = dict(name=sig.name, units=sig.units, fs=sig.fs, values=sig.values,
                  resolution=sig.resolution)
    return WfdbSignal(**{**fields, **changes})


@pytest.mark.parametrize('record', ['../x', 'a b', 'x.hea', ''])
def test_refuses_bad_record_name(tmp_path, record):
    with pytest.raises(ValueError, match='record name'):
        write_record(tmp_path, record, _signals())


def test_refuses_bad_signals(tmp_path):
    ecg, abp, pleth, flow = _signals()
    n300 = int(DURATION * 300)
    with pytest.raises(ValueError, match=r"'II'.*not an integer multiple"):
        write_record(tmp_path, 'r', [_with(ecg, fs=300.0, values=ecg.values[:n300]), abp])
    with pytest.raises(ValueError, match=r"'ABP'.*duration"):
        write_record(tmp_path, 'r', [ecg, _with(abp, values=abp.values[:-5])])
    with pytest.raises(ValueError, match=r"'II'.*whole number of frames"):
        write_record(tmp_path, 'r', [abp, _with(ecg, values=ecg.values[:-1])])
    bad = flow.values.copy()
    bad[10] = np.inf
    with pytest.raises(ValueError, match=r"'aortic_root/q'.*inf"):
        write_record(tmp_path, 'r', [_with(flow, values=bad)])
    with pytest.raises(ValueError, match='signal name'):
        write_record(tmp_path, 'r', [_with(abp, name='ABP\nx')])
    with pytest.raises(ValueError, match='all values are NaN'):
        write_record(tmp_path, 'r', [_with(abp, values=np.full(10, np.nan))])
    assert list(tmp_path.iterdir()) == []


def test_refuses_overwrite_unless_asked(tmp_path):
    sigs = _signals()[1:3]
    write_record(tmp_path, 'r', sigs, beats=BEATS)
    with pytest.raises(FileExistsError, match=r'r\.hea.*overwrite=True'):
        write_record(tmp_path, 'r', sigs)
    write_record(tmp_path, 'r', sigs, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['r.hea', 'r_0.dat', 'r_1.dat']
