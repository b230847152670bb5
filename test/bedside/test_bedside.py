"""The bedside monitor: ECG lead II, radial arterial line and PPG of the adult patient.

Checked by tools of the field, not by our own code: PhysioNet's ``wfdb`` reads the records
back, NeuroKit2 finds the ECG's R peaks and the PPG's beats in a 5-minute record with
heart-rate variability on (``hemo-sim run --scenario --wfdb``, the user's own command).
"""
import csv
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.bedside.ecg import RANGE_MV, BeatPhase, Ecgsyn
from hemo_ros.bedside.monitor import ARTERIAL_RATE, ECG_RATE, BedsideMonitor
from hemo_ros.bedside.ppg import pulse_foot
from hemo_ros.bedside.record import RecordingMonitor, signal_unit
from hemo_ros.case import load_case
from hemo_ros.cli import main
from hemo_ros.patient.model import build_model
from hemo_ros.patient.scenario import load_scenario
from hemo_ros.patient.scenario_player import run_scenario
from hemo_ros.units import MMHG

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'
ADULT = CASES / 'adult_live.yaml'
# Allen and Murray 1988 (Clin. Phys. Physiol. Meas. 9:319): ECG to pulse foot, means of 10
# normal subjects: ears 174 ms, fingers 245 ms, toes 361 ms. The wrist/hand bed lies between.
PAT_EAR, PAT_TOE = 0.174, 0.361


def test_beat_phase_puts_each_r_peak_at_the_activation_onset_it_is_given():
    phase, start = BeatPhase(), 0.0
    periods = [0.8, 0.95, 0.7, 1.1, 0.85]
    for T in periods:
        phase.add_beat(start, T, 0.2 * np.sqrt(T / 0.8))
        start += T
    r = np.array(phase.r_peaks)
    assert np.allclose(phase.at(r), 2 * np.pi * np.arange(r.size), atol=1e-12)
    t = np.linspace(0.0, start, 5001)
    assert np.all(np.diff(phase.at(t)) > 0)                        # continuous, increasing


def test_ecgsyn_spans_the_papers_range_and_peaks_at_each_r():
    phase, ecg, fs, T = BeatPhase(), Ecgsyn(ECG_RATE, 0.875), ECG_RATE, 0.875
    for k in range(12):
        phase.add_beat(k * T, T, 0.233)
    t = np.arange(0.0, 12 * T, 1 / fs)
    mv = ecg.samples(t, phase)
    last = t >= 10 * T
    assert mv[last].min() == pytest.approx(RANGE_MV[0], abs=0.02)
    assert mv[last].max() == pytest.approx(RANGE_MV[1], abs=0.02)
    for r in phase.r_peaks[1:]:
        near = np.abs(t - r) < 0.1
        assert abs(t[near][np.argmax(mv[near])] - r) <= 1.0 / fs


def test_ecg_in_frame_sized_pieces_equals_one_call_to_the_double():
    """A frame's few samples skip lfilter (ecg.SHORT); the doubles must not change."""
    phase, T = BeatPhase(), 0.875
    for k in range(6):
        phase.add_beat(k * T, T * (1.0 + 0.05 * (k % 3)), 0.233)
    t = np.arange(0.0, 5 * T, 1 / ECG_RATE)
    whole = Ecgsyn(ECG_RATE, T, 0.25).samples(t, phase)        # > SHORT: lfilter
    pieced = Ecgsyn(ECG_RATE, T, 0.25)
    cuts = np.cumsum(np.random.default_rng(3).integers(1, 12, t.size))
    parts = [pieced.samples(chunk, phase) for chunk in np.split(t, cuts[cuts < t.size])]
    assert np.array_equal(np.concatenate(parts), whole)


def test_monitor_output_does_not_depend_on_how_often_it_is_popped():
    """Popped every step or every 9 steps: the same samples and pulse arrivals.

    To rounding only: a sample falling on a step's time is interpolated in whichever of
    the two step intervals around it the pop holds.
    """
    models = [build_model(load_case(ADULT)) for _ in range(2)]
    monitors = [BedsideMonitor(m) for m in models]
    chunks: list[list] = [[], []]
    for k in range(int(3.0 / models[0].dt)):
        for every, model, monitor, out in zip((1, 9), models, monitors, chunks):
            model.step()
            monitor.after_step()
            if (k + 1) % every == 0:
                out.append(monitor.pop())
    for monitor, out in zip(monitors, chunks):
        out.append(monitor.pop())
    for key in ('II', 'ABP', 'PLETH'):
        a, b = (np.concatenate([c.signals[key].values for c in out]) for out in chunks)
        assert a.size == b.size > 0 and np.allclose(a, b, rtol=1e-12, atol=0.0)
    a, b = (np.array([p for c in out for p in c.pulse_arrival], float) for out in chunks)
    assert len(a) >= 2 and a.shape == b.shape and np.allclose(a, b, rtol=1e-9, atol=0.0)


def test_pulse_foot_by_intersecting_tangents_on_an_analytic_upstroke():
    t = np.linspace(0.0, 0.6, 601)
    y = 1.0 + np.where(t < 0.25, 0.0, 1.0 - np.exp(-(t - 0.25) / 0.05))   # foot at 0.25 s
    assert pulse_foot(t, y) == pytest.approx(0.25, abs=1.5e-3)
    assert pulse_foot(t, -t) is None


def _run(case_path: Path, seconds: float, scenario: Path | None = None,
         extra: tuple[str, ...] = ()) -> RecordingMonitor:
    case = load_case(case_path)
    model = build_model(case)
    rec = RecordingMonitor(BedsideMonitor(model, extra=extra))
    t0 = model.t
    sc = load_scenario(scenario, case) if scenario else None
    if sc is None:
        while model.t < seconds - 1e-9:
            model.step()
            rec.after_step()
    else:
        run_scenario(model, sc, seconds,
                     on_sample=lambda m: rec.after_step() if m.t > t0 else None)
    rec.recorder.add(rec.monitor.pop())
    return rec


@pytest.fixture(scope='module')
def resting():
    """Four beats of the resting adult with the aortic-root probe recorded too."""
    return _run(ADULT, 3.6, extra=('aortic_root',))


def test_wfdb_record_reads_back_equal_to_the_monitor_within_its_quantisation(resting, tmp_path):
    wfdb = pytest.importorskip('wfdb')
    hea = resting.write(tmp_path, 'rest')
    rec = wfdb.rdrecord(str(hea.with_suffix('')), smooth_frames=False)
    assert rec.sig_name == ['II', 'ABP', 'PLETH', 'aortic_root/p', 'aortic_root/q']
    assert [rec.fs * s for s in rec.samps_per_frame] == [500, 125, 125, 125, 125]
    assert rec.units == ['mV', 'mmHg', 'NU', 'mmHg', 'mL/s']
    for k, name in enumerate(rec.sig_name):
        _, si, resolution = signal_unit(name)
        t, v = resting.recorder.series(name)
        got = rec.e_p_signal[k]
        first = int(np.searchsorted(t, resting.recorder.series('ABP')[0][0] - 1e-9))
        assert np.max(np.abs(got - v[first:first + got.size] / si)) <= resolution + 1e-12
    assert signal_unit('II')[2] < 0.001 and signal_unit('ABP')[2] < 0.01   # the bounds
    ann = wfdb.rdann(str(hea.with_suffix('')), 'atr')
    t_abp = resting.recorder.series('ABP')[0]
    assert ann.fs == ECG_RATE and set(ann.symbol) == {'N'}
    assert np.allclose(ann.sample / ann.fs + t_abp[0], resting.recorder.r_peaks, atol=1e-3)


def test_resting_pulse_arrival_time_lies_between_the_ear_and_the_toe(resting):
    pat = np.array([p for _, p, _ in resting.recorder.pulse_arrival])
    assert pat.size >= 3
    assert np.all((PAT_EAR < pat) & (pat < PAT_TOE))
    # the physics behind it: the PPG foot follows the aortic valve opening (the aortic-root
    # pressure foot) by the transit through the arm, never precedes it
    t, p_root = resting.recorder.series('aortic_root/p')
    for r, pat_k, _ in resting.recorder.pulse_arrival:
        sel = (t >= r) & (t < r + 0.8)
        assert r < pulse_foot(t[sel], p_root[sel]) < r + pat_k - 0.08


def test_a_haemorrhage_lowers_the_arterial_line_and_the_ppg_pulse(tmp_path):
    bleed = tmp_path / 'bleed.yaml'
    bleed.write_text('actions:\n  - {at: 1.0, hemorrhage: {compartment: systemic_veins, '
                     'rate: 1.0e-4}}\n')
    rec = _run(ADULT, 12.0, bleed)
    t, abp = rec.recorder.series('ABP')
    _, ppg = rec.recorder.series('PLETH')
    early, late = t < 1.9, t > 10.2
    assert abp[late].mean() < abp[early].mean() - 15 * MMHG
    assert np.ptp(ppg[late]) < 0.7 * np.ptp(ppg[early])


def test_a_heart_rate_change_changes_the_ecg_rr(tmp_path):
    faster = tmp_path / 'hr.yaml'
    faster.write_text('actions:\n  - {at: 2.0, heart_rate: 1.4}\n')
    rec = _run(ADULT, 7.0, faster)
    rr = np.diff(rec.recorder.r_peaks)
    assert rr[0] == pytest.approx(0.875, rel=1e-6)
    assert rr[-1] == pytest.approx(0.875 / 1.4, rel=1e-6)


def test_wfdb_needs_a_radial_probe_and_refuses_an_existing_record(tmp_path, capsys):
    assert main(['run', str(CASES / 'default.yaml'), '--cycles', '1', '--wfdb',
                 str(tmp_path), '--out', str(tmp_path / 'x.csv')]) == 1
    assert 'radial' in capsys.readouterr().err
    (tmp_path / 'adult_live.hea').write_text('')
    assert main(['run', str(ADULT), '--cycles', '1', '--wfdb', str(tmp_path), '--out',
                 str(tmp_path / 'y.csv')]) == 1
    err = capsys.readouterr().err
    assert 'exists already' in err and not (tmp_path / 'y.csv').exists()


@pytest.fixture(scope='module')
def five_minutes(tmp_path_factory):
    """`hemo-sim run adult_live.yaml --scenario (variability) --duration 300 --wfdb DIR`."""
    out = tmp_path_factory.mktemp('five')
    scenario = out / 'hrv.yaml'
    scenario.write_text('variability: {seed: 3, sdnn: 0.05, lf_hf: 1.5, respiration_rate: '
                        '0.25, stroke_volume_amplitude: 0.03}\n')
    assert main(['run', str(ADULT), '--scenario', str(scenario), '--duration', '300',
                 '--wfdb', str(out), '--vitals', str(out / 'vitals.csv'),
                 '--out', str(out / 'run.csv')]) == 0
    return out


def test_neurokit_finds_the_annotated_r_peaks_and_the_heart_rate(five_minutes):
    wfdb = pytest.importorskip('wfdb')
    nk = pytest.importorskip('neurokit2')
    base = str(five_minutes / 'adult_live')
    ecg = wfdb.rdrecord(base, smooth_frames=False).e_p_signal[0]
    ref = wfdb.rdann(base, 'atr').sample
    _, info = nk.ecg_peaks(ecg, sampling_rate=ECG_RATE)
    found = np.asarray(info['ECG_R_Peaks'])
    assert ref.size > 300
    error = np.min(np.abs(found[None, :] - ref[:, None]), axis=1) / ECG_RATE
    assert np.mean(error <= 0.010) >= 0.99
    rr = np.diff(ref) / ECG_RATE
    assert np.std(rr) > 0.02                                        # variability is on
    with open(five_minutes / 'vitals.csv') as f:
        hr_vitals = np.array([float(r['heart_rate']) for r in csv.DictReader(f)]) * 60.0
    hr_nk = 60.0 * ECG_RATE / np.diff(found)
    assert abs(hr_nk.mean() - hr_vitals.mean()) < 1.0


def test_neurokit_finds_every_ppg_beat(five_minutes):
    wfdb = pytest.importorskip('wfdb')
    nk = pytest.importorskip('neurokit2')
    base = str(five_minutes / 'adult_live')
    rec = wfdb.rdrecord(base, smooth_frames=False)
    r = wfdb.rdann(base, 'atr').sample / ECG_RATE
    ppg = rec.e_p_signal[2]
    _, info = nk.ppg_peaks(ppg, sampling_rate=ARTERIAL_RATE)
    peaks = np.asarray(info['PPG_Peaks']) / ARTERIAL_RATE
    end = ppg.size / ARTERIAL_RATE
    for k in range(r.size - 1):                 # one PPG peak in every whole beat
        if r[k + 1] + 0.4 < end:
            assert np.sum((peaks > r[k]) & (peaks <= r[k + 1])) == 1, f'beat {k}'


def test_transit_time_shortens_as_pressure_rises_and_the_pre_ejection_period_lengthens(
        tmp_path):
    """Outlet resistances x0.6 then up to x1.8 over 30 s: the arteries stiffen with pressure
    (exponential walls), so the transit from the aortic valve to the PPG foot shortens with
    mean pressure; the ventricle takes longer to open its valve against a higher diastolic
    pressure, which offsets part of that in the arrival time from the R peak."""
    from scipy.stats import spearmanr
    ramp = tmp_path / 'resistance.yaml'
    ramp.write_text('actions:\n  - {at: 4, resistance: 0.6, ramp: 4}\n'
                    '  - {at: 10, resistance: 1.8, ramp: 30}\n')
    rec = _run(ADULT, 40.0, ramp)
    t, abp = rec.recorder.series('ABP')
    beats = np.array([(pat, ptt, abp[(t >= r) & (t < r + 0.8)].mean())
                      for r, pat, ptt in rec.recorder.pulse_arrival])
    pat, ptt, mean = beats.T
    assert spearmanr(ptt, mean)[0] <= -0.9
    pep = pat - ptt
    assert spearmanr(pep, mean)[0] >= 0.9
    assert np.ptp(mean) > 50 * MMHG and np.ptp(ptt) > 0.025
