"""Newton tangent dp/dA of every wall model against central finite differences."""
import numpy as np
from numpy.testing import assert_allclose
import pytest
from wall_params import R_REF, wall

from hemo_ros.laws.wall import WALL_MODELS
from hemo_ros.laws.wall_stress import wall_stress

KINDS = ['linear_elastic', 'kelvin_voigt', 'sls', 'prony', 'two_layer', 'gent']


def loaded_law(kind):
    """Law over 4 nodes of different radii, after 40 steps of pulsatile strain (history)."""
    R = R_REF * np.array([0.7, 1.0, 1.3, 2.0])
    law = WALL_MODELS[kind].from_specs([wall(kind)] * 4, R)
    dt = 1e-3
    state = law.init_state(law.A_ref * 1.02 ** 2)
    for k in range(40):
        A = law.A_ref * (1.02 + 0.04 * np.sin(0.1 * k + np.arange(4))) ** 2
        state = law.update_state(A, state, dt)
    return law, state, dt


def test_all_issue5_kinds_registered():
    assert set(KINDS) <= set(WALL_MODELS)


@pytest.mark.parametrize('kind', KINDS)
def test_tangent_matches_finite_difference(kind):
    law, state, dt = loaded_law(kind)
    A = law.A_ref * np.array([1.03, 1.1, 0.98, 1.2])
    p, dpdA = law.pressure(A, state, dt)
    d = 1e-6 * A
    fd = (law.pressure(A + d, state, dt)[0] - law.pressure(A - d, state, dt)[0]) / (2 * d)
    # central differences: truncation O(d^2) ~ 1e-12, round-off ~ 1e-16 p / d ~ 1e-9 relative
    assert_allclose(dpdA, fd, rtol=1e-7)
    # the viscous laws are stiffer at the step than their relaxed elastic law
    if kind in ('kelvin_voigt', 'sls', 'prony', 'two_layer'):
        assert np.all(dpdA > law.elastic_pressure(A)[1])


@pytest.mark.parametrize('kind', KINDS)
def test_wall_stress_outputs_every_model(kind):
    law, state, dt = loaded_law(kind)
    A = law.A_ref * 1.05
    p = law.pressure(A, state, dt)[0]
    state = law.update_state(A, state, dt)
    h = np.full(4, wall(kind).thickness) if kind == 'linear_elastic' else None
    s = wall_stress(law, A, p, state, thickness=h)
    assert_allclose(s.strain, np.full(4, np.sqrt(1.05) - 1.0), rtol=1e-12)
    # global equilibrium: int sigma_tt dr = p r_lumen (Laplace), exact for the thin laws; the
    # thick wall (linearised, reference radii) by the midpoint rule per layer, O((h/R)^2)
    R = np.sqrt(A / np.pi)
    if kind == 'two_layer':
        thick = law.radii[1:] - law.radii[:2]
        assert_allclose(np.sum(s.sigma_tt * thick, axis=0), p * law.radii[0], rtol=2e-3)
    else:
        hc = wall(kind).thickness * np.sqrt(law.A_ref / np.pi) / R
        assert_allclose(s.sigma_tt[0] * hc, p * R, rtol=1e-12)


def test_wall_stress_needs_thickness_for_plain_law():
    law = WALL_MODELS['linear_elastic'].from_specs([wall('linear_elastic')], np.array([R_REF]))
    with pytest.raises(ValueError, match='thickness'):
        wall_stress(law, law.A_ref, law.p_ref, None)
