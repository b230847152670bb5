"""Viscoelastic thin-wall laws: recursion vs convolution, SLS creep/relaxation, complex modulus."""
import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from wall_params import (
    OMEGA,
    P_REF,
    PHI,
    PRONY_MODULI,
    PRONY_RATES,
    R_REF,
    TAU_EPS,
    TAU_SIG,
    E,
    wall,
)

from hemo_ros.laws.viscoelastic import (
    KelvinVoigtTubeLaw,
    PronyTubeLaw,
    StandardLinearSolidTubeLaw,
    complex_modulus,
    relaxation_modulus,
    sls_prony_terms,
)
from hemo_ros.laws.wall import TubeLaw


def law_of(cls, walls, R=R_REF):
    return cls.from_specs(walls, np.full(len(walls), R))


def area_of(law, strain):
    return law.A_ref * (1.0 + strain) ** 2


def drive(law, strains, dts):
    """Pressure after each step of a prescribed strain path (state committed after each)."""
    state = law.init_state(area_of(law, strains[0]))
    out = []
    for eps, dt in zip(strains[1:], dts):
        A = area_of(law, eps)
        out.append(law.pressure(A, state, dt)[0])
        state = law.update_state(A, state, dt)
    return np.array(out)


def direct_convolution(t, eps, E_inf, moduli, rates):
    # sigma(t_k) = E_inf eps_0 + int_0^t_k E(t_k - s) eps'(s) ds, eps piecewise linear, by
    # 8-point Gauss-Legendre on every interval: the O(n^2) hereditary integral
    x, w = np.polynomial.legendre.leggauss(8)
    slope = np.diff(eps) / np.diff(t)
    mid, half = 0.5 * (t[1:] + t[:-1]), 0.5 * np.diff(t)
    s = mid[:, None] + half[:, None] * x[None, :]          # (nint, 8)
    out = np.empty(len(t) - 1)
    for k in range(1, len(t)):
        kern = relaxation_modulus(t[k] - s[:k], E_inf, moduli, rates)
        out[k - 1] = E_inf * eps[0] + np.sum(kern * w * (half[:k] * slope[:k])[:, None])
    return out


def test_recursive_history_equals_direct_convolution():
    # Three nodes: 3-term Prony, an SLS (1 term, padded) and a 2-term series; 1500 steps of
    # uneven length over ~1.6 cardiac cycles of a pulse-like strain.
    walls = [wall('prony'), wall('prony', prony_moduli=(E * 0.3,), prony_rates=(1 / TAU_EPS,)),
             wall('prony', prony_moduli=(2e5, 1e5), prony_rates=(0.5, 30.0))]
    law = law_of(PronyTubeLaw, walls)
    rng = np.random.default_rng(5)
    dts = 1.2e-3 * (0.5 + rng.random(1500))
    t = np.concatenate([[0.0], np.cumsum(dts)])
    strain = 0.05 * np.sin(OMEGA * t) ** 2 + 0.01 * np.sin(7 * OMEGA * t)
    p = drive(law, np.repeat(strain[:, None], 3, axis=1), dts)
    c = law.stiffness / E                                  # h / (R (1 - nu^2))
    for i, w in enumerate(walls):
        sigma = direct_convolution(t, strain, E, w.prony_moduli, w.prony_rates)
        # round-off: ~ nsteps * machine eps relative to the stress scale E * max strain
        assert_allclose(p[:, i] - P_REF, c[i] * sigma, rtol=0, atol=1e-11 * c[i] * E)


def sls_law():
    return law_of(StandardLinearSolidTubeLaw, [wall('sls')])


def test_sls_relaxation_after_ramp_matches_analytic():
    # strain ramped to eps0 over t0, then held: exact for piecewise-linear strain,
    # sigma(t) = eps0 [E_R + E_1 (e^{b t0} - 1)/(b t0) e^{-b t}], t >= t0 (Fung 1993, 2.11)
    law = sls_law()
    E1, b = sls_prony_terms(E, TAU_SIG, TAU_EPS)
    eps0, t0, dt = 0.04, 1e-3, 2e-3
    n = 600
    strains = np.concatenate([[0.0, eps0], np.full(n, eps0)])
    dts = np.concatenate([[t0], np.full(n, dt)])
    p = drive(law, strains[:, None], dts)[:, 0]
    t = t0 + dt * np.arange(n + 1)
    sigma = eps0 * (E + E1 * np.expm1(b * t0) / (b * t0) * np.exp(-b * t))
    c = law.stiffness[0] / E
    assert_allclose(p - P_REF, c * sigma, rtol=1e-12)
    # relaxed and instantaneous limits of the SLS: E_R and E_R tau_sigma / tau_eps
    assert_allclose(p[-1] - P_REF, c * E * eps0, rtol=1e-12 + np.exp(-b * t[-1]))
    assert_allclose(law.instantaneous_stiffness(), law.stiffness * TAU_SIG / TAU_EPS, rtol=1e-14)


def creep_strain(law, dp, dt, n, first=1e-9):
    """Strain under a pressure step p_ref + dp, solving the wall law by Newton each step."""
    state = law.init_state(law.A_ref.copy())
    A, out, t = law.A_ref.copy(), [], [0.0]
    for k in range(n + 1):
        h = first if k == 0 else dt              # tiny first step: the jump at t = 0+
        for _ in range(30):
            p, dpdA = law.pressure(A, state, h)
            dA = -(p - (P_REF + dp)) / dpdA
            A = A + dA
            if np.all(np.abs(dA) < 1e-15 * A):
                break
        state = law.update_state(A, state, h)
        out.append(np.sqrt(A / law.A_ref)[0] - 1.0)
        t.append(t[-1] + h)
    return np.array(t[1:]), np.array(out)


def test_sls_creep_matches_analytic_at_second_order():
    # eps(t) = sigma0 / E_R [1 - (1 - tau_eps/tau_sigma) exp(-t / tau_sigma)] (Fung 1993, 2.11)
    law = sls_law()
    c = law.stiffness[0] / E
    dp = 2.0e3
    sigma0 = dp / c
    errors = []
    for dt in (TAU_SIG / 100, TAU_SIG / 200):
        t, eps = creep_strain(law, dp, dt, int(round(5 * TAU_SIG / dt)))
        exact = sigma0 / E * (1.0 - (1.0 - TAU_EPS / TAU_SIG) * np.exp(-t / TAU_SIG))
        errors.append(np.max(np.abs(eps - exact)) / exact[-1])
    # glassy response at 0+ and full creep to sigma0/E_R; piecewise-linear strain: O(dt^2)
    assert errors[1] < 2e-6         # observed 2.2e-7 at tau_sigma/200
    assert abs(np.log2(errors[0] / errors[1]) - 2.0) < 0.15


def sinusoid_response(law, eps_a, omega, steps_per_cycle, cycles):
    dt = 2 * np.pi / omega / steps_per_cycle
    n = steps_per_cycle * cycles
    t = dt * np.arange(n + 1)
    strain = 0.01 + eps_a * np.sin(omega * t)
    p = drive(law, strain[:, None], np.full(n, dt))[:, 0]
    last = slice(n - steps_per_cycle, n)
    return t[1:][last], strain[1:][last], p[last]


@pytest.mark.parametrize('kind, cls', [('sls', StandardLinearSolidTubeLaw),
                                       ('prony', PronyTubeLaw)])
def test_sinusoid_loss_tangent_and_hysteresis_match_complex_modulus(kind, cls):
    w = wall(kind)
    law = law_of(cls, [w])
    if kind == 'sls':
        moduli, rates = zip(sls_prony_terms(E, TAU_SIG, TAU_EPS))
    else:
        moduli, rates = PRONY_MODULI, PRONY_RATES
    eps_a, nsteps = 0.02, 2000
    # 12 cycles: the slowest branch (1 s) start-up transient is below e^-13
    t, eps, p = sinusoid_response(law, eps_a, OMEGA, nsteps, 12)
    c = law.stiffness[0] / E
    sigma = (p - P_REF) / c - E * 0.01                 # remove the static prestrain
    # Fourier projection over the last (whole) cycle: sigma = eps_a (E' sin + E'' cos)
    E_store = 2.0 / nsteps * np.sum(sigma * np.sin(OMEGA * t)) / eps_a
    E_loss = 2.0 / nsteps * np.sum(sigma * np.cos(OMEGA * t)) / eps_a
    E_star = complex_modulus(OMEGA, E, moduli, rates)
    # time discretisation O((omega dt)^2) ~ 1e-5 relative
    assert_allclose([E_store, E_loss], [E_star.real, E_star.imag], rtol=1e-4)
    assert_allclose(E_loss / E_store, E_star.imag / E_star.real, rtol=1e-4)
    # hysteresis loop: closed integral of sigma d eps = pi eps_a^2 E''
    area = np.sum(0.5 * (sigma + np.roll(sigma, 1)) * (eps - np.roll(eps, 1)))
    assert_allclose(area, np.pi * eps_a ** 2 * E_star.imag, rtol=1e-4)


def test_kelvin_voigt_complex_modulus_first_order():
    law = law_of(KelvinVoigtTubeLaw, [wall('kelvin_voigt')])
    eps_a, nsteps = 0.02, 4000
    t, eps, p = sinusoid_response(law, eps_a, OMEGA, nsteps, 3)
    c = law.stiffness[0] / E
    sigma = (p - P_REF) / c - E * 0.01
    E_store = 2.0 / nsteps * np.sum(sigma * np.sin(OMEGA * t)) / eps_a
    E_loss = 2.0 / nsteps * np.sum(sigma * np.cos(OMEGA * t)) / eps_a
    # E* = E + i omega phi; the backward difference adds phi omega^2 dt / 2 to E' (first
    # order), relative size tan(15 deg) * omega dt / 2 ~ 2e-4
    assert_allclose(E_store, E, rtol=5e-4)
    assert_allclose(E_loss, OMEGA * PHI, rtol=1e-5)
    # Alastruey 2011's Gamma = (2/3) sqrt(pi) phi h at nu = 1/2
    assert_allclose(law.gamma, 2.0 / 3.0 * np.sqrt(np.pi) * PHI * 3e-4, rtol=1e-14)


def test_viscous_terms_zero_give_the_elastic_law_exactly():
    elastic = TubeLaw.from_specs([wall('linear_elastic')], np.array([R_REF]))
    laws = [law_of(StandardLinearSolidTubeLaw, [wall('sls', tau_sigma=0.0, tau_epsilon=0.0)]),
            law_of(StandardLinearSolidTubeLaw, [wall('sls', tau_sigma=0.2, tau_epsilon=0.2)]),
            law_of(PronyTubeLaw, [wall('prony', prony_moduli=(0.0, 0.0),
                                       prony_rates=(1.0, 10.0))]),
            law_of(KelvinVoigtTubeLaw, [wall('kelvin_voigt', wall_viscosity=0.0)])]
    rng = np.random.default_rng(1)
    strains = 0.05 * rng.random((50, 1))
    for law in laws:
        state = law.init_state(area_of(law, strains[0]))
        for eps in strains[1:]:
            A = area_of(law, eps)
            got, want = law.pressure(A, state, 1e-3), elastic.elastic_pressure(A)
            assert_array_equal(got[0], want[0])
            assert_array_equal(got[1], want[1])
            state = law.update_state(A, state, 1e-3)


def test_vanishing_relaxation_times_tend_to_elastic():
    # tau -> 0 at a fixed ratio: the branch weight E_1 g(dt/tau) ~ E (ts - te)/dt -> 0 linearly
    elastic = TubeLaw.from_specs([wall('linear_elastic')], np.array([R_REF]))
    A0, A1 = elastic.area(np.array([P_REF])), elastic.area(np.array([P_REF + 3e3]))
    gaps = []
    for scale in (1e-3, 1e-4, 1e-5):
        law = law_of(StandardLinearSolidTubeLaw,
                     [wall('sls', tau_sigma=TAU_SIG * scale, tau_epsilon=TAU_EPS * scale)])
        p = law.pressure(A1, law.init_state(A0), 1e-3)[0]
        gaps.append(abs(p - elastic.elastic_pressure(A1)[0])[0])
    assert_allclose(np.diff(np.log10(gaps)), -1.0, atol=0.01)


@pytest.mark.parametrize('field, kw', [
    ('tau_sigma', dict(tau_sigma=0.1, tau_epsilon=0.2)),
    ('tau_epsilon', dict(tau_sigma=0.1, tau_epsilon=0.0)),
])
def test_sls_rejects_inconsistent_times(field, kw):
    with pytest.raises(ValueError, match=field):
        law_of(StandardLinearSolidTubeLaw, [wall('sls', **kw)])


def test_prony_rejects_bad_series():
    with pytest.raises(ValueError, match='prony_rates'):
        law_of(PronyTubeLaw, [wall('prony', prony_moduli=(1e5,), prony_rates=(0.0,))])
    with pytest.raises(ValueError, match='same length'):
        law_of(PronyTubeLaw, [wall('prony', prony_moduli=(1e5, 1e5), prony_rates=(1.0,))])
    law = law_of(PronyTubeLaw, [wall('prony')])
    with pytest.raises(ValueError, match='dt'):
        law.pressure(law.A_ref, law.init_state(law.A_ref), 0.0)

