"""A priori axial velocity profiles of the 1D model: momentum-flux coefficient and friction.

The friction term of the momentum equation is -K_R q / A with K_R = k0 + k1 sqrt(A), so that
every profile is evaluated in one vectorised expression.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from hemo_ros.case import Profile


@dataclass(frozen=True)
class ProfileCoefficients:
    """delta: momentum-flux (Coriolis) coefficient [-]; K_R = k0 + k1 sqrt(A) [m^2/s]."""

    delta: float
    k0: float
    k1: float


def polynomial_profile(gamma: float, nu: float) -> ProfileCoefficients:
    """Profile u = U (g+2)/g (1 - (r/R)^g): delta = (g+2)/(g+1), K_R = 2 pi nu (g+2).

    References
    ----------
    Smith N.P., Pullan A.J., Hunter P.J. (2002) SIAM J. Appl. Math. 62:990-1018;
    Alastruey J. et al. (2011) J. Biomech. 44:2250-2258 (gamma = 9 fits in-vivo data).
    """
    if gamma <= 0:
        raise ValueError('`profile.gamma` must be positive.')
    delta = (gamma + 2.0) / (gamma + 1.0)
    return ProfileCoefficients(delta, 2.0 * np.pi * nu * (gamma + 2.0), 0.0)


def flat_profile(nu: float, period: float) -> ProfileCoefficients:
    """Plug flow with a Stokes boundary layer of thickness d = sqrt(nu T / (2 pi)).

    The wall shear is mu U / d, so K_R = 2 pi nu R / d = k1 sqrt(A), k1 = 2 sqrt(pi) nu / d,
    and delta = 1.

    References
    ----------
    Olufsen M.S. et al. (2000) Ann. Biomed. Eng. 28:1281-1299, section 2.
    """
    d = np.sqrt(nu * period / (2.0 * np.pi))
    return ProfileCoefficients(1.0, 0.0, 2.0 * np.sqrt(np.pi) * nu / d)


def profile_coefficients(profile: Profile, nu: float, period: float) -> ProfileCoefficients:
    """Coefficients for a case-file profile; ``nu`` [m^2/s], ``period`` [s].

    The profile's friction always; its momentum-flux coefficient unless ``profile.alpha``
    sets delta apart (e.g. Poiseuille friction K_R = 8 pi nu with delta = 1, Boileau et al.
    2015 benchmark 6).
    """
    if profile.kind == 'flat':
        coef = flat_profile(nu, period)
    elif profile.kind == 'parabolic':
        coef = polynomial_profile(2.0, nu)
    elif profile.kind == 'polynomial':
        coef = polynomial_profile(profile.gamma, nu)
    else:
        raise ValueError(f"unknown profile type '{profile.kind}': use flat, parabolic or "
                         'polynomial')
    return coef if profile.alpha is None else replace(coef, delta=float(profile.alpha))


def shear_thinning_friction(case_profiles: list[Profile], element_vessel: np.ndarray,
                            model, nu: float, period: float) -> Callable:
    """Friction ``(q, A) -> (K_R, dK_dq, dK_dA)`` for a shear-thinning blood ``model``.

    The viscosity is taken at the wall shear rate of each element's assumed profile
    (polynomial: (g+2) U / R; flat: U / d with the Newtonian Stokes-layer thickness d), the
    approximation of ``rheology_pipe.effective_friction``.
    """
    from hemo_ros.laws.rheology_pipe import effective_friction, effective_friction_flat
    gamma = np.array([2.0 if p.kind == 'parabolic' else p.gamma for p in case_profiles])
    flat = np.array([p.kind == 'flat' for p in case_profiles])[element_vessel][:, None]
    g = gamma[element_vessel][:, None]
    d = np.sqrt(nu * period / (2.0 * np.pi))

    def friction(q: np.ndarray, A: np.ndarray) -> tuple[np.ndarray, ...]:
        out = effective_friction(q, A, np.where(flat, 2.0, g), model)
        if flat.any():
            plug = effective_friction_flat(q, A, d, model)
            out = tuple(np.where(flat, a, b) for a, b in zip(plug, out))
        return out
    return friction
