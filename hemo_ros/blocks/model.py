"""A closed lumped circulation on its own: heart, valves and compartments, no 1D vessels.

:class:`CircuitModel` keeps the :class:`~hemo_ros.patient.model.Model` contract for a case
whose ``circulation`` has no 1D arteries (an imported svZeroDSolver deck): the compiled rows of
:mod:`.kernels` stepped by the theta rule or BDF2 with Newton on their exact tangent.
"""
from __future__ import annotations

from typing import Any, Optional

import numpy as np

from hemo_ros.blocks.circuit import UNIT_SCALE, Circuit, heart_clock
from hemo_ros.blocks.kernels import circuit_residual, circuit_values
from hemo_ros.blocks.waveforms import BeatClocked
from hemo_ros.case import Case
from hemo_ros.numerics.newton import SolverDivergence, StepInfo
from hemo_ros.numerics.timestepping import BDF2, TimeScheme, theta_method

NEWTON_TOL = 1.0e-10        # scaled residual and update norm that end a step [-]


def scheme_array(scheme: TimeScheme) -> np.ndarray:
    """(a0, a1, a2, theta) of a one-point scheme, as the compiled rows take it."""
    return np.array([scheme.a0, scheme.a1, scheme.a2, scheme.theta])


class CircuitModel(BeatClocked):
    """Time-stepped closed circulation of ``case`` (SI units; see the module docstring).

    Unknowns: chamber volumes [m^3], node pressures [Pa], compartment flows [m^3/s]. Probes
    are blocks (``case.circulation.probes``): a chamber gives (p, V), a compartment (p, q)
    at its inlet.
    """

    segment_names: tuple[str, ...] = ()
    probe_names: tuple[str, ...] = ()
    axisymmetric_segments: tuple[str, ...] = ()

    def __init__(self, case: Case) -> None:
        circ = case.circulation
        if circ is None or case.vessels:
            raise ValueError('CircuitModel takes a case with a circulation and no vessels')
        if case.solver.time_scheme == 'galerkin':
            raise ValueError(f'{case.source_path or "<dict>"}: solver.time_scheme: galerkin is '
                             'not offered for a lumped circulation; use theta or bdf2')
        self.case = case
        self.circuit = Circuit(circ, 0)
        self.n = self.circuit.nnew
        self.clocks = [heart_clock(circ)]
        self.t, self.dt = 0.0, case.solver.dt
        self.theta = case.solver.theta
        self.x = np.zeros(self.n)
        self.circuit.initial_state(self.x, 0.0)
        self.x_old = self.x.copy()
        self._history = False
        self._last_dt = self.dt
        self.block_probe_names = circ.probes
        s = self.circuit.stamps
        self._col_scale = np.array([UNIT_SCALE[u] for u in s.units])
        self._row_scale = np.array([1.0 / UNIT_SCALE[s.row_units[i]] for i in range(self.n)])
        self._values = np.zeros(self.circuit.nvalues)
        self._settle_pressures()

    # ------------------------------------------------------------------ contract
    def _scheme(self) -> np.ndarray:
        if self.case.solver.time_scheme == 'bdf2':
            return scheme_array(BDF2 if self._history and self._last_dt == self.dt
                                else theta_method(1.0))
        return scheme_array(theta_method(self.theta))

    def _residual(self, x: np.ndarray, scheme: np.ndarray) -> np.ndarray:
        r = np.zeros(self.n)
        circuit_residual(x, self.x, self.x_old, self.dt, scheme, self.circuit.arrays, r)
        return r

    def _jacobian(self, x: np.ndarray, scheme: np.ndarray) -> np.ndarray:
        circuit_values(x, self.dt, scheme, self.circuit.arrays, self._values)
        J = np.zeros((self.n, self.n))
        np.add.at(J, (self.circuit.rows, self.circuit.cols), self._values)
        return J

    def _newton(self, scheme: np.ndarray) -> tuple[np.ndarray, int, float]:
        x = self.x.copy()
        rs, cs = self._row_scale, self._col_scale
        for it in range(1, self.case.solver.max_newton + 1):
            r = self._residual(x, scheme) * rs
            J = self._jacobian(x, scheme) * rs[:, None] * cs[None, :]
            dx = np.linalg.solve(J, -r)
            x += dx * cs
            res = float(np.max(np.abs(r)))
            if not np.all(np.isfinite(x)):
                break
            if float(np.max(np.abs(dx))) < NEWTON_TOL or res < NEWTON_TOL:
                return x, it, res
        self._fail(x, 'Newton did not converge')
        raise AssertionError('unreachable')

    def _fail(self, x: np.ndarray, detail: str) -> None:
        r = np.abs(self._residual(x, self._scheme()) * self._row_scale)
        k = int(np.argmax(np.where(np.isfinite(r), r, np.inf)))
        raise SolverDivergence(f'{detail} in {self.case.solver.max_newton} iterations',
                               self.t + self.dt, self.circuit.unknown_name(k), 0.0,
                               'circulation')

    def _settle_pressures(self) -> None:
        """Make the chamber pressures consistent with their volumes at t = 0."""
        self.circuit.update(0.0)
        for c in self.circuit.chambers.values():
            self.x[c.p] = c.elastance(0.0) * (self.x[c.V] - c.spec.V_rest)

    def step(self) -> StepInfo:
        """Advance by ``dt``; SolverDivergence (state unchanged) if Newton fails."""
        clock = self.clocks[0]
        t_new = self.t + self.dt
        new_beat = clock.advance_to(t_new)
        self.circuit.beat_update(clock, t_new)
        try:
            x, its, res = self._newton(self._scheme())
        except (SolverDivergence, np.linalg.LinAlgError) as exc:
            if isinstance(exc, SolverDivergence):
                raise
            raise SolverDivergence(f'singular tangent ({exc})', t_new, 'circulation', 0.0,
                                   'circulation') from exc
        self.x_old, self.x = self.x, x
        self.t, self._history, self._last_dt = t_new, True, self.dt
        self.circuit.after_step(self.dt)
        return StepInfo(its, res, new_beat)

    def save_state(self) -> dict[str, Any]:
        """Snapshot of time, state and beat clock."""
        return {'t': self.t, 'x': self.x.copy(), 'x_old': self.x_old.copy(),
                'clock': self.clocks[0].snapshot(), 'history': self._history,
                'circuit': self.circuit.state()}

    def restore_state(self, state: dict[str, Any]) -> None:
        """Return to a :meth:`save_state` snapshot."""
        self.t, self._history = state['t'], state['history']
        self.x, self.x_old = state['x'].copy(), state['x_old'].copy()
        self.clocks[0] = state['clock'].snapshot()
        self.circuit.set_state(state['circuit'])

    def probe_values(self) -> dict[str, tuple[float, float, float]]:
        """No 1D probes in a lumped model."""
        return {}

    def block_values(self) -> dict[str, tuple[float, float]]:
        """(p, V) of each probed chamber, (p, q) of each probed compartment [SI]."""
        return {n: self.circuit.probe(n, self.x) for n in self.block_probe_names}

    def block_fields(self, name: str) -> tuple[str, str]:
        """Column names of block ``name`` (:meth:`Circuit.block_fields`)."""
        return self.circuit.block_fields(name)

    def heart_sample(self) -> tuple[float, ...]:
        """(aortic flow, LV volume, CVP, PA pressure, blood volume) now [SI].

        See :meth:`Circuit.heart_sample`.
        """
        return self.circuit.heart_sample(self.x) + (self.blood_volume(),)

    def blood_volume(self) -> float:
        """Blood in the chambers and compartments [m^3]."""
        return self.circuit.volume(self.x)

    def segment_positions(self, name: str) -> np.ndarray:
        """No vessels: always a KeyError naming the model."""
        raise KeyError(f'{name!r}: a lumped circulation has no 1D vessels')

    segment_fields = segment_positions

    def axisymmetric_outputs(self) -> dict[str, dict[str, Any]]:
        """No axisymmetric vessels."""
        return {}

    def topology(self) -> dict:
        """Blocks and their nodes, as plain data."""
        circ = self.case.circulation
        return {'vessels': [], 'chambers': [c.name for c in circ.chambers],
                'valves': [{'name': v.name, 'upstream': v.upstream, 'downstream': v.downstream}
                           for v in circ.valves],
                'compartments': [{'name': c.name, 'upstream': c.upstream,
                                  'downstream': c.downstream} for c in circ.compartments]}

    # ------------------------------------------------------------------ setters
    def set_inlet_waveform(self, t: np.ndarray, values: np.ndarray, inlet: int = 0,
                           period: Optional[float] = None) -> None:
        """A heart has no prescribed inlet: ValueError."""
        raise ValueError('this case has a heart: it takes no inlet waveform')

    def set_inlet_override(self, value: Optional[float], inlet: int = 0) -> None:
        """A heart has no prescribed inlet: ValueError."""
        raise ValueError('this case has a heart: it takes no inlet flow')

    def set_heart_rate_scale(self, factor: float) -> None:
        """Heart rate x ``factor`` from the next beat; the activations retime."""
        self.clocks[0].pending['rate_scale'] = float(factor)

    def set_flow_scale(self, factor: float) -> None:
        """Nothing: the heart sets the flow (use a contractility action)."""

    def set_resistance_scale(self, factor: float) -> None:
        """Compartment resistances x ``factor`` (relative to the case)."""
        for comp in self.circuit.compartments.values():
            self.circuit.arrays.f_val[comp.f_R] = factor * comp.spec.R
