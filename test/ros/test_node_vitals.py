"""hemo_node's per-beat vitals, settled start and several patients, on real node processes.

The vitals are checked against the raw probe pressures and inlet flows the same node logged
to MCAP (every solver step published), the settled start against the offline periodic beat.
"""
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import Float64, String  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.patient.model import build_model  # noqa: E402
from hemo_ros.patient.runner import run_periodic  # noqa: E402
from hemo_ros.patient.vitals import BeatMonitor  # noqa: E402
from hemo_ros.ros import (
    messages,  # noqa: E402
    qos,  # noqa: E402
)
from hemo_ros.units import MMHG  # noqa: E402

from ros_helpers import Listener, NodeProcess, diagnostics_values, read_mcap  # noqa: E402

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'
PROBES = ('aorta_mid', 'junction', 'iliac_mid')        # of the default case
PERIOD = 1.1                                          # default case's beat [s]


@pytest.fixture
def listener(ros_domain_id):
    node = Listener()
    yield node
    node.close()


def settled_beat(case_file: Path):
    """Offline: the case run to periodicity at its own dt; the vitals of its last beat."""
    case = load_case(case_file)
    sim = build_model(case)
    monitor = BeatMonitor(sim, case)
    result = run_periodic(sim, observer=monitor, align=False)
    assert result.converged
    return monitor.pop()[-1]


def _beats(log: dict, topic: str) -> list:
    """[(stamp ns, value)] of a vitals topic in an MCAP log."""
    return [(t, getattr(d, 'fluid_pressure', getattr(d, 'data', None)))
            for t, _, d in log['/' + topic]]          # logged under the resolved name


def _diags(listener: Listener, name: str = '/hemo_node: solver') -> list[dict]:
    """/diagnostics values of the node named ``name`` (the machine is shared: a node of
    another test process in the same domain must not be taken for ours)."""
    return [diagnostics_values(m) for _, m in listener.messages('/diagnostics')
            if m.status and m.status[0].name == name]


def _finished(listener: Listener) -> bool:
    diags = _diags(listener)
    return bool(diags) and diags[-1].get('finished') == 'True'


def _held_mean(t: np.ndarray, y: np.ndarray, t_end: float) -> float:
    return float(np.sum(np.diff(np.append(t, t_end)) * y) / (t_end - t[0]))


def test_vitals_on_the_topics_are_the_beats_of_the_logged_waveform(listener, tmp_path):
    """Default case, as fast as possible, every step published and logged: each beat's
    systolic / diastolic / mean is the max / min / mean of the logged probe pressure between
    its stamps, heart rate and stroke volume follow from the stamps and the logged inflow;
    the first beat is already the settled one; live time in the log and on /diagnostics."""
    dt = 5e-3
    log_path = tmp_path / 'vitals.mcap'
    listener.subscribe('vitals/heart_rate', Float64, qos.reliable_qos(100))
    listener.subscribe('probes/aorta_mid/systolic', FluidPressure, qos.reliable_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos(100))
    params = {'case': 'default.yaml', 'realtime': False, 'publish_rate_hz': 1 / dt,
              'segment_rate_hz': 1 / dt,
              'max_sim_time': 3.5 * PERIOD, 'mcap_path': str(log_path), 'start_delay_s': 5.0}
    with NodeProcess(params, tmp_path / 'node.log') as node:
        listener.wait_matched(30)
        listener.wait_for(lambda: _finished(listener), 60, 'the node to reach max_sim_time')
        listener.wait_for(lambda: len(listener.messages('vitals/heart_rate')) >= 3, 10,
                          'three beats of vitals/heart_rate')
        out = node.output()
        assert node.stop() == 0, out
    assert 'patient live at' in out and 'settling beats' in out, out
    log = read_mcap(log_path)
    stamps = np.array([t for t, _, _ in log['/probes/aorta_mid/pressure']])
    live_ns = stamps[0]
    diag = _diags(listener)[-1]
    assert diag['live'] == 'True' and int(diag['settle_beats']) >= 2
    assert float(diag['live_since_sim_time']) == pytest.approx(live_ns * 1e-9, abs=1e-4)
    # the network description lists every vitals topic
    net = json.loads(log['/network'][0][2].data)['topics']['vitals']
    assert net['probes']['aorta_mid'] == {k: f'probes/aorta_mid/{k}'
                                          for k in ('systolic', 'diastolic', 'mean')}
    assert net['pulse_wave_velocity'] == 'vitals/pulse_wave_velocity'
    assert net['pulse_wave_velocity_probes']['near'] == 'aorta_mid'
    ends = [t for t, _ in _beats(log, 'vitals/heart_rate')]
    assert len(ends) == 3                                # 3.5 beats run: 3 complete ones
    # the same messages reached a subscriber (reliable QoS)
    assert [v for _, m in listener.messages('vitals/heart_rate') for v in [m.data]] == \
        [v for _, v in _beats(log, 'vitals/heart_rate')]
    starts = [live_ns] + ends[:-1]
    t_s = stamps * 1e-9
    inflow = np.array([d.data[0] for _, _, d in log['/segments/parent/flow']])
    for k, (t0, t1) in enumerate(zip(starts, ends)):
        in_beat = (stamps >= t0) & (stamps < t1)
        assert in_beat.sum() == round(PERIOD / dt)
        t_end = t1 * 1e-9
        assert _beats(log, 'vitals/heart_rate')[k][1] == pytest.approx(1e9 / (t1 - t0),
                                                                      rel=1e-9)
        sv = _held_mean(t_s[in_beat], inflow[in_beat], t_end) * (t_end - t_s[in_beat][0])
        assert _beats(log, 'vitals/stroke_volume')[k][1] == pytest.approx(sv, rel=1e-12)
        assert _beats(log, 'vitals/cardiac_output')[k][1] == pytest.approx(sv / PERIOD,
                                                                          rel=1e-9)
        for name in PROBES:
            p = np.array([d.fluid_pressure for _, _, d in log[f'/probes/{name}/pressure']])
            got = {kind: _beats(log, f'probes/{name}/{kind}')[k]
                   for kind in ('systolic', 'diastolic', 'mean')}
            assert {v[0] for v in got.values()} == {t1}          # stamped at the beat's end
            # exact: the very samples the node published and logged
            assert got['systolic'][1] == p[in_beat].max()
            assert got['diastolic'][1] == p[in_beat].min()
            assert got['mean'][1] == pytest.approx(_held_mean(t_s[in_beat], p[in_beat], t_end),
                                                   rel=1e-12)
    # settled from the first sample: the first beat is the periodic beat to within the case's
    # periodic tolerance (1e-3 of the mean pressure); from rest it was 147 vs 129 mmHg
    ref = settled_beat(CASES / 'default.yaml')
    tol = load_case(CASES / 'default.yaml').solver.periodic_tol
    for name in PROBES:
        for kind in ('systolic', 'diastolic', 'mean'):
            first = _beats(log, f'probes/{name}/{kind}')[0][1]
            change = (first - getattr(ref, kind)[name]) / ref.mean[name]
            print(f'first beat vs settled, {name} {kind}: {change:+.2e} of the mean pressure')
            assert abs(change) < tol, (name, kind)
    pwv = [v for _, v in _beats(log, 'vitals/pulse_wave_velocity')]
    assert len(pwv) == 3 and pwv[0] == pytest.approx(ref.pwv, rel=1e-2)


def test_settle_false_goes_live_from_rest(listener, tmp_path):
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos(100))
    with NodeProcess({'case': 'default.yaml', 'realtime': False, 'max_sim_time': 0.5,
                      'settle': False,
                      'start_delay_s': 2.0}, tmp_path / 'node.log') as node:
        listener.wait_for(lambda: _finished(listener), 40, 'the node to finish')
        out = node.output()
    diag = _diags(listener)[-1]
    assert diag['live'] == 'True' and diag['settle'] == 'False'
    assert float(diag['live_since_sim_time']) == 0.0
    assert 'from rest (settle:=false)' in out


def test_two_patients_side_by_side(listener, tmp_path):
    """/bed1 (default case) and /bed2 (common carotid) run at once, each publishing its own
    vitals under its namespace: its own probes, and values of its own case."""
    beds = {'bed1': ('default.yaml', ('aorta_mid', 'junction', 'iliac_mid')),
            'bed2': ('common_carotid.yaml', ('inlet', 'mid', 'outlet'))}
    for bed, (_, probes) in beds.items():
        listener.subscribe(f'/{bed}/network', String, qos.latched_qos())
        listener.subscribe(f'/{bed}/vitals/stroke_volume', Float64, qos.reliable_qos(100))
        listener.subscribe(f'/{bed}/probes/{probes[1]}/systolic', FluidPressure,
                           qos.reliable_qos(100))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos(100))
    nodes = {bed: NodeProcess({'case': str(CASES / case), 'rate_factor': 2.0},
                              tmp_path / f'{bed}.log',
                              extra_args=['--ros-args', '-r', f'__ns:=/{bed}'])
             for bed, (case, _) in beds.items()}
    try:
        for bed, (_, probes) in beds.items():
            # /diagnostics comes once a second: a node started in 0.5 s can show two
            # beats of vitals before its first one
            listener.wait_for(
                lambda: len(listener.messages(f'/{bed}/vitals/stroke_volume')) >= 2 and
                len(listener.messages(f'/{bed}/probes/{probes[1]}/systolic')) >= 2 and
                f'/{bed}/hemo_node: solver' in {m.status[0].name for _, m in
                                                listener.messages('/diagnostics')}, 90,
                lambda: f'two beats of vitals from /{bed}: {nodes[bed].output()[-2000:]}')
        outputs = {bed: n.output() for bed, n in nodes.items()}
    finally:
        codes = {bed: n.stop() for bed, n in nodes.items()}
    assert codes == {'bed1': 0, 'bed2': 0}, outputs
    statuses = {m.status[0].name for _, m in listener.messages('/diagnostics')}
    assert {'/bed1/hemo_node: solver', '/bed2/hemo_node: solver'} <= statuses
    for bed, (case, probes) in beds.items():
        net = json.loads(listener.messages(f'/{bed}/network')[0][1].data)
        assert Path(net['case']).name == case
        assert sorted(net['topics']['vitals']['probes']) == sorted(probes)
        ref = settled_beat(CASES / case)
        sv = [m.data for _, m in listener.messages(f'/{bed}/vitals/stroke_volume')]
        sys_ = [m for _, m in listener.messages(f'/{bed}/probes/{probes[1]}/systolic')]
        assert sys_[0].header.frame_id == probes[1]
        # each bed's own settled case: to the periodic tolerance (1e-3 of the mean pressure)
        assert sv[0] == pytest.approx(ref.stroke_volume, rel=2e-3), bed
        assert sys_[0].fluid_pressure == pytest.approx(ref.systolic[probes[1]],
                                                       abs=1e-3 * ref.mean[probes[1]]), bed
    # the two cases differ (carotid vs aortic bifurcation): no cross-talk between the beds
    sv1 = listener.messages('/bed1/vitals/stroke_volume')[0][1].data
    sv2 = listener.messages('/bed2/vitals/stroke_volume')[0][1].data
    assert abs(sv1 / sv2 - 1) > 0.1
    assert messages.stamp_ns(sys_[0].header.stamp) > 0


def test_implausible_beats_are_withheld_and_reported_while_probes_go_on(listener, tmp_path):
    """Issue 26: a haemorrhage larger than the inflow drove the live node to -117 mmHg,
    published as vitals. Now such beats publish no vitals, /diagnostics says WARN with the
    band's text and counts them, and the stamped probe pressures go on."""
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos(100))
    scenario, log = tmp_path / 'bleed.yaml', tmp_path / 'bleed.mcap'
    scenario.write_text('actions:\n  - {at: 1.0, hemorrhage: {vessel: parent, rate: 1.2e-5}}\n')
    params = {'case': 'default.yaml', 'realtime': False, 'settle': False, 'max_sim_time': 14.0,
              'scenario': str(scenario), 'mcap_path': str(log)}
    with NodeProcess(params, tmp_path / 'node.log') as node:
        listener.wait_for(lambda: _finished(listener), 120, 'the node to finish')
        out = node.output()
    status = [m.status[0] for _, m in listener.messages('/diagnostics')
              if m.status and m.status[0].name == '/hemo_node: solver'][-1]
    assert status.level == b'\x01', status        # WARN
    assert 'vitals withheld' in status.message
    assert "probe 'aorta_mid': arterial pressure" in status.message
    assert 'outside the plausible -10..350 mmHg' in status.message
    diag = _diags(listener)[-1]
    assert int(diag['implausible_beats']) >= 3 and diag['last_beat_implausible'] == 'True'
    assert 'implausible beat, its vitals withheld' in out
    data = read_mcap(log)
    low = min(p for _, p in _beats(data, 'probes/aorta_mid/diastolic'))
    assert low > -10.0 * MMHG                     # every published beat is in the band
    raw = _beats(data, 'probes/aorta_mid/pressure')
    assert min(p for _, p in raw) < -10.0 * MMHG   # ... while the waveform left it
    last_vitals = max(t for t, _ in _beats(data, 'vitals/heart_rate'))
    assert raw[-1][0] > last_vitals + 3 * PERIOD * 1e9   # probes published to the end
