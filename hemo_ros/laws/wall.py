"""Tube laws closing the 1D system: transmural pressure as a function of lumen area.

Every law works on nodal arrays (one entry per mesh node of the vessels it serves), so
the solver evaluates all nodes of one wall kind in a single vectorised call. The contract:

* ``pressure(A, state, dt)`` -> ``(p, dp_dA)`` at the new time level, given the history
  ``state`` committed at the end of the previous step (None for elastic laws);
* ``init_state(A)`` -> history for a wall at rest at area ``A``;
* ``update_state(A, state, dt)`` -> the history after a converged step ending at ``A``;
* ``area(p)`` -> the elastic (equilibrium) area at pressure ``p``, for initial conditions;
* ``from_specs(walls, R_ref)`` (classmethod) builds the law for nodes whose case-file
  wall is ``walls[i]`` and reference radius ``R_ref[i]``.

The compiled step evaluates each law through its compiled function (``root_law`` and the
like below), registered with its class in :mod:`hemo_ros.laws.registry`, whose
``WALL_MODELS`` maps a case file's ``wall.type`` to its class.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from hemo_ros.case import Wall
from hemo_ros.laws.registry import WALL_MODELS, register_tube_law  # noqa: F401
from hemo_ros.numerics.jit import FAST, njit


@njit(cache=True, error_model='numpy', fastmath=FAST)
def root_law(A, A_ref, p0, k, c):
    """Linear elastic law p = p0 + k (s - 1), s = sqrt(A / A_ref): (p [Pa], dp/dA [Pa/m^2], True).

    Over one step also the viscoelastic and layered laws (their history in p0, their
    effective stiffness in k); ``c`` is unused.
    """
    s = np.sqrt(A / A_ref)
    return p0 + k * (s - 1.0), 0.5 * k / (s * A_ref), True


@njit(cache=True, error_model='numpy', fastmath=FAST)
def olufsen_law(A, A_ref, p0, k, c):
    """Olufsen's law p = p0 + k (1 - 1/s), s = sqrt(A / A_ref): (p [Pa], dp/dA [Pa/m^2], True)."""
    so = 1.0 / np.sqrt(A / A_ref)
    return p0 + k * (1.0 - so), 0.5 * k * so / A, True


@njit(cache=True, error_model='numpy', fastmath=FAST)
def exponential_law(A, A_ref, p0, k, c):
    """Exponential law p = p0 + k (exp(c (s - 1)) - 1) / c for s >= 1, root_law below.

    s = sqrt(A / A_ref), ``c`` the exponent beta [-]; returns (p [Pa], dp/dA [Pa/m^2], True).
    """
    s = np.sqrt(A / A_ref)
    if s < 1.0:
        return root_law(A, A_ref, p0, k, c)
    e = np.exp(c * (s - 1.0))
    # p0 - k (1 - e) / c is p0 + k (e - 1) / c to the bit; written so, LLVM does not merge the
    # two branches' final sums, which would drop the fused multiply-add below p_ref
    return p0 - k * (1.0 - e) / c, 0.5 * k * e / (s * A_ref), True


class TubeLaw:
    """Base class: elastic, history-free law ``p = p_ref + stiffness (sqrt(A/A_ref) - 1)``.

    Parameters
    ----------
    A_ref : ndarray, shape (nnodes,)
        Lumen area at the reference pressure [m^2].
    stiffness : ndarray, shape (nnodes,)
        E h / (R_ref (1 - nu^2)) [Pa].
    p_ref : ndarray, shape (nnodes,)
        Reference pressure [Pa].
    """

    form: int   # code of the compiled law in the registry, set by register_tube_law

    def __init__(self, A_ref: np.ndarray, stiffness: np.ndarray, p_ref: np.ndarray) -> None:
        self.A_ref = np.asarray(A_ref, dtype=float)
        self.stiffness = np.asarray(stiffness, dtype=float)
        self.p_ref = np.asarray(p_ref, dtype=float)

    @classmethod
    def from_specs(cls, walls: Sequence[Wall], R_ref: np.ndarray) -> 'TubeLaw':
        """Linear elastic thin-wall law for nodes of walls ``walls`` and radii ``R_ref`` [m]."""
        E = np.array([w.E for w in walls])
        h = np.array([w.thickness for w in walls])
        nu = np.array([w.poisson for w in walls])
        p_ref = np.array([w.reference_pressure for w in walls])
        return cls(np.pi * R_ref ** 2, linear_elastic_stiffness(E, h, R_ref, nu), p_ref)

    def init_state(self, A: np.ndarray) -> Any:
        """History of a wall at rest at area ``A`` (none for elastic laws)."""
        return None

    def update_state(self, A: np.ndarray, state: Any, dt: float) -> Any:
        """History after a converged step that ended at area ``A`` [m^2]."""
        return state

    def elastic_pressure(self, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elastic pressure [Pa] and its derivative dp/dA [Pa/m^2]."""
        s = np.sqrt(A / self.A_ref)
        p = self.p_ref + self.stiffness * (s - 1.0)
        return p, 0.5 * self.stiffness / (s * self.A_ref)

    def pressure(self, A: np.ndarray, state: Any, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Pressure [Pa] and dp/dA [Pa/m^2] at the new time level."""
        return self.elastic_pressure(A)

    def affine_pressure(self, A: np.ndarray, state: Any,
                        dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Pressure [Pa] and dp/dA [Pa/m^2] of p = p0 + k (s - 1) with ``step_terms``.

        The new-level pressure of every law of the root form (linear elastic with history:
        Kelvin-Voigt, standard linear solid, Prony series, two-layer).
        """
        p0, k = self.step_terms(state, dt)
        s = np.sqrt(A / self.A_ref)
        return p0 + k * (s - 1.0), 0.5 * k / (s * self.A_ref)

    def step_terms(self, state: Any, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(p0 [Pa], k [Pa]) of the new-level law p = p0 + k f(s) of ``form``, s = sqrt(A/A_ref).

        The history ``state`` and ``dt`` are fixed over a step, so ``pressure`` is this
        function of A alone (f = s - 1 for the linear elastic and viscoelastic laws).
        """
        return self.p_ref, self.stiffness

    def elastic_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """(k [Pa], Gent limit J_m [-]; 0 for other forms) of ``elastic_pressure`` in ``form``."""
        return self.stiffness, np.zeros_like(self.stiffness)

    def area(self, p: np.ndarray) -> np.ndarray:
        """Equilibrium lumen area [m^2] at pressure ``p`` [Pa] (inverse elastic law)."""
        s = 1.0 + (np.asarray(p, dtype=float) - self.p_ref) / self.stiffness
        if np.any(s <= 0.0):
            raise ValueError('pressure below the collapse limit of the tube law')
        return self.A_ref * s * s

    def wave_speed(self, A: np.ndarray, density: float) -> np.ndarray:
        """Pulse wave speed c = sqrt(A/rho dp/dA) [m/s]."""
        _, dpdA = self.elastic_pressure(A)
        return np.sqrt(A * dpdA / density)


class OlufsenTubeLaw(TubeLaw):
    """Olufsen's law p = p_ref + stiffness (1 - sqrt(A_ref/A)), stiffness = 4/3 E h / r0.

    References
    ----------
    Olufsen M.S. et al. (2000) Ann. Biomed. Eng. 28:1281-1299, eqs. (5)-(6); the default
    material model of SimVascular's svOneDSolver.
    """

    @classmethod
    def from_specs(cls, walls: Sequence[Wall], R_ref: np.ndarray) -> 'OlufsenTubeLaw':
        """Olufsen law for nodes with case walls ``walls`` and radii ``R_ref`` [m]."""
        stiffness = np.array([olufsen_stiffness(r, w.k1, w.k2, w.k3, w.poisson)
                              for w, r in zip(walls, R_ref)])
        p_ref = np.array([w.reference_pressure for w in walls])
        return cls(np.pi * R_ref ** 2, stiffness, p_ref)

    def elastic_pressure(self, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elastic pressure [Pa] and its derivative dp/dA [Pa/m^2]."""
        s = np.sqrt(self.A_ref / A)
        return self.p_ref + self.stiffness * (1.0 - s), 0.5 * self.stiffness * s / A

    def area(self, p: np.ndarray) -> np.ndarray:
        """Equilibrium lumen area [m^2] at pressure ``p`` [Pa]."""
        s = 1.0 - (np.asarray(p, dtype=float) - self.p_ref) / self.stiffness
        if np.any(s <= 0.0):
            raise ValueError('pressure above the asymptote of the Olufsen tube law')
        return self.A_ref / (s * s)


class ExponentialTubeLaw(TubeLaw):
    """Hayashi's exponential law ln(p / p_ref) = beta (sqrt(A / A_ref) - 1) above p_ref.

    The pressure-diameter relation of arteries whose stiffness parameter beta holds over the
    physiological range (Hayashi et al. 1980, J. Biomech. 13:175; Kawasaki et al. 1987,
    Cardiovasc. Res. 21:678): dp/ds = beta p, so the wall stiffens in proportion to pressure
    and the wave speed c = sqrt(beta p s / (2 rho)) grows as the root of the pressure. beta =
    stiffness / p_ref: at the reference pressure the law has the linear law's stiffness
    E h / (R_ref (1 - nu^2)); below p_ref it is that linear law (C1 at p_ref), so a wall at
    low pressure keeps a finite stiffness instead of the exponential's vanishing one.
    """

    def __init__(self, A_ref: np.ndarray, stiffness: np.ndarray, p_ref: np.ndarray) -> None:
        super().__init__(A_ref, stiffness, p_ref)
        if np.any(~(self.p_ref > 0.0)):
            raise ValueError("wall.reference_pressure must be positive for kind "
                             "'exponential' (beta = E h / (R (1 - nu^2)) / p_ref); give the "
                             'pressure at which the radii were measured, e.g. 10000 Pa')
        self.beta = self.stiffness / self.p_ref

    def elastic_pressure(self, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elastic pressure [Pa] and its derivative dp/dA [Pa/m^2]."""
        s = np.sqrt(A / self.A_ref)
        above = s >= 1.0
        e = np.exp(self.beta * (np.maximum(s, 1.0) - 1.0))
        p = np.where(above, self.p_ref * e, self.p_ref + self.stiffness * (s - 1.0))
        slope = np.where(above, self.stiffness * e, self.stiffness)          # dp/ds
        return p, 0.5 * slope / (s * self.A_ref)

    def elastic_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """(stiffness k [Pa], exponent beta [-]) of the exponential form in the compiled step."""
        return self.stiffness, self.beta

    def area(self, p: np.ndarray) -> np.ndarray:
        """Equilibrium lumen area [m^2] at pressure ``p`` [Pa]."""
        p = np.asarray(p, dtype=float)
        ratio = np.maximum(p / self.p_ref, 1.0)
        s = np.where(p >= self.p_ref, 1.0 + np.log(ratio) / self.beta,
                     1.0 + (p - self.p_ref) / self.stiffness)
        if np.any(s <= 0.0):
            raise ValueError('pressure below the collapse limit of the tube law')
        return self.A_ref * s * s


def linear_elastic_stiffness(E: np.ndarray, h: np.ndarray, R_ref: np.ndarray,
                             poisson: float | np.ndarray = 0.5) -> np.ndarray:
    """Thin-wall stiffness E h / (R_ref (1 - nu^2)) [Pa] of the linear elastic law."""
    return E * h / (R_ref * (1.0 - np.asarray(poisson) ** 2))


def olufsen_stiffness(R_ref: np.ndarray, k1: float, k2: float, k3: float,
                      poisson: float = 0.5) -> np.ndarray:
    """Stiffness of Olufsen's empirical law, E h / R_ref = k1 exp(k2 R_ref) + k3.

    The factor 1/(1 - nu^2) with nu = 0.5 gives Olufsen's 4/3.

    References
    ----------
    Olufsen M.S. et al. (2000) Ann. Biomed. Eng. 28:1281-1299, eq. (6).
    """
    return (k1 * np.exp(k2 * R_ref) + k3) / (1.0 - poisson ** 2)


register_tube_law('linear_elastic', TubeLaw, root_law)
register_tube_law('olufsen', OlufsenTubeLaw, olufsen_law)
register_tube_law('exponential', ExponentialTubeLaw, exponential_law)

# Issue-5 walls ('kelvin_voigt', 'sls', 'prony', 'two_layer', 'gent') subclass TubeLaw in their
# own modules and register themselves there; hemo_ros/laws/__init__.py imports them,
# so the registry is complete whichever model module is imported first.
