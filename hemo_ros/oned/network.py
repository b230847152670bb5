"""Mesh and degrees of freedom of a network of 1D vessels.

Every vessel has its own chain of quadratic elements; the nodes of all vessels are
numbered consecutively (a junction node is repeated once per vessel meeting there).
Node n carries the unknowns A, q, p at DOF 3n, 3n+1, 3n+2; Windkessel pressures follow
after all nodal DOFs. Equation rows use the same numbering: 3n mass, 3n+1 momentum,
3n+2 wall law; at a vessel end 3n becomes the outgoing characteristic compatibility and
3n+1 the boundary or junction condition.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hemo_ros.case import Case

A_, Q_, P_ = 0, 1, 2


@dataclass(frozen=True)
class VesselMesh:
    """Node range and geometry of one vessel: nodes ``first .. first + nnodes - 1``."""

    name: str
    first: int
    nnodes: int
    z: np.ndarray            # (nnodes,) node positions [m]
    first_element: int
    nelems: int

    @property
    def last(self) -> int:
        """Global index of the distal node."""
        return self.first + self.nnodes - 1

    def locate(self, fraction: float) -> tuple[int, float]:
        """Element (global index) and reference coordinate xi of a point at ``fraction`` of L."""
        s = min(max(fraction, 0.0), 1.0) * self.nelems
        local = min(int(s), self.nelems - 1)
        return self.first_element + local, 2.0 * (s - local) - 1.0


@dataclass(frozen=True)
class Junction:
    """Vessel ends meeting at one graph node; sign +1 where flow enters (a distal end)."""

    node_id: str
    nodes: np.ndarray        # (k,) global node indices of the vessel ends
    signs: np.ndarray        # (k,) +1 distal end (inflow), -1 proximal end (outflow)


class NetworkMesh:
    """All vessels' nodes, elements and junctions of a case."""

    def __init__(self, case: Case) -> None:
        self.vessels: dict[str, VesselMesh] = {}
        enodes, z_all = [], []
        first = elem = 0
        for v in case.vessels:
            n = 2 * v.elements + 1
            z = np.linspace(0.0, v.length, n)
            self.vessels[v.name] = VesselMesh(v.name, first, n, z, elem, v.elements)
            e = first + 2 * np.arange(v.elements)
            enodes.append(np.stack([e, e + 1, e + 2], axis=1))
            z_all.append(z)
            first += n
            elem += v.elements
        self.nnodes = first
        self.enodes = np.concatenate(enodes)                  # (nelems, 3)
        self.z = np.concatenate(z_all)                        # (nnodes,)
        self.element_length = self.z[self.enodes[:, 2]] - self.z[self.enodes[:, 0]]
        self.element_vessel = np.concatenate(
            [np.full(v.elements, i) for i, v in enumerate(case.vessels)])
        self.node_vessel = np.concatenate(
            [np.full(2 * v.elements + 1, i) for i, v in enumerate(case.vessels)])
        self.junctions = self._junctions(case)

    def _junctions(self, case: Case) -> list[Junction]:
        ends: dict[str, list[tuple[int, int]]] = {}
        for v in case.vessels:
            mesh = self.vessels[v.name]
            ends.setdefault(v.source, []).append((mesh.first, -1))
            ends.setdefault(v.target, []).append((mesh.last, +1))
        return [Junction(node_id, np.array([n for n, _ in e]), np.array([s for _, s in e]))
                for node_id, e in ends.items() if len(e) > 1]

    def vessel_at_node(self, node: int) -> str:
        """Name of the vessel owning global node ``node``."""
        return list(self.vessels)[self.node_vessel[node]]
