"""Run a simulation beat after beat until it is periodic, recording probe signals."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

from hemo_ros.patient.model import Model
from hemo_ros.units import MMHG

PROBE_FIELDS = ('p', 'q', 'A')
WALL_FIELDS = ('strain', 'sigma_tt', 'sigma_rr')


@dataclass
class CycleRecord:
    """Probe samples of one beat: t from the beat start [s], values (nt, nprobes, nfields).

    ``fields`` names the last axis: p, q, A [Pa, m^3/s, m^2], then optionally the wall's
    strain [-], sigma_tt, sigma_rr [Pa].
    """

    t: np.ndarray
    values: np.ndarray
    period: float
    fields: tuple[str, ...] = PROBE_FIELDS
    blocks: tuple[str, ...] = ()                    # 0D blocks probed (chambers, compartments)
    block_fields: tuple[tuple[str, str], ...] = ()  # per block: ('p', 'V') or ('p', 'q')
    block_values: Optional[np.ndarray] = None       # (nt, nblocks, 2)

    def tracked(self) -> np.ndarray:
        """(nt, nprobes + nblocks, 2): pressure and flow (a chamber: volume) of each."""
        parts = [self.values[:, :, :2]]
        if self.block_values is not None:
            parts.append(self.block_values)
        return np.concatenate(parts, axis=1)

    def tracked_names(self, probe_names: tuple[str, ...]) -> tuple[str, ...]:
        """Names of the columns of :meth:`tracked`."""
        return tuple(probe_names) + self.blocks


@dataclass
class PeriodicResult:
    """Outcome of ``run_periodic``: the last beat and the cycle-to-cycle changes."""

    last: CycleRecord
    probe_names: tuple[str, ...]
    cycles: int
    errors: list[tuple[float, float]] = field(default_factory=list)   # (pressure, flow) per beat
    converged: bool = False
    newton_iterations: float = 0.0
    worst: str = ''                     # where the last change was largest
    criterion: str = ''                 # the periodicity test applied, in words


def probe_changes(new: CycleRecord, old: CycleRecord) -> np.ndarray:
    """Per probe, the largest change between two beats at equal phase, (nprobes, 2).

    Columns: pressure relative to its mean, flow relative to its peak |q|.
    """
    phase_new, phase_old = new.t / new.period, old.t / old.period
    v_new, v_old = new.tracked(), old.tracked()
    out = np.empty((v_new.shape[1], 2))
    for k in range(v_new.shape[1]):
        p_old = np.interp(phase_new, phase_old, v_old[:, k, 0])
        q_old = np.interp(phase_new, phase_old, v_old[:, k, 1])
        p, q = v_new[:, k, 0], v_new[:, k, 1]
        out[k] = (np.max(np.abs(p - p_old)) / max(abs(np.mean(p)), 1e-30),
                  np.max(np.abs(q - q_old)) / max(np.max(np.abs(q)), 1e-30))
    return out


def cycle_change(new: CycleRecord, old: CycleRecord) -> tuple[float, float]:
    """Largest change between two beats at equal phase, relative to mean p and peak |q|."""
    ch = probe_changes(new, old)
    return float(ch[:, 0].max()), float(ch[:, 1].max())


def pressure_changes(new: CycleRecord, old: CycleRecord) -> np.ndarray:
    """Per probe, the largest absolute pressure change between two beats at equal phase [Pa].

    openBF's convergence test (Melis 2017, openBF ``check_convergence``): the largest
    difference of pressure between consecutive beats, compared with ``convergence_tolerance``
    in mmHg.
    """
    phase_new, phase_old = new.t / new.period, old.t / old.period
    v_new, v_old = new.tracked(), old.tracked()
    return np.array([np.max(np.abs(v_new[:, k, 0] - np.interp(
        phase_new, phase_old, v_old[:, k, 0]))) for k in range(v_new.shape[1])])


def worst_pressure_change(new: CycleRecord, old: CycleRecord, names: tuple[str, ...]) -> str:
    """Where the absolute beat-to-beat pressure change is largest, in mmHg."""
    ch = pressure_changes(new, old)
    k = int(np.argmax(ch))
    return (f'probe {new.tracked_names(names)[k]!r}: pressure changed by '
            f'{ch[k] / MMHG:.3g} mmHg')


def worst_change(new: CycleRecord, old: CycleRecord, names: tuple[str, ...]) -> str:
    """Where the cycle-to-cycle change is largest, for a not-periodic report."""
    ch = probe_changes(new, old)
    k, j = np.unravel_index(int(np.argmax(ch)), ch.shape)
    what = ('pressure', 'flow')[j]
    scale = ('its mean', 'its peak')[j]
    where = new.tracked_names(names)[k]
    return f'probe {where!r}: {what} changed by {100 * ch[k, j]:.3g} % of {scale}'



class Observers:
    """Several step observers as one: each gets ``after_step`` / ``after_restore`` in turn."""

    def __init__(self, *observers: Any) -> None:
        self.observers = [o for o in observers if o is not None]

    def after_step(self) -> None:
        """Pass the step on."""
        for o in self.observers:
            o.after_step()

    def after_restore(self) -> None:
        """Pass the rewind on."""
        for o in self.observers:
            o.after_restore()


def beat_record(sim: Model, names: tuple[str, ...], wall: bool = False,
                observer: Any = None) -> tuple[CycleRecord, list[int]]:
    """Step through one whole beat; return its probe record and Newton counts.

    ``observer.after_step()`` (e.g. a :class:`~hemo_ros.patient.vitals.BeatMonitor`) is
    called after every step.
    """
    start, period = sim.clocks[0].beat_start, sim.period
    blocks = tuple(getattr(sim, 'block_probe_names', ()))
    t, vals, its, bvals = [], [], [], []
    while True:
        if blocks:
            bv = sim.block_values()
            bvals.append([bv[n] for n in blocks])
        pv = sim.probe_values()
        if wall:
            ws = sim.probe_wall_stress()
            pv = {n: pv[n] + ws[n] for n in names}
        t.append(max(sim.t - start, 0.0))
        vals.append([pv[n] for n in names])
        info = sim.step()
        if observer is not None:
            observer.after_step()
        its.append(info.newton_iterations)
        if info.new_beat:
            break
    fields = PROBE_FIELDS + (WALL_FIELDS if wall else ())
    values = np.array(vals).reshape(len(t), len(names), len(fields))
    if not blocks:
        return CycleRecord(np.array(t), values, period, fields), its
    return CycleRecord(np.array(t), values, period, fields, blocks,
                       tuple(sim.block_fields(n) for n in blocks), np.array(bvals)), its


def align_step_to_period(sim: Model) -> float:
    """Shorten dt so that a beat is a whole number of steps; return the dt used [s].

    Beats sampled at alternating step phases differ by the interpolation error of the
    waveform, which can keep the cycle-to-cycle change above the tolerance (seen on the
    37-artery case, T = 0.821 s, dt = 2 ms: 410.5 steps per beat).
    """
    steps = int(np.ceil(sim.period / sim.dt - 1e-9))
    dt = sim.period / steps
    if abs(dt - sim.dt) > 1e-12 * sim.dt:
        sim.dt = dt
    return sim.dt


def run_periodic(sim: Model, cycles: Optional[int] = None, tol: Optional[float] = None,
                 min_cycles: Optional[int] = None,
                 progress: Optional[Callable[[int, int, tuple[float, float]], None]] = None,
                 wall_stress: bool = False, accelerate: bool = True, observer: Any = None,
                 align: bool = True) -> PeriodicResult:
    """Step ``sim`` beat by beat until the cycle-to-cycle change is below ``tol``.

    Parameters
    ----------
    cycles, tol, min_cycles : optional
        Maximum number of beats, relative periodicity tolerance, minimum number of beats;
        defaults from the case's solver settings.
    progress : callable, optional
        Called as progress(k, cycles, (p_err, q_err)) after each beat.
    wall_stress : bool
        Also record the wall strain and stresses at the probes.
    accelerate : bool
        Extrapolate the beat-start state to its periodic limit where the model offers it
        (``beat_extrapolator``, :mod:`hemo_ros.oned.periodic_start`).
    observer : optional
        ``observer.after_step()`` is called after every step (per-beat vitals).
    align : bool
        Shorten dt to a whole number of steps per beat first (:func:`align_step_to_period`);
        False keeps the model's dt (a live model whose dt is fixed).

    With ``solver.periodic_pressure_tol`` set (and ``tol`` not given) a beat is periodic when
    the largest absolute pressure change at every probe is below it (openBF's test) instead.
    A step that diverges (``SolverDivergence``) propagates with ``partial``, the result up to
    the last whole beat, set on it (when there was one).
    """
    s = sim.case.solver
    if align:
        align_step_to_period(sim)
    cycles = s.cycles if cycles is None else cycles
    p_tol = s.periodic_pressure_tol if tol is None else None
    tol = s.periodic_tol if tol is None else tol
    criterion = (f'pressure change below {p_tol / MMHG:.3g} mmHg' if p_tol is not None else
                 f'change below {tol:.3g} of mean pressure and peak flow')
    min_cycles = s.min_cycles if min_cycles is None else min_cycles
    names = sim.probe_names
    prev, errors, its, worst = None, [], [], ''
    make = getattr(sim, 'beat_extrapolator', None) if accelerate else None
    extrapolator = make() if make is not None else None
    for k in range(1, cycles + 1):
        try:
            rec, beat_its = beat_record(sim, names, wall_stress, observer)
        except RuntimeError as exc:      # a diverged step: keep the last whole beat on it
            if prev is not None:
                exc.partial = PeriodicResult(prev, names, k - 1, errors, False,
                                             float(np.mean(its)), worst, criterion)
            raise
        its += beat_its
        err = cycle_change(rec, prev) if prev is not None else (np.inf, np.inf)
        errors.append(err)
        if progress:
            progress(k, cycles, err)
        done = False
        if prev is not None and p_tol is not None:
            worst = worst_pressure_change(rec, prev, names)
            done = float(pressure_changes(rec, prev).max()) < p_tol
        elif prev is not None:
            worst = worst_change(rec, prev, names)
            done = max(err) < tol
        prev = rec
        if k >= max(min_cycles, 2) and done:
            return PeriodicResult(rec, names, k, errors, True, float(np.mean(its)), worst,
                                  criterion)
        if extrapolator is not None:
            extrapolator.after_beat()
    return PeriodicResult(prev, names, cycles, errors, False, float(np.mean(its)), worst,
                          criterion)
