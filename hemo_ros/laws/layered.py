"""Two-layer (media + adventitia) thick-walled tube law, each layer linear viscoelastic.

Small-strain Lame solution of an axially tethered (plane-strain) cylinder about the reference
state (lumen radius R_ref = r0 at p_ref, layer interfaces r1 = r0 + h1, r2 = r1 + h2): the
linearisation the thin-wall law of :mod:`hemo_ros.laws.wall` is the h/R -> 0 limit of.
In layer i the displacement is u = a_i r + b_i / r, so

    sigma_rr = C_i - B_i / r^2,   sigma_tt = C_i + B_i / r^2,

with, for an elastic layer, C_i = E_i a_i / ((1 + nu_i)(1 - 2 nu_i)), B_i = E_i b_i / (1 + nu_i).
The increment p - p_ref loads the lumen: sigma_rr(r0) = -(p - p_ref), sigma_rr(r2) = 0, and u
and sigma_rr are continuous at r1 (Lame 1852; Timoshenko & Goodier 1970, Theory of Elasticity,
sec. 28; the two-layer assembly as in Holzapfel, Gasser & Ogden 2000, J. Elasticity 61:1-48).
The strain of the tube law is the lumen hoop strain eps = u(r0)/r0 = sqrt(A/A_ref) - 1.

Viscoelasticity: each layer has a Prony (or SLS) relaxation modulus E_i(t) at constant nu_i. The
strain field always has the Lame form, so each Maxwell branch's stress has it too and is
tracked by two coefficients per branch (for C and B). Over a step the layer behaves elastically
with E_eff = E_inf + sum_n E_n g(beta_n dt) plus a self-equilibrated history stress (alpha_i,
beta_i) in the Lame form (the recursion of :mod:`hemo_ros.laws.viscoelastic`). The
problem is written in compliances f_i = (1 + nu)(1 - 2 nu)/E_eff, g_i = (1 + nu)/E_eff, so
nu = 1/2 (incompressible; C_i then a reaction) needs no special case. The new-level pressure
is affine in eps, p = p_ref + k_eff eps + p_hist, and dp/dA = k_eff / (2 s A_ref) is exact.

Layer parameters come from ``Wall.layers`` (innermost first); a single layer is a thick
single-layer wall (split internally into two identical halves, which is exact).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hemo_ros.case import Wall, WallLayer

# Module import (not names): wall.py imports this module while viscoelastic may be half-loaded.
from hemo_ros.laws import viscoelastic as ve
from hemo_ros.laws.registry import register_tube_law
from hemo_ros.laws.wall import TubeLaw, root_law


@dataclass(frozen=True)
class LayeredState:
    """Committed history of a two-layer wall.

    Attributes
    ----------
    m, n : ndarray, shape (2, nnodes)
        Unit-modulus Lame strain coefficients a/((1+nu)(1-2nu)) and b/((1+nu)) [-, m^2].
    hist_C, hist_B : ndarray, shape (2, nterms, nnodes)
        Maxwell-branch stress coefficients [Pa, Pa m^2].
    C, B : ndarray, shape (2, nnodes)
        Total incremental stress coefficients of each layer [Pa, Pa m^2].
    """

    m: np.ndarray
    n: np.ndarray
    hist_C: np.ndarray
    hist_B: np.ndarray
    C: np.ndarray
    B: np.ndarray


def layer_terms(layer: WallLayer, where: str) -> list[tuple[float, float]]:
    """Maxwell branches (E_n [Pa], beta_n [1/s]) of one layer: its SLS and its Prony series."""
    terms = []
    if layer.tau_sigma or layer.tau_epsilon:
        terms.append(ve.sls_prony_terms(layer.E, layer.tau_sigma, layer.tau_epsilon))
    ve.check_prony(layer.prony_moduli, layer.prony_rates, where)
    return terms + list(zip(layer.prony_moduli, layer.prony_rates))


def check_layer(layer: WallLayer, where: str) -> None:
    """Raise ValueError unless the layer's thickness, modulus and Poisson ratio are usable."""
    if not layer.thickness > 0.0:
        raise ValueError(f'{where}.thickness must be positive, got {layer.thickness!r}')
    if not layer.E > 0.0:
        raise ValueError(f'{where}.E must be positive, got {layer.E!r}')
    if not -1.0 < layer.poisson <= 0.5:
        raise ValueError(f'{where}.poisson must be in (-1, 0.5], got {layer.poisson!r}')


def split_layers(wall: Wall) -> tuple[WallLayer, WallLayer]:
    """The two layers of a wall; one layer is split into two identical halves."""
    if len(wall.layers) == 1:
        half = wall.layers[0].thickness / 2.0
        inner = WallLayer(**{**wall.layers[0].__dict__, 'thickness': half})
        return inner, inner
    if len(wall.layers) != 2:
        raise ValueError(f"wall.layers: kind 'two_layer' needs 2 layers (media, adventitia) or 1 "
                         f'(thick single layer), got {len(wall.layers)}')
    return wall.layers[0], wall.layers[1]


class TwoLayerTubeLaw(TubeLaw):
    """Thick-walled two-layer viscoelastic tube law (linearised Lame solution).

    Parameters
    ----------
    A_ref, p_ref : ndarray, shape (nnodes,)
        Lumen area at the reference pressure [m^2] and that pressure [Pa].
    radii : ndarray, shape (3, nnodes)
        r0 (lumen), r1 (interface), r2 (outer) at the reference state [m].
    E_inf, poisson : ndarray, shape (2, nnodes)
        Relaxed moduli [Pa] and Poisson ratios of media and adventitia.
    moduli, rates : ndarray, shape (2, nterms, nnodes)
        Maxwell-branch moduli E_n [Pa] and rates beta_n [1/s] per layer (0, 1 pad).
    """

    def __init__(self, A_ref: np.ndarray, p_ref: np.ndarray, radii: np.ndarray,
                 E_inf: np.ndarray, poisson: np.ndarray, moduli: np.ndarray,
                 rates: np.ndarray) -> None:
        self.radii = np.asarray(radii, dtype=float)
        self.E_inf = np.asarray(E_inf, dtype=float)
        self.poisson = np.asarray(poisson, dtype=float)
        self.moduli = np.asarray(moduli, dtype=float)
        self.rates = np.asarray(rates, dtype=float)
        self.thickness = self.radii[2] - self.radii[0]
        relaxed = self.lame_coefficients(self.E_inf)[0]
        super().__init__(A_ref, relaxed, p_ref)
        self._dt_cache: tuple | None = None
        self._state_cache: tuple | None = None

    @classmethod
    def from_specs(cls, walls: Sequence[Wall], R_ref: np.ndarray) -> 'TwoLayerTubeLaw':
        """Law for nodes with case walls ``walls`` (``wall.layers``) and radii ``R_ref`` [m]."""
        R_ref = np.asarray(R_ref, dtype=float)
        pairs = [split_layers(w) for w in walls]
        for pair in pairs:
            for j, layer in enumerate(pair):
                check_layer(layer, f'wall.layers[{j}]')
        h = np.array([[pr[j].thickness for pr in pairs] for j in range(2)])
        radii = np.stack([R_ref, R_ref + h[0], R_ref + h[0] + h[1]])
        E = np.array([[pr[j].E for pr in pairs] for j in range(2)])
        nu = np.array([[pr[j].poisson for pr in pairs] for j in range(2)])
        per_layer = [ve.pad_terms([layer_terms(pr[j], f'wall.layers[{j}]') for pr in pairs])
                     for j in range(2)]
        nterms = max(m.shape[0] for m, _ in per_layer)
        moduli = np.zeros((2, nterms, len(walls)))
        rates = np.ones((2, nterms, len(walls)))
        for j, (m, r) in enumerate(per_layer):
            moduli[j, :m.shape[0]], rates[j, :m.shape[0]] = m, r
        p_ref = np.array([w.reference_pressure for w in walls])
        return cls(np.pi * R_ref ** 2, p_ref, radii, E, nu, moduli, rates)

    def lame_coefficients(self, E: np.ndarray, alpha: np.ndarray | None = None,
                          beta: np.ndarray | None = None,
                          strain: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """Solve the two-layer Lame problem for layer moduli ``E`` (2, nnodes) [Pa].

        With ``strain`` None returns (k, p_hist): p - p_ref = k eps + p_hist for history stress
        coefficients ``alpha`` [Pa], ``beta`` [Pa m^2] (2, nnodes; None = 0). Otherwise returns
        the stress coefficients (C, B), each (2, nnodes), at lumen strain ``strain``.
        """
        r0, r1, r2 = self.radii
        f = (1.0 + self.poisson) * (1.0 - 2.0 * self.poisson) / E
        g = (1.0 + self.poisson) / E
        alpha = np.zeros_like(E) if alpha is None else alpha
        beta = np.zeros_like(E) if beta is None else beta
        D = 1.0 / r1 ** 2 - 1.0 / r2 ** 2
        kappa = (f[1] * r1 / r2 ** 2 + g[1] / r1) / D   # u(r1) per interface pressure, outer
        u_hist = f[1] * alpha[1] * r1 + g[1] * beta[1] / r1
        a11, a12 = f[0] * r1 + kappa, g[0] / r1 - kappa / r1 ** 2
        a21, a22 = f[0] * r0, g[0] / r0
        det = a11 * a22 - a12 * a21
        rhs3 = f[0] * alpha[0] * r1 + g[0] * beta[0] / r1 - u_hist
        rhs4_hist = f[0] * alpha[0] * r0 + g[0] * beta[0] / r0
        if strain is None:
            C0_e, B0_e = -a12 * r0 / det, a11 * r0 / det        # response to eps = 1
            C0_h = (rhs3 * a22 - a12 * rhs4_hist) / det
            B0_h = (a11 * rhs4_hist - a21 * rhs3) / det
            k = B0_e / r0 ** 2 - C0_e
            return k, B0_h / r0 ** 2 - C0_h
        rhs4 = strain * r0 + rhs4_hist
        C0 = (rhs3 * a22 - a12 * rhs4) / det
        B0 = (a11 * rhs4 - a21 * rhs3) / det
        B1 = (B0 / r1 ** 2 - C0) / D
        return np.stack([C0, B1 / r2 ** 2]), np.stack([B0, B1])

    def step_coefficients(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Decay (2, nterms, nnodes), weights E_n g(beta dt) and effective moduli (2, nnodes)."""
        if self._dt_cache is None or self._dt_cache[0] != dt:
            if not dt > 0.0:
                raise ValueError(f'dt must be positive, got {dt!r}')
            x = self.rates * dt
            weight = self.moduli * ve.relaxation_factor(x)
            self._dt_cache = (dt, np.exp(-x), weight, self.E_inf + weight.sum(axis=1))
        return self._dt_cache[1:]

    def history_stress(self, state: LayeredState,
                       dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Effective moduli and the history stress coefficients (alpha, beta) of the next step."""
        decay, weight, E_eff = self.step_coefficients(dt)
        wsum = weight.sum(axis=1)
        alpha = np.einsum('lij,lij->lj', decay, state.hist_C) - wsum * state.m
        beta = np.einsum('lij,lij->lj', decay, state.hist_B) - wsum * state.n
        return E_eff, alpha, beta

    def init_state(self, A: np.ndarray) -> LayeredState:
        """Fully relaxed wall at rest at area ``A`` [m^2]."""
        strain = np.sqrt(np.asarray(A, dtype=float) / self.A_ref) - 1.0
        C, B = self.lame_coefficients(self.E_inf, strain=strain)
        hist = np.zeros(self.moduli.shape[:2] + strain.shape)
        return LayeredState(C / self.E_inf, B / self.E_inf, hist, hist.copy(), C, B)

    def _affine_terms(self, state: LayeredState, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(k, p_hist) of p = p_ref + k eps + p_hist over the step from ``state``."""
        cache = self._state_cache
        if cache is None or cache[0] is not state or cache[1] != dt:
            E_eff, alpha, beta = self.history_stress(state, dt)
            self._state_cache = cache = (state, dt) + self.lame_coefficients(E_eff, alpha, beta)
        return cache[2], cache[3]

    def step_terms(self, state: LayeredState, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(p_ref + history pressure, effective stiffness) of the new-level law."""
        k, p_hist = self._affine_terms(state, dt)
        return self.p_ref + p_hist, k

    pressure = TubeLaw.affine_pressure

    def update_state(self, A: np.ndarray, state: LayeredState, dt: float) -> LayeredState:
        """History after a converged step of length ``dt`` [s] ending at area ``A`` [m^2]."""
        decay, weight, _ = self.step_coefficients(dt)
        E_eff, alpha, beta = self.history_stress(state, dt)
        strain = np.sqrt(np.asarray(A, dtype=float) / self.A_ref) - 1.0
        C, B = self.lame_coefficients(E_eff, alpha, beta, strain=strain)
        m, n = (C - alpha) / E_eff, (B - beta) / E_eff
        hist_C = decay * state.hist_C + weight * (m - state.m)[:, None, :]
        hist_B = decay * state.hist_B + weight * (n - state.n)[:, None, :]
        return LayeredState(m, n, hist_C, hist_B, C, B)


def lame_single_layer_stiffness(E: np.ndarray, poisson: np.ndarray, r_in: np.ndarray,
                                r_out: np.ndarray) -> np.ndarray:
    """Stiffness p / (u(r_in)/r_in) [Pa] of one plane-strain elastic thick tube.

    u(a) = p a (1 + nu) ((1 - 2 nu) a^2 + b^2) / (E (b^2 - a^2)) (Timoshenko & Goodier 1970,
    sec. 28, with plane strain), which tends to E h / (a (1 - nu^2)) as h = b - a -> 0.
    """
    a2, b2 = r_in ** 2, r_out ** 2
    return E * (b2 - a2) / ((1.0 + poisson) * ((1.0 - 2.0 * poisson) * a2 + b2))


register_tube_law('two_layer', TwoLayerTubeLaw, root_law)
