"""Blood viscosity laws: derivatives, limits, asymptotes, validation, case factory."""
from dataclasses import fields

import numpy as np
from numpy.testing import assert_allclose
import pytest

from hemo_ros.laws.blood import (
    BLOOD_MODELS,
    DERIVATIVE_FLOOR,
    CarreauBlood,
    CarreauYasudaBlood,
    CassonBlood,
    CrossBlood,
    NewtonianBlood,
    PowerLawBlood,
    blood_from_case,
    model_parameters,
)

# Shear rates from the axis of a large artery to the wall of a small one [1/s].
SHEAR_RATES = np.logspace(-5, 4, 91)

# Parameter sets beyond the defaults: exponents below 1 (vertical tangent at gd = 0),
# shear-thickening power law, a sharper Casson regularisation.
VARIANTS = [
    NewtonianBlood(),
    PowerLawBlood(),
    PowerLawBlood(flow_index=1.4),
    CarreauBlood(),
    CarreauYasudaBlood(),
    CarreauYasudaBlood(yasuda_exponent=0.644, power_index=0.392, relaxation_time=0.11),
    CrossBlood(),
    CrossBlood(cross_exponent=0.8),
    CassonBlood(),
    CassonBlood(regularisation=1.0e4),
]


@pytest.mark.parametrize('model', VARIANTS, ids=repr)
def test_viscosity_derivative_matches_central_differences(model):
    gd = SHEAR_RATES
    if isinstance(model, PowerLawBlood):   # stay clear of the kink at shear_rate_min
        gd = gd[np.abs(gd / max(model.shear_rate_min, 1e-300) - 1.0) > 1e-3]
    h = 1e-5 * gd
    fd = (model.viscosity(gd + h) - model.viscosity(gd - h)) / (2.0 * h)
    # Central differences with relative step 1e-5: truncation O(1e-10) relative, round-off
    # ~1e-16 mu / h; 1e-6 of the local derivative plus 1e-9 of mu/gd bounds both.
    assert_allclose(model.viscosity_derivative(gd), fd, rtol=1e-6,
                    atol=0.0 + 1e-9 * np.max(model.viscosity(gd) / gd))


@pytest.mark.parametrize('model', VARIANTS, ids=repr)
def test_zero_shear_is_finite_and_continuous(model):
    zero = np.zeros(3)
    mu0 = model.viscosity(zero)
    dmu0 = model.viscosity_derivative(zero)
    assert np.all(np.isfinite(mu0)) and np.all(mu0 > 0.0)
    assert np.all(np.isfinite(dmu0))
    # Continuity at 0: mu(eps) = mu(0) + eps mu'(0) + o(eps); with eps = 1e-9 1/s the
    # remainder is below 1e-5 mu(0) even for exponents below 1 (vertical tangent).
    eps = 1e-9
    assert_allclose(model.viscosity(np.full(3, eps)), mu0 + eps * dmu0, rtol=1e-5)


@pytest.mark.parametrize('model', VARIANTS, ids=repr)
def test_stress_increases_with_shear_rate(model):
    # Well-posedness of the generalised Newtonian law: tau(gd) strictly increasing.
    tau = model.stress(np.concatenate([[0.0], SHEAR_RATES]))
    assert np.all(np.diff(tau) > 0.0)
    assert np.all(model.stress_derivative(SHEAR_RATES) > 0.0)


def test_casson_series_branch_is_continuous():
    # The regularised Casson law switches to a Taylor series at m gd = 1e-2.
    model = CassonBlood()
    edge = 1e-2 / model.regularisation
    gd = edge * np.array([1.0 - 1e-9, 1.0 + 1e-9])
    mu, dmu = model.viscosity(gd), model.viscosity_derivative(gd)
    # Across the switch the change must be the smooth one, dmu * dgd (5e-12 Pa s here); a
    # branch mismatch would add the series truncation or the cancellation error (>1e-14).
    assert_allclose(mu[1] - mu[0], dmu[0] * (gd[1] - gd[0]), rtol=1e-3)
    assert_allclose(dmu[1], dmu[0], rtol=1e-8)


def test_casson_far_from_yield_is_the_ideal_casson_law():
    model = CassonBlood()
    gd = np.logspace(-1, 4, 11)   # m gd >= 10: the regularisation factor exp(-m gd) < 5e-5
    ideal = (np.sqrt(model.plastic_viscosity) + np.sqrt(model.yield_stress / gd)) ** 2
    assert_allclose(model.viscosity(gd), ideal, rtol=5e-5)


def test_carreau_yasuda_with_a_equal_2_is_carreau():
    cy = CarreauYasudaBlood(relaxation_time=3.313, power_index=0.3568, yasuda_exponent=2.0)
    assert_allclose(cy.viscosity(SHEAR_RATES), CarreauBlood().viscosity(SHEAR_RATES),
                    rtol=1e-14)
    assert_allclose(cy.viscosity_derivative(SHEAR_RATES),
                    CarreauBlood().viscosity_derivative(SHEAR_RATES), rtol=1e-12)


@pytest.mark.parametrize('cls', [CarreauBlood, CarreauYasudaBlood, CrossBlood])
def test_plateaus_of_the_bounded_laws(cls):
    model = cls()
    assert_allclose(model.viscosity(np.zeros(1)), model.mu_0, rtol=1e-15)
    # Far above 1/lambda the law tends to mu_inf; at 1e9 1/s the excess is below 1e-3 mu_inf
    # for the Cho & Kensey exponents.
    assert_allclose(model.viscosity(np.array([1e9])), model.mu_inf, rtol=1e-3)


@pytest.mark.parametrize('model, mu', [
    (PowerLawBlood(consistency=4e-3, flow_index=1.0), 4e-3),
    (CarreauBlood(relaxation_time=0.0), CarreauBlood().mu_0),
    (CarreauBlood(power_index=1.0), CarreauBlood().mu_0),
    (CarreauYasudaBlood(relaxation_time=0.0), CarreauYasudaBlood().mu_0),
    (CrossBlood(relaxation_time=0.0), CrossBlood().mu_0),
    (CassonBlood(yield_stress=0.0), CassonBlood().plastic_viscosity),
    (CarreauBlood(mu_0=3e-3, mu_inf=3e-3), 3e-3),
], ids=repr)
def test_newtonian_limits_have_constant_viscosity(model, mu):
    assert_allclose(model.viscosity(SHEAR_RATES), mu, rtol=1e-14)
    assert_allclose(model.viscosity_derivative(SHEAR_RATES), 0.0, atol=1e-14 * mu)


def test_derivative_floor_keeps_vertical_tangents_finite():
    model = CrossBlood(cross_exponent=0.5)
    d0 = model.viscosity_derivative(np.zeros(1))[0]
    assert_allclose(d0, model.viscosity_derivative(np.array([DERIVATIVE_FLOOR]))[0])


def _parameter_fields(cls):
    return [(cls, f.name) for f in fields(cls)]


@pytest.mark.parametrize('cls, name', [p for c in BLOOD_MODELS.values()
                                        for p in _parameter_fields(c)],
                         ids=lambda v: v if isinstance(v, str) else v.__name__)
def test_negative_parameter_is_rejected_by_name(cls, name):
    with pytest.raises(ValueError, match=f'`{name}`'):
        cls(**{name: -1.0})


@pytest.mark.parametrize('cls, name', [(NewtonianBlood, 'mu'), (CarreauBlood, 'mu_0'),
                                       (CarreauBlood, 'power_index'), (CassonBlood,
                                       'regularisation'), (PowerLawBlood, 'consistency'),
                                       (CarreauBlood, 'density')])
def test_zero_or_nan_where_positive_needed_is_rejected(cls, name):
    for bad in (0.0, float('nan')):
        with pytest.raises(ValueError, match=f'`{name}`'):
            cls(**{name: bad})


def test_power_law_needs_a_positive_cutoff():
    with pytest.raises(ValueError, match='`shear_rate_min`'):
        PowerLawBlood(flow_index=0.7, shear_rate_min=0.0)


def test_registry_names_round_trip():
    for key, cls in BLOOD_MODELS.items():
        assert cls().name == key


def test_blood_from_case_defaults_overrides_and_errors():
    from hemo_ros.case import Blood
    newt = blood_from_case(Blood(density=1050.0, viscosity=3.5e-3))
    assert newt == NewtonianBlood(mu=3.5e-3, density=1050.0)
    carreau = blood_from_case(Blood(model='carreau', parameters=(('mu_0', 0.05),)))
    assert carreau == CarreauBlood(mu_0=0.05, density=Blood().density)
    assert blood_from_case(Blood(model='casson')) == CassonBlood(density=Blood().density)
    with pytest.raises(ValueError, match='unknown name'):
        blood_from_case(Blood(model='cross', parameters=(('lambda', 1.0),)))
    with pytest.raises(ValueError, match='twice'):
        blood_from_case(Blood(model='cross', parameters=(('mu_0', 1.0), ('mu_0', 2.0))))
    with pytest.raises(ValueError, match='`model`'):
        blood_from_case(Blood(model='bingham'))
    with pytest.raises(ValueError, match='`relaxation_time`'):
        blood_from_case(Blood(model='carreau', parameters=(('relaxation_time', -1.0),)))
    assert model_parameters('newtonian') == ()
    assert 'yasuda_exponent' in model_parameters('carreau_yasuda')


@pytest.mark.parametrize('model', VARIANTS, ids=repr)
def test_combined_evaluation_equals_separate_calls(model):
    gd = np.concatenate([[0.0], SHEAR_RATES])
    mu, dmu = model.viscosity_and_derivative(gd)
    # Same formulas, possibly reordered: round-off only.
    assert_allclose(mu, model.viscosity(gd), rtol=1e-14)
    assert_allclose(dmu, model.viscosity_derivative(gd), rtol=1e-13, atol=0.0)
    assert np.shape(model.viscosity_and_derivative(2.0)[0]) == ()
