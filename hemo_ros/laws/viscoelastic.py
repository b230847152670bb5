"""Viscoelastic thin-wall tube laws: Kelvin-Voigt, standard linear solid, Prony series.

All three generalise the linear elastic law of :class:`~hemo_ros.laws.wall.TubeLaw`,

    p = p_ref + c E eps,    eps = sqrt(A/A_ref) - 1 = R/R_ref - 1,    c = h / (R_ref (1 - nu^2)),

by replacing the elastic stress E eps with a hereditary (linear viscoelastic) one. The wall is a
thin, axially tethered (plane-strain) cylinder, so the circumferential stress resultant is
N = h sigma / (1 - nu^2) and the Laplace law gives p - p_ref = N / R_ref. With every viscous
parameter zero the laws are exactly the elastic one.

Generalised Maxwell (Prony) solid, relaxation modulus E(t) = E_inf + sum_n E_n exp(-beta_n t):

    p(t) - p_ref = c [E_inf eps(t) + sum_n q_n(t)],
    q_n(t) = int_0^t E_n exp(-beta_n (t - s)) eps'(s) ds.

Over a step of length dt with eps varying linearly (the piecewise-linear strain of the
time-discrete solution) the branch integrals obey the exact recursion

    q_n^{k+1} = e^{-beta_n dt} q_n^k + E_n g(beta_n dt) (eps^{k+1} - eps^k),
    g(x) = (1 - e^{-x}) / x,

so cost and memory per step are constant however long the run (Taylor, Pister & Goudreau 1970,
Int. J. Numer. Meth. Eng. 2:45-59; Simo & Hughes 1998, Computational Inelasticity, sec. 10.3).
The new-level pressure is affine in eps^{k+1}, so its Newton tangent is exact:
dp/dA = c (E_inf + sum_n E_n g_n) / (2 s A_ref), s = sqrt(A/A_ref).

The code stores the branch histories already multiplied by c, i.e. as pressures q_n c [Pa]
(= N_n / R_ref, the thesis's history term of the stress resultant divided by the radius).

References
----------
Fung Y.C. (1993) Biomechanics: Mechanical Properties of Living Tissues, 2nd ed., Springer,
sec. 2.11 (standard linear solid, relaxation times tau_sigma, tau_epsilon).
Alastruey J., Khir A.W., Matthys K.S. et al. (2011) J. Biomech. 44:2250-2258 (Kelvin-Voigt
1D law p = p_ext + beta/A0 (sqrt(A) - sqrt(A0)) + Gamma/(A0 sqrt(A)) dA/dt,
Gamma = (2/3) sqrt(pi) phi h).
Valdez-Jasso D., Haider M.A., Banks H.T. et al. (2009) IEEE Trans. Biomed. Eng. 56:210-219
(SLS / Kelvin-body wall model fitted to ovine arteries).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hemo_ros.case import Wall
from hemo_ros.laws.registry import register_tube_law
from hemo_ros.laws.wall import TubeLaw, linear_elastic_stiffness, root_law


@dataclass(frozen=True)
class MaxwellState:
    """Committed history of a generalised Maxwell wall at the end of a step.

    Attributes
    ----------
    strain : ndarray, shape (nnodes,)
        Circumferential strain eps = sqrt(A/A_ref) - 1 at the end of the step [-].
    history : ndarray, shape (nterms, nnodes)
        Pressure carried by each Maxwell branch, c q_n [Pa].
    """

    strain: np.ndarray
    history: np.ndarray


def relaxation_factor(x: np.ndarray) -> np.ndarray:
    """g(x) = (1 - exp(-x)) / x, with g(0) = 1: the step weight of the exact recursion."""
    x = np.asarray(x, dtype=float)
    safe = np.where(x > 0.0, x, 1.0)
    return np.where(x > 1e-12, -np.expm1(-safe) / safe, 1.0 - 0.5 * x)


def relaxation_modulus(t: np.ndarray, E_inf: float, moduli: Sequence[float],
                       rates: Sequence[float]) -> np.ndarray:
    """Prony relaxation modulus E(t) = E_inf + sum_n E_n exp(-beta_n t) [Pa] at times ``t`` [s]."""
    t = np.asarray(t, dtype=float)
    out = np.full(t.shape, float(E_inf))
    for E_n, beta in zip(moduli, rates):
        out = out + E_n * np.exp(-beta * t)
    return out


def complex_modulus(omega: np.ndarray, E_inf: float, moduli: Sequence[float],
                    rates: Sequence[float]) -> np.ndarray:
    """Complex modulus E*(omega) = E_inf + sum_n E_n i omega / (i omega + beta_n) [Pa].

    Steady sinusoidal strain eps_a sin(omega t) gives the stress eps_a |E*| sin(omega t + delta)
    with loss tangent tan(delta) = E''/E' and dissipated energy pi eps_a^2 E'' per cycle (per
    unit volume); Fung (1993) sec. 2.11.
    """
    iw = 1j * np.asarray(omega, dtype=float)
    out = np.full(iw.shape, complex(E_inf))
    for E_n, beta in zip(moduli, rates):
        out = out + E_n * iw / (iw + beta)
    return out


def sls_prony_terms(E: float, tau_sigma: float, tau_epsilon: float) -> tuple[float, float]:
    """Maxwell-branch modulus E_1 [Pa] and rate beta_1 [1/s] of a standard linear solid.

    Fung's SLS, sigma + tau_eps dsigma/dt = E_R (eps + tau_sigma deps/dt), relaxes as
    E(t) = E_R [1 - (1 - tau_sigma/tau_eps) exp(-t/tau_eps)], i.e. one Prony term with
    E_1 = E_R (tau_sigma/tau_eps - 1), beta_1 = 1/tau_eps. Both times zero: elastic (0, 1).
    """
    if tau_sigma == 0.0 and tau_epsilon == 0.0:
        return 0.0, 1.0
    if not (tau_epsilon > 0.0 and tau_sigma >= tau_epsilon):
        raise ValueError(f'wall: the SLS needs tau_sigma >= tau_epsilon > 0 (got tau_sigma = '
                         f'{tau_sigma:g} s, tau_epsilon = {tau_epsilon:g} s); tau_sigma is the '
                         'creep (constant-stress) time, tau_epsilon the relaxation time; set '
                         'both to 0 for an elastic wall')
    return E * (tau_sigma / tau_epsilon - 1.0), 1.0 / tau_epsilon


def check_prony(moduli: Sequence[float], rates: Sequence[float], where: str = 'wall') -> None:
    """Raise ValueError unless the Prony moduli are >= 0 and the rates > 0, equal in number."""
    if len(moduli) != len(rates):
        raise ValueError(f'{where}: prony_moduli ({len(moduli)}) and prony_rates '
                         f'({len(rates)}) must have the same length')
    if any(not E_n >= 0.0 for E_n in moduli):
        raise ValueError(f'{where}: prony_moduli must be >= 0 Pa, got {tuple(moduli)}')
    if any(not beta > 0.0 for beta in rates):
        raise ValueError(f'{where}: prony_rates must be > 0 1/s, got {tuple(rates)}')


def pad_terms(terms: Sequence[Sequence[tuple[float, float]]]) -> tuple[np.ndarray, np.ndarray]:
    """Stack per-node lists of (E_n, beta_n) into (nterms, nnodes) arrays, padding with (0, 1)."""
    nterms = max([len(t) for t in terms] + [1])
    moduli = np.zeros((nterms, len(terms)))
    rates = np.ones((nterms, len(terms)))
    for i, node_terms in enumerate(terms):
        for n, (E_n, beta) in enumerate(node_terms):
            moduli[n, i], rates[n, i] = E_n, beta
    return moduli, rates


def check_positive(values: np.ndarray, field: str) -> None:
    """Raise ValueError naming ``field`` unless every value is positive."""
    if np.any(~(np.asarray(values) > 0.0)):
        raise ValueError(f'wall.{field} must be positive for this wall kind, got '
                         f'{np.unique(values)}')


class PronyTubeLaw(TubeLaw):
    """Generalised Maxwell (Prony series) thin-wall law with a recursive hereditary integral.

    Parameters
    ----------
    A_ref : ndarray, shape (nnodes,)
        Lumen area at the reference pressure [m^2].
    stiffness : ndarray, shape (nnodes,)
        Relaxed stiffness c E_inf = E_inf h / (R_ref (1 - nu^2)) [Pa].
    p_ref : ndarray, shape (nnodes,)
        Reference pressure [Pa].
    branch_stiffness : ndarray, shape (nterms, nnodes)
        c E_n of each Maxwell branch [Pa] (0 pads unused terms).
    rates : ndarray, shape (nterms, nnodes)
        Relaxation rates beta_n [1/s].
    thickness : ndarray, shape (nnodes,), optional
        Wall thickness at the reference state [m], for stress outputs.
    """

    def __init__(self, A_ref: np.ndarray, stiffness: np.ndarray, p_ref: np.ndarray,
                 branch_stiffness: np.ndarray, rates: np.ndarray,
                 thickness: np.ndarray | None = None) -> None:
        super().__init__(A_ref, stiffness, p_ref)
        self.branch_stiffness = np.atleast_2d(np.asarray(branch_stiffness, dtype=float))
        self.rates = np.atleast_2d(np.asarray(rates, dtype=float))
        self.thickness = None if thickness is None else np.asarray(thickness, dtype=float)
        self._dt_cache: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._state_cache: tuple[MaxwellState, float, np.ndarray, np.ndarray] | None = None

    @staticmethod
    def node_terms(wall: Wall) -> list[tuple[float, float]]:
        """(E_n [Pa], beta_n [1/s]) of one case wall: its Prony series."""
        check_prony(wall.prony_moduli, wall.prony_rates)
        return list(zip(wall.prony_moduli, wall.prony_rates))

    @classmethod
    def from_specs(cls, walls: Sequence[Wall], R_ref: np.ndarray) -> 'PronyTubeLaw':
        """Law for nodes with case walls ``walls`` and reference radii ``R_ref`` [m].

        ``wall.E`` is the relaxed (long-time) modulus E_inf.
        """
        R_ref = np.asarray(R_ref, dtype=float)
        E = np.array([w.E for w in walls])
        h = np.array([w.thickness for w in walls])
        nu = np.array([w.poisson for w in walls])
        check_positive(E, 'E')
        check_positive(h, 'thickness')
        moduli, rates = pad_terms([cls.node_terms(w) for w in walls])
        # the same expression as TubeLaw.from_specs, so the elastic limit is bit-identical
        stiffness = linear_elastic_stiffness(E, h, R_ref, nu)
        branches = linear_elastic_stiffness(moduli, h, R_ref, nu)
        p_ref = np.array([w.reference_pressure for w in walls])
        return cls(np.pi * R_ref ** 2, stiffness, p_ref, branches, rates, thickness=h)

    def init_state(self, A: np.ndarray) -> MaxwellState:
        """Wall at rest (fully relaxed) at area ``A`` [m^2]: no branch stress."""
        strain = np.sqrt(np.asarray(A, dtype=float) / self.A_ref) - 1.0
        return MaxwellState(strain, np.zeros_like(self.branch_stiffness * strain))

    def step_coefficients(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Decay e^{-beta dt}, weights c E_n g(beta dt) (nterms, nnodes) and c E_eff (nnodes,)."""
        if self._dt_cache is None or self._dt_cache[0] != dt:
            if not dt > 0.0:
                raise ValueError(f'dt must be positive, got {dt!r}')
            x = self.rates * dt
            weight = self.branch_stiffness * relaxation_factor(x)
            effective = self.stiffness + weight.sum(axis=0)
            self._dt_cache = (dt, np.exp(-x), weight, effective)
        return self._dt_cache[1], self._dt_cache[2], self._dt_cache[3]

    def _affine_terms(self, state: MaxwellState, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Tangent stiffness c E_eff and history pressure of p = p_ref + k eps + p_hist."""
        cache = self._state_cache
        if cache is None or cache[0] is not state or cache[1] != dt:
            decay, weight, effective = self.step_coefficients(dt)
            hist = np.einsum('ij,ij->j', decay, state.history) - weight.sum(axis=0) * state.strain
            self._state_cache = cache = (state, dt, effective, hist)
        return cache[2], cache[3]

    def step_terms(self, state: MaxwellState, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(p_ref + history pressure, c E_eff) of the new-level law (see TubeLaw)."""
        effective, hist = self._affine_terms(state, dt)
        return self.p_ref + hist, effective

    pressure = TubeLaw.affine_pressure

    def update_state(self, A: np.ndarray, state: MaxwellState, dt: float) -> MaxwellState:
        """Branch stresses after a converged step of length ``dt`` [s] ending at ``A`` [m^2]."""
        decay, weight, _ = self.step_coefficients(dt)
        strain = np.sqrt(np.asarray(A, dtype=float) / self.A_ref) - 1.0
        history = decay * state.history + weight * (strain - state.strain)
        return MaxwellState(strain, history)

    def instantaneous_stiffness(self) -> np.ndarray:
        """Glassy (t = 0+) stiffness c (E_inf + sum E_n) [Pa]."""
        return self.stiffness + self.branch_stiffness.sum(axis=0)


class StandardLinearSolidTubeLaw(PronyTubeLaw):
    """Standard linear solid (Zener / Kelvin body) thin-wall law.

    ``wall.E`` is the relaxed modulus E_R; ``wall.tau_sigma`` (creep time at constant stress)
    and ``wall.tau_epsilon`` (relaxation time at constant strain), tau_sigma >= tau_epsilon,
    give one Maxwell branch (see :func:`sls_prony_terms`). Its instantaneous modulus is
    E_R tau_sigma / tau_epsilon (Fung 1993, sec. 2.11).
    """

    @staticmethod
    def node_terms(wall: Wall) -> list[tuple[float, float]]:
        """The single SLS branch (E_1 [Pa], beta_1 [1/s]) of one case wall."""
        return [sls_prony_terms(wall.E, wall.tau_sigma, wall.tau_epsilon)]


class KelvinVoigtTubeLaw(TubeLaw):
    """Kelvin-Voigt thin-wall law p = p_ref + c (E eps + phi deps/dt).

    In area form this is Alastruey et al. (2011)'s p = p_e(A) + Gamma/(A_ref sqrt(A)) dA/dt with
    Gamma = sqrt(pi) phi h / (2 (1 - nu^2)), which is their (2/3) sqrt(pi) phi h at nu = 1/2.
    The strain rate at the new level is the backward difference (eps - eps_n)/dt from the
    committed strain: the limit of the Prony recursion for E_n -> inf, beta_n -> inf with
    E_n / beta_n = phi, so the Kelvin-Voigt law is discretised consistently with the others.
    It is first order in dt for the viscous part.

    Parameters
    ----------
    A_ref, stiffness, p_ref : ndarray, shape (nnodes,)
        As for :class:`TubeLaw`.
    viscous_stiffness : ndarray, shape (nnodes,)
        c phi = phi h / (R_ref (1 - nu^2)) [Pa s].
    thickness : ndarray, shape (nnodes,), optional
        Wall thickness at the reference state [m], for stress outputs.
    """

    def __init__(self, A_ref: np.ndarray, stiffness: np.ndarray, p_ref: np.ndarray,
                 viscous_stiffness: np.ndarray, thickness: np.ndarray | None = None) -> None:
        super().__init__(A_ref, stiffness, p_ref)
        self.viscous_stiffness = np.asarray(viscous_stiffness, dtype=float)
        self.thickness = None if thickness is None else np.asarray(thickness, dtype=float)

    @classmethod
    def from_specs(cls, walls: Sequence[Wall], R_ref: np.ndarray) -> 'KelvinVoigtTubeLaw':
        """Law for nodes with case walls ``walls`` (``wall_viscosity`` = phi [Pa s])."""
        R_ref = np.asarray(R_ref, dtype=float)
        E = np.array([w.E for w in walls])
        h = np.array([w.thickness for w in walls])
        nu = np.array([w.poisson for w in walls])
        phi = np.array([w.wall_viscosity for w in walls])
        check_positive(E, 'E')
        check_positive(h, 'thickness')
        if np.any(~(phi >= 0.0)):
            raise ValueError(f'wall.wall_viscosity must be >= 0 Pa s, got {np.unique(phi)}')
        p_ref = np.array([w.reference_pressure for w in walls])
        return cls(np.pi * R_ref ** 2, linear_elastic_stiffness(E, h, R_ref, nu), p_ref,
                   linear_elastic_stiffness(phi, h, R_ref, nu), thickness=h)

    @property
    def gamma(self) -> np.ndarray:
        """Alastruey's Gamma = c phi sqrt(A_ref) / 2 [Pa s m]."""
        return 0.5 * self.viscous_stiffness * np.sqrt(self.A_ref)

    def init_state(self, A: np.ndarray) -> np.ndarray:
        """Committed strain of a wall at rest at area ``A`` [m^2]."""
        return np.sqrt(np.asarray(A, dtype=float) / self.A_ref) - 1.0

    def update_state(self, A: np.ndarray, state: np.ndarray, dt: float) -> np.ndarray:
        """Committed strain after a converged step ending at ``A`` [m^2]."""
        return np.sqrt(np.asarray(A, dtype=float) / self.A_ref) - 1.0

    def step_terms(self, state: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(p_ref - eta eps_old, stiffness + eta), eta = c phi / dt, of the new-level law."""
        if not dt > 0.0:
            raise ValueError(f'dt must be positive, got {dt!r}')
        eta = self.viscous_stiffness / dt
        return self.p_ref - eta * state, self.stiffness + eta

    pressure = TubeLaw.affine_pressure


register_tube_law('kelvin_voigt', KelvinVoigtTubeLaw, root_law)
register_tube_law('sls', StandardLinearSolidTubeLaw, root_law)
register_tube_law('prony', PronyTubeLaw, root_law)
