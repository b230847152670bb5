"""The shipped 37-artery case as Boileau et al. (2015) benchmark 5 prescribes it (issue 12).

Checked on the benchmark's own inputs (../shared/reference/matthys2007_37artery/
boileau2015_benchmark5_{mesh,inflow}.txt) and on physics: the in vitro measurements are
withheld from ../shared on purpose, as the independent check, and are not used here.
"""
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import load_case
from hemo_ros.importers.benchmark5 import OUTFLOW_PRESSURE, SITES
from hemo_ros.oned.network import P_, Q_
from hemo_ros.oned.periodic_start import steady_state
from hemo_ros.oned.simulation import Simulation
from hemo_ros.patient.runner import run_periodic

from cases1d import reference_file

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'


@pytest.fixture(scope='module')
def case():
    return load_case(CASES / 'matthys37.yaml')


@pytest.fixture(scope='module')
def table():
    return np.loadtxt(reference_file('matthys2007_37artery/boileau2015_benchmark5_mesh.txt'))


def test_geometry_and_terminals_are_the_benchmark_table(case, table):
    """Lengths, radii, thicknesses and the 16 terminal resistances (to 432.6 Pa) of the table."""
    by_name = {v.name: v for v in case.vessels}
    for seg, n1, n2, L, r_in, r_out, h, *_pwv, R in table:
        v = by_name[f'v{int(seg)}']
        assert (v.source, v.target) == (str(int(n1)), str(int(n2)))
        assert (v.length, v.radius_proximal, v.radius_distal, v.wall.thickness) == \
            (L, r_in, r_out, h)
    terminals = {f'v{int(s)}': R * 1e9 for s, R in zip(table[:, 0], table[:, 9]) if R > 0}
    assert {o.vessel: o.R1 for o in case.outlets} == pytest.approx(terminals, rel=1e-12)
    assert all(o.kind == 'resistance' and o.venous_pressure == OUTFLOW_PRESSURE
               for o in case.outlets)
    assert (case.blood.density, case.blood.viscosity) == (1050.0, 2.5e-3)
    assert set(SITES) <= {p.name for p in case.probes}


def test_wall_law_gives_the_table_pulse_wave_velocities(case, table):
    """c = sqrt(A/rho dp/dA) at rest equals the table's PWV at each segment's two ends.

    Inlet: exact (E is set from it; 1e-6 for the rounding of E to 0.1 Pa). Outlet: the
    elastic law with one E h per segment gives c ~ r^(-1/2); the table agrees to 0.29 %
    (measured worst), bound 0.5 %.
    """
    sim = Simulation(case)
    A = sim.walls.A_ref
    c = np.sqrt(A * sim.walls.elastic_slope(A) / case.blood.density)
    worst_out = 0.0
    for seg, *_geo, c_in, c_out, _R in table:
        m = sim.mesh.vessels[f'v{int(seg)}']
        assert c[m.first] == pytest.approx(c_in, rel=1e-6)
        worst_out = max(worst_out, abs(c[m.last] / c_out - 1.0))
    print(f'worst outlet PWV error {worst_out:.2%}')
    assert worst_out < 0.005


def test_inflow_is_the_benchmark_fourier_series(case):
    """The inlet table is the series of boileau2015_benchmark5_inflow.txt, evaluated here by
    the file's own expression (numpy), period 0.827 s, mean 3.1199 l/min = 51.998 ml/s."""
    text = reference_file('matthys2007_37artery/boileau2015_benchmark5_inflow.txt').read_text()
    expr = next(line for line in text.splitlines() if line.startswith('inflow='))[7:]
    inlet = case.inlets[0]
    t = np.array(inlet.t)
    ml_s = eval(expr, {'PI': np.pi, 'T': 0.827, 't': t, 'sin': np.sin})   # noqa: S307
    np.testing.assert_allclose(np.array(inlet.values), ml_s * 1e-6, rtol=0, atol=1e-12)
    assert inlet.period == pytest.approx(0.827)
    assert np.mean(np.array(inlet.values)[:-1]) == pytest.approx(3.1199e-3 / 60, rel=1e-9)


@pytest.mark.slow
def test_periodic_mean_pressures_follow_the_resistances(case):
    """Mean pressure = mean flow x resistance + outflow pressure, in the periodic beat.

    Against the steady resistive solution at the mean inflow (periodic_start.steady_state:
    terminals R to 432.6 Pa in series with every segment's Poiseuille resistance, gamma =
    9): the mean pressure at each probe agrees to 0.3 % (measured worst 0.11 %: the
    convective and compliance nonlinearities of the pulsatile flow), the mean flows to 1 %
    (measured 0.19 %; the mass balance over the beat is in test_network_benchmarks).
    Measured (periodic after 6 beats, dt = 1 ms): aortic arch II 10.52-15.03 kPa (mean
    12.69), right anterior tibial 9.03-15.75 kPa (mean 11.63). (The withheld in vitro
    data, not this test, judge whether
    they are right.)
    """
    sim = Simulation(case)
    x_steady = steady_state(sim)
    res = run_periodic(sim)
    assert res.converged
    worst_p = worst_q = 0.0
    for k, name in enumerate(res.probe_names):
        probe = next(p for p in case.probes if p.name == name)
        m = sim.mesh.vessels[probe.vessel]
        mid = (m.first + m.last) // 2
        p_mean = res.last.values[:, k, 0].mean()
        q_mean = res.last.values[:, k, 1].mean()
        worst_p = max(worst_p, abs(p_mean / x_steady[3 * mid + P_] - 1.0))
        worst_q = max(worst_q, abs(q_mean / x_steady[3 * mid + Q_] - 1.0))
    print(f'worst mean pressure {worst_p:.2%}, mean flow {worst_q:.2%} vs the steady solution')
    assert worst_p < 0.003 and worst_q < 0.01
