"""Rows of the global system at vessel ends: inlets, outlets and junctions.

At each vessel end node b the Galerkin mass row 3b is replaced by the compatibility
condition along the outgoing characteristic, l_A * (mass row) + (momentum row), with
l = (lambda_out - 2 delta u, 1) the left eigenvector of the quasi-linear system frozen at
the start of the step; row 3b+1 holds the boundary or junction condition:

* inlet:          q - Q_in(t) = 0            (or q - A U_in(t) = 0 for a velocity inlet)
* Windkessel:     p - p_c - R1 q = 0, with C dp_c/dt = q - (p_c - p_ven)/R2 (same time
                  scheme as the vessels)
* resistance:     p - p_ven - R1 q = 0
* non-reflecting: l_in . (U - U_old) = 0 (the incoming characteristic does not change)
* flow:           q - q_set = 0, q_set given from outside each step (coupling to another
                  model, e.g. an axisymmetric vessel downstream)
* junction:       sum of signed flows = 0 in the first end's row, p (static, or total
                  p + rho u^2/2) continuous with the first end in the others.

With a heart (``case.circulation``) the rows of the heart and lumped circulation
(:class:`~hemo_ros.blocks.circuit.Circuit`) join these: the root vessel's row 3b+1
balances the aortic valve's flow, each Windkessel outlet's row the flow into its capacitor,
which empties into the venous compartment ``circulation.drain``; their unknowns follow the
1D ones.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hemo_ros.blocks.circuit import Circuit, CircuitArrays, no_circuit
from hemo_ros.blocks.elements import RootPort, WindkesselBlock
from hemo_ros.case import Case
from hemo_ros.oned.network import A_, P_, Q_, NetworkMesh


@dataclass
class OutletGroup:
    """Outlets of one kind, vectorised: nodes (k,), parameters (k,), Windkessel DOFs (k,)."""

    nodes: np.ndarray
    R1: np.ndarray
    C: np.ndarray
    R2: np.ndarray
    p_ven: np.ndarray
    pc_dofs: np.ndarray


class BoundaryArrays(NamedTuple):
    """What the compiled boundary rows take (``kernels.boundary_residual``, the ``bc`` record).

    Outlet parameters are the :class:`OutletGroup` arrays themselves, so a change in place
    (``Simulation.set_resistance_scale``, ``set_outlet_flow``) reaches the compiled step.
    """

    inlet_nodes: np.ndarray       # (k,) first node of each inlet vessel
    inlet_velocity: np.ndarray    # (k,) bool: the inlet prescribes a mean velocity
    wk_nodes: np.ndarray          # Windkessel outlets: node, R1, C, R2, p_ven, DOF of p_c
    wk_R1: np.ndarray
    wk_C: np.ndarray
    wk_R2: np.ndarray
    wk_p_ven: np.ndarray
    wk_pc: np.ndarray
    res_nodes: np.ndarray         # resistance outlets: node, R1, p_ven
    res_R1: np.ndarray
    res_p_ven: np.ndarray
    nonrefl_nodes: np.ndarray     # non-reflecting outlets
    flow_nodes: np.ndarray        # flow outlets and their flows [m^3/s] (set from outside)
    flow_value: np.ndarray
    j_first: np.ndarray           # junctions: first end's node per junction; every end's
    j_nodes: np.ndarray           # node, flow sign and junction; the ends after the first
    j_signs: np.ndarray           # and the first end of their junction
    j_index: np.ndarray
    j_rest: np.ndarray
    j_rest_first: np.ndarray
    junction_total: bool          # junctions continue the total pressure p + rho u^2 / 2
    circuit: CircuitArrays        # the heart and lumped circulation (empty without one)


class EndNodes(NamedTuple):
    """Vessel ends (``kernels.frozen_terms``, the ``ends`` record)."""

    nodes: np.ndarray      # every vessel's proximal then distal end node
    side: np.ndarray       # -1 proximal, +1 distal
    nonrefl: np.ndarray    # nodes of the non-reflecting outlets


class BoundaryRows:
    """Every row that is not a plain Galerkin row: its parameters and sparsity pattern.

    The compiled step evaluates them from :attr:`arrays` and :attr:`ends`
    (``kernels.boundary_residual``, ``boundary_values``); the numpy reference of the same
    rows, for tests, is :class:`hemo_ros.oned.assembly.BoundaryReference`.
    """

    def __init__(self, case: Case, mesh: NetworkMesh) -> None:
        self.mesh = mesh
        nd = 3 * mesh.nnodes
        heart = case.circulation is not None
        self.heart_outlets = [o for o in case.outlets if heart and o.kind == 'windkessel3']
        self.inlet_nodes = np.array([mesh.vessels[i.vessel].first for i in case.inlets], int)
        self.inlet_velocity = np.array([i.kind == 'velocity' for i in case.inlets], bool)
        self.wk = self._outlets(case, 'windkessel3', nd)
        self.res = self._outlets(case, 'resistance', nd)
        self.nonrefl = self._outlets(case, 'non_reflecting', nd)
        self.flow = self._outlets(case, 'flow', nd)
        self.flow_value = np.zeros(self.flow.nodes.size)     # [m^3/s], set by the caller
        self.ndofs = nd + self.wk.nodes.size
        self.circuit = self._circuit(case) if heart else None
        self.cz = self.circuit.arrays if heart else no_circuit()
        self.ndofs += self.circuit.nnew if heart else 0
        ends = [(m.first, -1.0) for m in mesh.vessels.values()]
        ends += [(m.last, 1.0) for m in mesh.vessels.values()]
        self.end_nodes = np.array([n for n, _ in ends])
        self.end_side = np.array([s for _, s in ends])
        self.junction_total = case.solver.junction_pressure == 'total'
        self.rho = case.blood.density
        self._junction_arrays(mesh)
        self.rows, self.cols = self._pattern()
        self._case_R = (self.wk.R1.copy(), self.wk.R2.copy(), self.res.R1.copy())
        self.arrays = self._record()
        self.ends = EndNodes(*(np.ascontiguousarray(a, dtype=t) for a, t in
                               ((self.end_nodes, np.int64), (self.end_side, float),
                                (self.nonrefl.nodes, np.int64))))

    def scale_resistances(self, windkessel: np.ndarray, resistance: np.ndarray) -> None:
        """Outlet resistances = their case values x per-outlet factors (order of ``wk``, ``res``).

        Each Windkessel's R1 and R2 and each resistance outlet's R1, in place: the compiled
        step reads these arrays (:attr:`arrays`) at its next step.
        """
        R1, R2, Rr = self._case_R
        self.wk.R1[:], self.wk.R2[:] = windkessel * R1, windkessel * R2
        self.res.R1[:] = resistance * Rr

    def _record(self) -> BoundaryArrays:
        """The compiled rows' record; its parameter arrays are this object's (shared)."""
        wk, res = self.wk, self.res
        fields = (self.inlet_nodes, self.inlet_velocity.astype(np.bool_), wk.nodes, wk.R1,
                  wk.C, wk.R2, wk.p_ven, wk.pc_dofs, res.nodes, res.R1, res.p_ven,
                  self.nonrefl.nodes, self.flow.nodes, self.flow_value, self.j_first,
                  self.j_nodes, self.j_signs, self.j_index, self.j_rest, self.j_rest_first)
        fields = tuple(np.ascontiguousarray(f, dtype=np.int64) if f.dtype.kind == 'i' else f
                       for f in fields)
        return BoundaryArrays(*fields, bool(self.junction_total), self.cz)

    def _junction_arrays(self, mesh: NetworkMesh) -> None:
        """Flatten all junctions: every end (node, sign, junction index, first end)."""
        js = mesh.junctions
        self.j_first = np.array([j.nodes[0] for j in js], dtype=int)

        def flat(parts: list, kind: type) -> np.ndarray:
            return np.concatenate(parts).astype(kind) if js else np.zeros(0, kind)
        self.j_nodes = flat([j.nodes for j in js], int)
        self.j_signs = flat([j.signs for j in js], float)
        self.j_index = flat([np.full(j.nodes.size, k) for k, j in enumerate(js)], int)
        rest = np.concatenate([[False], np.diff(self.j_index) == 0]) if js else np.zeros(0, bool)
        self.j_rest = self.j_nodes[rest]
        self.j_rest_first = self.j_first[self.j_index[rest]]

    def _circuit(self, case: Case) -> Circuit:
        """The heart and lumped circulation, joined at the valve-fed roots and the outlets."""
        circ, vessels = case.circulation, self.mesh.vessels

        def dofs(node: int) -> tuple[int, int, int]:     # pressure, flow, boundary row
            return 3 * int(node) + P_, 3 * int(node) + Q_, 3 * int(node) + Q_
        roots = [RootPort(v.downstream, *dofs(vessels[v.downstream].first))
                 for v in circ.valves if v.downstream in vessels]
        outlets = [WindkesselBlock(o.vessel, *dofs(vessels[o.vessel].last), o.R1, o.C, o.R2,
                                   circ.drain) for o in self.heart_outlets]
        return Circuit(circ, self.ndofs, roots, outlets)

    def _outlets(self, case: Case, kind: str, first_dof: int) -> OutletGroup:
        outs = [o for o in case.outlets if o.kind == kind and o not in self.heart_outlets]
        nodes = np.array([self.mesh.vessels[o.vessel].last for o in outs], dtype=int)

        def get(name: str) -> np.ndarray:
            return np.array([getattr(o, name) for o in outs], dtype=float)
        pcs = first_dof + np.arange(len(outs)) if kind == 'windkessel3' else np.zeros(0, int)
        return OutletGroup(nodes, get('R1'), get('C'), get('R2'), get('venous_pressure'), pcs)

    def windkessel_site(self, vessel: str) -> tuple[int, float] | None:
        """(DOF of p_c, C [m^3/Pa]) of the Windkessel at ``vessel``'s outlet, or None."""
        for w in (self.circuit.outlets if self.circuit is not None else ()):
            if w.vessel == vessel:
                return w.pc, w.C
        node = self.mesh.vessels[vessel].last
        hits = np.flatnonzero(self.wk.nodes == node)
        return (int(self.wk.pc_dofs[hits[0]]), float(self.wk.C[hits[0]])) if hits.size else None

    def _pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """Fixed COO rows/cols of all boundary entries, in ``kernels.boundary_values``' order."""
        rc: list[tuple[np.ndarray, np.ndarray]] = []
        b = self.inlet_nodes
        rc += [(3 * b + Q_, 3 * b + Q_), (3 * b + Q_, 3 * b + A_)]
        for g in (self.wk, self.res):
            n = g.nodes
            rc += [(3 * n + Q_, 3 * n + P_), (3 * n + Q_, 3 * n + Q_)]
        rc += [(3 * self.wk.nodes + Q_, self.wk.pc_dofs), (self.wk.pc_dofs, self.wk.pc_dofs),
               (self.wk.pc_dofs, 3 * self.wk.nodes + Q_)]
        n = self.nonrefl.nodes
        rc += [(3 * n + Q_, 3 * n + A_), (3 * n + Q_, 3 * n + Q_)]
        rc += [(3 * self.flow.nodes + Q_, 3 * self.flow.nodes + Q_)]
        rc += [(3 * self.j_first[self.j_index] + Q_, 3 * self.j_nodes + Q_)]
        for node in (self.j_rest_first, self.j_rest):
            rc += [(3 * self.j_rest + Q_, 3 * node + c) for c in (P_, A_, Q_)]
        if self.circuit is not None:
            rc.append((self.circuit.rows, self.circuit.cols))
        rows = np.concatenate([r for r, _ in rc]).astype(int)
        cols = np.concatenate([c for _, c in rc]).astype(int)
        return rows, cols
