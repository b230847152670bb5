"""All tube laws of a network, grouped by wall kind so each kind is one vectorised call."""
from __future__ import annotations

import copy
from types import ModuleType, SimpleNamespace
from typing import Any

import numpy as np

from hemo_ros.case import Case, Wall
from hemo_ros.laws import registry
from hemo_ros.laws.wall import WALL_MODELS, TubeLaw
from hemo_ros.laws.wall_stress import wall_stress
from hemo_ros.numerics import jit
from hemo_ros.oned import kernels
from hemo_ros.oned.network import NetworkMesh

_VARIANTS: dict[int, SimpleNamespace] = {}   # number of registered laws -> JIT step


def step_kernels(forms: np.ndarray) -> ModuleType | SimpleNamespace:
    """The compiled step for nodal tube-law codes ``forms``.

    :mod:`~hemo_ros.oned.kernels` itself (and so its ahead-of-time build) if every law is
    shipped; else a JIT copy of its kernels whose dispatch has every registered law, compiled
    on first call without numba's cache (see :mod:`hemo_ros.laws.registry`).
    """
    if all(registry.shipped(f) for f in set(forms.tolist())):
        return kernels
    n = len(registry.TUBE_LAWS)
    if n not in _VARIANTS:
        dispatch = registry.tube_law_dispatch(list(range(n)))
        _VARIANTS[n] = jit.variant(vars(kernels), {'tube_law': dispatch})
    return _VARIANTS[n]


def _length_fraction(case: Case, mesh: NetworkMesh) -> list[np.ndarray]:
    """Length fraction z / L [-] at the nodes of every vessel, in ``case.vessels`` order."""
    return [mesh.vessels[v.name].z / v.length for v in case.vessels]


def reference_radius(case: Case, mesh: NetworkMesh) -> np.ndarray:
    """Reference lumen radius at every node [m], linear taper from proximal to distal."""
    return np.concatenate([v.radius_at(s)
                           for v, s in zip(case.vessels, _length_fraction(case, mesh))])


def nodal_walls(case: Case, mesh: NetworkMesh) -> list[Wall]:
    """The case wall of every node of the network, with the node's own thickness."""
    return [w for v, s in zip(case.vessels, _length_fraction(case, mesh)) for w in v.walls_at(s)]


class WallSet:
    """Tube laws of every node; ``state`` holds each group's committed history."""

    def __init__(self, case: Case, mesh: NetworkMesh) -> None:
        R_ref = reference_radius(case, mesh)
        node_walls = nodal_walls(case, mesh)
        kinds = np.array([w.kind for w in node_walls])
        self.groups: list[tuple[np.ndarray, TubeLaw]] = []
        for kind in dict.fromkeys(kinds):
            if kind not in WALL_MODELS:
                raise ValueError(f"unknown wall type '{kind}': use one of {sorted(WALL_MODELS)}")
            idx = np.flatnonzero(kinds == kind)
            law = WALL_MODELS[kind].from_specs([node_walls[i] for i in idx], R_ref[idx])
            self.groups.append((idx, law))
        self.nnodes = mesh.nnodes
        self.thickness = np.array([w.thickness for w in node_walls], dtype=float)
        self.A_ref = np.empty(mesh.nnodes)
        for idx, law in self.groups:
            self.A_ref[idx] = law.A_ref
        self.state: list[Any] = [None] * len(self.groups)
        # groups whose law keeps a history (overrides update_state); the others skip commit
        self._with_history = [type(law).update_state is not TubeLaw.update_state
                              for _, law in self.groups]
        self._terms: tuple | None = None     # (dt, the states, (p0, k)) last computed
        self.modulus_scale = np.ones(mesh.nnodes)   # run-time factor on every wall's moduli
        self._kernel: tuple | None = None    # kernel_arrays, shared with the compiled step

    def area(self, p: np.ndarray) -> np.ndarray:
        """Equilibrium area [m^2] at nodal pressures ``p`` [Pa]."""
        A = np.empty(self.nnodes)
        for idx, law in self.groups:
            A[idx] = law.area(p[idx])
        return A

    def reset(self, A: np.ndarray) -> None:
        """Start every wall at rest at area ``A``."""
        self.state = [law.init_state(A[idx]) for idx, law in self.groups]

    def pressure(self, A: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Nodal pressure [Pa] and dp/dA [Pa/m^2] at the new time level.

        Every law is p = p0 + k f(A) over a step (``TubeLaw.step_terms``); the modulus scale
        multiplies its k.
        """
        p, dpdA = np.empty(self.nnodes), np.empty(self.nnodes)
        for (idx, law), state in zip(self.groups, self.state):
            p[idx], dpdA[idx] = law.pressure(A[idx], state, dt)
            s = self.modulus_scale[idx]
            if np.any(s != 1.0):
                p0 = law.step_terms(state, dt)[0]
                p[idx], dpdA[idx] = p0 + s * (p[idx] - p0), s * dpdA[idx]
        return p, dpdA

    def set_modulus_scale(self, scale: np.ndarray) -> None:
        """Multiply the wall moduli (the stiffness k of every tube law) by nodal ``scale``.

        Exact for the elastic laws (E x scale); for the viscoelastic ones it scales the
        instantaneous stiffness of each step, the stored history unchanged.
        """
        self.modulus_scale[:] = scale
        self._terms = None
        if self._kernel is not None:
            self._kernel[2][:] = self._kernel_base * self.modulus_scale

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Nodal (form, A_ref, elastic k, Gent J_m) of every tube law, for the compiled step.

        The same arrays every call: ``set_modulus_scale`` updates k in place.
        """
        if self._kernel is None:
            form = np.empty(self.nnodes, np.int64)
            k_el, jm = np.empty(self.nnodes), np.zeros(self.nnodes)
            for idx, law in self.groups:
                form[idx] = law.form
                k_el[idx], jm[idx] = law.elastic_terms()
            self._kernel_base = k_el.copy()
            self._kernel = (form, self.A_ref, k_el * self.modulus_scale, jm)
        return self._kernel

    def step_terms(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Nodal (p0 [Pa], k [Pa]) of every law over the next step (``TubeLaw.step_terms``)."""
        cached = self._terms
        if (cached is not None and cached[0] == dt
                and all(a is b for a, b in zip(cached[1], self.state))):
            return cached[2]
        p0, k = np.empty(self.nnodes), np.empty(self.nnodes)
        for (idx, law), state in zip(self.groups, self.state):
            p0[idx], k[idx] = law.step_terms(state, dt)
        k *= self.modulus_scale
        self._terms = (dt, tuple(self.state), (p0, k))
        return p0, k

    def elastic_slope(self, A: np.ndarray) -> np.ndarray:
        """Elastic dp/dA [Pa/m^2], for wave speeds and characteristics."""
        out = np.empty(self.nnodes)
        for idx, law in self.groups:
            out[idx] = law.elastic_pressure(A[idx])[1]
        return out * self.modulus_scale

    def commit(self, A: np.ndarray, dt: float) -> None:
        """Update every history after a converged step ending at ``A``."""
        self.state = [law.update_state(A[idx], s, dt) if keeps else s
                      for (idx, law), s, keeps in zip(self.groups, self.state, self._with_history)]

    def stresses(self, A: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Hoop strain [-], sigma_tt and sigma_rr [Pa] (innermost layer, mid-wall) per node.

        Shape (nnodes, 3); NaN where the wall has no thickness (e.g. Olufsen's law).
        """
        out = np.full((self.nnodes, 3), np.nan)
        for (idx, law), state in zip(self.groups, self.state):
            h = self.thickness[idx]
            if np.any(h <= 0.0) and not hasattr(law, 'radii'):
                continue
            s = wall_stress(law, A[idx], p[idx], state, thickness=h)
            out[idx] = np.stack([s.strain, s.sigma_tt[0], s.sigma_rr[0]], axis=1)
        return out

    def snapshot(self) -> list[Any]:
        """Copy of the committed histories."""
        return copy.deepcopy(self.state)
