"""Reaching the periodic state sooner: a steady start and beat-to-beat extrapolation.

* :func:`steady_state` solves the network at the mean inflow as a resistive circuit
  (Poiseuille-type resistance of every vessel, rho int K_R / A^2 dz with the case's
  velocity profile, in series with the terminals' R1 + R2 or R1), with the areas updated
  from the tube law until they settle. It gives every node's pressure, area and flow and
  every Windkessel pressure p_c = p_ven + R2 q, so that no mean volume has to be filled or
  drained beat after beat.
* :class:`BeatExtrapolator` removes the slow modes that are left: the pressures at the
  start of a beat approach their periodic values geometrically, e_{k+1} = lam e_k, with
  lam about exp(-T / tau) per beat (tau: the network's compliance times its resistance).
  From three successive beat-start states it jumps to the limit (Aitken's delta-squared
  extrapolation, as reduced rank extrapolation of rank one, applied to the whole state so
  that pressures, areas and flows stay consistent).
"""
from __future__ import annotations

import dataclasses
from typing import Any, Optional

import numpy as np

from hemo_ros.case import RESISTANCE_RANGE
from hemo_ros.oned.network import A_, P_, Q_

#: Outlet kinds with a resistance to ground (others leave the steady pressure undefined).
RESISTIVE_OUTLETS = ('windkessel3', 'resistance')
#: Picard passes of the steady solve (areas from the tube law, then the resistances).
STEADY_PASSES = 4
#: Smallest vessel resistance of the steady solve, relative to the smallest terminal one.
RESISTANCE_FLOOR = 1e-6
#: Largest |coefficient| of an extrapolation (20 is a contraction of 0.95 per beat), and
#: the largest norm of the combined differences, relative to the last difference, it may
#: leave (a combination that does not cancel them is not the periodic state).
MAX_WEIGHT = 20.0
MAX_RESIDUAL = 0.3


def mean_inflows(sim: Any) -> np.ndarray:
    """Mean flow of every inlet over its cycle [m^3/s] (velocity inlets x reference area)."""
    area = np.where(sim.bnd.inlet_velocity, sim.walls.A_ref[sim.bnd.inlet_nodes], 1.0)
    return np.array([a * c.scale * c.waveform.mean for a, c in zip(area, sim.clocks)])


def steady_state(sim: Any) -> Optional[np.ndarray]:
    """State vector of the steady flow at the mean inflow, or None where undefined.

    None when an outlet has no resistance to ground (non-reflecting or coupled 'flow'
    outlets) or the network has no outlet. ``sim`` is a :class:`Simulation`.
    """
    case = sim.case
    if not case.outlets or any(o.kind not in RESISTIVE_OUTLETS for o in case.outlets):
        return None
    ids = {n: i for i, n in enumerate(dict.fromkeys(
        x for v in case.vessels for x in (v.source, v.target)))}
    nn = sim.mesh.nnodes
    p = np.full(nn, sim.initial_pressure())
    for _ in range(STEADY_PASSES):
        cum = _cumulative_resistance(sim, sim.walls.area(p))
        node_p, q_v = _solve_circuit(sim, ids, cum, mean_inflows(sim))
        p = _nodal_pressures(sim, ids, cum, node_p, q_v)
    x = np.zeros(sim.ndofs)
    X = x[0:3 * nn].reshape(-1, 3)
    X[:, A_], X[:, P_] = sim.walls.area(p), p
    for i, v in enumerate(case.vessels):
        m = sim.mesh.vessels[v.name]
        X[m.first:m.last + 1, Q_] = q_v[i]
    wk = sim.bnd.wk
    x[wk.pc_dofs] = wk.p_ven + wk.R2 * X[wk.nodes, Q_]
    return x


def _cumulative_resistance(sim: Any, A: np.ndarray) -> np.ndarray:
    """Resistance rho int_0^z K_R / A^2 dz of every node from its vessel's proximal end.

    In Pa s/m^3.
    """
    mesh, (_, k0, k1) = sim.mesh, sim.element_coefficients
    en = mesh.enodes
    Ae = A[en]                                             # (nelems, 3)
    K = k0[:, None] + k1[:, None] * np.sqrt(Ae)
    # trapezoidal rule over each half element (nodes 0-1 and 1-2)
    g = sim.case.blood.density * K / Ae ** 2
    half = 0.25 * mesh.element_length[:, None] * (g[:, :2] + g[:, 1:])
    cum = np.zeros(mesh.nnodes)
    for vm in mesh.vessels.values():
        e = slice(vm.first_element, vm.first_element + vm.nelems)
        steps = half[e].ravel()
        cum[vm.first:vm.last + 1] = np.concatenate([[0.0], np.cumsum(steps)])
    return cum


def _solve_circuit(sim: Any, ids: dict, cum: np.ndarray,
                   q_in: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Graph-node pressures [Pa] and vessel flows [m^3/s] of the resistive circuit."""
    case, mesh = sim.case, sim.mesh
    n = len(ids)
    G, b = np.zeros((n, n)), np.zeros(n)
    g_v = []
    # an inviscid vessel or a pressure outlet (R1 = 0) has no resistance: a floor far below
    # the terminals' keeps G regular
    terminal = [o.R1 + (o.R2 if o.kind == 'windkessel3' else 0.0) for o in case.outlets]
    floor = RESISTANCE_FLOOR * min([r for r in terminal if r > 0.0] or [RESISTANCE_RANGE[0]])
    for v in case.vessels:
        s, t = ids[v.source], ids[v.target]
        g = 1.0 / max(cum[mesh.vessels[v.name].last], floor)
        g_v.append(g)
        G[s, s] += g
        G[t, t] += g
        G[s, t] -= g
        G[t, s] -= g
    by_vessel = {v.name: v for v in case.vessels}
    for o, r in zip(case.outlets, terminal):
        t = ids[by_vessel[o.vessel].target]
        g = 1.0 / max(r, floor)
        G[t, t] += g
        b[t] += g * o.venous_pressure
    for inlet, q in zip(case.inlets, q_in):
        b[ids[by_vessel[inlet.vessel].source]] += q
    node_p = np.linalg.solve(G, b)
    q_v = np.array([g * (node_p[ids[v.source]] - node_p[ids[v.target]])
                    for g, v in zip(g_v, case.vessels)])
    return node_p, q_v


def _nodal_pressures(sim: Any, ids: dict, cum: np.ndarray, node_p: np.ndarray,
                     q_v: np.ndarray) -> np.ndarray:
    """Pressure at every mesh node: its vessel's inlet pressure less the friction drop."""
    p = np.empty(sim.mesh.nnodes)
    for i, v in enumerate(sim.case.vessels):
        m = sim.mesh.vessels[v.name]
        p[m.first:m.last + 1] = node_p[ids[v.source]] - q_v[i] * cum[m.first:m.last + 1]
    return p


def _mix(states: list[Any], g: np.ndarray) -> Any:
    """Sum g_j states[j] for arrays, numbers and dataclasses of them (wall histories)."""
    first = states[0]
    if first is None:
        return None
    if isinstance(first, (np.ndarray, int, float)):
        return sum(w * s for w, s in zip(g, states))
    if dataclasses.is_dataclass(first):
        return dataclasses.replace(first, **{
            f.name: _mix([getattr(s, f.name) for s in states], g)
            for f in dataclasses.fields(first) if f.init})
    raise TypeError(f'cannot extrapolate a wall history of type {type(first).__name__}')


class BeatExtrapolator:
    """Extrapolation of a :class:`Simulation`'s beat-start state to its periodic limit.

    Call :meth:`after_beat` at every beat boundary. Near the periodic state the beat-start
    states x_k approach x* along the slowest mode, x_{k+1} - x* = lam (x_k - x*). From three
    successive starts, reduced rank extrapolation of rank one (Sidi 2017, Vector
    Extrapolation Methods with Applications, SIAM, ch. 1) fits the combination
    x* = g_0 x_1 + g_1 x_2 (g_0 + g_1 = 1) whose differences cancel in least squares: with
    one exact mode, Aitken's x* = x_2 + lam/(1 - lam) (x_2 - x_1). The Windkessel pressures
    choose the coefficients (all nodal pressures when there are none: the slow mode is the
    compliance emptying through the outlets); the whole state, its two previous steps and
    the wall histories are combined with them, so areas and flows follow consistently. A
    combination is used only if it cancels the differences to ``MAX_RESIDUAL`` of the last
    one and its coefficients stay bounded (``MAX_WEIGHT``). ``jumps`` counts them.
    (Fitting all nodal pressures, or a second mode from four starts, was measured to be
    no faster and to leave the bifurcation 3x farther from its periodic state.)
    """

    def __init__(self, sim: Any) -> None:
        self.sim = sim
        wk = sim.bnd.wk.pc_dofs
        self.watch = wk if wk.size else np.arange(P_, 3 * sim.mesh.nnodes, 3)
        self.starts: list[dict] = []
        self.jumps = 0

    def after_beat(self) -> bool:
        """Record the beat-start state; extrapolate it when a combination qualifies."""
        self.starts = self.starts[-2:] + [self.sim.save_state()]
        if len(self.starts) < 3:
            return False
        g = self._weights(self.starts)
        if g is None:
            return False
        self._apply(self.starts, g)
        return True

    def _weights(self, starts: list[dict]) -> Optional[np.ndarray]:
        """RRE coefficients of starts[1:], or None if they do not qualify."""
        X = np.array([s['x'][self.watch] for s in starts])
        U = np.diff(X, axis=0).T                             # (nwatch, m)
        scale = np.linalg.norm(U[:, -1])
        if scale == 0.0:
            return None
        U = U / scale
        try:
            y = np.linalg.solve(U.T @ U, np.ones(U.shape[1]))
        except np.linalg.LinAlgError:
            return None
        g = y / y.sum()
        if not np.all(np.isfinite(g)) or np.max(np.abs(g)) > MAX_WEIGHT:
            return None
        if np.linalg.norm(U @ g) > MAX_RESIDUAL:
            return None
        return g

    def _apply(self, starts: list[dict], g: np.ndarray) -> None:
        """Replace the state by sum g_j starts[j+1] (state, previous steps, wall history)."""
        last = starts[-1]
        state = dict(last)
        for key in ('x', 'x_prev', 'x_prev2'):
            state[key] = sum(w * s[key] for w, s in zip(g, starts[1:]))
        state['walls'] = [_mix([s['walls'][i] for s in starts[1:]], g)
                          for i in range(len(last['walls']))]
        self.sim.restore_state(state)
        self.starts = []     # the first beat after a jump carries its transient
        self.jumps += 1
