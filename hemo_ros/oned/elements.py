"""Lagrange line elements on the reference interval xi in [-1, 1].

Also the element record of the compiled 1D step (:class:`Elements`), its quadrature and the
sparsity of its Galerkin blocks.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hemo_ros.numerics.quadrature import gauss_line
from hemo_ros.oned.network import A_, P_, Q_


class ElementLineP2:
    """Quadratic 3-node line element with nodes at xi = -1, 0, 1."""

    nbfun = 3
    nodes = np.array([-1.0, 0.0, 1.0])

    @staticmethod
    def basis(xi: np.ndarray) -> np.ndarray:
        """Shape functions N_i(xi), shape (3, len(xi))."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        return np.array([0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0)])

    @staticmethod
    def grad(xi: np.ndarray) -> np.ndarray:
        """Derivatives dN_i/dxi, shape (3, len(xi))."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        return np.array([xi - 0.5, -2.0 * xi, xi + 0.5])


NQP = 4   # Gauss points: exact for the degree-7 integrands of q^2/A-like terms on smooth data
# Galerkin tangent blocks (mass-A, mass-q, mom-A, mom-q, mom-p): (row, column) field of each
GALERKIN_BLOCKS = ((A_, A_), (A_, Q_), (Q_, A_), (Q_, Q_), (Q_, P_))


class Quadrature(NamedTuple):
    """Shape functions at the Gauss points and the element integration weights."""

    N: np.ndarray            # (3, nqp) basis values
    dN: np.ndarray           # (3, nqp) dN/dxi
    W: np.ndarray            # (nelems, nqp) weights x dz/dxi [m]
    dz: np.ndarray           # (nelems,) dxi/dz [1/m]
    mass_local: np.ndarray   # (nelems, 9) element mass matrix int N_i N_j dz, entry 3 i + j


def line_quadrature(length: np.ndarray, npoints: int = NQP) -> Quadrature:
    """Gauss rule of ``npoints`` on quadratic elements of ``length`` [m]."""
    xi, w = gauss_line(npoints)
    N, dN = ElementLineP2.basis(xi), ElementLineP2.grad(xi)
    W = w[None, :] * (0.5 * length[:, None])
    NN = (N[:, None, :] * N[None, :, :]).reshape(9, -1).T
    return Quadrature(N, dN, W, 2.0 / length, W @ NN)


def lumped_mass(enodes: np.ndarray, quad: Quadrature | Elements, nnodes: int) -> np.ndarray:
    """Row sums of the consistent mass matrix, int N_i dz per node [m], shape (nnodes,).

    ``quad``: any record with the weights ``W`` and basis values ``N`` of the elements.
    """
    return np.bincount(enodes.ravel(), (quad.W @ quad.N.T).ravel(), nnodes)


def galerkin_pattern(enodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """COO rows/cols of the Galerkin blocks (``GALERKIN_BLOCKS``), each (5, nelems, 9)."""
    i, j = np.repeat(np.arange(3), 3), np.tile(np.arange(3), 3)
    ni, nj = enodes[:, i], enodes[:, j]
    return (np.stack([3 * ni + r for r, _ in GALERKIN_BLOCKS]),
            np.stack([3 * nj + c for _, c in GALERKIN_BLOCKS]))


class Elements(NamedTuple):
    """Element data of the compiled 1D step (``kernels``: the ``fe`` record), per element.

    Built by :func:`element_record`; ``s_lin``, ``s_quad`` (set by ``interventions``) and
    ``sink`` are updated in place during a run.
    """

    enodes: np.ndarray       # (nelems, 3) global nodes, int64
    W: np.ndarray            # (nelems, nqp) quadrature weights x dz/dxi [m]
    dz: np.ndarray           # (nelems,) dxi/dz [1/m]
    N: np.ndarray            # (3, nqp) basis values at the Gauss points
    dN: np.ndarray           # (3, nqp) dN/dxi there
    delta: np.ndarray        # (nelems,) momentum-flux coefficient [-]
    k0: np.ndarray           # (nelems,) friction K_R = k0 + k1 sqrt(A) [m^2/s], or 2 pi / rho
    k1: np.ndarray           # (nelems,) [m/s] (shear-thinning blood: see ``tab``)
    mass_local: np.ndarray   # (nelems, 9) element mass matrices [m]
    tab: np.ndarray          # (3, m) viscosity table (ln gd, mu, d mu / d ln gd); (3, 0): none
    gamma: np.ndarray        # (nelems,) profile order of shear-thinning friction [-]
    layer: np.ndarray        # (nelems,) wall-layer thickness of a flat profile [m]
    s_lin: np.ndarray        # (nelems,) stenosis loss gradient, linear [Pa s/m^4]
    s_quad: np.ndarray       # (nelems,) and quadratic [Pa s^2/m^7]
    sink: np.ndarray         # (nnodes,) mass drawn at each node [m^3/s]


def element_record(enodes: np.ndarray, quad: Quadrature, coefficients: tuple[np.ndarray, ...],
                   rheology: tuple[np.ndarray, ...], nnodes: int) -> Elements:
    """The ``Elements`` record of elements ``enodes`` with the rule ``quad``.

    ``coefficients``: (delta, k0, k1) per element; ``rheology``: (tab, gamma, layer); the
    stenosis losses and sinks start at zero.
    """
    ne = enodes.shape[0]
    delta, k0, k1 = (np.ascontiguousarray(c, dtype=float) for c in coefficients)
    return Elements(np.ascontiguousarray(enodes, dtype=np.int64), quad.W, quad.dz,
                    quad.N.copy(), quad.dN.copy(), delta, k0, k1, quad.mass_local, *rheology,
                    np.zeros(ne), np.zeros(ne), np.zeros(nnodes))
