"""Case-file front end of the axisymmetric model (hemo_ros.axisym.case).

Builds from the shipped carotid case and from small programmatic cases; checks the steady
resistance outlet against Poiseuille, the CSV / npz / PNG outputs against the run itself,
and that bad cases raise ValueError naming the problem.
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.axisym import WindkesselOutlet
from hemo_ros.axisym.case import (
    axisym_from_case,
    case_probes,
    refine_profile,
    run_axisym_periodic,
    run_case_axisymmetric,
)
from hemo_ros.case import (
    Blood,
    Case,
    Inlet,
    Outlet,
    Probe,
    SolverSettings,
    Vessel,
    Wall,
    load_case,
)
from hemo_ros.io.cycles import load_cycle, save_cycle, write_axisym_csv
from hemo_ros.plotting import plot_profiles

CAROTID = Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'common_carotid.yaml'
MU, RHO, R0, L = 4.0e-3, 1060.0, 3.0e-3, 0.05


def tube_case(q=5e-6, outlet=None, theta=0.5, dt=2e-3, vessels=1):
    """Straight elastic tube (carotid wall) with a constant inflow, built without a file."""
    wall = Wall(E=7.0e5, thickness=3.0e-4, poisson=0.5, reference_pressure=1.2e4)
    ves = tuple(Vessel(f'v{k}', L, R0, R0, 4, str(k), str(k + 1), wall) for k in range(vessels))
    t = np.linspace(0.0, 1.0, 8, endpoint=False)
    inlet = Inlet('v0', tuple(t), tuple(np.full(t.size, q)), 1.0)
    outlet = outlet or Outlet(f'v{vessels - 1}', 'resistance', R1=1.2e4 / q)
    return Case('tube', Blood(RHO, MU), ves, (inlet,), (outlet,),
                (Probe('mid', 'v0', 0.5),), SolverSettings(dt=dt, theta=theta))


def test_builds_the_carotid_from_the_shipped_case():
    case = load_case(CAROTID)
    v = axisym_from_case(case, n_r=4)
    cv = case.vessels[0]
    assert v.mesh.n_z == cv.elements and v.mesh.length == cv.length
    # the wall law is referenced to r = 3 mm at 10.9 kPa (the case's reference pressure)
    np.testing.assert_allclose(v.wall.A_ref, np.pi * cv.radius_proximal ** 2, rtol=1e-14)
    o = case.outlets[0]
    assert isinstance(v.outlet, WindkesselOutlet)
    assert (v.outlet.R1, v.outlet.C, v.outlet.R2) == (o.R1, o.C, o.R2)
    # the inlet is the 1D model's periodic spline: it interpolates the table's samples
    inlet = case.inlets[0]
    for t, q in list(zip(inlet.t, inlet.values))[::37]:
        assert v.inlet.flow(t) == pytest.approx(q, rel=1e-12, abs=1e-18)
    # rest state at mean inflow times (R1 + R2): the 1D model's initial-pressure estimate
    q_mean = np.trapezoid(inlet.values, inlet.t) / inlet.period
    assert np.mean(v.pressure) == pytest.approx(q_mean * (o.R1 + o.R2), rel=2e-2)
    assert case_probes(case, v) == {'inlet': 0.0, 'mid': 0.5 * cv.length, 'outlet': cv.length}


def test_steady_flow_with_resistance_outlet_matches_poiseuille():
    Q = 5e-6
    case = tube_case(Q, theta=1.0, dt=0.5)
    v = axisym_from_case(case, n_r=4, newton_tol=1e-9)   # round-off floor ~3e-11
    # backward Euler is L-stable and its steady state does not depend on dt: 40 steps of
    # 0.5 s damp the slowest viscous mode (rate 5.8 nu/R^2 = 2.4/s) by 2.2^-40 ~ 1e-14
    v.run(20.0)
    exact_drop = 8.0 * MU * L * Q / (np.pi * R0 ** 4)
    # resistance outlet p = p_ven + R Q is imposed weakly (traction); the collocated nodal
    # pressure of the equal-order u-p pair meets it to a small fraction of the axial drop
    # (measured 2.7e-5 of it): bound 3e-4 of the drop
    assert v.pressure[-1] == pytest.approx(case.outlets[0].R1 * Q, abs=3e-4 * exact_drop)
    np.testing.assert_allclose(v.flow, Q, rtol=1e-7)
    # the wall dilates by < 1e-4 over the small drop (K = 9.3e4 Pa, drop 3.5 Pa), so the
    # drop is Poiseuille's at the reference radius to that order (measured 2.3e-5): bound 2e-4
    drop = v.pressure[0] - v.pressure[-1]
    assert drop == pytest.approx(exact_drop, rel=2e-4)


def test_run_writes_csv_profiles_and_plot(tmp_path):
    case = load_case(CAROTID)
    cyc = run_case_axisymmetric(case, n_r=4, n_z=4, dt=5e-3, cycles=2)
    assert cyc.cycles == 2 and len(cyc.errors) == 2 and np.isinf(cyc.errors[0][0])
    nt = int(round(1.1 / 5e-3))
    assert cyc.t.shape == (nt,) and cyc.p.shape == (nt, cyc.z.size)
    assert cyc.u.shape == (nt, 3, cyc.eta.size) and np.all(cyc.u[:, :, -1] == 0.0)
    csv = tmp_path / 'run.csv'
    write_axisym_csv(csv, cyc)
    header = csv.read_text().splitlines()[0].split(',')
    # the 1D `hemo-sim run` columns (t, NAME/p, NAME/q, NAME/A) plus NAME/wss per probe
    assert header == ['t'] + [f'{n}/{k}' for n in ('inlet', 'mid', 'outlet')
                              for k in ('p', 'q', 'A', 'wss')]
    data = np.loadtxt(csv, delimiter=',', skiprows=1)
    mid = cyc.at_probe('mid')
    for j, k in enumerate(('p', 'q', 'A', 'wss')):
        np.testing.assert_allclose(data[:, 5 + j], mid[k], rtol=1e-9)   # %.10g round trip
    # the inlet probe carries the prescribed flow (to the Newton tolerance, 1e-6)
    q_in = np.array([cyc.q[0, 0]] + [case_flow(case, t) for t in cyc.t[1:]])
    np.testing.assert_allclose(data[:, 2], q_in, rtol=1e-5)
    save_cycle(tmp_path / 'run.npz', cyc)
    back = load_cycle(tmp_path / 'run.npz')
    np.testing.assert_array_equal(back.u, cyc.u)
    assert back.probe_names == cyc.probe_names and back.period == cyc.period
    png = plot_profiles(back, tmp_path / 'profiles.png')
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def case_flow(case, t):
    """Inlet flow of the axisymmetric vessel built from ``case`` at time ``t`` [s]."""
    return axisym_from_case(case, n_r=1, n_z=1).inlet.flow(t)


def test_refined_profile_is_exact_for_a_parabola():
    eta = np.array([0.0, 0.3, 0.6, 0.8, 1.0])
    e, u = refine_profile(eta, 1.0 - eta ** 2)
    np.testing.assert_allclose(u, 1.0 - e ** 2, atol=1e-14)
    assert e[0] == 0.0 and e[-1] == 1.0 and np.all(np.diff(e) > 0.0)


def test_periodic_run_stops_when_periodic():
    case = tube_case(outlet=Outlet('v0', 'windkessel3', R1=2e8, C=1e-11, R2=2.2e9))
    v = axisym_from_case(case, n_r=2, n_z=2, dt=0.01)
    cyc = run_axisym_periodic(v, 1.0, {'mid': L / 2}, max_cycles=10, tol=1e-4)
    # constant inflow into R2 C = 0.022 s: periodic (steady) within a few beats
    assert cyc.converged and cyc.cycles < 10 and max(cyc.errors[-1]) < 1e-4
    np.testing.assert_allclose(cyc.at_probe('mid')['q'], 5e-6, rtol=1e-5)


def test_bad_cases_raise_value_error():
    with pytest.raises(ValueError, match='vessel_name'):
        axisym_from_case(tube_case(vessels=2))
    with pytest.raises(ValueError, match='exactly one inlet'):
        axisym_from_case(tube_case(vessels=2), 'v1')
    with pytest.raises(ValueError, match="'nope'"):
        axisym_from_case(tube_case(), 'nope')
    with pytest.raises(ValueError, match='non_reflecting'):
        axisym_from_case(tube_case(outlet=Outlet('v0', 'non_reflecting')))
    bad_wall = dataclasses.replace(tube_case().vessels[0],
                                   wall=Wall(kind='no_such_wall', E=1e5, thickness=1e-4))
    with pytest.raises(ValueError, match='no_such_wall'):
        axisym_from_case(dataclasses.replace(tube_case(), vessels=(bad_wall,)))
    v = axisym_from_case(tube_case(), n_r=1, n_z=1, dt=0.3)
    with pytest.raises(ValueError, match='divide'):
        run_axisym_periodic(v, 1.0, {'mid': L / 2})


def test_cli_command_functions(tmp_path):
    import argparse

    from hemo_ros.cli import cmd_profiles_plot, cmd_run_axisymmetric
    out = tmp_path / 'cca.csv'
    args = argparse.Namespace(case=str(CAROTID), dt=5e-3, cycles=1, probe=[], out=str(out),
                              vessel=None, n_r=2, n_z=2)
    assert cmd_run_axisymmetric(args) == 0
    npz = tmp_path / 'cca.csv.profiles.npz'
    assert out.exists() and npz.exists()
    assert load_cycle(npz).u.shape == (220, 3, 5)
    png = tmp_path / 'p.png'
    assert cmd_profiles_plot(argparse.Namespace(source=str(npz), out=str(png), phases=4)) == 0
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
