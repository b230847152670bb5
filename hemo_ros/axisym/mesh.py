"""Structured mesh of the mapped vessel section for the axisymmetric model.

The fluid domain 0 <= r <= R(z, t), 0 <= z <= L is mapped onto the fixed rectangle
0 <= eta <= 1, 0 <= z <= L by eta = r / R(z, t). Physical node coordinates are
r = eta R(z_b, t): the nodes follow the wall at every Newton iteration automatically, and the
isoparametric map of a 9-node element is exactly r = eta R_h(z), with R_h the quadratic
interpolant of the nodal radii. The mesh here stores only the fixed (eta, z) structure.

Numbering: node (a, b), a along eta (0 = axis, n_eta - 1 = wall), b along z, has the global
index ``b * n_eta + a``; element nodes are ordered ``3 * lb + la`` (la, lb in 0..2).
"""
from __future__ import annotations

import numpy as np


def lagrange_p2(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quadratic Lagrange basis on [-1, 1] with nodes -1, 0, 1.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Reference coordinates.

    Returns
    -------
    phi, dphi : ndarray, shape (3, n)
        Basis values and derivatives d/dx.
    """
    x = np.asarray(x, dtype=float)
    phi = np.array([0.5 * x * (x - 1.0), 1.0 - x * x, 0.5 * x * (x + 1.0)])
    dphi = np.array([x - 0.5, -2.0 * x, x + 0.5])
    return phi, dphi


def graded_edges(n: int, grading: float) -> np.ndarray:
    """Element edges in eta, clustered toward the wall: eta_k = 1 - (1 - k/n)^grading.

    Parameters
    ----------
    n : int
        Number of elements across the radius.
    grading : float
        1 gives a uniform mesh; 2 makes the wall element about 2/n times the uniform size.
    """
    if n < 1:
        raise ValueError('n_r must be at least 1')
    if grading < 1.0:
        raise ValueError('grading must be >= 1 (1 = uniform; larger clusters toward the wall)')
    return 1.0 - (1.0 - np.arange(n + 1) / n) ** grading


class AxisymmetricMesh:
    """Fixed (eta, z) structure of 9-node biquadratic elements, n_r x n_z of them.

    Parameters
    ----------
    length : float
        Vessel length L [m].
    n_r : int
        Number of elements across the radius (eta direction).
    n_z : int
        Number of elements along the vessel.
    grading : float
        Radial clustering toward the wall (see :func:`graded_edges`).
    nqp : int
        Gauss points per direction (4 integrates the cubic-in-u convective term exactly
        on affine elements).

    Attributes
    ----------
    eta : ndarray, shape (n_eta,)
        Mapped radial node coordinates [-].
    z : ndarray, shape (n_zn,)
        Axial node coordinates [m].
    t : ndarray, shape (nelems, 9)
        Global velocity-node indices of each element.
    tz : ndarray, shape (nelems, 3)
        z-node indices of each element (the 3-node line element under it).
    section_weights : ndarray, shape (n_eta,)
        m_a = int_0^1 L_a(eta) eta d eta, so that int_0^1 u eta d eta = sum_a m_a u_a.
    """

    def __init__(self, length: float, n_r: int, n_z: int, grading: float = 1.0,
                 nqp: int = 4) -> None:
        if length <= 0.0:
            raise ValueError('length must be positive [m]')
        if n_z < 1:
            raise ValueError('n_z must be at least 1')
        self.length = float(length)
        self.n_r, self.n_z = int(n_r), int(n_z)
        edges = graded_edges(self.n_r, grading)
        self.eta = _with_midnodes(edges)
        self.z = _with_midnodes(np.linspace(0.0, self.length, self.n_z + 1))
        self.n_eta, self.n_zn = self.eta.size, self.z.size
        self.n_nodes = self.n_eta * self.n_zn
        self._build_connectivity()
        self._build_quadrature(nqp)
        self.section_weights = self._section_weights()

    def _build_connectivity(self) -> None:
        ir, iz = np.meshgrid(np.arange(self.n_r), np.arange(self.n_z), indexing='xy')
        ir, iz = ir.ravel(), iz.ravel()
        la = np.tile(np.arange(3), 3)
        lb = np.repeat(np.arange(3), 3)
        a = 2 * ir[:, None] + la[None, :]
        b = 2 * iz[:, None] + lb[None, :]
        self.t = b * self.n_eta + a
        self.tz = 2 * iz[:, None] + np.arange(3)[None, :]
        self.elem_iz = iz
        self.h_eta = self.eta[2 * ir + 2] - self.eta[2 * ir]
        self.eta0 = self.eta[2 * ir]
        self.h_z = self.z[2 * iz + 2] - self.z[2 * iz]
        self.nelems = ir.size

    def _build_quadrature(self, nqp: int) -> None:
        x, w = np.polynomial.legendre.leggauss(nqp)
        L, dL = lagrange_p2(x)
        # tensor quadrature: point q = qz * nqp + qe
        qe = np.tile(np.arange(nqp), nqp)
        qz = np.repeat(np.arange(nqp), nqp)
        la = np.tile(np.arange(3), 3)
        lb = np.repeat(np.arange(3), 3)
        self.phi = L[la][:, qe] * L[lb][:, qz]          # (9, Q)
        self.dphi_dxi = dL[la][:, qe] * L[lb][:, qz]
        self.dphi_dzeta = L[la][:, qe] * dL[lb][:, qz]
        self.psi = L[:, qz]                              # 1D z basis at the 2D points (3, Q)
        self.dpsi = dL[:, qz]
        self.qweights = w[qe] * w[qz]
        self.xi = x[qe]
        # physical eta at quadrature points and the scaled weights (nelems, Q)
        self.eta_q = self.eta0[:, None] + 0.5 * (self.xi[None, :] + 1.0) * self.h_eta[:, None]
        self.dx = 0.25 * self.qweights[None, :] * (self.h_eta * self.h_z)[:, None]
        # 1D line elements along z (for the section-mass equation)
        self.tz1 = 2 * np.arange(self.n_z)[:, None] + np.arange(3)[None, :]
        self.hz1 = self.z[2::2] - self.z[:-2:2]
        self.psi1, self.dpsi1 = L, dL
        self.dz1 = 0.5 * w[None, :] * self.hz1[:, None]  # (n_z, nqp)

    def _section_weights(self) -> np.ndarray:
        x, w = np.polynomial.legendre.leggauss(3)
        L, _ = lagrange_p2(x)
        m = np.zeros(self.n_eta)
        for k in range(self.n_r):   # setup only, once per mesh
            e0, h = self.eta[2 * k], self.eta[2 * k + 2] - self.eta[2 * k]
            eta_q = e0 + 0.5 * (x + 1.0) * h
            m[2 * k:2 * k + 3] += L @ (w * eta_q * 0.5 * h)
        return m

    def node(self, a: np.ndarray | int, b: np.ndarray | int) -> np.ndarray:
        """Global velocity-node index of radial node ``a`` and axial node ``b``."""
        return np.asarray(b) * self.n_eta + np.asarray(a)

    @property
    def wall_nodes(self) -> np.ndarray:
        """Velocity nodes on the wall (eta = 1), where u = 0."""
        return self.node(self.n_eta - 1, np.arange(self.n_zn))

    def section_nodes(self, b: int) -> np.ndarray:
        """Velocity nodes of the section at z-node ``b`` (axis to wall)."""
        return self.node(np.arange(self.n_eta), b)

    def locate(self, z: float) -> tuple[np.ndarray, np.ndarray]:
        """z-nodes and quadratic weights interpolating a nodal field at axial position ``z``."""
        if not 0.0 <= z <= self.length:
            raise ValueError(f'z = {z} m is outside the vessel [0, {self.length}]')
        k = min(int(np.searchsorted(self.z[::2], z, side='right')) - 1, self.n_z - 1)
        z0, h = self.z[2 * k], self.z[2 * k + 2] - self.z[2 * k]
        L, _ = lagrange_p2(np.array([2.0 * (z - z0) / h - 1.0]))
        return 2 * k + np.arange(3), L[:, 0]


def _with_midnodes(edges: np.ndarray) -> np.ndarray:
    """Element edges -> node coordinates with a midnode in each element."""
    nodes = np.empty(2 * edges.size - 1)
    nodes[::2] = edges
    nodes[1::2] = 0.5 * (edges[:-1] + edges[1:])
    return nodes
