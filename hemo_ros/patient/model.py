"""The contract every model keeps, and the factory that chooses the model of a case.

:class:`Model` is what the runners (:func:`hemo_ros.patient.runner.run_periodic`,
:class:`hemo_ros.ros.runner.SolverRunner`), the node, the CLI and the studies use: they call
:func:`build_model` and never ask which model they hold. Two models keep it today: the 1D
network model :class:`~hemo_ros.oned.simulation.Simulation` and, for a case with a vessel
of ``model: axisymmetric``, :class:`~hemo_ros.axisym.coupled.CoupledSimulation`.
"""
from __future__ import annotations

from typing import Any, Optional, Protocol

import numpy as np

from hemo_ros.case import Case, field_error
from hemo_ros.laws.blood import blood_from_case
from hemo_ros.laws.wall import WALL_MODELS
from hemo_ros.numerics.newton import StepInfo
from hemo_ros.oned.simulation import Simulation
from hemo_ros.patient.memory import check_case_memory


class Model(Protocol):
    """A time-stepped blood-flow model of one case (SI units throughout).

    ``t`` is the model time [s] and ``dt`` the step [s] (settable). The state after
    :meth:`step` is read through the probe and segment accessors; :meth:`save_state` and
    :meth:`restore_state` rewind it (the runners use them to recover from a diverged step).
    The setters change the inlet and the scales live, from the next beat boundary unless
    they say otherwise.
    """

    t: float
    dt: float

    @property
    def period(self) -> float:
        """Current cardiac period [s]."""

    @property
    def beat_index(self) -> int:
        """Number of completed beats."""

    @property
    def segment_names(self) -> tuple[str, ...]:
        """Vessel names, in case order."""

    @property
    def probe_names(self) -> tuple[str, ...]:
        """Probe names, in case order."""

    @property
    def axisymmetric_segments(self) -> tuple[str, ...]:
        """Vessels that also give :meth:`axisymmetric_outputs` (empty for a 1D model)."""

    def step(self) -> StepInfo:
        """Advance by ``dt``; raises SolverDivergence (state unchanged) if it fails."""

    def save_state(self) -> dict[str, Any]:
        """Snapshot of the whole state, for :meth:`restore_state`."""

    def restore_state(self, state: dict[str, Any]) -> None:
        """Return to a snapshot of :meth:`save_state`."""

    def probe_values(self) -> dict[str, tuple[float, float, float]]:
        """(p [Pa], q [m^3/s], A [m^2]) at every probe."""

    def segment_positions(self, name: str) -> np.ndarray:
        """Axial node positions of vessel ``name`` [m], shape (nnodes,)."""

    def segment_fields(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nodal (p [Pa], q [m^3/s], A [m^2]) of vessel ``name``, each shape (nnodes,)."""

    def axisymmetric_outputs(self) -> dict[str, dict[str, Any]]:
        """Wall shear stress and velocity profiles per axisymmetric vessel ({} if none)."""

    def topology(self) -> dict:
        """Vessels, nodes and boundaries as plain data (the node's ``network`` topic)."""

    def set_inlet_waveform(self, t: np.ndarray, values: np.ndarray, inlet: int = 0,
                           period: Optional[float] = None) -> None:
        """Adopt a new periodic inlet cycle at the next beat boundary."""

    def set_inlet_override(self, value: Optional[float], inlet: int = 0) -> None:
        """Use a streamed inlet flow [m^3/s] instead of the waveform (None: back to it)."""

    def set_heart_rate_scale(self, factor: float) -> None:
        """Heart rate x ``factor`` from the next beat."""

    def set_flow_scale(self, factor: float) -> None:
        """Inlet amplitude x ``factor`` (relative to the case) from the next beat."""

    def set_resistance_scale(self, factor: float) -> None:
        """Outlet resistances x ``factor`` (relative to the case) from the next beat."""


def check_models(case: Case) -> None:
    """Let each vessel's tube law and the blood law reject values only they know are invalid.

    The case loader checks keys, types and plausible ranges; this runs the models' own
    constraints (e.g. an SLS wall's tau_sigma >= tau_epsilon > 0) with the loader's message
    form: file, field path, problem and fix.

    Raises
    ------
    ValueError
        Naming the case file and the field, e.g. ``vessels[0] (name 'cca').wall``.
    """
    source = case.source_path or '<dict>'
    for i, v in enumerate(case.vessels):
        radius = 0.5 * (v.radius_proximal + v.radius_distal)
        try:
            WALL_MODELS[v.wall.kind].from_specs([v.wall], np.array([radius]))
        except ValueError as err:
            raise field_error(source, f'vessels[{i}] (name {v.name!r}).wall', str(err),
                              f'correct the {v.wall.kind} wall parameters') from err
    try:
        blood_from_case(case.blood)
    except ValueError as err:
        raise field_error(source, 'blood.parameters', str(err),
                          f'give valid {case.blood.model} parameters (see '
                          'hemo_ros.laws.blood)') from err


def build_model(case: Case, **kwargs: Any) -> Model:
    """The model of ``case``: coupled 1D-axisymmetric if a vessel is axisymmetric, else 1D.

    ``kwargs`` go to :class:`~hemo_ros.axisym.coupled.CoupledSimulation` (ignored for an
    all-1D case). Runs :func:`check_models` first, and refuses a case whose meshes would
    not fit in the memory available (:func:`~hemo_ros.patient.memory.check_case_memory`).
    """
    check_models(case)
    check_case_memory(case)
    if case.circulation is not None and not case.vessels:
        from hemo_ros.blocks.model import CircuitModel
        return CircuitModel(case)
    if any(v.model == 'axisymmetric' for v in case.vessels):
        # Local import: only such cases need the axisymmetric package (~20 ms more to import).
        from hemo_ros.axisym.coupled import CoupledSimulation
        return CoupledSimulation(case, **kwargs)
    return Simulation(case)
