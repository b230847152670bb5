"""Blood rheology: generalised Newtonian viscosity laws mu(gamma_dot).

Every model is a frozen dataclass with a ``density`` [kg/m^3] and two vectorised methods that
take the shear-rate magnitude ``gamma_dot >= 0`` [1/s] as an ndarray of any shape:

* ``viscosity(shear_rate)`` -> apparent viscosity mu [Pa s];
* ``viscosity_derivative(shear_rate)`` -> d mu / d gamma_dot [Pa s^2].

Both are finite at ``shear_rate = 0`` for every parameter set the constructors accept, so the
axisymmetric solver can evaluate them on the symmetry axis and the 1D solver at zero flow.
``stress`` (tau = mu gamma_dot [Pa]) and ``stress_derivative`` (d tau / d gamma_dot [Pa s])
follow from them; a well-posed law has ``stress_derivative > 0``.

The default parameters are those fitted to whole human blood by Cho & Kensey (1991); the
asymptotic viscosity 3.45 mPa s is the Newtonian reference they compare against.
``BLOOD_MODELS`` maps a case file's ``blood.model`` to its class and ``blood_from_case`` builds
the model from a :class:`hemo_ros.case.Blood`.

References
----------
.. [1] Y. I. Cho and K. R. Kensey, "Effects of the non-Newtonian viscosity of blood on flows
   in a diseased arterial vessel. Part 1: Steady flows", Biorheology 28:241-262, 1991.
.. [2] T. C. Papanastasiou, "Flows of materials with yield", J. Rheol. 31:385-404, 1987.
.. [3] K. Yasuda, R. C. Armstrong and R. E. Cohen, "Shear flow properties of concentrated
   solutions of linear and star branched polystyrenes", Rheol. Acta 20:163-178, 1981.
.. [4] M. M. Cross, "Rheology of non-Newtonian fluids: a new flow equation for pseudoplastic
   systems", J. Colloid Sci. 20:417-437, 1965.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # only for the annotation: the models do not need the case module
    from hemo_ros.case import Blood

#: Density of whole blood [kg/m^3], the default of :class:`hemo_ros.case.Blood`.
BLOOD_DENSITY = 1060.0
#: Cho & Kensey (1991) [1] high-shear (asymptotic) viscosity of whole blood [Pa s].
MU_INF_CHO_KENSEY = 3.45e-3
#: Cho & Kensey (1991) [1] zero-shear viscosity of whole blood [Pa s].
MU_0_CHO_KENSEY = 0.056
#: Where a law's derivative has a vertical tangent at gamma_dot = 0 (an exponent below 1),
#: the derivative is evaluated at this shear rate instead [1/s] so that it stays finite.
DERIVATIVE_FLOOR = 1.0e-6


def _check_positive(model: str, name: str, value: float) -> None:
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f'{model}: `{name}` must be positive and finite, got {value!r}.')


def _check_nonnegative(model: str, name: str, value: float) -> None:
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f'{model}: `{name}` must be non-negative and finite, got {value!r}.')


def _magnitude(shear_rate: np.ndarray) -> np.ndarray:
    return np.abs(np.asarray(shear_rate, dtype=float))


def _floored(x: np.ndarray, exponent: float) -> np.ndarray:
    """Shear rate at which to evaluate a derivative containing ``x ** (exponent - 1)``.

    For ``exponent < 1`` that power is unbounded at 0, so x is floored at
    ``DERIVATIVE_FLOOR``; otherwise x is returned unchanged.
    """
    return np.maximum(x, DERIVATIVE_FLOOR) if exponent < 1.0 else x


class BloodModel:
    """Base class documenting the contract of a blood viscosity law.

    Subclasses are frozen dataclasses with a ``density`` field [kg/m^3] that validate their
    parameters in ``__post_init__`` (``ValueError`` naming the parameter) and implement
    ``viscosity`` and ``viscosity_derivative``.
    """

    density: float

    @property
    def name(self) -> str:
        """Key of this law in :data:`BLOOD_MODELS`."""
        return next(k for k, v in BLOOD_MODELS.items() if v is type(self))

    def viscosity(self, shear_rate: np.ndarray) -> np.ndarray:
        """Apparent viscosity mu [Pa s] at shear-rate magnitude ``shear_rate`` [1/s]."""
        raise NotImplementedError

    def viscosity_derivative(self, shear_rate: np.ndarray) -> np.ndarray:
        """Derivative d mu / d gamma_dot [Pa s^2] at ``shear_rate`` [1/s]."""
        raise NotImplementedError

    def viscosity_and_derivative(self, shear_rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Both ``viscosity`` [Pa s] and ``viscosity_derivative`` [Pa s^2] in one call.

        Laws whose two formulas share work override this; callers that need both (Newton
        tangents) should use it.
        """
        return self.viscosity(shear_rate), self.viscosity_derivative(shear_rate)

    def stress(self, shear_rate: np.ndarray) -> np.ndarray:
        """Shear stress magnitude tau = mu(gamma_dot) gamma_dot [Pa]."""
        gd = _magnitude(shear_rate)
        return self.viscosity(gd) * gd

    def stress_derivative(self, shear_rate: np.ndarray) -> np.ndarray:
        """Tangent d tau / d gamma_dot = mu + gamma_dot d mu / d gamma_dot [Pa s]."""
        gd = _magnitude(shear_rate)
        mu, dmu = self.viscosity_and_derivative(gd)
        return mu + gd * dmu

    def _check_density(self) -> None:
        _check_positive(type(self).__name__, 'density', self.density)


@dataclass(frozen=True)
class NewtonianBlood(BloodModel):
    """Constant viscosity ``mu``.

    Parameters
    ----------
    mu : float
        Dynamic viscosity [Pa s]; default 3.45 mPa s, the Newtonian reference of [1].
    density : float
        [kg/m^3].
    """

    mu: float = MU_INF_CHO_KENSEY
    density: float = BLOOD_DENSITY

    def __post_init__(self) -> None:
        _check_positive('NewtonianBlood', 'mu', self.mu)
        self._check_density()

    def viscosity(self, shear_rate: np.ndarray) -> np.ndarray:
        """Constant viscosity [Pa s], broadcast to the shape of ``shear_rate``."""
        return np.full(np.shape(shear_rate), self.mu)

    def viscosity_derivative(self, shear_rate: np.ndarray) -> np.ndarray:
        """Zero [Pa s^2]."""
        return np.zeros(np.shape(shear_rate))


@dataclass(frozen=True)
class PowerLawBlood(BloodModel):
    """Ostwald-de Waele power law mu = K max(gamma_dot, gamma_min)^(n - 1).

    The viscosity of a shear-thinning power law (n < 1) is unbounded as gamma_dot -> 0, so it
    is held at its value at ``shear_rate_min`` below that rate (a Newtonian core; the
    derivative is zero there).

    Parameters
    ----------
    consistency : float
        K [Pa s^n]; default 0.035 Pa s^n [1].
    flow_index : float
        n [-]; default 0.6 [1].
    shear_rate_min : float
        gamma_min > 0 [1/s]; default 1e-3 1/s (mu <= 0.55 Pa s with the defaults).
    density : float
        [kg/m^3].
    """

    consistency: float = 0.035
    flow_index: float = 0.6
    shear_rate_min: float = 1.0e-3
    density: float = BLOOD_DENSITY

    def __post_init__(self) -> None:
        _check_positive('PowerLawBlood', 'consistency', self.consistency)
        _check_positive('PowerLawBlood', 'flow_index', self.flow_index)
        # Positive so that mu(0) is finite (n < 1) and non-zero (n > 1).
        _check_positive('PowerLawBlood', 'shear_rate_min', self.shear_rate_min)
        self._check_density()

    def viscosity(self, shear_rate: np.ndarray) -> np.ndarray:
        """Power-law viscosity K max(gamma_dot, gamma_min)^(n - 1) [Pa s]."""
        gd = np.maximum(_magnitude(shear_rate), self.shear_rate_min)
        return self.consistency * np.power(gd, self.flow_index - 1.0)

    def viscosity_derivative(self, shear_rate: np.ndarray) -> np.ndarray:
        """K (n - 1) gamma_dot^(n - 2) above gamma_min, zero below [Pa s^2]."""
        gd = _magnitude(shear_rate)
        n = self.flow_index
        active = gd > self.shear_rate_min
        gd_safe = np.maximum(gd, self.shear_rate_min)
        return np.where(active, self.consistency * (n - 1.0) * gd_safe ** (n - 2.0), 0.0)


@dataclass(frozen=True)
class CarreauBlood(BloodModel):
    """Carreau law mu = mu_inf + (mu_0 - mu_inf) (1 + (lambda gamma_dot)^2)^((n - 1)/2).

    Parameters
    ----------
    mu_0, mu_inf : float
        Zero- and infinite-shear viscosities [Pa s]; defaults 0.056 and 3.45e-3 Pa s [1].
    relaxation_time : float
        lambda [s]; default 3.313 s [1].
    power_index : float
        n [-]; default 0.3568 [1].
    density : float
        [kg/m^3].
    """

    mu_0: float = MU_0_CHO_KENSEY
    mu_inf: float = MU_INF_CHO_KENSEY
    relaxation_time: float = 3.313
    power_index: float = 0.3568
    density: float = BLOOD_DENSITY

    def __post_init__(self) -> None:
        _check_positive('CarreauBlood', 'mu_0', self.mu_0)
        _check_nonnegative('CarreauBlood', 'mu_inf', self.mu_inf)
        _check_nonnegative('CarreauBlood', 'relaxation_time', self.relaxation_time)
        _check_positive('CarreauBlood', 'power_index', self.power_index)
        self._check_density()

    def viscosity(self, shear_rate: np.ndarray) -> np.ndarray:
        """Carreau viscosity [Pa s]."""
        x2 = (self.relaxation_time * _magnitude(shear_rate)) ** 2
        return self.mu_inf + (self.mu_0 - self.mu_inf) * (1.0 + x2) ** (
            0.5 * (self.power_index - 1.0))

    def viscosity_derivative(self, shear_rate: np.ndarray) -> np.ndarray:
        """(mu_0 - mu_inf) (n - 1) lambda^2 gamma_dot (1 + (lambda gamma_dot)^2)^((n-3)/2)."""
        gd = _magnitude(shear_rate)
        lam, n = self.relaxation_time, self.power_index
        return ((self.mu_0 - self.mu_inf) * (n - 1.0) * lam * lam * gd
                * (1.0 + (lam * gd) ** 2) ** (0.5 * (n - 3.0)))

    def viscosity_and_derivative(self, shear_rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Viscosity [Pa s] and its derivative [Pa s^2], sharing one power evaluation."""
        gd = _magnitude(shear_rate)
        lam, n = self.relaxation_time, self.power_index
        s = 1.0 + (lam * gd) ** 2
        excess = (self.mu_0 - self.mu_inf) * s ** (0.5 * (n - 1.0))
        return self.mu_inf + excess, excess * (n - 1.0) * lam * lam * gd / s


@dataclass(frozen=True)
class CarreauYasudaBlood(BloodModel):
    """Carreau-Yasuda law [3] mu = mu_inf + (mu_0 - mu_inf) (1 + (lambda gd)^a)^((n - 1)/a).

    Parameters
    ----------
    mu_0, mu_inf : float
        Zero- and infinite-shear viscosities [Pa s]; defaults 0.056 and 3.45e-3 Pa s [1].
    relaxation_time : float
        lambda [s]; default 1.902 s [1].
    power_index : float
        n [-]; default 0.22 [1].
    yasuda_exponent : float
        a [-]; default 1.25 [1]. a = 2 is the Carreau law.
    density : float
        [kg/m^3].
    """

    mu_0: float = MU_0_CHO_KENSEY
    mu_inf: float = MU_INF_CHO_KENSEY
    relaxation_time: float = 1.902
    power_index: float = 0.22
    yasuda_exponent: float = 1.25
    density: float = BLOOD_DENSITY

    def __post_init__(self) -> None:
        _check_positive('CarreauYasudaBlood', 'mu_0', self.mu_0)
        _check_nonnegative('CarreauYasudaBlood', 'mu_inf', self.mu_inf)
        _check_nonnegative('CarreauYasudaBlood', 'relaxation_time', self.relaxation_time)
        _check_positive('CarreauYasudaBlood', 'power_index', self.power_index)
        _check_positive('CarreauYasudaBlood', 'yasuda_exponent', self.yasuda_exponent)
        self._check_density()

    def viscosity(self, shear_rate: np.ndarray) -> np.ndarray:
        """Carreau-Yasuda viscosity [Pa s]."""
        a = self.yasuda_exponent
        xa = (self.relaxation_time * _magnitude(shear_rate)) ** a
        return self.mu_inf + (self.mu_0 - self.mu_inf) * (1.0 + xa) ** (
            (self.power_index - 1.0) / a)

    def viscosity_derivative(self, shear_rate: np.ndarray) -> np.ndarray:
        """(mu_0 - mu_inf) (n-1) lambda^a gd^(a-1) (1 + (lambda gd)^a)^((n-1)/a - 1).

        For a < 1 the tangent is vertical at gd = 0 and gd is floored at
        ``DERIVATIVE_FLOOR``.
        """
        lam, n, a = self.relaxation_time, self.power_index, self.yasuda_exponent
        gd = _floored(_magnitude(shear_rate), a)
        return ((self.mu_0 - self.mu_inf) * (n - 1.0) * lam ** a * gd ** (a - 1.0)
                * (1.0 + (lam * gd) ** a) ** ((n - 1.0) / a - 1.0))


@dataclass(frozen=True)
class CrossBlood(BloodModel):
    """Cross law [4] mu = mu_inf + (mu_0 - mu_inf) / (1 + (lambda gamma_dot)^m).

    Parameters
    ----------
    mu_0, mu_inf : float
        Zero- and infinite-shear viscosities [Pa s]; defaults 0.056 and 3.45e-3 Pa s [1].
    relaxation_time : float
        lambda [s]; default 1.007 s [1].
    cross_exponent : float
        m [-]; default 1.028 [1].
    density : float
        [kg/m^3].
    """

    mu_0: float = MU_0_CHO_KENSEY
    mu_inf: float = MU_INF_CHO_KENSEY
    relaxation_time: float = 1.007
    cross_exponent: float = 1.028
    density: float = BLOOD_DENSITY

    def __post_init__(self) -> None:
        _check_positive('CrossBlood', 'mu_0', self.mu_0)
        _check_nonnegative('CrossBlood', 'mu_inf', self.mu_inf)
        _check_nonnegative('CrossBlood', 'relaxation_time', self.relaxation_time)
        _check_positive('CrossBlood', 'cross_exponent', self.cross_exponent)
        self._check_density()

    def viscosity(self, shear_rate: np.ndarray) -> np.ndarray:
        """Cross viscosity [Pa s]."""
        xm = (self.relaxation_time * _magnitude(shear_rate)) ** self.cross_exponent
        return self.mu_inf + (self.mu_0 - self.mu_inf) / (1.0 + xm)

    def viscosity_derivative(self, shear_rate: np.ndarray) -> np.ndarray:
        """-(mu_0 - mu_inf) m lambda^m gd^(m-1) / (1 + (lambda gd)^m)^2 [Pa s^2].

        For m < 1 gd is floored at ``DERIVATIVE_FLOOR``.
        """
        lam, m = self.relaxation_time, self.cross_exponent
        gd = _floored(_magnitude(shear_rate), m)
        return (-(self.mu_0 - self.mu_inf) * m * lam ** m * gd ** (m - 1.0)
                / (1.0 + (lam * gd) ** m) ** 2)


@dataclass(frozen=True)
class CassonBlood(BloodModel):
    """Casson law sqrt(tau) = sqrt(tau_y) + sqrt(eta gd), with a regularised yield stress.

    The ideal Casson viscosity (sqrt(eta) + sqrt(tau_y / gd))^2 is unbounded at gd = 0. The
    yield term is regularised with Papanastasiou's exponential [2], tau_y -> tau_y (1 -
    exp(-m gd)), inside the Casson square root:

        mu = eta + f + 2 sqrt(eta f),   f = tau_y (1 - exp(-m gd)) / gd,

    so mu(0) = (sqrt(eta) + sqrt(m tau_y))^2 and mu is smooth in gd; for m gd >> 1 it is the
    Casson law. tau_y = 0 gives the Newtonian fluid of viscosity eta exactly.

    Parameters
    ----------
    plastic_viscosity : float
        Casson viscosity eta [Pa s]; default 3.45e-3 Pa s [1].
    yield_stress : float
        tau_y [Pa]; default 5.0e-3 Pa (0.05 dyn/cm^2), the whole-blood value used by [1].
    regularisation : float
        Papanastasiou exponent m [s]; default 100 s (mu(0) = 0.59 Pa s with the defaults;
        the stress is within 1% of Casson's for gd > 0.05 1/s).
    density : float
        [kg/m^3].
    """

    plastic_viscosity: float = MU_INF_CHO_KENSEY
    yield_stress: float = 5.0e-3
    regularisation: float = 100.0
    density: float = BLOOD_DENSITY

    def __post_init__(self) -> None:
        _check_positive('CassonBlood', 'plastic_viscosity', self.plastic_viscosity)
        _check_nonnegative('CassonBlood', 'yield_stress', self.yield_stress)
        _check_positive('CassonBlood', 'regularisation', self.regularisation)
        self._check_density()

    def _h(self, x: np.ndarray) -> np.ndarray:
        """h(x) = (1 - e^-x) / x, h(0) = 1, at x = m gd >= 0."""
        xs = np.where(x > 0.0, x, 1.0)
        return np.where(x > 0.0, -np.expm1(-xs) / xs, 1.0)

    def _g(self, x: np.ndarray) -> np.ndarray:
        """g(x) = h'(x) = (x e^-x - (1 - e^-x)) / x^2, g(0) = -1/2, at x = m gd >= 0."""
        small = x < 1.0e-2
        xb = np.where(small, 1.0, x)
        g = (xb * np.exp(-xb) + np.expm1(-xb)) / (xb * xb)
        # The direct form cancels for small x (it loses ~4e-16/x relative): use the Taylor
        # series there, truncated with an error below x^5 / 840 < 2e-13.
        if small.any():
            xk = x[small]
            g[small] = -0.5 + xk * (1 / 3 - xk * (1 / 8 - xk * (1 / 30 - xk / 144)))
        return g

    def viscosity(self, shear_rate: np.ndarray) -> np.ndarray:
        """Regularised Casson viscosity [Pa s]."""
        f = self.yield_stress * self.regularisation * self._h(
            self.regularisation * _magnitude(shear_rate))
        return self.plastic_viscosity + f + 2.0 * np.sqrt(self.plastic_viscosity * f)

    def viscosity_derivative(self, shear_rate: np.ndarray) -> np.ndarray:
        """Derivative f' (1 + sqrt(eta / f)), written without dividing by f [Pa s^2]."""
        return self.viscosity_and_derivative(shear_rate)[1]

    def viscosity_and_derivative(self, shear_rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Viscosity [Pa s] and derivative [Pa s^2] from one evaluation of h and g."""
        m, ty, eta = self.regularisation, self.yield_stress, self.plastic_viscosity
        x = m * _magnitude(shear_rate)
        h, g = self._h(x), self._g(x)
        sqrt_h = np.sqrt(h)
        mu = eta + ty * m * h + 2.0 * np.sqrt(eta * ty * m) * sqrt_h
        return mu, ty * m * m * g + np.sqrt(eta * ty) * m ** 1.5 * g / sqrt_h


BLOOD_MODELS: dict[str, type[BloodModel]] = {
    'newtonian': NewtonianBlood,
    'power_law': PowerLawBlood,
    'carreau': CarreauBlood,
    'carreau_yasuda': CarreauYasudaBlood,
    'cross': CrossBlood,
    'casson': CassonBlood,
}


def model_parameters(model: str) -> tuple[str, ...]:
    """Names a case file may set in ``blood.parameters`` for law ``model``.

    Density always comes from ``blood.density`` and the Newtonian viscosity from
    ``blood.viscosity``, so 'newtonian' takes no parameters.
    """
    if model not in BLOOD_MODELS:
        raise ValueError(f'blood `model` must be one of {sorted(BLOOD_MODELS)}, got {model!r}.')
    if model == 'newtonian':
        return ()
    return tuple(f.name for f in fields(BLOOD_MODELS[model]) if f.name != 'density')


def blood_from_case(blood: Blood) -> BloodModel:
    """Build the viscosity law of a case's :class:`hemo_ros.case.Blood`.

    ``blood.model`` selects the class in :data:`BLOOD_MODELS`; ``blood.density`` is used
    as is. For 'newtonian' the viscosity is ``blood.viscosity``. For the other laws
    ``blood.viscosity`` is not used: the law's parameters are the defaults of its class
    (Cho & Kensey 1991), overridden by the ``(name, value)`` pairs of ``blood.parameters``
    (names as in :func:`model_parameters`).

    Raises
    ------
    ValueError
        Unknown model, unknown or repeated parameter name, or an invalid value.
    """
    allowed = model_parameters(blood.model)
    params = dict(blood.parameters)
    if len(params) != len(blood.parameters):
        raise ValueError(f'blood `parameters`: a name is given twice in {blood.parameters!r}.')
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise ValueError(f'blood `parameters`: unknown name(s) {unknown} for model '
                         f'{blood.model!r}; allowed: {list(allowed)}.')
    if blood.model == 'newtonian':
        return NewtonianBlood(mu=float(blood.viscosity), density=float(blood.density))
    kwargs = {k: float(v) for k, v in params.items()}
    return BLOOD_MODELS[blood.model](density=float(blood.density), **kwargs)
