"""A case's circulation gathered into the arrays of the compiled rows (:mod:`.kernels`)."""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from hemo_ros.blocks.elements import (
    FLOW,
    PRESSURE,
    VOLUME,
    ChamberBlock,
    CompartmentBlock,
    RootPort,
    Stamps,
    ValveBlock,
    WindkesselBlock,
)
from hemo_ros.blocks.kernels import diode
from hemo_ros.blocks.waveforms import BeatClock, PeriodicWaveform
from hemo_ros.case import Circulation

Q_REF = 1.0e-4          # flow scale of the Newton system [m^3/s]
V_REF = 1.0e-4          # volume scale [m^3]
P_REF = 1.0e4           # pressure scale [Pa]
UNIT_SCALE = {PRESSURE: P_REF, FLOW: Q_REF, VOLUME: V_REF}


class CircuitArrays(NamedTuple):
    """What the compiled rows take (:func:`.kernels.circuit_residual`), by field."""

    own: np.ndarray         # global rows the circulation writes
    f_row: np.ndarray       # linear entries: row, column, value, row is differential
    f_col: np.ndarray
    f_val: np.ndarray
    f_diff: np.ndarray
    e_row: np.ndarray       # storage entries: row, column, value
    e_col: np.ndarray
    e_val: np.ndarray
    c_row: np.ndarray       # constants: row, value, row is differential
    c_val: np.ndarray
    c_diff: np.ndarray
    d_a: np.ndarray         # diodes: pressure unknowns up- and downstream, their rows
    d_b: np.ndarray
    d_row_a: np.ndarray
    d_row_b: np.ndarray
    d_diff_a: np.ndarray
    d_diff_b: np.ndarray
    g_open: np.ndarray      # [m^3/(s Pa)]
    g_closed: np.ndarray
    width: np.ndarray       # [Pa]
    slope: np.ndarray       # valve d flow / d dp in the factorised tangent [m^3/(s Pa)]


def heart_clock(circ: Circulation) -> BeatClock:
    """The beat clock of a heart: period ``circ.period``, no prescribed flow."""
    t = np.linspace(0.0, 0.75, 4) * circ.period
    return BeatClock(PeriodicWaveform(t, np.zeros(4), circ.period))


def no_circuit() -> CircuitArrays:
    """The compiled rows' arguments of a case without a circulation (all empty)."""
    i, b, f = np.zeros(0, np.int64), np.zeros(0, np.bool_), np.zeros(0)
    return CircuitArrays(i, i, i, f, b, i, i, f, i, f, b, i, i, i, i, b, b, f, f, f, f.copy())


def _ints(values: Sequence[int]) -> np.ndarray:
    return np.array(values, dtype=np.int64).reshape(-1)


def _floats(values: Sequence[float]) -> np.ndarray:
    return np.array(values, dtype=np.float64).reshape(-1)


class Circuit:
    """Heart, valves, compartments and 1D ports of one case, stamped once.

    ``first`` is the first global index free for the circulation's unknowns; ``roots`` the
    1D vessels fed by a valve; ``outlets`` the 1D Windkessels that empty into
    ``circ.drain``. ``nnew`` unknowns are added; :attr:`rows`, :attr:`cols` give the pattern
    of :func:`.kernels.circuit_values`.
    """

    def __init__(self, circ: Circulation, first: int, roots: Sequence[RootPort] = (),
                 outlets: Sequence[WindkesselBlock] = ()) -> None:
        self.spec, self.period = circ, circ.period
        self.chambers = {c.name: ChamberBlock(c, circ.period) for c in circ.chambers}
        self.valves = {v.name: ValveBlock(v, circ.valve_smoothing) for v in circ.valves}
        self.compartments = {c.name: CompartmentBlock(c) for c in circ.compartments}
        self.outlets = list(outlets)
        s = Stamps(first)
        for block in self.chambers.values():
            block.stamp(s)
        for port in roots:
            port.stamp(s)
        for comp in self.compartments.values():
            comp.stamp_node(s)
        for block in (*self.outlets, *self.compartments.values(), *self.valves.values()):
            block.stamp(s)
        if s.nrows != len(s.units):
            raise ValueError(f'circulation: {s.nrows} equations for {len(s.units)} unknowns; '
                             'every node needs a block that sets its flow')
        self.stamps, self.nnew = s, len(s.units)
        self.arrays = self._arrays(s)
        self.rows, self.cols = self._pattern(s)
        self.nvalues = self.rows.size
        self.base_R = [(w.R1, w.R2) for w in self.outlets]
        self._sites = self._heart_sites()
        # what volume() reads of x: chamber volumes, and compliance x pressure [m^3/Pa, -]
        self._volume_dofs = np.array([c.V for c in self.chambers.values()], dtype=int)
        self._stored = (np.array([c.spec.C for c in self.compartments.values()]
                                 + [w.C for w in self.outlets]),
                        np.array([c.p for c in self.compartments.values()]
                                 + [w.pc for w in self.outlets], dtype=int))

    def _arrays(self, s: Stamps) -> CircuitArrays:
        diff = {r for r, _, _ in s.E}
        nodes = [(s.node(a), s.node(b)) for a, b, *_ in s.D]
        return CircuitArrays(
            _ints(sorted(s.row_units)),
            _ints([r for r, _, _ in s.F]), _ints([c for _, c, _ in s.F]),
            _floats([v for _, _, v in s.F]), np.array([r in diff for r, _, _ in s.F], bool),
            _ints([r for r, _, _ in s.E]), _ints([c for _, c, _ in s.E]),
            _floats([v for _, _, v in s.E]),
            _ints([r for r, _ in s.C]), _floats([v for _, v in s.C]),
            np.array([r in diff for r, _ in s.C], bool),
            _ints([a.p for a, _ in nodes]), _ints([b.p for _, b in nodes]),
            _ints([a.row for a, _ in nodes]), _ints([b.row for _, b in nodes]),
            np.array([a.row in diff for a, _ in nodes], bool),
            np.array([b.row in diff for _, b in nodes], bool),
            _floats([d[2] for d in s.D]), _floats([d[3] for d in s.D]),
            _floats([d[4] for d in s.D]), np.zeros(len(s.D)))

    @staticmethod
    def _pattern(s: Stamps) -> tuple[np.ndarray, np.ndarray]:
        rows = [r for r, _, _ in s.F] + [r for r, _, _ in s.E]
        cols = [c for _, c, _ in s.F] + [c for _, c, _ in s.E]
        for a, b, *_ in s.D:
            na, nb = s.node(a), s.node(b)
            rows += [na.row, na.row, nb.row, nb.row]
            cols += [na.p, nb.p, na.p, nb.p]
        return _ints(rows), _ints(cols)

    # ------------------------------------------------------------------ stepping
    def update(self, t_beat: float) -> None:
        """Elastances at ``t_beat`` [s] since the start of the beat, into the arrays."""
        for c in self.chambers.values():
            c.update(t_beat, self.arrays.f_val, self.arrays.c_val)

    def set_period(self, period: float) -> None:
        """Heart period [s] of the activations from now on."""
        self.period = float(period)
        for c in self.chambers.values():
            c.activation.set_period(period)

    def set_contractility(self, factor: float, side: str | None = None) -> None:
        """E_act x ``factor`` of the chambers of ``side`` ('left', 'right'; None: all)."""
        for c in self.chambers.values():
            if side is None or c.spec.side == side:
                c.contractility = float(factor)

    def set_valve(self, name: str, stenosis: float, regurgitation: float) -> None:
        """Lesion fractions of valve ``name`` (see :class:`~hemo_ros.case.Valve`)."""
        v = self.valves[name]
        self.arrays.g_open[v.index], self.arrays.g_closed[v.index] = v.conductances(
            stenosis, regurgitation)

    def set_sink(self, compartment: str, rate: float) -> None:
        """Volume drawn from ``compartment`` [m^3/s] (negative: infused)."""
        comp = self.compartments[compartment]
        comp.drawn = float(rate)
        self._write_sink(comp)

    def shift_unstressed(self, compartment: str, shift: float, duration: float) -> None:
        """Move ``compartment``'s unstressed volume to V0 + ``shift`` [m^3] (venous tone).

        At a constant rate over ``duration`` [s]; the blood it frees or takes changes the
        node's pressure.
        """
        comp = self.compartments[compartment]
        comp.shift_target = float(shift)
        comp.shift_rate = (comp.shift_target - comp.shift) / max(duration, 1e-9)
        self._write_sink(comp)

    def after_step(self, dt: float) -> None:
        """Advance the unstressed-volume shifts over a completed step of ``dt`` [s]."""
        for comp in self.compartments.values():
            if comp.shift_rate:
                comp.shift += comp.shift_rate * dt
                if (comp.shift - comp.shift_target) * comp.shift_rate >= 0.0:
                    comp.shift_rate = 0.0      # arrived (the shift keeps what was moved)
                    self._write_sink(comp)

    def state(self) -> list[tuple[float, float, float]]:
        """The unstressed-volume shifts in progress, for :meth:`set_state`."""
        return [(c.shift, c.shift_target, c.shift_rate) for c in self.compartments.values()]

    def set_state(self, state: list[tuple[float, float, float]]) -> None:
        """Return to the shifts of :meth:`state`."""
        for comp, (shift, target, rate) in zip(self.compartments.values(), state):
            comp.shift, comp.shift_target, comp.shift_rate = shift, target, rate
            self._write_sink(comp)

    def _write_sink(self, comp: CompartmentBlock) -> None:
        # C dp/dt = q_in - q_out - drawn - dV0/dt
        self.arrays.c_val[comp.sink] = comp.drawn + comp.shift_rate

    def set_outlet_resistance(self, scales: Sequence[float]) -> None:
        """R1 and R2 of each outlet Windkessel x its factor in ``scales`` (case values x1)."""
        fv = self.arrays.f_val
        for w, (R1, R2), f in zip(self.outlets, self.base_R, scales):
            for idx, g in ((w.g1, 1.0 / (f * R1)), (w.g2, 1.0 / (f * R2))):
                fv[idx] = (g, -g, -g, g)

    # ------------------------------------------------------------------- state
    def initial_state(self, x: np.ndarray, p_arterial: float) -> None:
        """Initial values of the new unknowns in ``x``: the case's, Windkessels at p_arterial."""
        for c in self.chambers.values():
            x[c.V] = c.spec.initial_volume
            x[c.p] = c.elastance(0.0) * (c.spec.initial_volume - c.spec.V_rest)
        for comp in self.compartments.values():
            x[comp.p] = comp.spec.initial_pressure
            x[comp.q] = comp.spec.initial_flow
        for w in self.outlets:
            x[w.pc] = p_arterial

    def volume(self, x: np.ndarray) -> float:
        """Blood in the chambers, compartments and Windkessels [m^3] (1D vessels apart)."""
        C, dofs = self._stored
        unstressed = sum(c.spec.V0 + c.shift for c in self.compartments.values())
        return float(self.spec.peripheral_volume + unstressed + x[self._volume_dofs].sum()
                     + C @ x[dofs])

    def heart_sample(self, x: np.ndarray) -> tuple[float, float, float, float]:
        """What a monitor reads of the heart at state ``x`` (NaN where a site is missing).

        (aortic valve flow [m^3/s], left-ventricular volume [m^3], central venous pressure:
        the right atrium's [Pa], pulmonary artery pressure: downstream of the pulmonary valve
        [Pa]). Sites by name: chambers 'LV' and 'RA', the valves leaving 'LV' and 'RV'.
        """
        aortic, lv, ra, pa = self._sites
        return (sum(self.valve_flow(v, x) for v in aortic) if aortic else np.nan,
                x[lv] if lv >= 0 else np.nan, x[ra] if ra >= 0 else np.nan,
                x[pa] if pa >= 0 else np.nan)

    def _heart_sites(self) -> tuple[list[int], int, int, int]:
        s, ch = self.stamps, self.chambers
        aortic = [v.index for v in self.valves.values() if v.spec.upstream == 'LV']
        pulmonary = [v.spec.downstream for v in self.valves.values() if v.spec.upstream == 'RV']
        return (aortic, ch['LV'].V if 'LV' in ch else -1, ch['RA'].p if 'RA' in ch else -1,
                s.node(pulmonary[0]).p if pulmonary else -1)

    def block_fields(self, name: str) -> tuple[str, str]:
        """Column names of block ``name``: ('p', 'V') for a chamber, ('p', 'q') otherwise."""
        return ('p', 'V') if name in self.chambers else ('p', 'q')

    def beat_update(self, clock: BeatClock, t_new: float) -> None:
        """Elastances at ``t_new`` [s] of ``clock``'s beat (retimed if its period changed)."""
        if self.period != clock.period:
            self.set_period(clock.period)
        self.update(t_new - clock.beat_start)

    @property
    def block_names(self) -> tuple[str, ...]:
        """Chambers and compartments, which ``probe`` reads."""
        return tuple(self.chambers) + tuple(self.compartments)

    def probe(self, name: str, x: np.ndarray) -> tuple[float, float]:
        """(p [Pa], V [m^3]) of a chamber, (p [Pa], q [m^3/s] at its inlet) of a compartment."""
        if name in self.chambers:
            c = self.chambers[name]
            return float(x[c.p]), float(x[c.V])
        comp = self.compartments[name]
        return float(x[comp.p]), self.inflow(name, x)

    def inflow(self, compartment: str, x: np.ndarray) -> float:
        """Flow into ``compartment``'s upstream node from the blocks upstream [m^3/s]."""
        node = self.compartments[compartment].spec.upstream
        a = self.arrays
        total = 0.0
        for valve in self.valves.values():
            if valve.spec.downstream == node:
                total += self.valve_flow(valve.index, x)
        for comp in self.compartments.values():
            if comp.spec.downstream == node:
                total += x[comp.q]
        for w in self.outlets:
            if w.drain == node:
                i = w.g2[0]
                total += a.f_val[i] * (x[w.pc] - x[self.stamps.node(node).p])
        return float(total)

    def valve_flow(self, index: int, x: np.ndarray) -> float:
        """Flow through the diode ``index`` [m^3/s] at state ``x``."""
        a = self.arrays
        return float(diode(x[a.d_a[index]] - x[a.d_b[index]], a.g_open[index],
                           a.g_closed[index], a.width[index])[0])

    def unknown_name(self, index: int) -> str:
        """Name of global unknown ``index`` of the circulation (e.g. 'LV/V')."""
        return self.stamps.names[index - self.stamps.first]
