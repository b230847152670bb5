"""hemo_node on the adult patient (a heart): block topics, heart vitals, inlets refused.

One node process on ``adult_live.yaml`` from rest (settle:=false, as fast as it can, 3 s of
simulated time) logging to MCAP; the log is read back.
"""
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

from hemo_ros.ros import qos  # noqa: E402
from hemo_ros.units import MMHG  # noqa: E402

from ros_helpers import Listener, NodeProcess, diagnostics_values, read_mcap  # noqa: E402

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'
CHAMBERS = ('LV', 'LA', 'RV', 'RA')


@pytest.fixture
def listener(ros_domain_id):
    node = Listener()
    yield node
    node.close()


def _finished(listener: Listener) -> bool:
    diags = [diagnostics_values(m) for _, m in listener.messages('/diagnostics')
             if m.status and m.status[0].name == '/hemo_node: solver']
    return bool(diags) and diags[-1].get('finished') == 'True'


def test_adult_node_publishes_heart_blocks_and_vitals(listener, tmp_path):
    log = tmp_path / 'adult.mcap'
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos(100))
    listener.subscribe('/network', String, qos.latched_qos())
    params = {'case': str(CASES / 'adult_live.yaml'), 'realtime': False, 'settle': False,
              'max_sim_time': 3.0, 'mcap_path': str(log), 'start_delay_s': 2.0}
    with NodeProcess(params, tmp_path / 'node.log') as node:
        listener.wait_for(lambda: listener.messages('/network'), 60, 'the network topic')
        pub = listener.node.create_publisher(Float64MultiArray, '/inlet/waveform',
                                             qos.reliable_qos(10))
        listener.wait_for(lambda: pub.get_subscription_count() > 0, 30, 'the inlet subscriber')
        pub.publish(Float64MultiArray(data=[0.0, 0.3, 0.6, 1.0, 1e-5, 2e-4, 5e-5, 1e-5]))
        refused = listener.set_parameters('hemo_node', {'flow_scale': 0.6})[0]
        listener.wait_for(lambda: _finished(listener), 240, 'the node to finish')
        out = node.output()
    net = json.loads(listener.messages('/network')[-1][1].data)
    blocks = net['topics']['blocks']
    assert set(CHAMBERS) <= set(blocks) and 'volume' in blocks['LV']
    assert 'ejection_fraction' in net['topics']['vitals']
    data = read_mcap(log)
    lv_p = [m.fluid_pressure for _, _, m in data['/blocks/LV/pressure']]
    lv_v = [m.data for _, _, m in data['/blocks/LV/volume']]
    assert len(lv_p) == len(lv_v) > 100
    assert 80 * MMHG < max(lv_p) < 160 * MMHG and min(lv_p) < 15 * MMHG
    assert 20e-6 < min(lv_v) < max(lv_v) < 200e-6
    ef = [m.data for _, _, m in data['/vitals/ejection_fraction']]
    bv = [m.data for _, _, m in data['/vitals/blood_volume']]
    assert ef and 0.3 < ef[-1] < 0.8 and 4.5e-3 < bv[-1] < 5.5e-3
    assert 'inlet/waveform rejected' in out and 'has a heart' in out
    # flow_scale scales a prescribed inflow: refused, pointing to the heart's own actions
    assert not refused.successful and 'contractility' in refused.reason


def test_adult_node_publishes_the_bedside_monitor_and_exports_wfdb(listener, tmp_path):
    """ECG, arterial line and PPG from the node: one message per sample on its time grid,
    beats, pulse arrival; the log exported as WFDB reads back equal within quantisation."""
    wfdb = pytest.importorskip('wfdb')
    from hemo_ros.bedside.record import signal_unit
    from hemo_ros.cli import main
    log = tmp_path / 'bed.mcap'
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos(100))
    listener.subscribe('/network', String, qos.latched_qos())
    params = {'case': str(CASES / 'adult_live.yaml'), 'realtime': False, 'settle': False,
              'max_sim_time': 4.0, 'mcap_path': str(log)}
    with NodeProcess(params, tmp_path / 'node.log'):
        listener.wait_for(lambda: _finished(listener), 240, 'the node to finish')
    net = json.loads(listener.messages('/network')[-1][1].data)
    monitor = net['topics']['monitor']
    assert monitor['II'] == 'monitor/ecg' and monitor['rates_hz'] == {
        'II': 500.0, 'ABP': 125.0, 'PLETH': 125.0}
    data = read_mcap(log)
    stamps = {}
    for topic, rate in (('monitor/ecg', 500), ('monitor/abp', 125), ('monitor/pleth', 125)):
        ns = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                       for _, _, m in data['/' + topic]])
        assert 3.9 * rate < ns.size <= 4.0 * rate + 2
        assert np.all(np.abs(np.diff(ns) - 1e9 / rate) <= 1)     # every sample, on its grid
        stamps[topic] = ns
    ecg = np.array([m.position[0] for _, _, m in data['/monitor/ecg']])
    assert 0.9e-3 < ecg.max() < 1.6e-3 and -0.6e-3 < ecg.min() < -0.2e-3      # volts
    r_peaks = [m for _, _, m in data['/monitor/r_peak']]
    assert len(r_peaks) >= 4 and {h.frame_id for h in r_peaks} == {'N'}
    pat = [m.data for _, _, m in data['/vitals/pulse_arrival_time']]
    assert len(pat) >= 3 and all(0.15 < p < 0.3 for p in pat)
    assert main(['export', str(log), '--format', 'wfdb', '--out-dir', str(tmp_path / 'wf'),
                 '--probe', 'brachial']) == 0
    rec = wfdb.rdrecord(str(tmp_path / 'wf' / 'bed'), smooth_frames=False)
    assert rec.sig_name == ['II', 'ABP', 'PLETH', 'brachial/p']
    for k, (name, topic) in enumerate((('II', 'monitor/ecg'), ('ABP', 'monitor/abp'),
                                       ('PLETH', 'monitor/pleth'))):
        unit, si, resolution = signal_unit(name)
        logged = np.array([getattr(m, 'fluid_pressure', None) or m.position[0]
                           for _, _, m in data['/' + topic]]) / si
        got = rec.e_p_signal[k]
        first = int(np.searchsorted(stamps[topic], stamps['monitor/abp'][0]))
        assert np.max(np.abs(got - logged[first:first + got.size])) <= resolution + 1e-9
    ann = wfdb.rdann(str(tmp_path / 'wf' / 'bed'), 'atr')
    assert ann.fs == 500 and len(ann.sample) >= len(r_peaks) - 1
