"""hemo_node on a case with an axisymmetric vessel (real subprocess, observed from a listener).

The common carotid (Boileau et al. 2015 benchmark 2) with ``model: axisymmetric``, written to
tmp_path at a coarse resolution (8 x 6 elements, dt = 2 ms) so it runs faster than real time on
a shared core. The node must publish the wall shear stress along the segment and the velocity
profile at each probe as standard messages, describe them on the latched ``network`` topic, and
publish the same numbers as the offline CoupledSimulation.
"""
import json
import time

import numpy as np
import pytest

pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from sensor_msgs.msg import FluidPressure  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.io import messages  # noqa: E402
from hemo_ros.ros import qos  # noqa: E402
from hemo_ros.solver.coupled import CoupledSimulation  # noqa: E402
from hemo_ros.solver.model import build_model as make_simulation  # noqa: E402

from ros_helpers import REPO, Listener, NodeProcess, diagnostics_values  # noqa: E402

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
    node = NodeProcess({'case': str(path), 'publish_rate_hz': 1 / (every * DT),
                        'segment_rate_hz': 1 / (every * DT), 'realtime': False,
                        'max_sim_time': t_end, 'start_delay_s': 2.0}, tmp_path / 'node.log')
    try:
        listener.wait_for(lambda: _diag(listener).get('finished') == 'True', 60,
                          'the node to reach max_sim_time')
        time.sleep(0.3)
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
    wss = listener.messages('segments/cca/wall_shear_stress')
    prof = listener.messages('probes/mid/velocity_profile')
    assert len(wss) >= 10 and len(prof) >= 10 and listener.messages('probes/outlet/'
                                                                    'velocity_profile')
    # the stamps are simulated time (realtime:=false); locate each sample by its arrival
    # order against the probe pressure stamps published in the same frame
    stamps = [round(messages.stamp_ns(m.header.stamp) * 1e-9 / DT)
              for _, m in listener.messages('probes/mid/pressure')]
    for _, msg in listener.messages('probes/mid/pressure'):
        k = round(messages.stamp_ns(msg.header.stamp) * 1e-9 / DT)
        np.testing.assert_allclose(msg.fluid_pressure, ref[k][2]['mid'], rtol=1e-12)
    (dim,) = wss[-1][1].layout.dim
    assert (dim.label, dim.size) == ('node', len(seg['z']))
    d0, d1 = prof[-1][1].layout.dim
    assert (d0.label, d0.size, d1.label) == ('channel', 2, 'sample')
    # same code, same inputs: equal to round-off, in the same order as the offline frames
    # (sensor QoS with a 1000-deep queue on localhost drops nothing here)
    assert len(wss) == len(stamps)
    for (_, w), (_, p), k in zip(wss, prof, stamps):
        np.testing.assert_allclose(w.data, ref[k][0], rtol=1e-10, atol=1e-12)
        r, u = np.asarray(p.data).reshape(2, -1)
        np.testing.assert_allclose(r, ref[k][1]['mid'][0], rtol=1e-12)
        np.testing.assert_allclose(u, ref[k][1]['mid'][1], rtol=1e-10, atol=1e-12)
    r, u = np.asarray(prof[-1][1].data).reshape(2, -1)
    assert r[0] == 0.0 and u[-1] == 0.0 and np.all(np.diff(r) > 0)   # axis to wall, no slip
