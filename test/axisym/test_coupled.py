"""Axisymmetric vessels inside 1D networks (hemo_ros.axisym.coupled).

Figures measured on this machine (``pytest -s`` prints them):

* chain a - b - c (three 4.2 cm carotid-like vessels, parabolic 1D profile), b axisymmetric
  vs all 1D, second beat, relative RMS (p to its mean, q to its peak): p 0.086 / 0.034 /
  0.022 %, q 0.022 / 0.064 / 0.066 % at a, b, c mid; identical to 3 digits at dt = 1 ms,
  so it is the models' difference (profile physics), not time or coupling error. 3.1
  coupling iterations per step on average (max 5).
* interfaces: flow continuity to round-off, pressure mismatch < 1e-3 Pa (the tolerance);
  the axisymmetric *nodal* end pressure differs from the weakly imposed traction by up to
  40 Pa (start-up wave front; 34 Pa later, 8 Pa RMS) with 4 axial elements, 8.7 and 1.9 Pa
  with 8 and 16: the axisymmetric model's own discretisation error, second order in h.
* aortic bifurcation (the benchmark's walls, issue 12), parent axisymmetric, dt = 2 ms,
  periodic after 12 beats (the coupled model has no beat extrapolation), vs the 3D
  reference (Boileau et al. 2015, benchmark 4), best-shift measure: p 0.43 / 0.46 / 0.54 %,
  q 0.85 / 1.15 / 0.63 % (aorta mid, junction, iliac mid); the paper's eq 10 / 12: p 0.47 /
  0.50 / 0.52 %, q 0.85 / 1.15 / 0.68 % (0.40 / 0.43 / 0.45 % periodic to 1e-4,
  bench/validation.py --coupled); the all-1D model 0.38 / 0.42 / 0.45 % in eq 10
  (test_network_benchmarks.py).
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.axisym.case import axisym_from_case
from hemo_ros.axisym.coupled import COUPLING_TOL, CoupledSimulation
from hemo_ros.case import case_from_dict, load_case
from hemo_ros.numerics.newton import SolverDivergence
from hemo_ros.oned.simulation import Simulation
from hemo_ros.patient.model import build_model as make_simulation
from hemo_ros.patient.runner import run_periodic
from hemo_ros.validation import BOILEAU_LAGS, boileau_errors, rms_errors

from cases1d import reference_file

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'
PERIOD = 1.0
DT = 2e-3
# (pressure, flow) RMS error bounds of the axisymmetric-parent bifurcation vs 3D (best-shift
# measure), about 10 % above p 0.43 / 0.46 / 0.54 %, q 0.85 / 1.15 / 0.63 % (measured with the
# benchmark's walls, issue 12; with openBF's stiffer zero-pressure walls it was p 0.97 / 0.95 /
# 0.92 %, q 0.52 / 0.45 / 1.05 %); the published-level 2 % / 5 % stay as the looser statement
AXI_PARENT_REGRESSION = {'aorta_mid': (0.0048, 0.0094), 'junction': (0.0051, 0.0127),
                         'iliac_mid': (0.0060, 0.0070)}


def _chain(middle: str = '1d', dt: float = DT, first: str = '1d') -> 'Case':  # noqa: F821
    """Three carotid-like vessels (R = 3 mm, E = 700 kPa, h = 0.3 mm; Boileau 2015 benchmark
    2 values) in series, 4.2 cm each, with the carotid Windkessel and a smooth pulse inlet."""
    t = np.linspace(0.0, PERIOD, 101)
    q = 4e-6 + 8e-6 * np.exp(-((t - 0.25) / 0.07) ** 2)
    wall = {'type': 'linear_elastic', 'E': 7e5, 'thickness': 3e-4, 'reference_pressure': 1.09e4}
    vessels = []
    for name, s, tg in (('a', 1, 2), ('b', 2, 3), ('c', 3, 4)):
        v = {'name': name, 'source': s, 'target': tg, 'length': 0.042, 'radius': 3e-3,
             'elements': 4, 'profile': {'type': 'parabolic'}, 'wall': wall}
        model = {'a': first, 'b': middle}.get(name, '1d')
        if model != '1d':
            v['model'] = model
        vessels.append(v)
    return case_from_dict({
        'name': 'chain', 'blood': {'density': 1060.0, 'viscosity': 4e-3},
        'solver': {'dt': dt, 'theta': 0.5}, 'vessels': vessels,
        'inlets': [{'vessel': 'a', 'type': 'flow', 'period': PERIOD,
                    'table': np.c_[t, q].tolist()}],
        'outlets': [{'vessel': 'c', 'type': 'windkessel3', 'R1': 2.4875e8, 'C': 1.7529e-10,
                     'R2': 1.8697e9}],
        'probes': [{'name': f'{n}_mid', 'vessel': n, 'at': 0.5} for n in 'abc']})


@pytest.fixture(scope='module')
def chain_run():
    """Two beats of the all-1D and the coupled chain side by side (second beat recorded)."""
    one_d, coupled = Simulation(_chain()), CoupledSimulation(_chain('axisymmetric'))
    one_d.reset(steady=False)        # the coupled model's start: uniform pressure at rest
    n = round(PERIOD / DT)
    rec, interfaces, infos = {'1d': [], 'axi': []}, [], []
    for k in range(2 * n):
        one_d.step()
        infos.append(coupled.step())
        interfaces.append(coupled.interface_state())
        if k >= n:
            for key, sim in (('1d', one_d), ('axi', coupled)):
                pv = sim.probe_values()
                rec[key].append([pv[name] for name in sim.probe_names])
    return {k: np.array(v) for k, v in rec.items()}, interfaces, infos, coupled


def test_chain_axisymmetric_middle_agrees_with_all_1d(chain_run):
    """p and q at the three midpoints within 0.2 % / 0.25 % RMS of the all-1D chain.

    With the parabolic 1D profile the models differ only by the profile physics (evolving
    Womersley-like profile, its friction and momentum flux). On the carotid alone the same
    two models differ by 0.07 % (p) and 0.10-0.12 % (q) (test_axisym_carotid.py); the bounds
    are twice that, and far below the 1D-vs-3D errors (~1 %), so a coupling error of that
    order (e.g. a lost or doubled interface flow) fails the test.
    """
    rec = chain_run[0]
    for j, name in enumerate(('a_mid', 'b_mid', 'c_mid')):
        p1, q1 = rec['1d'][:, j, 0], rec['1d'][:, j, 1]
        p2, q2 = rec['axi'][:, j, 0], rec['axi'][:, j, 1]
        ep = np.sqrt(np.mean((p2 - p1) ** 2)) / np.mean(p1)
        eq = np.sqrt(np.mean((q2 - q1) ** 2)) / np.max(np.abs(q1))
        print(f'{name}: axisymmetric middle vs all 1D: p {100 * ep:.3f} %, q {100 * eq:.3f} %')
        assert ep < 2e-3 and eq < 2.5e-3, name


def test_chain_interfaces_conserve_mass_and_pressure_every_step(chain_run):
    """At every step: q continuous to round-off, p to the coupling tolerance."""
    _, interfaces, infos, _ = chain_run
    worst_q = worst_p = worst_nodal = 0.0
    for step in interfaces:
        for itf in step:
            (vessel, p1d, f1d), = itf['ends']
            worst_q = max(worst_q, abs(itf['axi_flow'] + f1d))       # both flows into node
            worst_p = max(worst_p, abs(p1d - itf['P']))
            worst_nodal = max(worst_nodal, abs(p1d - itf['axi_pressure']))
    q_peak = 1.2e-5
    print(f'interfaces: max |sum q| {worst_q:.2e} m^3/s, max |p_1D - P| {worst_p:.2e} Pa, '
          f'max |p_1D - p_axi nodal| {worst_nodal:.2f} Pa; coupling iterations mean '
          f'{np.mean([i.coupling_iterations for i in infos]):.2f}')
    assert worst_q < 1e-10 * q_peak              # the 1D flows are set to the axisymmetric ones
    assert worst_p < COUPLING_TOL
    # the nodal pressure is the wall law's, the imposed one a weak traction: they differ by
    # the axisymmetric model's discretisation error, second order in the axial element size
    # (max over the first beat 40 / 8.7 / 1.9 Pa with 4 / 8 / 16 elements of this vessel);
    # bound 0.5 % of the 11 kPa mean pressure for the 4 elements used here
    assert worst_nodal < 55.0
    assert all(i.interface_residual < COUPLING_TOL for i in infos)
    assert np.mean([i.coupling_iterations for i in infos]) < 4.0


def test_chain_simulation_api(chain_run):
    """Segments, positions, fields, topology and axisymmetric outputs of the coupled chain."""
    sim = chain_run[3]
    assert sim.segment_names == ('a', 'b', 'c') and sim.probe_names == ('a_mid', 'b_mid', 'c_mid')
    p, q, A = sim.segment_fields('b')
    z = sim.segment_positions('b')
    assert p.shape == q.shape == A.shape == z.shape and z[-1] == pytest.approx(0.042)
    topo = sim.topology()
    assert [s['model'] for s in topo['segments']] == ['1d', 'axisymmetric', '1d']
    assert topo['coupling']['tolerance_pa'] == COUPLING_TOL
    out = sim.axisymmetric_outputs()['b']
    r, u = out['profiles']['b_mid']
    assert out['wall_shear_stress'].shape == z.shape and r[0] == 0.0 and u[-1] == 0.0
    # the profile carries the probe's flow: q = int 2 pi r u dr (trapezoid on 17 nodes)
    assert np.trapezoid(2 * np.pi * r * u, r) == pytest.approx(sim.probe_values()['b_mid'][1],
                                                               rel=0.02)


def test_save_restore_reproduces_steps():
    sim = CoupledSimulation(_chain('axisymmetric'))
    for _ in range(5):
        sim.step()
    state = sim.save_state()
    first = [sim.step() and sim.segment_fields('b')[0] for _ in range(3)][-1]
    sim.restore_state(state)
    assert sim.t == pytest.approx(5 * DT)
    again = [sim.step() and sim.segment_fields('b')[0] for _ in range(3)][-1]
    np.testing.assert_allclose(again, first, rtol=1e-9)


def test_failed_coupling_raises_solver_divergence_and_keeps_state():
    sim = CoupledSimulation(_chain('axisymmetric'), max_iterations=1)
    before = sim.segment_fields('a')[0]
    with pytest.raises(SolverDivergence) as err:
        sim.step()
    assert err.value.vessel == 'b' and err.value.quantity == 'interface pressure'
    assert sim.t == 0.0
    np.testing.assert_array_equal(sim.segment_fields('a')[0], before)


def test_make_simulation_and_restrictions():
    assert type(make_simulation(_chain())) is Simulation
    assert isinstance(make_simulation(_chain('axisymmetric')), CoupledSimulation)
    with pytest.raises(ValueError, match='no vessel with model: axisymmetric'):
        CoupledSimulation(_chain())
    with pytest.raises(ValueError, match="axisymmetric vessels 'a' and 'b' meet"):
        CoupledSimulation(_chain('axisymmetric', first='axisymmetric'))


def test_single_axisymmetric_vessel_equals_the_standalone_model():
    """The carotid alone (no 1D part) steps exactly as axisym_from_case's vessel."""
    case = load_case(CASES / 'common_carotid.yaml')
    vessel = dataclasses.replace(case.vessels[0], model='axisymmetric', elements=6,
                                 radial_elements=6)
    case = dataclasses.replace(case, vessels=(vessel,), solver=dataclasses.replace(
        case.solver, dt=DT, initial_pressure=1.1e4))
    sim = CoupledSimulation(case)
    ref = axisym_from_case(case, n_r=6, newton_tol=sim.axi['cca'].newton_tol)
    for _ in range(50):
        sim.step()
        ref.step()
    p, q, _ = sim.segment_fields('cca')
    np.testing.assert_allclose(p, ref.pressure, rtol=1e-10)
    np.testing.assert_allclose(q, ref.flow, rtol=1e-8, atol=1e-14)
    sim.set_inlet_override(5e-6)
    sim.step()
    assert sim.segment_fields('cca')[1][0] == pytest.approx(5e-6, rel=1e-10)


@pytest.mark.slow
def test_bifurcation_with_axisymmetric_parent_against_3d_reference():
    """Boileau (2015) benchmark 4 with the parent vessel axisymmetric (daughters 1D).

    The parent's distal end meets both daughters: its outflow is split between them at
    equal pressure (module hemo_ros.axisym.coupled, step 3). Acceptance as for the 1D model
    (issue 3): p RMS <= 2 % of the mean, q RMS <= 5 % of the peak, at dt = 2 ms (the 1D
    errors do not change from 1 to 10 ms, bench_networks.py). Figures: module docstring.
    """
    case = load_case(CASES / 'aortic_bifurcation.yaml')
    vessels = tuple(dataclasses.replace(v, model='axisymmetric') if v.name == 'parent' else v
                    for v in case.vessels)
    case = dataclasses.replace(case, vessels=vessels,
                               solver=dataclasses.replace(case.solver, dt=DT))
    sim = CoupledSimulation(case)
    res = run_periodic(sim)
    (itf,) = sim.interface_state()         # the parent's distal end meets d1 and d2
    assert [e[0] for e in itf['ends']] == ['d1', 'd2']
    assert abs(itf['axi_flow'] + sum(e[2] for e in itf['ends'])) < 1e-15
    assert max(abs(e[1] - itf['P']) for e in itf['ends']) < COUPLING_TOL
    assert res.converged, f'not periodic after {res.cycles} beats: {res.errors[-1]}'
    names = list(res.probe_names)
    for site, name in (('aorta_mid', 'B3D_AortaMid.txt'), ('junction', 'B3D_Junction.txt'),
                       ('iliac_mid', 'B3D_IliacMid.txt')):
        d = np.loadtxt(reference_file(f'boileau2015_ibif/{name}'))
        k = names.index(site)
        err = rms_errors(res.last.t, res.last.values[:, k, 0], res.last.values[:, k, 1],
                         d[:, 0], 1e3 * d[:, 1], 1e-6 * d[:, 2], case.inlets[0].period)
        print(f'{site}: axisymmetric parent vs 3D: p {100 * err.pressure:.2f} %, '
              f'q {100 * err.flow:.2f} % (shift {1e3 * err.shift:.0f} ms), '
              f'{res.cycles} beats')
        lag = BOILEAU_LAGS['aortic_bifurcation']
        paper = [boileau_errors(res.last.t, res.last.values[:, k, j], d[:, 0], scale * d[:, j + 1],
                                case.inlets[0].period, lag, pressure=(j == 0)).rms
                 for j, scale in ((0, 1e3), (1, 1e-6))]
        print(f'{site}: Boileau eq 10 / 12 RMS p {100 * paper[0]:.2f} %, q {100 * paper[1]:.2f} %')
        assert err.pressure <= 0.02 and err.flow <= 0.05, site
        assert abs(err.shift) <= 0.005
        # regression of what we reach: about 10 % above the measured figures (module
        # docstring), shifts 1 / 1 / 0 ms measured
        p_max, q_max = AXI_PARENT_REGRESSION[site]
        assert err.pressure <= p_max and err.flow <= q_max, (site, err)
        assert abs(err.shift) <= 0.002, (site, err)
