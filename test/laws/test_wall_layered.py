"""Two-layer thick wall: Lame solution, limits, viscoelastic layers, stresses."""
from dataclasses import replace

import numpy as np
from numpy.testing import assert_allclose
import pytest
from wall_params import ADVENTITIA, MEDIA, P_REF, R_REF, TAU_EPS, TAU_SIG, E, H, wall

from hemo_ros.case import WallLayer
from hemo_ros.laws.layered import TwoLayerTubeLaw, lame_single_layer_stiffness
from hemo_ros.laws.viscoelastic import PronyTubeLaw, complex_modulus, sls_prony_terms
from hemo_ros.laws.wall_stress import layered_wall_stress


def two_layer(layers, R=R_REF, p_ref=P_REF):
    return TwoLayerTubeLaw.from_specs([wall('two_layer', layers=layers, reference_pressure=p_ref)],
                                      np.array([R]))


def drive(law, strains, dt):
    state = law.init_state(law.A_ref * (1.0 + strains[0]) ** 2)
    out = []
    for eps in strains[1:]:
        A = law.A_ref * (1.0 + eps) ** 2
        out.append(law.pressure(A, state, dt)[0][0])
        state = law.update_state(A, state, dt)
    return np.array(out), state


def fem_compound_cylinder(layers, r0, p, nel=400):
    # Independent check: P1 finite elements for u(r) of a plane-strain layered tube under
    # internal pressure p, minimising
    # int [lam/2 (u' + u/r)^2 + mu (u'^2 + (u/r)^2)] r dr - p r0 u(r0).
    nodes, mats = [r0], []
    for L in layers:
        nodes += list(nodes[-1] + L.thickness * np.arange(1, nel + 1) / nel)
        lam = L.E * L.poisson / ((1 + L.poisson) * (1 - 2 * L.poisson))
        mats += [(lam, L.E / (2 * (1 + L.poisson)))] * nel
    r = np.array(nodes)
    n = r.size
    K = np.zeros((n, n))
    x, w = np.polynomial.legendre.leggauss(3)
    for e, (lam, mu) in enumerate(mats):
        a, b = r[e], r[e + 1]
        rq, wq = 0.5 * (a + b) + 0.5 * (b - a) * x, 0.5 * (b - a) * w
        N = np.stack([(b - rq) / (b - a), (rq - a) / (b - a)])
        dN = np.array([[-1.0], [1.0]]) / (b - a)
        for i in range(2):
            for j in range(2):
                div_i, div_j = dN[i] + N[i] / rq, dN[j] + N[j] / rq
                K[e + i, e + j] += np.sum(wq * rq * (lam * div_i * div_j + 2 * mu * (
                    dN[i] * dN[j] + N[i] * N[j] / rq ** 2)))
    F = np.zeros(n)
    F[0] = p * r0
    u = np.linalg.solve(K, F)
    return r, u, mats


@pytest.mark.parametrize('nu', [0.3, 0.45, 0.5])
def test_two_identical_layers_equal_single_thick_layer(nu):
    L = WallLayer(thickness=H, E=E, poisson=nu)
    k_single = lame_single_layer_stiffness(E, nu, R_REF, R_REF + H)
    for split in (0.3, 0.5, 0.8):
        layers = (replace(L, thickness=split * H), replace(L, thickness=(1 - split) * H))
        assert_allclose(two_layer(layers).stiffness, k_single, rtol=1e-12)
    assert_allclose(two_layer((L,)).stiffness, k_single, rtol=1e-12)


@pytest.mark.parametrize('nu', [0.45, 0.5])
def test_identical_viscoelastic_layers_equal_thick_prony_wall(nu):
    # constant nu: the whole elasticity tensor relaxes with E(t), so one thick layer is the
    # Prony law with every stiffness scaled by the Lame factor k/E
    L = WallLayer(thickness=H, E=E, poisson=nu, tau_sigma=TAU_SIG, tau_epsilon=TAU_EPS,
                  prony_moduli=(1e5,), prony_rates=(50.0,))
    law = two_layer((replace(L, thickness=0.35 * H), replace(L, thickness=0.65 * H)))
    factor = lame_single_layer_stiffness(1.0, nu, R_REF, R_REF + H)
    E1, b1 = sls_prony_terms(E, TAU_SIG, TAU_EPS)
    ref = PronyTubeLaw(law.A_ref, np.array([factor * E]), law.p_ref,
                       factor * np.array([[E1], [1e5]]), np.array([[b1], [50.0]]))
    t = 1e-3 * np.arange(1500)
    strain = 0.05 * np.sin(5.7 * t) ** 2 + 0.005 * np.sin(40 * t)
    got, _ = drive(law, strain, 1e-3)
    want, _ = drive(ref, strain, 1e-3)
    assert_allclose(got, want, rtol=1e-12)


def test_thick_wall_tends_to_thin_law():
    # relative gap O(h/R): one decade of h/R gives one decade of error
    gaps = []
    for ratio in (1e-1, 1e-2, 1e-3):
        h = ratio * R_REF
        layers = (replace(MEDIA, thickness=2 * h / 3, poisson=0.45),
                  replace(ADVENTITIA, thickness=h / 3, poisson=0.4))
        thin = sum(L.E * L.thickness / (R_REF * (1 - L.poisson ** 2)) for L in layers)
        gaps.append(abs(two_layer(layers).stiffness[0] / thin - 1.0))
    assert gaps[-1] < 2e-3
    assert_allclose(np.diff(np.log10(gaps)), -1.0, atol=0.05)


def test_incompressible_layers_sum_lame_weights():
    # nu = 1/2: u = b/r in both layers, p = sum_i (2 E_i / 3) r0^2 (1/r_{i-1}^2 - 1/r_i^2) eps
    law = two_layer((MEDIA, ADVENTITIA))
    r = R_REF + np.cumsum([0.0, MEDIA.thickness, ADVENTITIA.thickness])
    k = sum(2 * L.E / 3 * r[0] ** 2 * (1 / r[i] ** 2 - 1 / r[i + 1] ** 2)
            for i, L in enumerate((MEDIA, ADVENTITIA)))
    assert_allclose(law.stiffness, k, rtol=1e-13)


def test_incompressible_viscoelastic_layers_relax_as_weighted_sum():
    # ramp to eps0 over t0 then hold; every branch relaxes as E_n (e^{b t0}-1)/(b t0) e^{-b t}
    law = two_layer((MEDIA, ADVENTITIA))
    r = R_REF + np.cumsum([0.0, MEDIA.thickness, ADVENTITIA.thickness])
    eps0, t0 = 0.03, 1e-3
    n = 800
    strain = np.concatenate([[0.0, eps0], np.full(n, eps0)])
    state = law.init_state(law.A_ref)
    p = []
    for k, eps in enumerate(strain[1:]):
        dt = t0 if k == 0 else 2e-3
        A = law.A_ref * (1 + eps) ** 2
        p.append(law.pressure(A, state, dt)[0][0])
        state = law.update_state(A, state, dt)
    t = t0 + 2e-3 * np.arange(n + 1)
    exact = np.zeros_like(t)
    for i, L in enumerate((MEDIA, ADVENTITIA)):
        w = 2.0 / 3.0 * r[0] ** 2 * (1 / r[i] ** 2 - 1 / r[i + 1] ** 2)
        terms = ([sls_prony_terms(L.E, L.tau_sigma, L.tau_epsilon)] if L.tau_sigma else []) + \
            list(zip(L.prony_moduli, L.prony_rates))
        relax = L.E + sum(En * np.expm1(b * t0) / (b * t0) * np.exp(-b * t) for En, b in terms)
        exact += w * relax * eps0
    assert_allclose(np.array(p) - P_REF, exact, rtol=1e-12)


def test_compressible_viscoelastic_layers_follow_correspondence_principle():
    # steady sinusoid: complex stiffness = elastic two-layer Lame stiffness with E_i -> E_i*(w)
    media = replace(MEDIA, poisson=0.45)
    adv = replace(ADVENTITIA, poisson=0.4)
    law = two_layer((media, adv))
    omega, nsteps, cycles, eps_a = 2 * np.pi / 1.1, 2000, 10, 0.02
    dt = 1.1 / nsteps
    t = dt * np.arange(nsteps * cycles + 1)
    p, _ = drive(law, eps_a * np.sin(omega * t), dt)
    tl, pl = t[1:][-nsteps:], p[-nsteps:] - P_REF
    k_meas = 2.0 / nsteps * (np.sum(pl * np.sin(omega * tl))
                             + 1j * np.sum(pl * np.cos(omega * tl)))
    E_star = np.array([[complex_modulus(omega, media.E, *zip(sls_prony_terms(
        media.E, media.tau_sigma, media.tau_epsilon)))], [complex_modulus(
            omega, adv.E, adv.prony_moduli, adv.prony_rates)]])
    k_star = law.lame_coefficients(E_star)[0][0]
    # time discretisation O((omega dt)^2) ~ 1e-5
    assert_allclose(k_meas / eps_a, k_star, rtol=1e-4)


@pytest.mark.parametrize('nu', [(0.45, 0.45), (0.45, 0.3)])
def test_lame_stresses_match_finite_elements(nu):
    layers = (replace(MEDIA, poisson=nu[0]), replace(ADVENTITIA, poisson=nu[1]))
    law = two_layer(layers)
    p = np.array([1.6e4])
    A = law.area(p)
    stress = layered_wall_stress(law, A, law.init_state(A))
    r, u, mats = fem_compound_cylinder(layers, R_REF, p[0])
    # lumen strain from the reference state (p_ref): the linear response to p - p_ref
    assert_allclose(np.sqrt(A / law.A_ref) - 1.0, u[0] / R_REF * (1 - P_REF / p[0]), rtol=1e-6)
    for i, mid in enumerate((200, 600)):                  # mid-layer nodes (400 per layer)
        lam, mu = mats[mid]
        du = (u[mid + 1] - u[mid - 1]) / (r[mid + 1] - r[mid - 1])
        s_rr = lam * (du + u[mid] / r[mid]) + 2 * mu * du
        s_tt = lam * (du + u[mid] / r[mid]) + 2 * mu * u[mid] / r[mid]
        assert_allclose(stress.radius[i], r[mid], rtol=1e-12)
        # P1 with 400 elements per layer: O(h^2) ~ 1e-6
        assert_allclose(stress.sigma_tt[i], s_tt, rtol=1e-5)
        assert_allclose(stress.sigma_rr[i], s_rr, rtol=1e-4, atol=1e-5 * p[0])


def test_single_layer_lame_stresses_analytic():
    # sigma_rr = p a^2/(b^2-a^2) (1 - b^2/r^2), sigma_tt = p a^2/(b^2-a^2) (1 + b^2/r^2)
    law = two_layer((WallLayer(thickness=H, E=E, poisson=0.49),))
    p = np.array([1.6e4])
    A = law.area(p)
    s = layered_wall_stress(law, A, law.init_state(A))
    a, b, r = R_REF, R_REF + H, s.radius[:, 0]
    coef = p[0] * a ** 2 / (b ** 2 - a ** 2)
    assert_allclose(s.sigma_rr[:, 0], coef * (1 - b ** 2 / r ** 2), rtol=1e-12)
    assert_allclose(s.sigma_tt[:, 0], coef * (1 + b ** 2 / r ** 2), rtol=1e-12)


def test_layered_state_interface_continuity():
    # after viscoelastic steps, u and sigma_rr stay continuous at r1, sigma_rr(r2) = 0
    law = two_layer((replace(MEDIA, poisson=0.45), replace(ADVENTITIA, poisson=0.4)))
    t = 1e-3 * np.arange(300)
    _, st = drive(law, 0.04 * np.sin(6 * t) ** 2, 1e-3)
    r0, r1, r2 = law.radii[:, 0]
    C, B = st.C[:, 0], st.B[:, 0]
    s_rr = lambda i, r: C[i] - B[i] / r ** 2   # noqa: E731
    assert abs(s_rr(1, r2)) < 1e-9 * abs(C[0])
    assert_allclose(s_rr(0, r1), s_rr(1, r1), rtol=1e-12)
    # current displacement from the committed strain coefficients: a = (1+nu)(1-2nu) m
    nu = law.poisson[:, 0]
    a, bb = (1 + nu) * (1 - 2 * nu) * st.m[:, 0], (1 + nu) * st.n[:, 0]
    assert_allclose(a[0] * r1 + bb[0] / r1, a[1] * r1 + bb[1] / r1, rtol=1e-12)
    assert_allclose((a[0] * r0 + bb[0] / r0) / r0, 0.04 * np.sin(6 * t[-1]) ** 2, rtol=1e-12)


def test_two_layer_rejects_bad_layers():
    with pytest.raises(ValueError, match='layers'):
        two_layer(())
    with pytest.raises(ValueError, match='poisson'):
        two_layer((replace(MEDIA, poisson=0.6), ADVENTITIA))
    with pytest.raises(ValueError, match='thickness'):
        two_layer((replace(MEDIA, thickness=0.0), ADVENTITIA))
