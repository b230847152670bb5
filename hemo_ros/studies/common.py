"""Shared machinery of the comparison studies: run variants, compare, tabulate, write, plot.

A study is a :class:`StudyPlan`: variants of one case (each a complete :class:`Case`), the
name of the baseline variant, and the phase windows over which differences are reported.
:func:`execute` runs every variant to a periodic state (or a fixed number of beats),
:func:`compare` computes the metrics, and :func:`format_report`, :func:`write_waveforms_csv`
and :func:`plot_waveforms` produce the outputs.

Metrics, per probe and variant (display units: mmHg, ml/s):

* max, min and mean over the last beat of pressure and flow;
* pulse pressure PP = max - min of the pressure;
* differences to the baseline at equal phase, over each window W (a phase interval of the
  beat, t / T in [start, end)): dmax = max_W(x) - max_W(x_b), dmean = mean_W(x) - mean_W(x_b),
  rms = sqrt(mean_W((x - x_b)^2)), dPP (pulse pressure within W); relative RMS as in
  Boileau et al. (2015, Int. J. Numer. Meth. Biomed. Eng. 31:e02732, sec. 3): the window's
  pressure RMS over the baseline's whole-beat mean pressure, flow RMS over its peak |flow|;
* the work of the pressure on the wall over the beat, W = loop integral of p dA [J/m]: zero
  for an elastic wall, the energy the wall dissipates per unit length and beat otherwise.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
import os
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from hemo_ros.case import Case, Probe
from hemo_ros.numerics.newton import SolverDivergence
from hemo_ros.patient.model import build_model
from hemo_ros.patient.runner import run_periodic
from hemo_ros.units import ML, MMHG

MJ = 1.0e-3               # J per mJ


@dataclass(frozen=True)
class Window:
    """Phase interval [start, end) of the beat (fractions of the period) for differences."""

    label: str
    start: float = 0.0
    end: float = 1.0

    def mask(self, t: np.ndarray, period: float) -> np.ndarray:
        """Boolean mask of the samples at times ``t`` [s] from the beat start in the window."""
        phase = np.asarray(t) / period
        return (phase >= self.start - 1e-12) & (phase < self.end - 1e-12)


FULL_BEAT = Window('whole beat', 0.0, 1.0)


@dataclass(frozen=True)
class Variant:
    """One variant of a study: a name (CSV/plot label), its case and a description."""

    name: str
    case: Case
    description: str = ''


@dataclass(frozen=True)
class StudyPlan:
    """Variants to run, the baseline's name, windows, and notes printed with the report."""

    study: str
    title: str
    variants: tuple[Variant, ...]
    baseline: str
    windows: tuple[Window, ...] = (FULL_BEAT,)
    notes: tuple[str, ...] = ()
    wall_work: bool = False
    #: Runs one variant (default :func:`run_variant`, the 1D model); a study on another model
    #: (e.g. :mod:`.rheology_axisym`) gives its own, called in plan order.
    runner: Optional[Callable[[Variant, Optional[int]], VariantRun]] = None
    #: Extra outputs after the CSV and PNG: extras(result, prefix) -> (report lines, files).
    extras: Optional[Callable[['StudyResult', str], tuple[list[str], tuple[str, ...]]]] = None


@dataclass(frozen=True)
class VariantRun:
    """Last beat of one variant: t [s] from the beat start (nt,), values (nt, nprobes, 3).

    ``values[..., 0:3]`` are p [Pa], q [m^3/s], A [m^2]. ``error`` is set (and the arrays
    empty) when the run diverged.
    """

    name: str
    t: np.ndarray
    values: np.ndarray
    period: float
    cycles: int
    converged: bool
    periodicity: tuple[float, float] = (np.inf, np.inf)
    error: str = ''


@dataclass
class StudyResult:
    """Runs of every variant and the metrics tables, keyed by probe then variant."""

    plan: StudyPlan
    probes: tuple[Probe, ...]
    runs: dict[str, VariantRun]
    stats: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    diffs: dict[str, dict[str, dict[str, dict[str, float]]]] = field(default_factory=dict)
    files: tuple[str, ...] = ()
    extra_lines: tuple[str, ...] = ()


def with_resolution(case: Case, dt: Optional[float] = None,
                    elements: Optional[int] = None) -> Case:
    """``case`` with time step ``dt`` [s] and/or ``elements`` quadratic elements per vessel."""
    if dt is not None:
        if not dt > 0.0:
            raise ValueError(f'`dt` must be positive, got {dt!r}. Fix: give a step in seconds.')
        case = replace(case, solver=replace(case.solver, dt=float(dt)))
    if elements is not None:
        if elements < 1:
            raise ValueError(f'`elements` must be >= 1, got {elements!r}.')
        case = replace(case, vessels=tuple(replace(v, elements=int(elements))
                                           for v in case.vessels))
    return case


def select_probes(case: Case, probe: Optional[str]) -> Case:
    """``case`` restricted to probe ``probe`` (None: all; no probes: every vessel midpoint)."""
    probes = case.probes or tuple(Probe(f'{v.name}_mid', v.name, 0.5) for v in case.vessels)
    if probe is not None:
        chosen = tuple(p for p in probes if p.name == probe)
        if not chosen:
            raise ValueError(f'--probe-name {probe!r}: the case has no such probe. Fix: use '
                             f'one of {[p.name for p in probes]}.')
        probes = chosen
    return replace(case, probes=probes)


def run_variant(variant: Variant, cycles: Optional[int] = None) -> VariantRun:
    """Run ``variant`` to a periodic state (``cycles``: exactly that many beats instead)."""
    sim = build_model(variant.case)
    try:
        if cycles is None:
            res = run_periodic(sim)
        else:
            res = run_periodic(sim, cycles=cycles, tol=0.0, min_cycles=cycles)
    except SolverDivergence as exc:
        return VariantRun(variant.name, np.empty(0), np.empty((0, 0, 3)), sim.period, 0,
                          False, error=str(exc))
    return VariantRun(variant.name, res.last.t, res.last.values, res.last.period, res.cycles,
                      res.converged, res.errors[-1])


def execute(plan: StudyPlan, cycles: Optional[int] = None) -> StudyResult:
    """Run all variants of ``plan``; raise if the baseline diverges."""
    run = plan.runner or run_variant
    runs = {v.name: run(v, cycles) for v in plan.variants}
    if runs[plan.baseline].error:
        raise ValueError(f'{plan.study} study: the baseline {plan.baseline!r} diverged: '
                         f'{runs[plan.baseline].error}. Fix: reduce --dt or refine the mesh.')
    return StudyResult(plan, tuple(plan.variants[0].case.probes), runs)


def at_baseline_phase(run: VariantRun, base: VariantRun) -> np.ndarray:
    """``run.values`` resampled (periodically, linearly) to the baseline's phases."""
    if run.t.shape == base.t.shape and np.allclose(run.t, base.t, rtol=0, atol=1e-12):
        return run.values
    phase, phase_b = run.t / run.period, base.t / base.period
    pp = np.concatenate([phase - 1.0, phase, phase + 1.0])
    vals = np.concatenate([run.values] * 3)
    flat = vals.reshape(vals.shape[0], -1)
    out = np.stack([np.interp(phase_b, pp, flat[:, j]) for j in range(flat.shape[1])], axis=1)
    return out.reshape((-1,) + run.values.shape[1:])


def loop_work(p: np.ndarray, A: np.ndarray) -> float:
    """Closed-loop integral of p dA over one beat [J/m] (trapezoidal, wrapping around)."""
    dA = np.roll(A, -1) - A
    return float(np.sum(0.5 * (p + np.roll(p, -1)) * dA))


def waveform_stats(values: np.ndarray) -> dict[str, float]:
    """Max/min/mean/PP of p [mmHg], max/min/mean q [ml/s], wall work [mJ/m] (nt, 3)."""
    p, q = values[:, 0] / MMHG, values[:, 1] / ML
    return {'p_max': p.max(), 'p_min': p.min(), 'p_mean': p.mean(), 'pp': p.max() - p.min(),
            'q_max': q.max(),
            'q_min': q.min(), 'q_mean': q.mean(),
            'work': loop_work(values[:, 0], values[:, 2]) / MJ}


def differences(values: np.ndarray, base: np.ndarray, mask: np.ndarray) -> dict[str, float]:
    """Differences of one probe's ``values`` to ``base`` (both (nt, 3), SI) over ``mask``.

    dmax, dmean, rms of p [mmHg] and q [ml/s] in the window, the pulse-pressure difference
    dpp [mmHg] (max - min in the window), and the window's RMS relative to the baseline's
    whole-beat mean pressure (p_rel) and peak |flow| (q_rel).
    """
    out = {}
    for key, col, unit in (('p', 0, MMHG), ('q', 1, ML)):
        x, xb = values[mask, col] / unit, base[mask, col] / unit
        out[f'd{key}_max'] = float(x.max() - xb.max())
        out[f'd{key}_mean'] = float(x.mean() - xb.mean())
        out[f'{key}_rms'] = float(np.sqrt(np.mean((x - xb) ** 2)))
        if key == 'p':
            out['dpp'] = float((x.max() - x.min()) - (xb.max() - xb.min()))
    out['p_rel'] = out['p_rms'] * MMHG / abs(np.mean(base[:, 0]))
    out['q_rel'] = out['q_rms'] * ML / max(np.max(np.abs(base[:, 1])), 1e-30)
    return out


def compare(result: StudyResult) -> StudyResult:
    """Fill ``result.stats`` and ``result.diffs`` (probe -> variant -> window -> metric)."""
    base = result.runs[result.plan.baseline]
    for k, probe in enumerate(result.probes):
        result.stats[probe.name], result.diffs[probe.name] = {}, {}
        for name, run in result.runs.items():
            if run.error:
                continue
            vals = at_baseline_phase(run, base)[:, k]
            result.stats[probe.name][name] = waveform_stats(vals)
            result.diffs[probe.name][name] = {
                w.label: differences(vals, base.values[:, k], w.mask(base.t, base.period))
                for w in result.plan.windows}
    return result


def _cycle_text(run: VariantRun) -> str:
    if run.error:
        return f'DIVERGED: {run.error}'
    state = 'periodic' if run.converged else 'fixed number of beats / NOT periodic'
    return (f'{run.cycles} beats, {state} (last beat-to-beat change p {run.periodicity[0]:.1e},'
            f' q {run.periodicity[1]:.1e})')


def _stats_table(result: StudyResult, probe: str) -> list[str]:
    work = result.plan.wall_work
    head = (f"  {'variant':<18}{'Pmax':>8}{'Pmin':>8}{'Pmean':>8}{'PP':>8}{'Qmax':>8}{'Qmin':>8}"
            f"{'Qmean':>8}" + (f"{'W_wall':>9}" if work else ''))
    unit = (f"  {'':<18}{'mmHg':>8}{'mmHg':>8}{'mmHg':>8}{'mmHg':>8}{'ml/s':>8}{'ml/s':>8}"
            f"{'ml/s':>8}"
            + (f"{'mJ/m':>9}" if work else ''))
    lines = [head, unit]
    for name, s in result.stats[probe].items():
        mark = '*' if name == result.plan.baseline else ''
        row = (f'  {name + mark:<18}{s["p_max"]:8.2f}{s["p_min"]:8.2f}{s["p_mean"]:8.2f}'
               f'{s["pp"]:8.2f}'
               f'{s["q_max"]:8.3f}{s["q_min"]:8.3f}{s["q_mean"]:8.3f}')
        lines.append(row + (f'{s["work"]:9.4f}' if work else ''))
    return lines


def _diff_table(result: StudyResult, probe: str, window: Window) -> list[str]:
    lines = [f'  differences to {result.plan.baseline} over {window.label} '
             f'(phase {window.start:.2f}-{window.end:.2f} of the beat):',
             f"  {'variant':<18}{'dPmax':>8}{'dPmean':>8}{'dPP':>8}{'rmsP':>8}{'dQmax':>8}"
             f"{'dQmean':>8}{'rmsQ':>8}{'rmsP/P':>8}{'rmsQ/Q':>8}",
             f"  {'':<18}{'mmHg':>8}{'mmHg':>8}{'mmHg':>8}{'mmHg':>8}{'ml/s':>8}{'ml/s':>8}"
             f"{'ml/s':>8}{'%':>8}{'%':>8}"]
    for name, d in result.diffs[probe].items():
        if name == result.plan.baseline:
            continue
        x = d[window.label]
        lines.append(f'  {name:<18}{x["dp_max"]:+8.3f}{x["dp_mean"]:+8.3f}{x["dpp"]:+8.3f}'
                     f'{x["p_rms"]:8.3f}'
                     f'{x["dq_max"]:+8.3f}{x["dq_mean"]:+8.3f}{x["q_rms"]:8.3f}'
                     f'{100 * x["p_rel"]:8.2f}{100 * x["q_rel"]:8.2f}')
    return lines


def format_report(result: StudyResult) -> str:
    """The study report: variants, notes, then per probe the stats and difference tables."""
    plan, case = result.plan, result.plan.variants[0].case
    lines = [f'{plan.title}: case {case.name!r}, dt = {case.solver.dt * 1e3:g} ms, '
             f'{sum(v.elements for v in case.vessels)} elements; baseline (*) '
             f'{plan.baseline!r}', 'variants:']
    for v in plan.variants:
        lines.append(f'  {v.name}: {v.description}; {_cycle_text(result.runs[v.name])}')
    lines += [f'note: {n}' for n in plan.notes]
    if plan.windows != (FULL_BEAT,) or len(plan.windows) > 1:
        lines += [f'window {w.label!r}: phase t/T in [{w.start:.2f}, {w.end:.2f}) of the beat'
                  for w in plan.windows]
    lines += list(result.extra_lines)
    for probe in result.probes:
        lines += ['', f'probe {probe.name} ({probe.vessel} at {probe.at:.2f} of its length)']
        lines += _stats_table(result, probe.name)
        for w in plan.windows:
            lines += _diff_table(result, probe.name, w)
    if result.files:
        lines += [''] + [f'wrote {f}' for f in result.files]
    return '\n'.join(lines)


def ok_runs(result: StudyResult) -> list[VariantRun]:
    """Runs that did not diverge, in plan order."""
    return [result.runs[v.name] for v in result.plan.variants if not result.runs[v.name].error]


def write_waveforms_csv(result: StudyResult, path: Path) -> None:
    """Last beats of all variants: t, then VARIANT/PROBE/p, /q, /A (SI), baseline phases."""
    base = result.runs[result.plan.baseline]
    cols, data = ['t'], [base.t]
    for run in ok_runs(result):
        vals = at_baseline_phase(run, base)
        for k, probe in enumerate(result.probes):
            for j, key in enumerate(('p', 'q', 'A')):
                cols.append(f'{run.name}/{probe.name}/{key}')
                data.append(vals[:, k, j])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + '.part')
    np.savetxt(tmp, np.column_stack(data), delimiter=',', header=','.join(cols), comments='',
               fmt='%.10g')
    os.replace(tmp, path)


def read_waveforms_csv(path: Path) -> dict[str, np.ndarray]:
    """Columns of a CSV written by :func:`write_waveforms_csv`, by header name."""
    with open(path) as f:
        header = f.readline().strip().split(',')
    data = np.loadtxt(path, delimiter=',', skiprows=1, ndmin=2)
    return {name: data[:, j] for j, name in enumerate(header)}


def plot_waveforms(result: StudyResult, path: Path) -> None:
    """PNG: pressure [mmHg] (top) and flow [ml/s] (bottom) vs time, a column per probe."""
    from hemo_ros.plotting import plt, save_figure
    n = len(result.probes)
    fig, axes = plt.subplots(2, n, sharex=True, figsize=(4.5 * n + 1.0, 6.0), squeeze=False)
    for run in ok_runs(result):
        style = dict(color='k', lw=2.0, ls='--') if run.name == result.plan.baseline else {}
        for k in range(n):
            axes[0, k].plot(run.t, run.values[:, k, 0] / MMHG, label=run.name, **style)
            axes[1, k].plot(run.t, run.values[:, k, 1] / ML, label=run.name, **style)
    period = result.runs[result.plan.baseline].period
    for k, probe in enumerate(result.probes):
        axes[0, k].set_title(f'{probe.name} ({probe.vessel} @ {probe.at:.2f})')
        axes[1, k].set_xlabel('time in beat [s]')
        for w in result.plan.windows:
            if w != FULL_BEAT:
                for ax in axes[:, k]:
                    ax.axvspan(w.start * period, w.end * period, color='0.9', zorder=0)
    axes[0, 0].set_ylabel('pressure [mmHg]')
    axes[1, 0].set_ylabel('flow [ml/s]')
    axes[0, 0].legend(fontsize='small')
    fig.suptitle(f'{result.plan.title}: {result.plan.variants[0].case.name}')
    save_figure(fig, path)


def run_plan(plan: StudyPlan, out_prefix: Optional[str], cycles: Optional[int] = None
             ) -> tuple[str, StudyResult]:
    """Execute, compare, write ``<prefix>.csv`` and ``<prefix>.png``; return (report, result)."""
    result = compare(execute(plan, cycles))
    prefix = out_prefix or f'{plan.variants[0].case.name}_{plan.study}'
    csv_path, png_path = Path(prefix + '.csv'), Path(prefix + '.png')
    write_waveforms_csv(result, csv_path)
    plot_waveforms(result, png_path)
    result.files = (str(csv_path), str(png_path))
    if plan.extras is not None:
        lines, files = plan.extras(result, prefix)
        result.extra_lines, result.files = tuple(lines), result.files + tuple(files)
    return format_report(result), result

