"""Validation of the axisymmetric model: tangent, Poiseuille, Womersley, convergence, mass.

Tolerances are set from the discretisation error of the stated meshes (measured once and
explained beside each assert), not from hard-coded results.
"""
import numpy as np
import pytest

from hemo_ros.axisym import (
    AxisymmetricMesh,
    AxisymmetricVessel,
    FlowInlet,
    PressureBoundary,
    WindkesselOutlet,
)
from hemo_ros.axisym.womersley import WomersleyFlowProfile, WomersleyPressureDriven
from hemo_ros.laws.blood import CarreauBlood, NewtonianBlood
from hemo_ros.laws.wall import TubeLaw

RHO, MU, R0 = 1060.0, 4.0e-3, 3.0e-3
BLOOD = NewtonianBlood(mu=MU, density=RHO)


def rigid_wall(mesh, radius=R0, stiffness=1e11):
    """Near-rigid thin-wall law: K = 1e11 Pa gives dR/R = dp/(2K) < 1e-9 for dp < 100 Pa."""
    n = mesh.n_zn
    R = np.broadcast_to(radius, (n,))
    return TubeLaw(np.pi * R ** 2, np.full(n, stiffness), np.zeros(n))


def elastic_wall(mesh, stiffness=9.33e4, p_ref=0.0):
    """Carotid-like wall: K = E h / (R (1 - nu^2)) with E = 700 kPa, h = 0.3 mm, R = 3 mm."""
    n = mesh.n_zn
    return TubeLaw(np.full(n, np.pi * R0 ** 2), np.full(n, stiffness), np.full(n, p_ref))


# ---------------------------------------------------------------------------- tangent
@pytest.mark.parametrize('inlet_kind,outlet_kind,blood', [
    ('flow', 'pressure', BLOOD),
    ('pressure', 'windkessel', BLOOD),
    ('flow', 'windkessel', CarreauBlood(density=RHO)),
])
def test_tangent_matches_finite_differences(inlet_kind, outlet_kind, blood):
    mesh = AxisymmetricMesh(0.05, 2, 2, grading=1.5)
    wall = TubeLaw(np.pi * R0 ** 2 * (1.0 + 0.1 * mesh.z / mesh.length),
                   np.full(mesh.n_zn, 1e5), np.zeros(mesh.n_zn))
    inlet = FlowInlet(lambda t: 5e-6) if inlet_kind == 'flow' else \
        PressureBoundary(lambda t: 1100.0)
    outlet = WindkesselOutlet(1e8, 1e-10, 1e9) if outlet_kind == 'windkessel' else \
        PressureBoundary(lambda t: 0.0)
    v = AxisymmetricVessel(mesh, blood, wall, inlet, outlet, dt=0.01, initial_pressure=1e3)
    rng = np.random.default_rng(1)
    x = v.x.copy()
    x[:v.iP] += 0.1 * rng.normal(size=v.iP)
    x[v.iP:v.iR] += 100.0 * rng.normal(size=mesh.n_zn)
    x[v.iR:v.iC] *= 1.0 + 0.01 * rng.normal(size=mesh.n_zn)
    J = v._residual_jacobian(x, jac=True)[1].toarray()
    Jfd = np.empty_like(J)
    for k in range(v.n):   # column-by-column central differences (test only)
        h = 1e-7 * max(abs(x[k]), 1e-3)
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        Jfd[:, k] = (v._residual_jacobian(xp, False)[0] -
                     v._residual_jacobian(xm, False)[0]) / (2.0 * h)
    # central differences with h ~ 1e-7 |x| are accurate to ~1e-6 of each row's scale
    row_scale = np.abs(Jfd).max(axis=1, keepdims=True)
    assert np.max(np.abs(J - Jfd) / row_scale) < 1e-5


# ---------------------------------------------------------------------------- Poiseuille
def test_steady_poiseuille_profile_and_pressure_drop():
    L, Q = 0.05, 5e-6
    mesh = AxisymmetricMesh(L, 4, 4)
    v = AxisymmetricVessel(mesh, BLOOD, rigid_wall(mesh, stiffness=1e12), FlowInlet(lambda t: Q),
                           PressureBoundary(lambda t: 0.0), dt=0.05, theta=1.0)
    v.run(2.0)   # 40 backward-Euler steps of 0.05 s: viscous time R^2/nu = 2.4 s, decays e^-...
    for z in (0.0, L / 2, L):
        r, u = v.profile(z)
        exact = 2.0 * Q / (np.pi * R0 ** 2) * (1.0 - (r / R0) ** 2)
        # the parabola is in the quadratic element space: only the 1e-11 wall strain and the
        # remaining start-up transient (e^(-40 * 0.05 / 0.0417) ~ 0 for the slowest mode) remain
        np.testing.assert_allclose(u, exact, rtol=0, atol=1e-8 * exact.max())
    drop = v.pressure[0] - v.pressure[-1]
    exact_drop = 8.0 * MU * L * Q / (np.pi * R0 ** 4)
    # 1e-4: the equal-order (u, p) pair in z leaves a pressure mode that only the tiny wall
    # compliance controls; measured 3e-5 of the drop
    assert drop == pytest.approx(exact_drop, rel=1e-4)
    np.testing.assert_allclose(v.flow, Q, rtol=1e-10)
    np.testing.assert_allclose(v.wall_shear_stress(), 4.0 * MU * Q / (np.pi * R0 ** 3),
                               rtol=1e-6)


# ---------------------------------------------------------------------------- Womersley
def womersley_errors(alpha, n_r, grading, nsteps=200, n_z=2):
    """Max over one period of the midpoint profile / WSS error, relative to their peaks."""
    L, G = 0.01, 1000.0
    omega = (alpha / R0) ** 2 * MU / RHO
    period = 2.0 * np.pi / omega
    exact = WomersleyPressureDriven(R0, RHO, MU, omega, G)
    mesh = AxisymmetricMesh(L, n_r, n_z, grading)
    v = AxisymmetricVessel(
        mesh, BLOOD, rigid_wall(mesh), PressureBoundary(lambda t: 0.5 * G * L * np.cos(omega * t)),
        PressureBoundary(lambda t: -0.5 * G * L * np.cos(omega * t)), dt=period / nsteps,
        initial_velocity=lambda eta, z: exact.velocity(eta * R0, 0.0))
    eu, ew, um, wm = 0.0, 0.0, 0.0, 0.0
    for _ in range(nsteps):
        v.step()
        r, u = v.profile(L / 2)
        ue = exact.velocity(r, v.t)
        eu, um = max(eu, np.max(np.abs(u - ue))), max(um, np.max(np.abs(ue)))
        we = exact.wall_shear_stress(v.t)
        ew, wm = max(ew, abs(v.at(L / 2, v.wall_shear_stress()) - we)), max(wm, abs(we))
    return eu / um, ew / wm


@pytest.mark.parametrize('alpha', [3.0, 8.0, 15.0])
def test_womersley_profile_and_wall_shear_stress(alpha):
    # 8 radial elements graded toward the wall (grading 2), 200 CN steps per period.
    # Measured: profile 0.05 / 0.12 / 0.09 %, WSS 0.02 / 0.11 / 0.41 % for alpha 3 / 8 / 15;
    # bounds of 0.5 % (profile) and 1 % (WSS) leave a factor > 2 above the worst case.
    e_u, e_w = womersley_errors(alpha, n_r=8, grading=2.0)
    assert e_u < 5e-3
    assert e_w < 1e-2


def test_womersley_radial_mesh_convergence():
    # alpha = 8, uniform radial meshes 4, 8, 16 elements, 400 steps/period (time error
    # ~(omega dt)^2/12 ~ 2e-5, below the spatial error of these meshes).
    errs = np.array([womersley_errors(8.0, n, 1.0, nsteps=400) for n in (4, 8, 16)])
    rates = np.log2(errs[:-1] / errs[1:])
    # nodal velocity of quadratic elements converges at least at O(h^3) (measured 3.9, 3.4:
    # superconvergent at the nodes); WSS is the derivative of the wall element, O(h^2),
    # approached from below on these meshes (measured 1.6, 1.8)
    assert rates[-1, 0] > 2.9
    assert 1.65 < rates[-1, 1] < 2.2
    assert errs[-1, 0] < 1e-4 and errs[-1, 1] < 2e-2


# ---------------------------------------------------------------------------- axial
def pulse_in_elastic_tube(n_z, n_r=3, dt=2e-4, t_end=0.03):
    """Midpoint pressure history of a smooth flow pulse in a carotid-like elastic tube."""
    L = 0.126

    def flow(t):   # a C3 sin^4 bump of 20 ms, peak 10 ml/s (smooth: no kinks propagate)
        return 1e-5 * np.sin(np.pi * min(t / 0.02, 1.0)) ** 4

    mesh = AxisymmetricMesh(L, n_r, n_z, 1.5)
    v = AxisymmetricVessel(mesh, BLOOD, elastic_wall(mesh), FlowInlet(flow),
                           PressureBoundary(lambda t: 0.0), dt=dt)
    out = []
    v.run(t_end, callback=lambda s: out.append(s.at(L / 2, s.pressure)))
    return np.array(out)


def test_axial_mesh_convergence():
    # Same dt everywhere, so the time error is common and cancels against the reference
    # (n_z = 64); the pulse (c ~ 6.6 m/s, 20 ms: wavelength ~ 0.13 m = L) is resolved by
    # 8-32 quadratic elements. Measured max-in-time midpoint pressure errors 31.5, 6.8,
    # 1.3 Pa for 8, 16, 32 elements: observed order 2.2-2.3 (nodal pressure of the
    # equal-order u-p pair along z: at least second order, asserted > 2).
    ref = pulse_in_elastic_tube(64)
    errs = np.array([np.max(np.abs(pulse_in_elastic_tube(n) - ref)) for n in (8, 16, 32)])
    rates = np.log2(errs[:-1] / errs[1:])
    assert rates.min() > 2.0
    assert errs[-1] < 1e-3 * np.max(np.abs(ref))


# ---------------------------------------------------------------------------- mass
def test_volume_conservation_with_windkessel():
    L, T = 0.126, 1.0
    mesh = AxisymmetricMesh(L, 3, 6, 1.5)
    wk = WindkesselOutlet(2.4875e8, 1.7529e-10, 1.8697e9)

    def flow(t):
        return 6.5e-6 + 4e-6 * np.sin(2.0 * np.pi * t / T)

    v = AxisymmetricVessel(mesh, BLOOD, elastic_wall(mesh, p_ref=13e3), FlowInlet(flow),
                           wk, dt=2e-3, initial_pressure=13e3)
    V0, qin, qout = v.volume(), [v.flow[0]], [v.flow[-1]]
    v.run(0.2, callback=lambda s: (qin.append(s.flow[0]), qout.append(s.flow[-1])))
    net = np.trapezoid(np.array(qin) - np.array(qout), dx=v.dt)   # CN = trapezoidal rule
    # summed mass rows: Gauss quadrature integrates the section volume and dq/dz exactly, so
    # the balance holds to the Newton tolerance (1e-8 relative updates)
    assert v.volume() - V0 == pytest.approx(net, rel=1e-7, abs=1e-8 * abs(net))
    # the inlet Dirichlet rows carry Q(t) exactly once Newton has converged: to its update
    # tolerance with the (default) modified Newton, whose error after stopping is below
    # newton_tol (measured 1.6e-9); 1e-10 with full Newton's quadratic convergence
    np.testing.assert_allclose(qin[1:], [flow(k * v.dt) for k in range(1, len(qin))],
                               rtol=v.newton_tol)


# ---------------------------------------------------------------------------- inputs
def test_womersley_inlet_profile_carries_the_flow_rate():
    T = 1.1

    def flow(t):
        return 6e-6 + 3e-6 * np.cos(2 * np.pi * t / T) + 1e-6 * np.sin(6 * np.pi * t / T)

    prof = WomersleyFlowProfile(flow, T, R0, RHO, MU, harmonics=8)
    eta = np.linspace(0.0, 1.0, 2001)
    for t in (0.0, 0.3, 0.71):
        u = prof.velocity(eta, t)
        q = 2.0 * np.pi * R0 ** 2 * np.trapezoid(u * eta, eta)
        assert q == pytest.approx(flow(t), rel=1e-6)   # trapezoid on 2001 points: ~1e-7
        assert abs(u[-1]) < 1e-12


def test_bad_inputs_raise_value_error():
    mesh = AxisymmetricMesh(0.05, 2, 2)
    args = (mesh, BLOOD, rigid_wall(mesh), FlowInlet(lambda t: 1e-6),
            PressureBoundary(lambda t: 0.0))
    with pytest.raises(ValueError, match='dt'):
        AxisymmetricVessel(*args, dt=0.0)
    with pytest.raises(ValueError, match='theta'):
        AxisymmetricVessel(*args, dt=1e-3, theta=0.2)
    with pytest.raises(ValueError, match='grading'):
        AxisymmetricMesh(0.05, 2, 2, grading=0.5)
    with pytest.raises(ValueError, match='R2'):
        WindkesselOutlet(1e8, 1e-10, 0.0)
    with pytest.raises(ValueError, match='outside'):
        AxisymmetricVessel(*args, dt=1e-3).profile(0.06)


# ---------------------------------------------------------------------------- Newton
def test_modified_newton_matches_full_newton_and_falls_back():
    def run(reuse):
        L = 0.126
        mesh = AxisymmetricMesh(L, 3, 6, 1.5)

        def flow(t):
            return 6.5e-6 + 4e-6 * np.sin(2.0 * np.pi * t)
        v = AxisymmetricVessel(mesh, BLOOD, elastic_wall(mesh, p_ref=13e3), FlowInlet(flow),
                               WindkesselOutlet(2.4875e8, 1.7529e-10, 1.8697e9), dt=2e-3,
                               initial_pressure=13e3, reuse_jacobian=reuse)
        out = []
        v.run(0.3, callback=lambda s: out.append(np.concatenate([s.pressure, s.flow])))
        return v, np.array(out)
    vm, xm = run(True)
    vf, xf = run(False)
    # both stop within newton_tol = 1e-8 of the scaled solution per step; over 150 steps
    # the histories agree to 1e-6 relative (measured ~1e-9)
    scale = np.max(np.abs(xf), axis=0)
    assert np.max(np.abs(xm - xf) / scale) < 1e-6
    # one factorisation serves many steps (full Newton: one per iteration)
    assert vm.factorizations < 0.1 * 150 < vf.factorizations
    # fallback: a tangent that no longer contracts (factorised for 100 x the time step) is
    # detected and rebuilt at the current iterate, and the step still converges
    x_before, n_before = vm.x.copy(), vm.factorizations
    vm.dt *= 100.0
    vm._refactor(vm.x)
    vm._lu_dt = vm.dt = 2e-3      # keep the wrong factorisation as if it were current
    vm.step()
    vf.step()
    assert vm.factorizations >= n_before + 2
    assert np.max(np.abs(vm.x - x_before)) > 0.0
    np.testing.assert_allclose(vm.x, vf.x, rtol=1e-6, atol=1e-6 * np.max(np.abs(vf.x[:vf.iP])))
