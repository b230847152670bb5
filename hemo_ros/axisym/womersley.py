"""Analytic Womersley solutions for oscillatory flow in a rigid circular tube.

For a pressure gradient -dp/dz = Re(G exp(i omega t)) the fully developed axial velocity is

    u(r, t) = Re{ G / (i omega rho) [1 - J0(Lambda r/R) / J0(Lambda)] exp(i omega t) },

with Lambda = i^(3/2) alpha and the Womersley number alpha = R sqrt(omega rho / mu).
The flow rate and the wall shear stress follow by integrating / differentiating the Bessel
functions (J0' = -J1, int_0^1 J0(L x) x dx = J1(L)/L).

References
----------
Womersley J.R. (1955) J. Physiol. 127:553-563, eqs. (8)-(9).
Zamir M. (2000) The Physics of Pulsatile Flow, Springer, ch. 4 (flow-rate form).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

_I32 = np.exp(0.75j * np.pi)   # i^(3/2)


def bessel_j(order: int, z: np.ndarray) -> np.ndarray:
    """Bessel function of the first kind J_order(z), complex ``z``.

    ``scipy.special`` is imported on first use: importing it costs about 0.2 s, which every
    run of the 1D model would otherwise pay at start-up.
    """
    from scipy.special import jv
    return jv(order, z)


def womersley_number(radius: float, omega: float, density: float, viscosity: float) -> float:
    """Womersley number R sqrt(omega rho / mu) [-] (R [m], omega [rad/s], rho, mu SI)."""
    return radius * np.sqrt(omega * density / viscosity)


def _shape(eta: np.ndarray, alpha: float) -> np.ndarray:
    """1 - J0(Lambda eta)/J0(Lambda), the complex profile of one harmonic."""
    lam = _I32 * alpha
    return 1.0 - bessel_j(0, lam * np.asarray(eta)) / bessel_j(0, lam)


def _flow_factor(alpha: float) -> complex:
    """1 - 2 J1(Lambda) / (Lambda J0(Lambda)) = mean of :func:`_shape` over the section."""
    lam = _I32 * alpha
    return 1.0 - 2.0 * bessel_j(1, lam) / (lam * bessel_j(0, lam))


class WomersleyPressureDriven:
    """Womersley flow driven by -dp/dz = G cos(omega t) (plus a steady part G0).

    Parameters
    ----------
    radius : float
        Tube radius R [m].
    density, viscosity : float
        rho [kg/m^3] and mu [Pa s].
    omega : float
        Angular frequency [rad/s].
    G : float
        Amplitude of -dp/dz [Pa/m].
    G0 : float
        Steady part of -dp/dz [Pa/m] (Poiseuille).
    """

    def __init__(self, radius: float, density: float, viscosity: float, omega: float,
                 G: float, G0: float = 0.0) -> None:
        self.R, self.rho, self.mu, self.omega = radius, density, viscosity, omega
        self.G, self.G0 = G, G0
        self.alpha = womersley_number(radius, omega, density, viscosity)
        self._amp = G / (1j * omega * density)

    def velocity(self, r: np.ndarray, t: float) -> np.ndarray:
        """Axial velocity u(r, t) [m/s] at radii ``r`` [m]."""
        eta = np.asarray(r) / self.R
        steady = self.G0 * self.R ** 2 / (4.0 * self.mu) * (1.0 - eta ** 2)
        return steady + np.real(self._amp * _shape(eta, self.alpha) * np.exp(1j * self.omega * t))

    def wall_shear_stress(self, t: float) -> float:
        """tau_w = -mu du/dr at r = R [Pa] (positive for forward flow)."""
        lam = _I32 * self.alpha
        dudr = self._amp * lam / self.R * bessel_j(1, lam) / bessel_j(0, lam)
        return self.G0 * self.R / 2.0 - self.mu * np.real(dudr * np.exp(1j * self.omega * t))

    def flow(self, t: float) -> float:
        """Flow rate q(t) [m^3/s]."""
        area = np.pi * self.R ** 2
        steady = self.G0 * np.pi * self.R ** 4 / (8.0 * self.mu)
        osc = self._amp * area * _flow_factor(self.alpha) * np.exp(1j * self.omega * t)
        return steady + np.real(osc)


class WomersleyFlowProfile:
    """Womersley velocity profile carrying a periodic flow-rate waveform Q(t).

    Each Fourier harmonic n of Q gets the rigid-tube Womersley shape of alpha_n =
    R sqrt(n omega rho / mu); the mean gets the Poiseuille parabola.

    Parameters
    ----------
    flow : callable
        Q(t) [m^3/s], periodic with ``period``.
    period : float
        Cardiac period T [s].
    radius : float
        Radius R [m] at which the profile is built.
    density, viscosity : float
        rho [kg/m^3], mu [Pa s].
    harmonics : int
        Number of harmonics kept.
    """

    def __init__(self, flow: Callable[[float], float], period: float, radius: float,
                 density: float, viscosity: float, harmonics: int = 24) -> None:
        if period <= 0.0:
            raise ValueError('period must be positive [s]')
        nsamp = max(4 * harmonics, 256)
        ts = np.arange(nsamp) * period / nsamp
        coef = np.fft.rfft(np.array([flow(t) for t in ts])) / nsamp
        self.coef = coef[:harmonics + 1]
        self.coef[1:] *= 2.0
        self.omega = 2.0 * np.pi / period
        self.R = radius
        n = np.arange(1, self.coef.size)
        self.alphas = womersley_number(radius, n * self.omega, density, viscosity)
        self._n = n

    def basis(self, eta: np.ndarray) -> np.ndarray:
        """Complex unit-flow shapes of the mean and every harmonic, shape (nh + 1, neta).

        Row n carries unit flow rate [m^3/s] of harmonic n: u = Re(sum_n c_n e^(i n w t) B_n).
        Compute once for fixed ``eta`` and pass it to :meth:`velocity`.
        """
        eta = np.asarray(eta, dtype=float)
        area = np.pi * self.R ** 2
        rows = [2.0 / area * (1.0 - eta ** 2) + 0j]
        rows += [_shape(eta, al) / (_flow_factor(al) * area) for al in self.alphas]
        return np.array(rows)

    def velocity(self, eta: np.ndarray, t: float, basis: np.ndarray | None = None
                 ) -> np.ndarray:
        """u(eta, t) [m/s] at mapped radii ``eta`` = r/R [-] (``basis`` from :meth:`basis`)."""
        B = self.basis(eta) if basis is None else basis
        phase = np.exp(1j * np.arange(self.coef.size) * self.omega * t)
        return np.real((self.coef * phase) @ B)
