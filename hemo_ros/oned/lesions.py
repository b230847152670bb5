"""Stenoses and haemorrhages of a 1D network: the terms they add to the residual.

A **stenosis** is a lumped pressure loss (Young & Tsai 1973, J. Biomech. 6:395 and 6:547;
corrected length of Seeley & Young 1976, J. Biomech. 9:439), as svOneDSolver's ``STENOSIS``
minor loss (``cvOneDMthSegmentModel::N_MinorLoss``):

    dP(q) = Kv mu / (A0 D0) q + Kt rho / (2 A0^2) (A0/A1 - 1)^2 |q| q,
    Kv = 32 La / D0 (A0/A1)^2,  La = 0.83 Ls + 1.64 D1,  Kt = 1.52,

with A0, D0 the unstenosed lumen area and diameter, A1 = (1 - area_reduction) A0, D1 its
diameter and Ls the stenosed length. It enters the momentum equation as an extra pressure
gradient g_s = dP(q) / Ls over the stenosed length (``assembly``, ``kernels``): each element
carries the fraction of Ls it overlaps, so the gradient integrates to exactly dP(q). The
mesh, the lumen's reference area and the sparsity pattern stay as they are: a stenosis can be
added, ramped or removed at any step. The unsteady Young-Tsai term Ku rho Ls / A0 dq/dt
(Ku = 1.2) is left out, as svOneDSolver does: the 1D momentum equation over the stenosed
length already carries rho Ls / A0 dq/dt, i.e. all but 0.2 of it.

A **haemorrhage** draws a flow [m^3/s] out of the mass equation, spread uniformly over the
vessel's middle element (its mass rows gain the consistent load of the rate); its tangent is
zero.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hemo_ros.oned.network import NetworkMesh

YOUNG_TSAI_KT = 1.52   # turbulent (expansion) loss coefficient, Young & Tsai 1973


@dataclass(frozen=True)
class Stenosis:
    """A stenosis centred at ``at`` (fraction of the vessel length), ``length`` [m] long."""

    vessel: str
    at: float
    length: float
    area_reduction: float      # 1 - A1/A0, in [0, 1)


def young_tsai_coefficients(area: float, area_reduction: float, length: float,
                            viscosity: float, density: float) -> tuple[float, float]:
    """(a [Pa s/m^3], b [Pa s^2/m^6]) of the loss dP = a q + b |q| q.

    ``area`` is the unstenosed lumen A0 [m^2], ``length`` the stenosed length [m],
    ``viscosity`` [Pa s] and ``density`` [kg/m^3] the blood's.
    """
    ratio = 1.0 / (1.0 - area_reduction)                  # A0 / A1
    d0 = np.sqrt(4.0 * area / np.pi)
    d1 = d0 / np.sqrt(ratio)
    la = 0.83 * length + 1.64 * d1
    kv = 32.0 * la / d0 * ratio ** 2
    return (float(kv * viscosity / (area * d0)),
            float(YOUNG_TSAI_KT * density / (2.0 * area ** 2) * (ratio - 1.0) ** 2))


def young_tsai_loss(q: float | np.ndarray, area: float, area_reduction: float, length: float,
                    viscosity: float, density: float) -> float | np.ndarray:
    """Pressure loss [Pa] across a stenosis at flow ``q`` [m^3/s] (closed form)."""
    a, b = young_tsai_coefficients(area, area_reduction, length, viscosity, density)
    return a * q + b * np.abs(q) * q


def element_overlaps(mesh: NetworkMesh, st: Stenosis) -> tuple[np.ndarray, np.ndarray]:
    """Global element indices and the length [m] of each that lies inside the stenosis."""
    v = mesh.vessels[st.vessel]
    z_nodes = v.z[::2]                                    # element ends
    lo = st.at * v.z[-1] - 0.5 * st.length
    hi = lo + st.length
    overlap = np.clip(np.minimum(z_nodes[1:], hi) - np.maximum(z_nodes[:-1], lo), 0.0, None)
    return v.first_element + np.arange(v.nelems), overlap


def stenosis_gradients(mesh: NetworkMesh, reference_area: np.ndarray,
                       stenoses: list[Stenosis], viscosity: float, density: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Per-element (s_lin [Pa s/m^4], s_quad [Pa s^2/m^7]) with g_s = (s_lin + s_quad |q|) q.

    A0 of each stenosis is the mean reference area of the nodes inside it
    (``reference_area`` per node [m^2]).
    """
    ne = mesh.enodes.shape[0]
    s_lin, s_quad = np.zeros(ne), np.zeros(ne)
    for st in stenoses:
        if st.area_reduction <= 0.0:
            continue
        elems, overlap = element_overlaps(mesh, st)
        inside = overlap > 0.0
        a0 = float(np.mean(reference_area[mesh.enodes[elems[inside]]]))
        a, b = young_tsai_coefficients(a0, st.area_reduction, st.length, viscosity, density)
        weight = overlap[inside] / (mesh.element_length[elems[inside]] * st.length)
        s_lin[elems[inside]] += a * weight
        s_quad[elems[inside]] += b * weight
    return s_lin, s_quad


def sink_rows(mesh: NetworkMesh, vessel: str, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and mass-row terms [m^3/s] of ``rate`` drawn over ``vessel``'s middle element.

    The consistent load of a uniform sink on that element: (1/6, 2/3, 1/6) x rate.

    A point sink at one node would excite the checkerboard mode of the P2 Galerkin mass rows
    (q' = -rate delta has no local quadratic solution): spread over one element, q falls
    linearly across it and the network conserves mass exactly (``test_scenario``).
    """
    v = mesh.vessels[vessel]
    e = v.first_element + v.nelems // 2
    return mesh.enodes[e], rate * np.array([1.0, 4.0, 1.0]) / 6.0
