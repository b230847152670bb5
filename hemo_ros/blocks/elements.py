"""The 0D block contract: each block stamps its unknowns, rows and entries into :class:`Stamps`.

A block is a small class with ``stamp(s)``: it asks :class:`Stamps` for new unknowns
(``s.unknown``) and rows (``s.row``), finds nodes by name (``s.node``: pressure unknown and
flow-balance row), and adds linear entries (``s.linear``), storage entries (``s.storage``: a
coefficient of the unknown's rate), constants (``s.constant``) and diodes (``s.diode``). The
compiled rows (:mod:`.kernels`) evaluate all blocks alike, so a new block is a new class and an
entry in :data:`BLOCKS`, with no compiled code to edit. A node's balance row reads
(storage rate) + (flows out) - (flows in) = 0.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from hemo_ros.blocks.activation import TwoHill
from hemo_ros.case import Chamber, Compartment, Valve

PRESSURE, FLOW, VOLUME = 'pressure', 'flow', 'volume'


@dataclass
class Node:
    """A pressure unknown and the row that balances the flows at it."""

    name: str
    p: int                  # global index of the pressure unknown
    row: int                # global index of its flow-balance row


@dataclass
class Stamps:
    """Unknowns, rows and entries of the circulation, as blocks add them.

    New unknowns and rows both take global indices from ``first`` on (the system is square:
    each block adds as many rows as unknowns, except at a 1D port, whose boundary row the
    port's node takes).
    """

    first: int
    nodes: dict[str, Node] = field(default_factory=dict)
    units: list[str] = field(default_factory=list)        # of each new unknown
    names: list[str] = field(default_factory=list)
    row_units: dict[int, str] = field(default_factory=dict)
    F: list[tuple[int, int, float]] = field(default_factory=list)
    E: list[tuple[int, int, float]] = field(default_factory=list)
    C: list[tuple[int, float]] = field(default_factory=list)
    D: list[tuple[str, str, float, float, float]] = field(default_factory=list)
    nrows: int = 0

    def unknown(self, name: str, unit: str) -> int:
        """A new unknown [SI ``unit``]; its global index."""
        self.units.append(unit)
        self.names.append(name)
        return self.first + len(self.units) - 1

    def row(self, unit: str) -> int:
        """A new row whose residual is in ``unit`` (flow or pressure); its global index."""
        index = self.first + self.nrows
        self.nrows += 1
        self.row_units[index] = unit
        return index

    def add_node(self, name: str, p: int | None = None, row: int | None = None) -> Node:
        """Node ``name``: a new pressure unknown and balance row unless given (1D ports)."""
        if name in self.nodes:
            raise ValueError(f'circulation: node {name!r} is defined twice')
        if p is None:
            p = self.unknown(f'{name}/p', PRESSURE)
        if row is None:
            row = self.row(FLOW)
        else:
            self.row_units[row] = FLOW
        self.nodes[name] = node = Node(name, p, row)
        return node

    def node(self, name: str) -> Node:
        """Node ``name`` (ValueError naming it if no block made it)."""
        if name not in self.nodes:
            raise ValueError(f'circulation: unknown node {name!r} (have {sorted(self.nodes)})')
        return self.nodes[name]

    def linear(self, row: int, col: int, value: float) -> int:
        """Entry value * x[col] in ``row``; its index among the linear entries."""
        self.F.append((row, col, float(value)))
        return len(self.F) - 1

    def storage(self, row: int, col: int, value: float) -> int:
        """Entry value * d x[col] / dt in ``row`` (makes the row differential)."""
        self.E.append((row, col, float(value)))
        return len(self.E) - 1

    def constant(self, row: int, value: float) -> int:
        """Constant term of ``row``; its index among the constants."""
        self.C.append((row, float(value)))
        return len(self.C) - 1

    def conductance(self, a: Node, b: Node, g: float) -> list[int]:
        """Flow g (p_a - p_b) from node a to node b; the indices of its four entries."""
        return [self.linear(a.row, a.p, g), self.linear(a.row, b.p, -g),
                self.linear(b.row, a.p, -g), self.linear(b.row, b.p, g)]

    def diode(self, a: str, b: str, g_open: float, g_closed: float, width: float) -> int:
        """A valve from node a to node b; its index among the diodes."""
        self.D.append((a, b, g_open, g_closed, width))
        return len(self.D) - 1


class ChamberBlock:
    """Heart chamber at its own node: p = E(t) (V - V_rest), E = E_pass + c E_act a(t).

    The volume V is an unknown; the node's balance row stores dV/dt. ``c`` is the
    contractility factor (1 at baseline).
    """

    def __init__(self, spec: Chamber, period: float) -> None:
        self.spec, self.activation = spec, TwoHill(spec.activation, period)
        self.contractility = 1.0

    def stamp(self, s: Stamps) -> None:
        """Volume unknown, elastance row, storage at the node."""
        node = s.add_node(self.spec.name)
        self.p, self.V = node.p, s.unknown(f'{self.spec.name}/V', VOLUME)
        row = s.row(PRESSURE)
        s.linear(row, node.p, 1.0)
        self.f_E = s.linear(row, self.V, -self.spec.E_pass)
        self.c_E = s.constant(row, self.spec.E_pass * self.spec.V_rest)
        s.storage(node.row, self.V, 1.0)

    def elastance(self, t_beat: float) -> float:
        """E [Pa/m^3] at ``t_beat`` [s] since the start of the beat."""
        return self.spec.E_pass + self.contractility * self.spec.E_act * self.activation(t_beat)

    def update(self, t_beat: float, fv: np.ndarray, cv: np.ndarray) -> None:
        """Write this step's elastance into the linear values ``fv`` and constants ``cv``."""
        E = self.elastance(t_beat)
        fv[self.f_E] = -E
        cv[self.c_E] = E * self.spec.V_rest


class ValveBlock:
    """Valve between two nodes: a smoothed diode (see :func:`.kernels.diode`)."""

    def __init__(self, spec: Valve, width: float) -> None:
        self.spec, self.width = spec, width

    def conductances(self, stenosis: float, regurgitation: float) -> tuple[float, float]:
        """(open, closed) conductance [m^3/(s Pa)] for these lesion fractions."""
        g_open = (1.0 - stenosis) ** 2 / self.spec.R_min
        return g_open, 1.0 / self.spec.R_max + regurgitation / self.spec.R_min

    def stamp(self, s: Stamps) -> None:
        """One diode from ``upstream`` to ``downstream``."""
        self.index = s.diode(self.spec.upstream, self.spec.downstream,
                             *self.conductances(self.spec.stenosis, self.spec.regurgitation),
                             self.width)


class CompartmentBlock:
    """Lumped vessel: C at its upstream node, R and L (flow unknown) to its downstream node."""

    def __init__(self, spec: Compartment) -> None:
        self.spec = spec
        self.drawn = 0.0            # volume drawn (haemorrhage - infusion) [m^3/s]
        self.shift = 0.0            # unstressed volume added to V0 so far [m^3]
        self.shift_target = 0.0     # where the shift is heading [m^3]
        self.shift_rate = 0.0       # [m^3/s]

    def stamp_node(self, s: Stamps) -> None:
        """The upstream node (made first, so that any block may drain into it)."""
        if self.spec.upstream not in s.nodes:
            s.add_node(self.spec.upstream)
        node = s.nodes[self.spec.upstream]
        self.p = node.p
        s.storage(node.row, node.p, self.spec.C)
        self.sink = s.constant(node.row, 0.0)

    def stamp(self, s: Stamps) -> None:
        """Flow unknown and its row L dq/dt + R q - p_up + p_down = 0."""
        up, down = s.node(self.spec.upstream), s.node(self.spec.downstream)
        self.q = s.unknown(f'{self.spec.name}/q', FLOW)
        row = s.row(PRESSURE)
        if self.spec.L > 0.0:
            s.storage(row, self.q, self.spec.L)
        self.f_R = s.linear(row, self.q, self.spec.R)
        s.linear(row, up.p, -1.0)
        s.linear(row, down.p, 1.0)
        s.linear(up.row, self.q, 1.0)
        s.linear(down.row, self.q, -1.0)


@dataclass
class WindkesselBlock:
    """A 1D outlet's Windkessel emptying into node ``drain``: R1, then C parallel to R2.

    The outlet's boundary row becomes the balance of its end node: q = (p - p_c) / R1.
    """

    vessel: str
    p_end: int              # pressure unknown at the vessel's distal node
    q_end: int              # flow unknown there
    row_end: int            # its boundary row
    R1: float
    C: float
    R2: float
    drain: str

    def stamp(self, s: Stamps) -> None:
        """End node, capacitor node and the two resistors."""
        end = s.add_node(f'{self.vessel}/outlet', self.p_end, self.row_end)
        s.linear(end.row, self.q_end, -1.0)
        cap = s.add_node(f'{self.vessel}/pc')
        self.pc = cap.p
        s.storage(cap.row, cap.p, self.C)
        self.g1 = s.conductance(end, cap, 1.0 / self.R1)
        self.g2 = s.conductance(cap, s.node(self.drain), 1.0 / self.R2)


@dataclass
class RootPort:
    """The proximal end of a 1D vessel as a node: the valve feeding it fills the vessel."""

    vessel: str
    p_root: int
    q_root: int
    row_root: int

    def stamp(self, s: Stamps) -> None:
        """Node on the vessel's pressure unknown; its outflow is the vessel's inflow."""
        node = s.add_node(self.vessel, self.p_root, self.row_root)
        s.linear(node.row, self.q_root, 1.0)


#: Block kinds of a case's ``circulation`` section and the classes that stamp them.
BLOCKS: dict[str, Callable] = {'chambers': ChamberBlock, 'valves': ValveBlock,
                               'compartments': CompartmentBlock}
