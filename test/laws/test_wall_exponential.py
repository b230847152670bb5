"""Hayashi's exponential tube law: its analytic form, inverse, wave speed and compiled form."""
import numpy as np
from numpy.testing import assert_allclose
import pytest

from hemo_ros.case import Wall
from hemo_ros.laws.wall import ExponentialTubeLaw, TubeLaw
from hemo_ros.oned import kernels

R_REF, H, E, P_REF, RHO = 0.01, 1.5e-3, 225e3, 1.0e4, 1040.0


def law(p_ref: float = P_REF) -> ExponentialTubeLaw:
    walls = [Wall('exponential', E=E, thickness=H, reference_pressure=p_ref)]
    return ExponentialTubeLaw.from_specs(walls, np.array([R_REF]))


def test_hayashi_form_and_the_linear_stiffness_at_the_reference_pressure():
    ex = law()
    linear = TubeLaw.from_specs([Wall('linear_elastic', E=E, thickness=H,
                                      reference_pressure=P_REF)], np.array([R_REF]))
    D = np.linspace(1.0, 1.3, 7)                     # D / D_ref = sqrt(A / A_ref)
    p, _ = ex.elastic_pressure(ex.A_ref * D ** 2)
    assert_allclose(np.log(p / P_REF), ex.beta * (D - 1.0), rtol=1e-12)   # ln p linear in D
    below = ex.A_ref * np.array([0.7, 0.9]) ** 2       # below p_ref: the linear law itself
    assert_allclose(ex.elastic_pressure(below)[0], linear.elastic_pressure(below)[0])
    assert ex.beta[0] == pytest.approx(E * H / (R_REF * 0.75) / P_REF)
    assert_allclose(ex.elastic_pressure(ex.A_ref)[1], linear.elastic_pressure(linear.A_ref)[1])


def test_area_inverts_the_law_and_the_wave_speed_grows_as_the_root_of_pressure():
    ex = law()
    p = np.array([4e3, 6e3, 1e4, 1.33e4, 2e4])
    A = ex.area(p)
    assert_allclose(ex.elastic_pressure(A)[0], p, rtol=1e-12)
    c = ex.wave_speed(A, RHO)
    s = np.sqrt(A / ex.A_ref)
    hayashi = np.sqrt(ex.beta * p * s / (2 * RHO))   # c^2 = beta p s / 2 rho above p_ref
    assert_allclose(c[2:], hayashi[2:], rtol=1e-12)
    assert c[3] / c[2] > 1.12                        # +33 % pressure: faster by >12 %


def test_compiled_form_equals_the_law_and_its_derivative():
    ex = law()
    k, beta = ex.elastic_terms()
    form = ExponentialTubeLaw.form
    for A in ex.A_ref * np.array([0.8, 0.99, 1.0, 1.01, 1.2, 1.5]):
        p, dpdA, ok = kernels.tube_law(A, form, ex.A_ref[0], P_REF, k[0], beta[0])
        p_ref, dp_ref = ex.elastic_pressure(np.array([A]))
        assert ok and p == pytest.approx(p_ref[0], rel=1e-12)
        assert dpdA == pytest.approx(dp_ref[0], rel=1e-12)
        h = 1e-7 * A
        fd = (kernels.tube_law(A + h, form, ex.A_ref[0], P_REF, k[0], beta[0])[0]
              - kernels.tube_law(A - h, form, ex.A_ref[0], P_REF, k[0], beta[0])[0]) / (2 * h)
        assert dpdA == pytest.approx(fd, rel=1e-6)


def test_exponential_law_needs_a_positive_reference_pressure():
    with pytest.raises(ValueError, match='reference_pressure'):
        law(p_ref=0.0)
