"""Gent hyperelastic tube law: small-strain limit, strain-energy consistency, inversion."""
import numpy as np
from numpy.testing import assert_allclose
import pytest
from wall_params import P_REF, R_REF, E, H, wall

from hemo_ros.laws.hyperelastic import GentTubeLaw
from hemo_ros.laws.wall import TubeLaw


def gent(**kw):
    return GentTubeLaw.from_specs([wall('gent', **kw)], np.array([R_REF]))


def test_small_strain_is_linear_with_E_equal_3G():
    # G = E/3 and nu = 1/2: the gap to the linear law is O(eps)
    law = gent(shear_modulus=E / 3.0, jm=0.8)
    linear = TubeLaw.from_specs([wall('linear_elastic')], np.array([R_REF]))
    gaps = []
    for eps in (1e-2, 1e-3, 1e-4):
        A = law.A_ref * (1 + eps) ** 2
        gaps.append(abs((law.elastic_pressure(A)[0] - P_REF)
                        / (linear.elastic_pressure(A)[0] - P_REF) - 1.0)[0])
    assert gaps[-1] < 1e-3
    assert_allclose(np.diff(np.log10(gaps)), -1.0, atol=0.02)
    assert_allclose(law.elastic_pressure(law.A_ref)[1], linear.elastic_pressure(law.A_ref)[1],
                    rtol=1e-14)


@pytest.mark.parametrize('jm', [0.5, 2.3, 1e9])
def test_pressure_from_strain_energy(jm):
    # independent route: W(lam) = -(G Jm/2) ln(1 - (I1-3)/Jm), I1 = lam^2 + 1 + lam^-2;
    # sigma_tt = lam dW/dlam (central difference), Laplace p = sigma_tt H/(R lam^2)
    G = 2.0e5
    law = gent(shear_modulus=G, jm=jm)
    lam = np.linspace(0.85, 1.3, 10)

    def W(x):
        return -0.5 * G * jm * np.log1p(-(x ** 2 + x ** -2 - 2.0) / jm)

    d = 1e-6
    sigma = lam * (W(lam + d) - W(lam - d)) / (2 * d)
    p_energy = P_REF + sigma * H / (R_REF * lam ** 2)
    many = GentTubeLaw(np.full(lam.size, law.A_ref[0]), np.full(lam.size, P_REF),
                       np.full(lam.size, G), np.full(lam.size, jm), np.full(lam.size, H))
    p = many.elastic_pressure(many.A_ref * lam ** 2)[0]
    # central difference O(d^2) and round-off ~ eps W / d
    assert_allclose(p, p_energy, rtol=1e-7, atol=1e-6 * G * H / R_REF)
    if jm > 1e8:   # neo-Hookean tube: p = p_ref + G H / R (1 - lam^-4)
        assert_allclose(p, P_REF + G * H / R_REF * (1 - lam ** -4), rtol=1e-8)


def test_area_inverts_pressure_and_stiffens():
    law = gent(shear_modulus=E / 3.0, jm=1.0)
    lo, hi = law.stretch_limits()
    p = np.array([-5e4, P_REF, 1.6e4, 1e5, 1e6])
    many = GentTubeLaw(np.full(5, law.A_ref[0]), np.full(5, P_REF), np.full(5, E / 3),
                       np.ones(5), np.full(5, H))
    A = many.area(p)
    assert_allclose(many.elastic_pressure(A)[0], p, rtol=1e-10)
    lam = np.sqrt(A / many.A_ref)
    assert np.all((lam > lo) & (lam < hi))
    slope = many.elastic_pressure(A)[1] * A
    # A dp/dA first softens slightly (the neo-Hookean 1 - lam^-4), then the chain-extensibility
    # limit stiffens the wall far beyond its small-strain value
    assert slope[2] < slope[1] < slope[3] < slope[4]
    assert slope[4] > 100 * slope[1]


def test_beyond_extensibility_raises():
    law = gent(jm=0.5)
    lo, hi = law.stretch_limits()
    with pytest.raises(ValueError, match='jm'):
        law.elastic_pressure(law.A_ref * (1.01 * hi) ** 2)
    with pytest.raises(ValueError, match='jm'):
        gent(jm=0.0)
