"""Steady non-Newtonian tube flow and the 1D effective friction.

Checked against analytic solutions and an independent integration of the radial ODE.
"""
import numpy as np
from numpy.testing import assert_allclose
import pytest
from scipy.integrate import solve_ivp

from hemo_ros.laws.blood import (
    CarreauBlood,
    CarreauYasudaBlood,
    CassonBlood,
    CrossBlood,
    NewtonianBlood,
    PowerLawBlood,
)
from hemo_ros.laws.rheology_pipe import (
    effective_friction,
    effective_friction_flat,
    friction,
    pipe_flow,
    pipe_flow_rate,
    pipe_velocity,
    pressure_gradient_for_flow,
    shear_rate_from_stress,
)

# Common carotid scale: R = 3 mm; G = 200 Pa/m gives a mean velocity of ~0.1-0.3 m/s and
# wall shear rates of ~100-300 1/s with the Cho & Kensey laws.
R = 3.0e-3
G = 200.0
LENGTH = 0.126   # [m], the common carotid of Boileau et al. (2015)
RADII = np.linspace(0.0, R, 31)

ALL_DEFAULTS = [NewtonianBlood(), PowerLawBlood(), CarreauBlood(), CarreauYasudaBlood(),
                CrossBlood(), CassonBlood()]


def poiseuille(mu, G, R, r):
    return G * (R ** 2 - r ** 2) / (4.0 * mu), np.pi * G * R ** 4 / (8.0 * mu)


@pytest.mark.parametrize('model', ALL_DEFAULTS, ids=repr)
def test_shear_rate_from_stress_inverts_the_law(model):
    gd = np.concatenate([[0.0], np.logspace(-4, 4, 81)])
    tau = model.stress(gd)
    # Newton converges to rtol 1e-13 on gd; the check allows 1e-11 for the conditioning
    # d(log gd)/d(log tau) = mu / (d tau/d gd), at most ~10 for these laws.
    assert_allclose(shear_rate_from_stress(model, tau), gd, rtol=1e-11, atol=0.0)


@pytest.mark.parametrize('n', [0.4, 0.6, 0.8, 1.0, 1.3])
def test_power_law_profile_flow_and_pressure_drop_are_analytic(n):
    K = 0.035
    # A cutoff of 1e-12 1/s changes u by < gd_min R = 3e-15 m/s: invisible at rtol 1e-9.
    model = PowerLawBlood(consistency=K, flow_index=n, shear_rate_min=1e-12)
    u_exact = n / (n + 1.0) * (G / (2 * K)) ** (1 / n) * (R ** (1 + 1 / n) - RADII ** (1 + 1 / n))
    q_exact = np.pi * n / (3 * n + 1) * (G / (2 * K)) ** (1 / n) * R ** (3 + 1 / n)
    flow = pipe_flow(model, G, R, RADII)
    # 128-point composite Gauss on [r, R]: the only non-smooth integrand is s^(1/n) at s = 0
    # (r = 0); the measured quadrature error is < 1e-9 relative for n >= 0.4.
    assert_allclose(flow.u, u_exact, rtol=1e-9, atol=1e-9 * u_exact[0])
    assert_allclose(flow.flow_rate, q_exact, rtol=1e-9)
    assert_allclose(flow.wall_shear_rate, (G * R / (2 * K)) ** (1 / n), rtol=1e-12)
    # Pressure drop over the vessel for a prescribed flow: dp = L 2K ((3n+1) q/(pi n R^(3+1/n)))^n.
    q = 2.0e-6
    dp_exact = LENGTH * 2 * K * ((3 * n + 1) * q / (np.pi * n * R ** (3 + 1 / n))) ** n
    dp = LENGTH * pressure_gradient_for_flow(model, q, R)
    assert_allclose(dp, dp_exact, rtol=1e-9)


def radial_ode_reference(model, G, R, r_eval):
    """Integrate the radial ODE: an independent reference for the tube flow.

    d(gd)/dr = (G/2) / (d tau/d gd) from gd(0) = 0, with du/dr = -gd and dQ/dr = pi r^2 gd
    (no root finding and no quadrature rule).
    """
    def rhs(r, y):
        gd = max(y[0], 0.0)
        return [0.5 * G / model.stress_derivative(np.array([gd]))[0], -gd, np.pi * r * r * gd]

    sol = solve_ivp(rhs, (0.0, R), [0.0, 0.0, 0.0], method='DOP853', rtol=1e-12,
                    atol=[1e-12, 1e-16, 1e-20], dense_output=True)
    assert sol.success
    y = sol.sol(r_eval)
    u_R = sol.y[1, -1]
    return y[1] - u_R, sol.y[2, -1], sol.y[0, -1]


@pytest.mark.parametrize('model', [CarreauBlood(), CarreauYasudaBlood(), CrossBlood(),
                                   CassonBlood()], ids=repr)
@pytest.mark.parametrize('G_', [20.0, 200.0, 2000.0])
def test_profile_matches_independent_radial_ode(model, G_):
    u_ref, q_ref, gd_w_ref = radial_ode_reference(model, G_, R, RADII)
    flow = pipe_flow(model, G_, R, RADII)
    # Both sides are converged to ~1e-11; 1e-8 leaves room for the ODE's error accumulation
    # over the steep low-shear core of the Casson law.
    assert_allclose(flow.u, u_ref, rtol=1e-8, atol=1e-8 * u_ref[0])
    assert_allclose(flow.flow_rate, q_ref, rtol=1e-8)
    assert_allclose(flow.wall_shear_rate, gd_w_ref, rtol=1e-8)


@pytest.mark.parametrize('model, mu', [
    (NewtonianBlood(mu=4e-3), 4e-3),
    (PowerLawBlood(consistency=4e-3, flow_index=1.0), 4e-3),
    (CarreauBlood(relaxation_time=0.0), CarreauBlood().mu_0),
    (CarreauBlood(power_index=1.0), CarreauBlood().mu_0),
    (CarreauYasudaBlood(relaxation_time=0.0), CarreauYasudaBlood().mu_0),
    (CrossBlood(relaxation_time=0.0), CrossBlood().mu_0),
    (CassonBlood(yield_stress=0.0), CassonBlood().plastic_viscosity),
], ids=repr)
def test_newtonian_limits_recover_poiseuille(model, mu):
    u_exact, q_exact = poiseuille(mu, G, R, RADII)
    flow = pipe_flow(model, G, R, RADII)
    # Quadratic integrands: Gauss is exact, so only round-off remains.
    assert_allclose(flow.u, u_exact, rtol=1e-12, atol=1e-14 * u_exact[0])
    assert_allclose(flow.flow_rate, q_exact, rtol=1e-12)
    assert_allclose(pressure_gradient_for_flow(model, q_exact, R), G, rtol=1e-10)


@pytest.mark.parametrize('cls, name, limit, order', [
    # mu - mu_0 ~ (lambda gd)^2, (lambda gd)^a, (lambda gd)^m; Casson: 2 sqrt(eta tau_y / gd).
    (CarreauBlood, 'relaxation_time', 'mu_0', 2.0),
    (CarreauYasudaBlood, 'relaxation_time', 'mu_0', CarreauYasudaBlood().yasuda_exponent),
    (CrossBlood, 'relaxation_time', 'mu_0', CrossBlood().cross_exponent),
    (CassonBlood, 'yield_stress', 'plastic_viscosity', 0.5),
])
def test_approach_to_the_newtonian_limit_has_the_expected_order(cls, name, limit, order):
    # As lambda -> 0 (tau_y -> 0) the flow rate tends to Poiseuille's with mu_0 (eta) at
    # the order of the leading term of mu - mu_limit; asserted like a convergence rate.
    q_exact = poiseuille(getattr(cls(), limit), G, R, RADII)[1]
    params = np.array([1e-3, 1e-4, 1e-5])
    errors = [abs(pipe_flow_rate(cls(**{name: p}), G, R) / q_exact - 1.0) for p in params]
    rate = np.polyfit(np.log(params), np.log(errors), 1)[0]
    assert abs(rate - order) < 0.05
    # Absolute bound at the smallest parameter (1e-5 s or Pa): measured 6e-10 (Carreau) to
    # 3e-5 (Cross); Casson's error ~ sqrt(tau_y / tau_w) is 1.3e-2 at tau_w = 0.3 Pa.
    assert errors[-1] < 3e-2


@pytest.mark.parametrize('model', ALL_DEFAULTS, ids=repr)
def test_inverse_round_trip_and_odd_symmetry(model):
    for G_ in (5.0, 200.0, 5000.0):
        q = pipe_flow_rate(model, G_, R)
        assert_allclose(pressure_gradient_for_flow(model, q, R), G_, rtol=1e-10)
        assert_allclose(pressure_gradient_for_flow(model, -q, R), -G_, rtol=1e-10)
    assert pressure_gradient_for_flow(model, 0.0, R) == 0.0
    u = pipe_velocity(model, -G, R, RADII)
    assert_allclose(u, -pipe_velocity(model, G, R, RADII), rtol=1e-15)


def test_shear_thinning_needs_less_pressure_than_zero_shear_newtonian():
    # Physical sanity for a viscosity bounded by mu_0: G(q) <= Poiseuille G with mu_0.
    q = 5.0e-6
    for model in (CarreauBlood(), CarreauYasudaBlood(), CrossBlood()):
        G_newt = 8.0 * model.mu_0 * q / (np.pi * R ** 4)
        G_inf = 8.0 * model.mu_inf * q / (np.pi * R ** 4)
        assert G_inf < pressure_gradient_for_flow(model, q, R) < G_newt


@pytest.mark.parametrize('gamma, coefficient', [(2.0, 8.0), (9.0, 22.0)])
def test_effective_friction_newtonian_is_science_md_value(gamma, coefficient):
    model = NewtonianBlood(mu=4e-3, density=1060.0)
    q = np.array([-3e-6, 0.0, 1e-7, 5e-6])
    A = np.pi * np.array([2.5e-3, 3e-3, 3e-3, 3.5e-3]) ** 2
    K, dK_dq, dK_dA = effective_friction(q, A, gamma, model)
    assert_allclose(K, coefficient * np.pi * 4e-3 / 1060.0, rtol=1e-14)
    assert np.all(dK_dq == 0.0) and np.all(dK_dA == 0.0)


@pytest.mark.parametrize('n', [0.5, 0.6, 0.8])
def test_effective_friction_exact_for_power_law_with_its_own_profile(n):
    # The steady power-law profile IS the polynomial profile with gamma = 1 + 1/n, so with
    # that gamma the 1D friction must equal the steady tube flow's: K_R = A^2 G / (rho q).
    model = PowerLawBlood(flow_index=n, shear_rate_min=1e-12)
    A = np.pi * R ** 2
    q = pipe_flow_rate(model, G, R)
    K, _, _ = effective_friction(np.array([q]), np.array([A]), 1.0 + 1.0 / n, model)
    assert_allclose(K, A * A * G / (model.density * q), rtol=1e-9)


@pytest.mark.parametrize('model', [CarreauBlood(), CarreauYasudaBlood(), CrossBlood(),
                                   CassonBlood(), PowerLawBlood()], ids=repr)
@pytest.mark.parametrize('gamma', [2.0, 9.0])
def test_friction_tangents_match_finite_differences(model, gamma):
    q = np.array([-4e-6, -1e-7, 2e-8, 1e-6, 6e-6])
    A = np.pi * np.array([2.8e-3, 3.0e-3, 3.1e-3, 3.3e-3, 2.9e-3]) ** 2
    K, dK_dq, dK_dA = effective_friction(q, A, gamma, model)
    F, dF_dq, dF_dA = friction(q, A, gamma, model)
    assert_allclose(F, -K * q / A, rtol=1e-15)
    hq, hA = 1e-6 * np.abs(q), 1e-6 * A

    def fd(fun, x, h, *args):
        return (fun(x + h, *args)[0] - fun(x - h, *args)[0]) / (2.0 * h)

    # Relative step 1e-6: truncation ~1e-12, round-off ~1e-10 relative; tolerance 1e-6.
    assert_allclose(dK_dq, fd(lambda x: effective_friction(x, A, gamma, model), q, hq),
                    rtol=1e-6, atol=1e-12 * np.max(np.abs(K / q)))
    assert_allclose(dK_dA, fd(lambda x: effective_friction(q, x, gamma, model), A, hA),
                    rtol=1e-6, atol=1e-12 * np.max(K / A))
    assert_allclose(dF_dq, fd(lambda x: friction(x, A, gamma, model), q, hq), rtol=1e-6)
    assert_allclose(dF_dA, fd(lambda x: friction(q, x, gamma, model), A, hA), rtol=1e-6)


def test_effective_friction_shear_thinning_lies_between_plateaus():
    q = np.linspace(-5e-6, 5e-6, 11)
    A = np.full_like(q, np.pi * R ** 2)
    model = CarreauBlood()
    K, _, _ = effective_friction(q, A, 9.0, model)
    K0 = 22.0 * np.pi * model.mu_0 / model.density
    Kinf = 22.0 * np.pi * model.mu_inf / model.density
    assert np.all((K > Kinf) & (K <= K0))
    assert_allclose(K[5], K0, rtol=1e-15)          # q = 0: zero-shear viscosity
    assert_allclose(K, K[::-1], rtol=1e-15)        # even in q


def test_input_validation():
    model = CarreauBlood()
    with pytest.raises(ValueError, match='`profile_gamma`'):
        effective_friction(np.ones(2), np.ones(2), 0.0, model)
    with pytest.raises(ValueError, match='`A`'):
        effective_friction(np.ones(2), np.array([1.0, -1.0]), 9.0, model)
    with pytest.raises(ValueError, match='`radius`'):
        pipe_flow(model, G, -1.0)
    with pytest.raises(ValueError, match='`r`'):
        pipe_velocity(model, G, R, np.array([0.0, 2 * R]))


def test_flat_profile_friction_newtonian_is_the_stokes_layer_value():
    model = NewtonianBlood(mu=4e-3)
    nu, period = 4e-3 / model.density, 1.1
    d = np.sqrt(nu * period / (2.0 * np.pi))
    q = np.array([-2e-6, 0.0, 5e-6])
    A = np.pi * np.array([2.9e-3, 3e-3, 3.1e-3]) ** 2
    K, dK_dq, dK_dA = effective_friction_flat(q, A, d, model)
    k1 = 2.0 * np.sqrt(np.pi) * nu / d
    assert_allclose(K, k1 * np.sqrt(A), rtol=1e-14)
    assert_allclose(dK_dA, 0.5 * k1 / np.sqrt(A), rtol=1e-14)
    assert np.all(dK_dq == 0.0)


@pytest.mark.parametrize('model', [CarreauBlood(), CassonBlood(), PowerLawBlood()], ids=repr)
def test_flat_profile_friction_tangents_match_finite_differences(model):
    d = 2.5e-4
    q = np.array([-4e-6, 1e-7, 6e-6])
    A = np.pi * np.array([2.8e-3, 3.0e-3, 3.3e-3]) ** 2
    K, dK_dq, dK_dA = effective_friction_flat(q, A, d, model)
    hq, hA = 1e-6 * np.abs(q), 1e-6 * A
    fd_q = (effective_friction_flat(q + hq, A, d, model)[0]
            - effective_friction_flat(q - hq, A, d, model)[0]) / (2 * hq)
    fd_A = (effective_friction_flat(q, A + hA, d, model)[0]
            - effective_friction_flat(q, A - hA, d, model)[0]) / (2 * hA)
    # Relative step 1e-6: truncation ~1e-12, round-off ~1e-10 relative.
    assert_allclose(dK_dq, fd_q, rtol=1e-6, atol=1e-12 * np.max(np.abs(K / q)))
    assert_allclose(dK_dA, fd_A, rtol=1e-6)
    with pytest.raises(ValueError, match='`boundary_layer`'):
        effective_friction_flat(q, A, 0.0, model)
