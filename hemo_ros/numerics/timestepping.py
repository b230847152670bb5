"""Time discretisations of M dU/dt + F(U) = 0, in one form for the assembly.

Every scheme is written as

    M (a0 U + a1 U_n + a2 U_{n-1}) / dt + sum_g w_g F(U_n + tau_g (U - U_n))
        + (1 - sum_g w_g) F(U_n) = 0,

so the assembly handles the theta method (one point tau = 1 of weight theta; theta = 1/2:
Crank-Nicolson, second order, no damping of unresolved modes), BDF2 (tau = 1, weight 1;
second order and L-stable: it damps the high-frequency ringing Crank-Nicolson leaves at large
steps) and the continuous Galerkin method in time cG(1) (U linear over the step, the
equations tested with a constant and integrated by 2-point Gauss quadrature: tau = 1/2 -+
sqrt(3)/6, weights 1/2) with the same code. ``theta`` is the weight the linear lumped
models (Windkessel ODEs) put on the new time level.
"""
from __future__ import annotations

from dataclasses import dataclass
import functools

import numpy as np


@dataclass(frozen=True)
class TimeScheme:
    """Coefficients of the form in the module docstring."""

    a0: float
    a1: float
    a2: float
    theta: float
    gauss: tuple[tuple[float, float], ...]      # (tau_g, w_g): where F is evaluated

    @property
    def old_weight(self) -> float:
        """Weight of F(U_n), known at the start of the step."""
        return 1.0 - sum(w for _, w in self.gauss)


@functools.lru_cache(maxsize=16)
def theta_method(theta: float) -> TimeScheme:
    """One-step theta rule (0.5: Crank-Nicolson, 1: backward Euler); one object per theta."""
    return TimeScheme(1.0, -1.0, 0.0, theta, ((1.0, theta),))


BDF2 = TimeScheme(1.5, -2.0, 0.5, 1.0, ((1.0, 1.0),))
"""Second-order backward differentiation (constant step); needs one previous step."""

_G = np.sqrt(3.0) / 6.0
GALERKIN = TimeScheme(1.0, -1.0, 0.0, 0.5, ((0.5 - _G, 0.5), (0.5 + _G, 0.5)))
"""Continuous Galerkin in time, cG(1), 2-point Gauss rule (second order at the steps).

References
----------
Hulme B.L. (1972) Math. Comp. 26:415-426 (one-step Galerkin methods in time); the thesis
this package follows uses a Galerkin time integration as its alternative to Crank-Nicolson.
"""
