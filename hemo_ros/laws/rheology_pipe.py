"""Steady, fully developed flow of a generalised Newtonian fluid in a rigid circular tube.

With the pressure gradient G = -dp/dz [Pa/m] the axial momentum balance gives the shear stress
tau(r) = G r / 2 exactly, for any viscosity law. The shear rate gamma_dot(r) = -du/dr solves
mu(gamma_dot) gamma_dot = tau(r) pointwise, and

    u(r) = int_r^R gamma_dot(s) ds,        q = 2 pi int_0^R u r dr = pi int_0^R r^2 gamma_dot dr

(the second form by parts, with u(R) = 0). This is the independent steady reference for the
axisymmetric solver and the source of the 1D model's effective friction.

The module also gives that friction: :func:`effective_friction` evaluates the viscosity at the
wall shear rate of the 1D model's assumed profile (see its docstring for the approximation).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from hemo_ros.laws.blood import BloodModel


def shear_rate_from_stress(model: BloodModel, stress: np.ndarray, rtol: float = 1e-13,
                           max_iter: int = 200) -> np.ndarray:
    """Solve mu(gamma_dot) gamma_dot = tau for the shear rate, elementwise.

    A bracket [lo, hi] with tau(lo) <= tau <= tau(hi) is grown geometrically, then refined by
    Newton steps on tau(gamma_dot) - tau, falling back to bisection when a step leaves the
    bracket. Assumes tau(gamma_dot) increases (``model.stress_derivative > 0``).

    Parameters
    ----------
    model : BloodModel
        Viscosity law.
    stress : ndarray, any shape
        Shear stress magnitude tau >= 0 [Pa].
    rtol : float
        Relative tolerance on gamma_dot.
    max_iter : int
        Iteration cap of each phase; ``RuntimeError`` if it is reached.

    Returns
    -------
    ndarray, same shape as ``stress``
        Shear rate gamma_dot >= 0 [1/s].
    """
    tau = np.abs(np.asarray(stress, dtype=float))
    mu0 = model.viscosity(np.zeros(1))[0]
    hi = np.maximum(tau / mu0, np.finfo(float).tiny)
    lo = np.zeros_like(tau)
    for _ in range(max_iter):
        short = model.stress(hi) < tau
        if not short.any():
            break
        lo = np.where(short, hi, lo)
        hi = np.where(short, 4.0 * hi, hi)
    else:
        raise RuntimeError('shear_rate_from_stress: could not bracket the shear rate.')
    x = np.where(tau > 0.0, hi, 0.0)
    return _newton_bisect(model, tau, x, lo, hi, rtol, max_iter)


def _newton_bisect(model: BloodModel, tau: np.ndarray, x: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray, rtol: float, max_iter: int) -> np.ndarray:
    """Safeguarded Newton iteration for tau(x) = tau inside the bracket [lo, hi]."""
    for _ in range(max_iter):
        mu, dmu = model.viscosity_and_derivative(x)
        f = mu * x - tau
        lo = np.where(f < 0.0, x, lo)
        hi = np.where(f > 0.0, x, hi)
        df = mu + x * dmu
        with np.errstate(divide='ignore', invalid='ignore'):
            step = np.where(f == 0.0, 0.0, f / df)
        x_new = x - step
        outside = ~np.isfinite(x_new) | (x_new < lo) | (x_new > hi)
        x_new = np.where(outside, 0.5 * (lo + hi), x_new)
        done = np.abs(x_new - x) <= rtol * np.abs(x_new)
        x = x_new
        if done.all():
            return x
    raise RuntimeError('shear_rate_from_stress: Newton iteration did not converge.')


def _graded_edges(panels: int, ratio: float = 0.25) -> np.ndarray:
    """Panel edges on [0, 1], graded geometrically (``ratio``) towards both ends."""
    half = max(panels // 2, 1)
    left = np.concatenate([[0.0], 0.5 * ratio ** np.arange(half - 1, -1, -1.0)])
    return np.concatenate([left, 1.0 - left[-2::-1]])


def _gauss_panels(a: np.ndarray, b: np.ndarray, panels: int,
                  order: int) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights on [a, b], shape a.shape + (nq,).

    The panels are graded towards both ends, where the integrands of this module lose
    smoothness: on the axis the shear rate of a power law behaves like r^(1/n).
    """
    xi, w = np.polynomial.legendre.leggauss(order)
    edges = _graded_edges(panels)
    t = (edges[:-1, None] + 0.5 * (xi[None, :] + 1.0) * np.diff(edges)[:, None]).ravel()
    wt = (0.5 * w[None, :] * np.diff(edges)[:, None]).ravel()
    a, b = np.asarray(a, dtype=float)[..., None], np.asarray(b, dtype=float)[..., None]
    return a + (b - a) * t, (b - a) * wt


def _radial_rule(model: BloodModel, pressure_gradient: float, a: np.ndarray, b: np.ndarray,
                 panels: int, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature on [a, b] for integrands in gamma_dot(G s / 2).

    For a law with a yield stress tau_y the interval is split at the yield radius
    r_y = 2 tau_y / G, where the (regularised) shear rate turns sharply from ~0 to the
    Casson branch.
    """
    tau_y = float(getattr(model, 'yield_stress', 0.0))
    if tau_y <= 0.0 or pressure_gradient == 0.0:
        return _gauss_panels(a, b, panels, order)
    c = np.clip(2.0 * tau_y / abs(pressure_gradient), a, b)
    s1, w1 = _gauss_panels(a, c, panels, order)
    s2, w2 = _gauss_panels(c, b, panels, order)
    return np.concatenate([s1, s2], axis=-1), np.concatenate([w1, w2], axis=-1)


@dataclass(frozen=True)
class PipeFlow:
    """Steady tube flow of one viscosity law.

    Attributes
    ----------
    pressure_gradient : float
        G = -dp/dz [Pa/m].
    radius : float
        R [m].
    r : ndarray, shape (nr,)
        Radii of the profile [m].
    u : ndarray, shape (nr,)
        Axial velocity u(r) [m/s].
    flow_rate : float
        q [m^3/s].
    wall_shear_stress : float
        tau_w = G R / 2 [Pa].
    wall_shear_rate : float
        gamma_dot at r = R [1/s].
    """

    pressure_gradient: float
    radius: float
    r: np.ndarray
    u: np.ndarray
    flow_rate: float
    wall_shear_stress: float
    wall_shear_rate: float


def pipe_velocity(model: BloodModel, pressure_gradient: float, radius: float, r: np.ndarray,
                  panels: int = 12, order: int = 10) -> np.ndarray:
    """Velocity u(r) = int_r^R gamma_dot(G s / 2) ds [m/s] by composite Gauss quadrature.

    Parameters
    ----------
    model : BloodModel
        Viscosity law.
    pressure_gradient : float
        G = -dp/dz [Pa/m]; negative G gives the mirrored (negative) profile.
    radius : float
        Tube radius R [m].
    r : ndarray, shape (nr,)
        Radii 0 <= r <= R [m].
    panels, order : int
        Composite Gauss-Legendre rule on each [r, R] (split at the yield radius of a
        yield-stress law): ``panels`` graded panels of ``order`` points.

    Returns
    -------
    ndarray, shape (nr,)
        u(r) [m/s].
    """
    r = np.asarray(r, dtype=float)
    _check_geometry(radius, r)
    s, w = _radial_rule(model, pressure_gradient, r, np.full_like(r, radius), panels, order)
    gd = shear_rate_from_stress(model, 0.5 * abs(pressure_gradient) * s)
    return np.sign(pressure_gradient) * np.sum(gd * w, axis=-1)


def pipe_flow_rate(model: BloodModel, pressure_gradient: float, radius: float,
                   panels: int = 12, order: int = 10) -> float:
    """Flow rate q = pi int_0^R r^2 gamma_dot(G r / 2) dr [m^3/s] of the steady tube flow."""
    _check_geometry(radius, np.zeros(1))
    s, w = _radial_rule(model, pressure_gradient, np.zeros(()), np.full((), radius), panels,
                        order)
    gd = shear_rate_from_stress(model, 0.5 * abs(pressure_gradient) * s)
    return float(np.sign(pressure_gradient) * np.pi * np.sum(s * s * gd * w))


def pipe_flow(model: BloodModel, pressure_gradient: float, radius: float,
              r: np.ndarray | None = None) -> PipeFlow:
    """Steady fully developed tube flow for a given pressure gradient G = -dp/dz [Pa/m].

    ``r`` [m] defaults to 101 equally spaced radii on [0, R].
    """
    r = np.linspace(0.0, radius, 101) if r is None else np.asarray(r, dtype=float)
    tau_w = 0.5 * pressure_gradient * radius
    gd_w = float(shear_rate_from_stress(model, np.array([tau_w]))[0])
    return PipeFlow(pressure_gradient=float(pressure_gradient), radius=float(radius), r=r,
                    u=pipe_velocity(model, pressure_gradient, radius, r),
                    flow_rate=pipe_flow_rate(model, pressure_gradient, radius),
                    wall_shear_stress=float(tau_w), wall_shear_rate=gd_w)


def pressure_gradient_for_flow(model: BloodModel, flow_rate: float, radius: float,
                               rtol: float = 1e-12) -> float:
    """Inverse problem: the G = -dp/dz [Pa/m] that drives flow rate ``flow_rate`` [m^3/s].

    q(G) is odd and increasing; G is bracketed from the Newtonian estimate with the zero-shear
    viscosity, then found with Brent's method to relative tolerance ``rtol``.
    """
    _check_geometry(radius, np.zeros(1))
    q = abs(float(flow_rate))
    if q == 0.0:
        return 0.0
    mu0 = model.viscosity(np.zeros(1))[0]
    lo = hi = 8.0 * mu0 * q / (np.pi * radius ** 4)
    while pipe_flow_rate(model, hi, radius) < q:
        lo, hi = hi, 4.0 * hi
    while pipe_flow_rate(model, lo, radius) > q:
        lo, hi = 0.25 * lo, lo
    G = brentq(lambda g: pipe_flow_rate(model, g, radius) - q, lo, hi, xtol=1e-300,
               rtol=max(rtol, 4.0 * np.finfo(float).eps))
    return float(np.sign(flow_rate) * G)


def _check_geometry(radius: float, r: np.ndarray) -> None:
    if not np.isfinite(radius) or radius <= 0.0:
        raise ValueError(f'`radius` must be positive and finite, got {radius!r}.')
    if np.any(r < 0.0) or np.any(r > radius * (1.0 + 1e-12)):
        raise ValueError('`r` must lie in [0, radius].')


def polynomial_wall_shear_rate(q: np.ndarray, A: np.ndarray,
                               profile_gamma: float | np.ndarray) -> np.ndarray:
    """Wall shear rate |du/dr|(R) = (gamma + 2) |U| / R of the profile U (g+2)/g (1-(r/R)^g).

    Parameters
    ----------
    q : ndarray, shape (nnodes,)
        Flow rate [m^3/s].
    A : ndarray, shape (nnodes,)
        Lumen area [m^2]; U = q / A, R = sqrt(A / pi).
    profile_gamma : float or ndarray, shape (nnodes,)
        Profile order gamma > 0 [-].

    Returns
    -------
    ndarray, shape (nnodes,)
        [1/s].
    """
    A = np.asarray(A, dtype=float)
    return (profile_gamma + 2.0) * np.abs(q) * np.sqrt(np.pi) / A ** 1.5


def effective_friction(q: np.ndarray, A: np.ndarray, profile_gamma: float | np.ndarray,
                       model: BloodModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1D friction coefficient K_R and its derivatives, for any viscosity law.

    The 1D momentum equation carries the friction -K_R q / A. For the polynomial profile
    u = U (g+2)/g (1 - (r/R)^g), U = q/A, R = sqrt(A/pi), the wall shear stress of a Newtonian
    fluid is mu (g+2) U / R, which gives K_R = 2 pi mu (g+2) / rho (8 pi nu for g = 2,
    22 pi nu for g = 9; SCIENCE.md section 1).

    Approximation (for non-Newtonian laws): the profile shape is kept, and the viscosity is
    the law's value at the profile's wall shear rate gd_w = (g+2) |U| / R, so the wall shear
    stress is taken as mu(gd_w) gd_w:

        K_R = 2 pi mu(gd_w) (g+2) / rho.

    This is exact for a Newtonian fluid; for a shear-thinning fluid it neglects the flattening
    of the real profile (its wall shear rate differs from gd_w) and the dependence of the
    momentum-flux coefficient on the rheology.

    Parameters
    ----------
    q : ndarray, shape (nnodes,)
        Flow rate [m^3/s].
    A : ndarray, shape (nnodes,)
        Lumen area [m^2].
    profile_gamma : float or ndarray, shape (nnodes,)
        Polynomial profile order g > 0 [-].
    model : BloodModel
        Viscosity law (its ``density`` is rho).

    Returns
    -------
    K_R : ndarray, shape (nnodes,)
        [m^2/s].
    dK_dq : ndarray, shape (nnodes,)
        dK_R/dq [1/m].
    dK_dA : ndarray, shape (nnodes,)
        dK_R/dA [1/s].
    """
    q = np.asarray(q, dtype=float)
    A = np.asarray(A, dtype=float)
    g = np.asarray(profile_gamma, dtype=float)
    if np.any(g <= 0.0):
        raise ValueError('`profile_gamma` must be positive.')
    if np.any(A <= 0.0):
        raise ValueError('`A` must be positive.')
    gd_w = polynomial_wall_shear_rate(q, A, g)
    c = 2.0 * np.pi * (g + 2.0) / model.density
    mu, dmu = model.viscosity_and_derivative(gd_w)
    K_R = c * mu
    dK_dgd = c * dmu
    dgd_dq = (g + 2.0) * np.sign(q) * np.sqrt(np.pi) / A ** 1.5
    return K_R, dK_dgd * dgd_dq, dK_dgd * (-1.5 * gd_w / A)


def effective_friction_flat(q: np.ndarray, A: np.ndarray, boundary_layer: float | np.ndarray,
                            model: BloodModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1D friction coefficient K_R of the flat (plug) profile with a wall boundary layer.

    The velocity U = q/A falls to 0 across a layer of thickness d at the wall, so the wall
    shear rate is gd_w = |U| / d and, with the same approximation as
    :func:`effective_friction` (viscosity taken at gd_w),

        K_R = 2 pi R mu(gd_w) / (rho d),   R = sqrt(A / pi).

    For a Newtonian fluid and d = sqrt(nu T / (2 pi)) this is the Stokes-layer friction of
    SCIENCE.md section 1, K_R = k1 sqrt(A) with k1 = 2 sqrt(pi) nu / d. For a shear-thinning
    law d is an input (e.g. from the high-shear viscosity), not recomputed from mu(gd_w).

    Parameters
    ----------
    q, A : ndarray, shape (nnodes,)
        Flow rate [m^3/s] and lumen area [m^2].
    boundary_layer : float or ndarray, shape (nnodes,)
        Layer thickness d > 0 [m].
    model : BloodModel
        Viscosity law.

    Returns
    -------
    K_R, dK_dq, dK_dA : ndarray, shape (nnodes,)
        [m^2/s], [1/m], [1/s].
    """
    q = np.asarray(q, dtype=float)
    A = np.asarray(A, dtype=float)
    d = np.asarray(boundary_layer, dtype=float)
    if np.any(d <= 0.0):
        raise ValueError('`boundary_layer` must be positive.')
    if np.any(A <= 0.0):
        raise ValueError('`A` must be positive.')
    R = np.sqrt(A / np.pi)
    gd_w = np.abs(q) / (A * d)
    mu, dmu = model.viscosity_and_derivative(gd_w)
    c = 2.0 * np.pi / (model.density * d)
    K_R = c * R * mu
    dK_dq = c * R * dmu * np.sign(q) / (A * d)
    dK_dA = c * (mu * R / (2.0 * A) - R * dmu * gd_w / A)
    return K_R, dK_dq, dK_dA


def friction(q: np.ndarray, A: np.ndarray, profile_gamma: float | np.ndarray,
             model: BloodModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 1D friction source F = -K_R q / A [m^3/s^2] and its tangents dF/dq, dF/dA.

    See :func:`effective_friction` for K_R. Returns ``(F, dF_dq [1/s], dF_dA [m/s^2])``.
    """
    q = np.asarray(q, dtype=float)
    A = np.asarray(A, dtype=float)
    K, dK_dq, dK_dA = effective_friction(q, A, profile_gamma, model)
    F = -K * q / A
    return F, -(K + q * dK_dq) / A, -q * dK_dA / A + K * q / (A * A)
