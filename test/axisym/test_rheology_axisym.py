"""Non-Newtonian blood in the axisymmetric model: steady validation, limits, Newton, study.

The viscosity follows the local shear rate |du/dr| inside the axisymmetric Newton iteration
(hemo_ros.axisym). Checked here through the axisymmetric solver itself:

* power law (n = 0.6, 1.3), near-rigid tube, prescribed flow, resistance outlet: u(r), the
  pressure drop and the wall shear stress against the analytic solution, on 2..16 radial
  elements. Measured max profile errors (relative to the peak velocity) n = 0.6: 3.7e-3,
  6.2e-4, 9.9e-5, 1.6e-5 (order 2.6); n = 1.3: 5.8e-3, 1.7e-3, 5.0e-4, 1.5e-4 (order 1.77).
  Both orders are 1 + 1/n, the regularity of u ~ 1 - (r/R)^(1 + 1/n) at the axis, which
  limits the quadratic elements there. Pressure drop error 1.1e-6 / 8.3e-7 at 8 elements
  (the floor of the 1e-7 wall strain).
* Carreau (Cho & Kensey defaults), pressure-driven (no imposed profile): u(r), q and the wall
  shear stress against rheology_pipe.pipe_flow (independent composite-Gauss integration of
  the radial equation). Profile errors 2.8e-3, 1.1e-3, 1.7e-4, 1.2e-5 on 2..16 elements.
* Casson (regularised yield stress), pressure-driven with the yield radius at 0.5 R and
  0.2 R: the core r < r_y moves nearly as a plug (velocity drop across it 4-5 % and
  0.15 % of u(0), against 25 % and 4 % for a parabola) and the profile agrees with
  pipe_flow to 4e-4 (8 elements).
* Newtonian limits: power law n = 1 and Casson tau_y = 0 reproduce the Newtonian run to
  round-off; Carreau, Carreau-Yasuda and Cross with lambda -> 0 converge to it as lambda^2,
  lambda^a and lambda^m (the leading term of each law).
* Newton (full Newton, reuse_jacobian=False, newton_tol 1e-10), pulsatile carotid-like
  compliant vessel (8 x 6 elements, dt = 2 ms): mean iterations per step 3.00 Newtonian,
  3.83 Carreau, 3.65 Carreau-Yasuda, 3.12 Cross, 4.80 power law, 3.08 Casson; observed
  order of the first updates log(e3/e2) / log(e2/e1): 1.80 Newtonian (the limit of double
  precision: the third update is 7e-11), 1.78 Carreau, 2.36 Carreau-Yasuda, 2.73 Cross,
  1.94 power law, 1.73 Casson. Casson converges from a developed flow but the undamped
  iteration stalls from rest (see hemo_ros/studies/rheology_axisym.py), so it starts from a
  Newtonian state here.
"""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse.linalg import splu

from hemo_ros.axisym import (
    AxisymmetricMesh,
    AxisymmetricVessel,
    FlowInlet,
    PressureBoundary,
    WindkesselOutlet,
)
from hemo_ros.case import load_case
from hemo_ros.cli import build_parser
from hemo_ros.laws.blood import (
    CarreauBlood,
    CarreauYasudaBlood,
    CassonBlood,
    CrossBlood,
    NewtonianBlood,
    PowerLawBlood,
)
from hemo_ros.laws.rheology_pipe import pipe_flow
from hemo_ros.laws.wall import TubeLaw
from hemo_ros.studies import study_result
from hemo_ros.studies.common import read_waveforms_csv

RHO, R0, MU = 1060.0, 3.0e-3, 4.0e-3
CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'


def rigid_wall(mesh, stiffness=1e12):
    """Near-rigid thin-wall law: dR/R = p / (2 K) < 1e-8 for p < 1e4 Pa."""
    n = mesh.n_zn
    return TubeLaw(np.full(n, np.pi * R0 ** 2), np.full(n, stiffness), np.zeros(n))


def compliant_wall(mesh):
    """Carotid wall K = E h / (R (1 - nu^2)), E = 700 kPa, h = 0.3 mm, R = 3 mm (Boileau 2015)."""
    n = mesh.n_zn
    return TubeLaw(np.full(n, np.pi * R0 ** 2), np.full(n, 9.33e4), np.full(n, 13e3))


def carotid_like(blood, n_r=4, n_z=4, **kwargs):
    """12.6 cm compliant vessel, sinusoidal inflow around the carotid mean, carotid WK3."""
    mesh = AxisymmetricMesh(0.126, n_r, n_z, 2.0)

    def flow(t):
        return 6.5e-6 + 4e-6 * np.sin(2.0 * np.pi * t / 1.1)
    return AxisymmetricVessel(mesh, blood, compliant_wall(mesh), FlowInlet(flow, 'womersley', 1.1),
                              WindkesselOutlet(2.4875e8, 1.7529e-10, 1.8697e9), dt=2e-3,
                              initial_pressure=13e3, **kwargs)


def run_to_steady(v, t_end=30.0, dt_max=2.0):
    """Backward-Euler steps from dt = 1 ms growing by 1.5x to dt_max until t_end [s].

    The ramp starts the flow gently (the undamped Newton iteration stalls on an impulsive
    start with the Casson law) and reaches the steady state: the slowest viscous mode
    decays like exp(-5.8 nu t / R^2), t_end = 30 s is > 10 decay times for mu >= 3.45 mPa s.
    """
    while v.t < t_end:
        v.step()
        v.dt = min(1.5 * v.dt, dt_max)
    return v


def pressure_driven(blood, G, n_r, L=0.01):
    """Steady tube flow under G = -dp/dz [Pa/m], tractions at both ends, no imposed profile."""
    mesh = AxisymmetricMesh(L, n_r, 2)
    v = AxisymmetricVessel(mesh, blood, rigid_wall(mesh), PressureBoundary(lambda t: G * L / 2),
                           PressureBoundary(lambda t: -G * L / 2), dt=1e-3, theta=1.0,
                           reuse_jacobian=False, max_newton=30)
    return run_to_steady(v)


def rates(n_elements, err):
    """Observed orders between successive refinements (element size ~ 1 / n_elements)."""
    return -np.diff(np.log(err)) / np.diff(np.log(n_elements))


# ---------------------------------------------------------------------------- power law
@pytest.mark.parametrize('n', [0.6, 1.3])
def test_power_law_profile_pressure_drop_and_wss_are_analytic(n):
    K, Q, L, R_out = 0.035, 2e-6, 0.02, 1e9
    # gd_min = 1e-9 1/s: the Newtonian core it leaves changes u by < gd_min R = 3e-12 m/s
    blood = PowerLawBlood(consistency=K, flow_index=n, shear_rate_min=1e-9, density=RHO)
    G = 2.0 * K * (Q / (np.pi * n / (3 * n + 1) * R0 ** (3 + 1 / n))) ** n   # analytic q(G)

    def exact(r):
        return n / (n + 1) * (G / (2 * K)) ** (1 / n) * (R0 ** (1 + 1 / n) - r ** (1 + 1 / n))
    n_rs = np.array([2, 4, 8, 16])
    eu, ep, ew = [], [], []
    for n_r in n_rs:
        mesh = AxisymmetricMesh(L, n_r, 4)
        # prescribed flow Q carried by the analytic shape at the inlet section only; the
        # profile elsewhere, the pressures and the wall shear stress are computed
        # K = 1e10 Pa (strain p / 2K = 1e-7): the solver's pressure tolerance is relative to
        # 1e-6 A dp/dA = 2e-6 K, so a stiffer wall would leave ~0.05 Pa of iteration error
        v = AxisymmetricVessel(mesh, blood, rigid_wall(mesh, 1e10),
                               FlowInlet(lambda t: Q, lambda eta: 1.0 - eta ** (1 + 1 / n)),
                               WindkesselOutlet(0.0, 0.0, R_out), dt=1e-3, theta=1.0,
                               initial_pressure=Q * R_out, reuse_jacobian=False, max_newton=30)
        # dt <= 0.5 s: with 2 s steps the n = 1.3 iteration meets the round-off of the
        # 1e12 Pa wall in the pressure rows; 10 s are > 20 viscous decay times at mu >= 0.01
        run_to_steady(v, t_end=10.0, dt_max=0.5)
        err = 0.0
        for z in (L / 2, L):
            r, u = v.profile(z)
            err = max(err, np.max(np.abs(u - exact(r))) / exact(0.0))
        eu.append(err)
        ep.append(abs((v.pressure[0] - v.pressure[-1]) / (G * L) - 1.0))
        ew.append(abs(v.at(L / 2, v.wall_shear_stress()) / (G * R0 / 2) - 1.0))
        # the resistance outlet holds p = R q at the outlet, q = Q in the steady state
        assert v.pressure[-1] == pytest.approx(R_out * Q, rel=1e-6)
    print(f'power law n = {n}: profile errors {np.array(eu)}, pressure drop {np.array(ep)}, '
          f'WSS {np.array(ew)}')
    # the profile converges at the order 1 + 1/n of its regularity at the axis (measured
    # 2.57-2.65 for n = 0.6, 1.77-1.78 for n = 1.3)
    assert np.all(np.abs(rates(n_rs, eu) - (1 + 1 / n)) < 0.15)
    assert eu[2] < (2e-4 if n < 1 else 1e-3)       # measured 9.9e-5 / 5.0e-4 at 8 elements
    # pressure drop: 3e-4 / 4e-5 on 2 elements, then down to the 1e-6 floor of the wall
    # strain (drop ~ R^-(3n+1), strain p / 2K = 1e-7): measured 1.1e-6 / 8.3e-7 on 8
    assert ep[0] > 10 * ep[2] and max(ep[2:]) < 3e-6
    assert np.all(rates(n_rs, ew) > 1.8) and ew[2] < 2e-3   # second order; 8.7e-4 / 3.1e-4


# ---------------------------------------------------------------------------- Carreau
def test_carreau_steady_profile_matches_independent_pipe_integration():
    blood, G = CarreauBlood(density=RHO), 200.0   # carotid-scale gradient [Pa/m]
    n_rs = np.array([2, 4, 8, 16])
    eu, eq, ew = [], [], []
    for n_r in n_rs:
        v = pressure_driven(blood, G, n_r)
        r, u = v.profile(0.005)
        ref = pipe_flow(blood, G, R0, r)
        eu.append(np.max(np.abs(u - ref.u)) / ref.u.max())
        eq.append(abs(v.flow[2] / ref.flow_rate - 1.0))
        ew.append(abs(v.at(0.005, v.wall_shear_stress()) / ref.wall_shear_stress - 1.0))
    print(f'Carreau vs pipe_flow: profile {np.array(eu)}, flow {np.array(eq)}, '
          f'WSS {np.array(ew)}')
    # pipe_flow is accurate to ~1e-12 (test_blood_pipe.py): the differences are the FE
    # error, measured 2.8e-3, 1.1e-3, 1.7e-4, 1.2e-5 (profile), 1.5e-4 .. 5.7e-8 (flow)
    assert np.all(np.diff(np.log(eu)) < -0.5) and eu[2] < 3e-4 and eu[3] < 3e-5
    assert np.all(np.diff(np.log(eq)) < -1.0) and eq[2] < 3e-6
    assert np.all(rates(n_rs, ew) > 1.8) and ew[2] < 3e-4


# ---------------------------------------------------------------------------- Casson
@pytest.mark.parametrize('core', [0.5, 0.2])
def test_casson_core_below_the_yield_stress_moves_as_a_plug(core):
    blood = CassonBlood(density=RHO)
    G = 2.0 * blood.yield_stress / (core * R0)    # stress G r / 2 = tau_y at r = core R
    v = pressure_driven(blood, G, 8)
    r, u = v.profile(0.005)
    ref = pipe_flow(blood, G, R0, r)
    # profile including the core: measured 3.7e-4 / 2.0e-4 of u(0) on 8 elements
    assert np.max(np.abs(u - ref.u)) < 1e-3 * ref.u.max()
    assert v.flow[2] == pytest.approx(ref.flow_rate, rel=1e-4)
    # plug: the velocity drop across the core is a small fraction of that of a parabola with
    # the same centreline velocity, (r_y / R)^2 = 25 % / 4 % (measured 4.4 % and 0.15 %)
    drop = (u[0] - np.interp(core * R0, r, u)) / u[0]
    assert drop < 0.25 * core ** 2
    # outside the core the fluid shears: the drop there is the rest of u(0)
    assert np.interp(core * R0, r, u) > 0.7 * u[0]


# ---------------------------------------------------------------------------- limits
def _history(blood, steps=60, n_r=4):
    v = carotid_like(blood, n_r=n_r, newton_tol=1e-12, reuse_jacobian=False)
    out = []
    for _ in range(steps):
        v.step()
        out.append(np.concatenate([v.pressure, 1e9 * v.flow, v.wall_shear_stress()]))
    return np.array(out)


@pytest.fixture(scope='module')
def newtonian_history():
    return _history(NewtonianBlood(mu=MU, density=RHO))


def _rel(a, b):
    return float(np.max(np.abs(a - b) / np.max(np.abs(b), axis=0)))


@pytest.mark.parametrize('blood', [
    PowerLawBlood(consistency=MU, flow_index=1.0, density=RHO),
    CassonBlood(plastic_viscosity=MU, yield_stress=0.0, density=RHO),
], ids=['power_law_n1', 'casson_tau0'])
def test_exact_newtonian_limits_reproduce_the_newtonian_run(blood, newtonian_history):
    # mu = K gd^0 = K and mu = eta + 0: the same numbers; 1e-10 allows for the 1e-12 Newton
    # tolerance over 60 steps
    assert _rel(_history(blood), newtonian_history) < 1e-10


@pytest.mark.parametrize('make,order', [
    (lambda lam: CarreauBlood(mu_0=MU, relaxation_time=lam, density=RHO), 2.0),
    (lambda lam: CarreauYasudaBlood(mu_0=MU, relaxation_time=lam, density=RHO), 1.25),
    (lambda lam: CrossBlood(mu_0=MU, relaxation_time=lam, density=RHO), 1.028),
], ids=['carreau', 'carreau_yasuda', 'cross'])
def test_vanishing_relaxation_time_converges_to_newtonian(make, order, newtonian_history):
    # mu - mu_0 ~ (lambda gd)^p for lambda gd << 1 (p = 2, a, m): with gd < ~1e3 1/s here,
    # lambda = 1e-5 .. 1e-6 s keeps the next term ((lambda gd)^2p) below 1 % of it, so the
    # difference falls as lambda^p
    d = np.array([_rel(_history(make(lam)), newtonian_history) for lam in (1e-5, 1e-6)])
    print(f'lambda -> 0: differences {d}, order {np.log10(d[0] / d[1]):.3f} (law: {order})')
    assert abs(np.log10(d[0] / d[1]) - order) < 0.1
    assert d[1] < 1e-3


# ---------------------------------------------------------------------------- Newton
def update_norms(v, maxit=8):
    """Scaled full-Newton update norms of the next step from the solver's own predictor."""
    x, scale, out = v._predict(), v._update_scale(), []
    for _ in range(maxit):
        F, J = v._residual_jacobian(x, jac=True)
        dx = splu(J).solve(-F)
        out.append(float(np.max(np.abs(dx) / scale)))
        x += dx
        if out[-1] < 1e-12:
            break
    return np.array(out)


@pytest.mark.parametrize('blood,max_mean,min_order', [
    (NewtonianBlood(mu=MU, density=RHO), 3.05, 1.7),
    (CarreauBlood(density=RHO), 4.2, 1.4),
    (CarreauYasudaBlood(density=RHO), 4.2, 1.4),
    (CrossBlood(density=RHO), 4.2, 1.4),
    (PowerLawBlood(density=RHO), 5.3, 1.1),
    (CassonBlood(density=RHO), 4.2, 1.4),
], ids=['newtonian', 'carreau', 'carreau_yasuda', 'cross', 'power_law', 'casson'])
def test_full_newton_converges_quadratically(blood, max_mean, min_order):
    v = carotid_like(blood, n_r=8, n_z=6, newton_tol=1e-10, reuse_jacobian=False)
    if isinstance(blood, CassonBlood):   # from a developed flow (module docstring)
        warm = carotid_like(NewtonianBlood(mu=MU, density=RHO), n_r=8, n_z=6)
        warm.run(0.2)
        v.restore_state(warm.save_state())
    its = [v.step() for _ in range(60)]
    e = update_norms(v)
    order = np.log(e[2] / e[1]) / np.log(e[1] / e[0])
    print(f'{type(blood).__name__}: full Newton {np.mean(its[20:]):.2f} iterations/step '
          f'(tol 1e-10), update norms {e}, observed order {order:.2f}')
    assert np.mean(its[20:]) <= max_mean
    assert order >= min_order


# ---------------------------------------------------------------------------- study
def test_rheology_axisym_study_writes_consistent_outputs(tmp_path):
    case = load_case(CASES / 'common_carotid.yaml')
    case = replace(case, vessels=tuple(replace(v, elements=4, radial_elements=4)
                                       for v in case.vessels))
    prefix = str(tmp_path / 'cca')
    report, res = study_result('rheology-axisym', case, probe='mid', out_prefix=prefix,
                               dt=5e-3, cycles=2)
    assert 'DIVERGED' not in report       # Casson too, from the Newtonian state
    wss_heading = 'wall shear stress at probe mid'
    assert wss_heading in report and 'over diastole' in report
    for suffix in ('.csv', '.png', '_wss.csv', '_wss.png'):
        assert Path(prefix + suffix).stat().st_size > 0
    wss = read_waveforms_csv(Path(prefix + '_wss.csv'))
    pq = read_waveforms_csv(Path(prefix + '.csv'))
    base = res.runs['newtonian']
    np.testing.assert_allclose(wss['newtonian/mid/wss'], base.values[:, 0, 3], rtol=1e-9)
    np.testing.assert_allclose(pq['casson/mid/q'], res.runs['casson'].values[:, 0, 1],
                               rtol=1e-9)
    # Newtonian flow is nearly linear in mu at equal flow: the beat-mean WSS (that of the
    # mean flow, Womersley harmonics average out) scales with mu; 1 %: convection and wall
    # motion, measured 0.1 %
    ratio = wss['newtonian_mu_inf/mid/wss'].mean() / wss['newtonian/mid/wss'].mean()
    assert ratio == pytest.approx(3.45e-3 / MU, rel=1e-2)
    # the table reports the CSV's numbers
    assert f'{wss["casson/mid/wss"].mean():8.3f}' in report


def test_cli_offers_the_study():
    args = build_parser().parse_args(['compare', 'rheology-axisym', 'case.yaml'])
    assert args.study == 'rheology-axisym'


def test_casson_starts_from_rest_through_the_damped_newton_fallback():
    """An impulsive start with the Casson law stalls the plain iteration (its updates cycle
    at ~1e-2); the damped fallback takes those steps, and the plain one the rest."""
    from hemo_ros.axisym.case import axisym_from_case
    from hemo_ros.case import load_case
    case = load_case(Path(__file__).resolve().parents[2] / 'config' / 'cases'
                     / 'common_carotid.yaml')
    case = replace(case, blood=replace(case.blood, model='casson'))
    v = axisym_from_case(case, n_r=6, dt=1e-3)
    damped = []
    fallback = v._damped_newton

    def spy(x, scale):
        damped.append(v.t)
        return fallback(x, scale)
    v._damped_newton = spy
    while v.t < 0.3:
        v.step()
    assert 0 < len(damped) < 60                   # only the start-up needs it
    F = v._residual_jacobian(v.x, jac=False)[0]
    assert np.all(np.isfinite(F)) and np.isfinite(v.flow).all()
    assert 1e-6 < v.flow.max() < 2e-5             # m^3/s: a carotid flow, not a blow-up
