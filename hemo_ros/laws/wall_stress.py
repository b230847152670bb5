"""Per-node wall outputs: circumferential (hoop) and radial stress, hoop strain.

* Thin-wall laws (linear elastic, Kelvin-Voigt, SLS, Prony, Gent): the membrane (mid-wall)
  stresses from equilibrium alone, the Laplace law in the current configuration of an
  incompressible, axially tethered wall: R = sqrt(A/pi), h = H R_ref / R,
  sigma_tt = p R / h, sigma_rr = -p / 2 (the mean of -p at the lumen and 0 outside).
* Two-layer wall: the Lame stresses at mid-thickness of each layer, the prestress of p_ref
  (relaxed elastic Lame solution) plus the committed viscoelastic increment of the state.

``p`` is the transmural pressure (external pressure 0) [Pa]. All arrays are per node.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hemo_ros.laws.layered import LayeredState, TwoLayerTubeLaw
from hemo_ros.laws.wall import TubeLaw


@dataclass(frozen=True)
class WallStress:
    """Wall outputs at the nodes; one row per layer (a thin wall is one layer).

    Attributes
    ----------
    strain : ndarray, shape (nnodes,)
        Lumen hoop strain sqrt(A/A_ref) - 1 [-].
    radius : ndarray, shape (nlayers, nnodes)
        Radius where the stresses are given (mid-layer, reference configuration) [m].
    sigma_tt, sigma_rr : ndarray, shape (nlayers, nnodes)
        Circumferential and radial Cauchy stress [Pa].
    """

    strain: np.ndarray
    radius: np.ndarray
    sigma_tt: np.ndarray
    sigma_rr: np.ndarray


def hoop_strain(A: np.ndarray, A_ref: np.ndarray) -> np.ndarray:
    """Lumen hoop strain eps = R/R_ref - 1 = sqrt(A/A_ref) - 1 [-]."""
    return np.sqrt(np.asarray(A, dtype=float) / A_ref) - 1.0


def thin_wall_stress(A: np.ndarray, p: np.ndarray, A_ref: np.ndarray,
                     thickness: np.ndarray) -> WallStress:
    """Membrane stresses of a thin incompressible tethered wall (Laplace law).

    Parameters
    ----------
    A, p : ndarray, shape (nnodes,)
        Lumen area [m^2] and transmural pressure [Pa].
    A_ref, thickness : ndarray, shape (nnodes,)
        Reference lumen area [m^2] and the wall thickness there [m].
    """
    R = np.sqrt(np.asarray(A, dtype=float) / np.pi)
    h = thickness * np.sqrt(A_ref / np.pi) / R
    p = np.asarray(p, dtype=float)
    return WallStress(hoop_strain(A, A_ref), (R + 0.5 * h)[None], (p * R / h)[None],
                      (-0.5 * p)[None])


def layered_wall_stress(law: TwoLayerTubeLaw, A: np.ndarray,
                        state: LayeredState | None) -> WallStress:
    """Mid-layer Lame stresses of a two-layer wall at its committed ``state``.

    The reference state carries p_ref with the relaxed elastic Lame distribution; the
    increment is the state's (C, B). ``state`` None: elastic at area ``A`` [m^2].
    """
    if state is None:
        state = law.init_state(A)
    r_mid = 0.5 * (law.radii[:2] + law.radii[1:])
    pre_C, pre_B = law.lame_coefficients(law.E_inf, strain=np.ones_like(law.p_ref))
    k = pre_B[0] / law.radii[0] ** 2 - pre_C[0]
    scale = law.p_ref / k              # reference strain that carries p_ref
    C, B = state.C + scale * pre_C, state.B + scale * pre_B
    return WallStress(hoop_strain(A, law.A_ref), r_mid, C + B / r_mid ** 2,
                      C - B / r_mid ** 2)


def wall_stress(law: TubeLaw, A: np.ndarray, p: np.ndarray, state: Any,
                thickness: np.ndarray | None = None) -> WallStress:
    """Wall outputs of any tube law at nodal area ``A`` [m^2] and pressure ``p`` [Pa].

    Layered walls take their stresses from the committed ``state`` (which fixes p); thin-wall
    laws use ``p`` and their thickness (pass ``thickness`` [m] for laws that do not store it,
    such as :class:`~hemo_ros.laws.wall.TubeLaw`).
    """
    if isinstance(law, TwoLayerTubeLaw):
        return layered_wall_stress(law, A, state)
    h = thickness if thickness is not None else getattr(law, 'thickness', None)
    if h is None:
        raise ValueError('wall_stress: this tube law stores no wall thickness; pass '
                         'thickness= (the wall.thickness of each node) [m]')
    return thin_wall_stress(A, p, law.A_ref, np.asarray(h, dtype=float))
