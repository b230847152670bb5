"""hemo_node on a case with an axisymmetric vessel (real subprocess, observed from a listener).

The common carotid (Boileau et al. 2015 benchmark 2) with ``model: axisymmetric``, written to
tmp_path at a coarse resolution (8 x 6 elements, dt = 2 ms) so it runs faster than real time on
a shared core. The node must publish the wall shear stress along the segment and the velocity
profile at each probe as standard messages, describe them on the latched ``network`` topic, and
publish the same numbers as the offline CoupledSimulation.
"""
import json

import numpy as np
import pytest

pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

from hemo_ros.axisym.coupled import CoupledSimulation  # noqa: E402
from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.patient.model import build_model as make_simulation  # noqa: E402
from hemo_ros.ros import qos  # noqa: E402

from ros_helpers import (  # noqa: E402
    REPO,
    START_DELAY_S,
    Listener,
    NodeProcess,
    diagnostics_values,
    positions_in_log,
    read_mcap,
)

DT = 2e-3
CASE = f"""\
name: carotid_axisymmetric_test
description: "Boileau 2015 common carotid, axisymmetric, coarse (node test)"
blood: {{density: 1060.0, viscosity: 4.0e-3, model: newtonian}}
solver: {{dt: {DT}, theta: 0.5}}
vessels:
  - name: cca
    source: 1
    target: 2
    length: 0.126
    radius: 3.0e-3
    elements: 8
    model: axisymmetric
    radial_elements: 6
    wall: {{type: linear_elastic, E: 7.0e+5, thickness: 3.0e-4, poisson: 0.5,
           reference_pressure: 1.09e+4}}
inlets:
  - {{vessel: cca, type: flow, file: {REPO / 'config' / 'cases' / 'data' / 'cca_inlet.dat'}}}
outlets:
  - {{vessel: cca, type: windkessel3, R1: 2.4875e+8, C: 1.7529e-10, R2: 1.8697e+9}}
probes:
  - {{name: mid, vessel: cca, at: 0.5}}
  - {{name: outlet, vessel: cca, at: 1.0}}
"""


@pytest.fixture
def listener(ros_domain_id):
    node = Listener()
    yield node
    node.close()


def _diag(listener):
    msgs = listener.messages('/diagnostics')
    return diagnostics_values(msgs[-1][1]) if msgs else {}


def _value(msg):
    """The payload of a FluidPressure (a float) or a Float64MultiArray (an array)."""
    return msg.fluid_pressure if hasattr(msg, 'fluid_pressure') else np.asarray(msg.data)


def _offline(path, t_end, every):
    """{step: (wss, {probe: (r, u)}, {probe: p})} of the offline model at publish steps."""
    sim = make_simulation(load_case(path))
    assert isinstance(sim, CoupledSimulation)
    out = {}
    for k in range(round(t_end / DT) + 1):
        if k % every == 0:
            axi = sim.axisymmetric_outputs()['cca']
            out[k] = (axi['wall_shear_stress'], axi['profiles'],
                      {n: v[0] for n, v in sim.probe_values().items()})
        if k < round(t_end / DT):
            sim.step()
    return out


def test_axisymmetric_segment_publishes_wss_and_profiles(listener, tmp_path):
    """WSS (dim 'node') and u(r) (2 x N, 'channel' = [r, u]) arrive, are described on
    ``network``, and equal the offline CoupledSimulation to round-off."""
    path = tmp_path / 'carotid_axisymmetric.yaml'
    path.write_text(CASE)
    t_end, every = 0.4, 10
    topics = {'segments/cca/wall_shear_stress': Float64MultiArray,
              'probes/mid/velocity_profile': Float64MultiArray,
              'probes/outlet/velocity_profile': Float64MultiArray,
              'probes/mid/pressure': FluidPressure}
    for topic, kind in topics.items():
        listener.subscribe(topic, kind, qos.sensor_qos(1000))
    listener.subscribe('/diagnostics', DiagnosticArray, qos.reliable_qos())
    log = tmp_path / 'axisym.mcap'
    node = NodeProcess({'case': str(path), 'publish_rate_hz': 1 / (every * DT),
                        'segment_rate_hz': 1 / (every * DT), 'realtime': False,
                        'max_sim_time': t_end, 'start_delay_s': START_DELAY_S,
                        'mcap_path': str(log), 'settle': False},   # from rest, as offline
                       tmp_path / 'node.log')
    try:
        listener.wait_matched(30)
        listener.wait_for(lambda: _diag(listener).get('finished') == 'True', 60,
                          'the node to reach max_sim_time')
        listener.subscribe('network', String, qos.latched_qos())
        listener.wait_for(lambda: listener.messages('network'), 10, 'latched network')
    finally:
        assert node.stop() == 0, node.output()
    net = json.loads(listener.messages('network')[0][1].data)
    seg = {s['name']: s for s in net['segments']}['cca']
    assert seg['model'] == 'axisymmetric' and seg['radial_elements'] == 6
    assert net['topics']['segments']['cca']['wall_shear_stress'] == \
        'segments/cca/wall_shear_stress'
    assert net['topics']['velocity_profiles'] == {'mid': 'probes/mid/velocity_profile',
                                                  'outlet': 'probes/outlet/velocity_profile'}
    assert 'channel' in net['velocity_profile_layout'] and net['units']['velocity'] == 'm/s'
    ref = _offline(path, t_end, every)
    # the stamps are simulated time (realtime:=false): the log pairs every frame's topics by
    # stamp, and the same code on the same inputs equals the offline model to round-off
    rec = read_mcap(log)
    frames = {topic: {round(t * 1e-9 / DT): _value(d) for t, _, d in rec['/' + topic]}
              for topic in topics}
    for topic, by_step in frames.items():
        assert sorted(by_step) == sorted(ref), topic          # every frame logged, once
    for k, (w_ref, prof_ref, p_ref) in ref.items():
        np.testing.assert_allclose(frames['probes/mid/pressure'][k], p_ref['mid'], rtol=1e-12)
        np.testing.assert_allclose(frames['segments/cca/wall_shear_stress'][k], w_ref,
                                   rtol=1e-10, atol=1e-12)
        for probe in ('mid', 'outlet'):
            r, u = frames[f'probes/{probe}/velocity_profile'][k].reshape(2, -1)
            np.testing.assert_allclose(r, prof_ref[probe][0], rtol=1e-12)
            np.testing.assert_allclose(u, prof_ref[probe][1], rtol=1e-10, atol=1e-12)
    # what the listener received is what was logged, in order, and most of it: best effort
    # on localhost with a 1000-deep queue: 21 of 21 in each of 6 runs; allow 10 % lost
    for topic in topics:
        got = listener.messages(topic)
        positions_in_log([_value(m) for _, m in got],
                         [frames[topic][k] for k in sorted(frames[topic])])
        print(f'{topic}: received {len(got)} of {len(ref)} frames')
        assert len(got) >= 0.9 * len(ref), f'{topic}: {len(got)} of {len(ref)} frames'
    (dim,) = listener.messages('segments/cca/wall_shear_stress')[-1][1].layout.dim
    assert (dim.label, dim.size) == ('node', len(seg['z']))
    prof = listener.messages('probes/mid/velocity_profile')
    d0, d1 = prof[-1][1].layout.dim
    assert (d0.label, d0.size, d1.label) == ('channel', 2, 'sample')
    r, u = np.asarray(prof[-1][1].data).reshape(2, -1)
    assert r[0] == 0.0 and u[-1] == 0.0 and np.all(np.diff(r) > 0)   # axis to wall, no slip
