"""Gent hyperelastic thin-wall tube law for large wall strains.

Strain energy (Gent 1996, Rubber Chem. Technol. 69:59-61), incompressible:

    W = -(G J_m / 2) ln(1 - (I1 - 3) / J_m).

The wall is a thin, axially tethered (lambda_z = 1) incompressible membrane, the configuration at
p_ref with lumen radius R_ref and thickness H being taken as the natural state of the increment
(as the linear law does). With hoop stretch lam = R/R_ref = sqrt(A/A_ref), radial stretch 1/lam,
I1 - 3 = (lam - 1/lam)^2 and the Cauchy hoop stress is

    sigma_tt = lam dW/dlam = G J_m (lam^2 - lam^-2) / (J_m - (lam - 1/lam)^2).

The Laplace law with the current radius R_ref lam and thickness H / lam gives

    p = p_ref + (G H / R_ref) J_m (1 - lam^-4) / (J_m - (lam - 1/lam)^2),

strictly increasing in lam on its domain |lam - 1/lam| < sqrt(J_m) and stiffening without bound
towards the limit (limiting chain extensibility). At small strain p - p_ref ~ 4 G H eps / R_ref,
the linear law with E = 3 G, nu = 1/2; J_m -> inf is the neo-Hookean tube. Its use for
arteries: Horgan & Saccomandi (2003) Biomech. Model. Mechanobiol. 1:251-266.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from hemo_ros.case import Wall
from hemo_ros.laws.registry import register_tube_law
from hemo_ros.laws.wall import TubeLaw
from hemo_ros.numerics.jit import FAST, njit


@njit(cache=True, error_model='numpy', fastmath=FAST)
def gent_law(A, A_ref, p0, k, c):
    """Gent law p = p0 + k (1 - s^-4) / (c - (s - 1/s)^2), s = sqrt(A / A_ref), c = J_m [-].

    Returns (p [Pa], dp/dA [Pa/m^2], inside); outside is an area beyond the limiting
    extensibility, (s - 1/s)^2 >= J_m.
    """
    s = np.sqrt(A / A_ref)
    x = s - 1.0 / s
    den = c - x * x
    ok = den > 0.0
    if not ok:
        den = 1e-300
    num = 1.0 - s ** -4
    dnum = 4.0 * s ** -5
    dden = -2.0 * x * (1.0 + s ** -2)
    return (p0 + k * num / den, k * (dnum * den - num * dden) / (den * den) / (2.0 * s * A_ref),
            ok)


class GentTubeLaw(TubeLaw):
    """Gent hyperelastic thin-wall law (history-free).

    Parameters
    ----------
    A_ref, p_ref : ndarray, shape (nnodes,)
        Lumen area at the reference pressure [m^2] and that pressure [Pa].
    shear_modulus : ndarray, shape (nnodes,)
        G [Pa].
    jm : ndarray, shape (nnodes,)
        Limiting extensibility J_m [-].
    thickness : ndarray, shape (nnodes,)
        Wall thickness H at the reference state [m].
    """

    def __init__(self, A_ref: np.ndarray, p_ref: np.ndarray, shear_modulus: np.ndarray,
                 jm: np.ndarray, thickness: np.ndarray) -> None:
        A_ref = np.asarray(A_ref, dtype=float)
        self.shear_modulus = np.asarray(shear_modulus, dtype=float)
        self.jm = np.asarray(jm, dtype=float)
        self.thickness = np.asarray(thickness, dtype=float)
        self.scale = self.shear_modulus * self.thickness / np.sqrt(A_ref / np.pi)   # G H / R
        super().__init__(A_ref, 4.0 * self.scale, p_ref)   # small-strain stiffness 4 G H / R

    @classmethod
    def from_specs(cls, walls: Sequence[Wall], R_ref: np.ndarray) -> 'GentTubeLaw':
        """Law for case walls ``walls``: ``shear_modulus`` (0: E/3), ``jm``, ``thickness``."""
        R_ref = np.asarray(R_ref, dtype=float)
        G = np.array([w.shear_modulus if w.shear_modulus else w.E / 3.0 for w in walls])
        jm = np.array([w.jm for w in walls])
        h = np.array([w.thickness for w in walls])
        if np.any(~(G > 0.0)):
            raise ValueError("wall.shear_modulus (or wall.E = 3 G) must be positive for kind "
                             "'gent'")
        if np.any(~(jm > 0.0)):
            raise ValueError("wall.jm (Gent limiting extensibility J_m) must be positive for "
                             "kind 'gent'")
        if np.any(~(h > 0.0)):
            raise ValueError("wall.thickness must be positive for kind 'gent'")
        p_ref = np.array([w.reference_pressure for w in walls])
        return cls(np.pi * R_ref ** 2, p_ref, G, jm, h)

    def step_terms(self, state: None, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(p_ref, G H J_m / R) of the Gent form in the compiled step (see TubeLaw)."""
        return self.p_ref, self.scale * self.jm

    def elastic_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """(G H J_m / R [Pa], J_m [-]) of the Gent form in the compiled step."""
        return self.scale * self.jm, self.jm

    def stretch_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Hoop stretches at which I1 - 3 = J_m (compressive, tensile) [-]."""
        root = np.sqrt(self.jm + 4.0)
        return 0.5 * (root - np.sqrt(self.jm)), 0.5 * (root + np.sqrt(self.jm))

    def pressure_of_stretch(self, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pressure increment p - p_ref [Pa] and d/dlam [Pa] at hoop stretch ``lam``."""
        x = lam - 1.0 / lam
        den = self.jm - x * x
        if np.any(den <= 0.0):
            raise ValueError('Gent wall: area beyond the limiting extensibility (I1 - 3 >= '
                             'J_m); raise wall.jm or check the pressure')
        num = 1.0 - lam ** -4
        dnum = 4.0 * lam ** -5
        dden = -2.0 * x * (1.0 + lam ** -2)
        c = self.scale * self.jm
        return c * num / den, c * (dnum * den - num * dden) / (den * den)

    def elastic_pressure(self, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pressure [Pa] and dp/dA [Pa/m^2]."""
        lam = np.sqrt(A / self.A_ref)
        dp, dp_dlam = self.pressure_of_stretch(lam)
        return self.p_ref + dp, dp_dlam / (2.0 * lam * self.A_ref)

    def area(self, p: np.ndarray) -> np.ndarray:
        """Equilibrium area [m^2] at pressure ``p`` [Pa], by bisection on the monotone law."""
        target = np.broadcast_to(np.asarray(p, dtype=float) - self.p_ref, self.A_ref.shape)
        lo, hi = self.stretch_limits()
        lo, hi = lo * (1.0 + 1e-12), hi * (1.0 - 1e-12)
        for _ in range(64):   # interval < 2 / 2^64: below round-off
            mid = 0.5 * (lo + hi)
            below = self.pressure_of_stretch(mid)[0] < target
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        lam = 0.5 * (lo + hi)
        return self.A_ref * lam * lam


register_tube_law('gent', GentTubeLaw, gent_law)
