"""Blood-rheology study on the axisymmetric model: pressure, flow and wall shear stress.

The variants are those of :mod:`.rheology` (Newtonian at the case viscosity as baseline,
Newtonian at the Cho & Kensey (1991) high-shear viscosity 3.45 mPa s, and the Carreau,
Carreau-Yasuda, power-law, Casson and Cross laws with the defaults of
:mod:`hemo_ros.laws.blood`), run with one vessel of the case in the axisymmetric
model (:class:`hemo_ros.axisym.coupled.CoupledSimulation`). There the viscosity follows the local
shear rate gamma_dot = |du/dr| of the computed profile at every quadrature point, inside the
Newton iteration; the 1D vessels of a network keep the 1D model's effective friction (the
viscosity at the assumed profile's wall shear rate). The axisymmetric vessel is the only
vessel of a single-vessel case, else the vessel of the network inlet (the bifurcation's
parent), or the one named.

Besides the pressure and flow tables of :mod:`.common` the report gives the wall shear
stress tau_w = -mu du/dr at r = R at every probe on the axisymmetric vessel (max, min, mean
over the beat; differences to the baseline over the whole beat and in diastole, RMS also
relative to the baseline's peak |tau_w|) and the mean Newton iterations per step. It writes
``<prefix>.csv`` / ``<prefix>.png`` (p, q, A as the other studies), ``<prefix>_wss.csv``
(t, then VARIANT/PROBE/wss [Pa] at the baseline's phases) and ``<prefix>_wss.png``.

Diastole is the window of :mod:`.rheology`: phase t/T in [0.6, 1.0) of the beat, t from the
start of the inlet waveform's cycle. For the Boileau et al. (2015) carotid inflow the systolic
pulse (peak at 0.18 T) has decayed to the diastolic plateau by 0.6 T; for their aortic
bifurcation inflow (peak at 0.21 T) the flow is small and slightly reversed after 0.6 T.

Start-up: the baseline starts from rest; every other variant starts from the baseline's
periodic state and is then run to its own periodic state (same tolerance, at least two
beats), since the periodic state does not depend on the initial condition. The first step
after the switch uses the baseline's spatial operator for its theta-method old level, a
one-step perturbation of the initial condition, and is taken in ten sub-steps. Besides
saving beats, this avoids a start from rest with the Casson law: from u = 0 under a
prescribed inflow (an impulsive start, a flat core with zero shear) the undamped Newton
iteration of the axisymmetric model stalls with the regularised Casson law (measured: the
update norm cycles at ~1e-2 on the carotid and in a straight tube), while from a developed
flow it converges in 2-3 iterations. In the bifurcation's flow reversal it still can stall.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any, Optional

import numpy as np

from hemo_ros.axisym import AxisymmetricDivergence
from hemo_ros.axisym.coupled import CoupledSimulation
from hemo_ros.case import Case
from hemo_ros.io.cycles import atomic_savetxt
from hemo_ros.numerics.newton import SolverDivergence
from hemo_ros.patient.model import build_model
from hemo_ros.patient.runner import CycleRecord, align_step_to_period, cycle_change
from hemo_ros.studies import rheology
from hemo_ros.studies.common import (
    StudyPlan,
    StudyResult,
    Variant,
    VariantRun,
    Window,
    at_baseline_phase,
    ok_runs,
)

#: Column of the wall shear stress [Pa] in ``VariantRun.values`` (after p, q, A); NaN at
#: probes on 1D vessels.
WSS = 3


def axisymmetric_vessel(case: Case, vessel: Optional[str] = None) -> str:
    """Name of the vessel to solve axisymmetrically (see the module docstring)."""
    names = [v.name for v in case.vessels]
    if vessel is not None:
        if vessel not in names:
            raise ValueError(f'`vessel` {vessel!r} is not in case {case.name!r}. Fix: use one '
                             f'of {names}.')
        return vessel
    if len(names) == 1:
        return names[0]
    return case.inlets[0].vessel


def axisymmetric_case(case: Case, vessel: Optional[str] = None) -> Case:
    """``case`` with vessel ``vessel`` (default :func:`axisymmetric_vessel`) axisymmetric."""
    name = axisymmetric_vessel(case, vessel)
    return replace(case, vessels=tuple(replace(v, model='axisymmetric' if v.name == name
                                               else '1d') for v in case.vessels))


class AxisymRunner:
    """Runs the variants of the study with the axisymmetric model (``StudyPlan.runner``).

    Called in plan order; keeps the baseline's periodic state to start the other variants
    from (module docstring) and the mean Newton iterations per step of every variant in
    ``newton_iterations`` (summed over the models and coupling iterations of a step).

    Parameters
    ----------
    baseline : str
        Name of the baseline variant.
    n_r, n_z : int, optional
        Radial / axial elements of the axisymmetric vessel (default: the case's).
    """

    def __init__(self, baseline: str, n_r: Optional[int] = None,
                 n_z: Optional[int] = None) -> None:
        self.baseline, self.n_r, self.n_z = baseline, n_r, n_z
        self.newton_iterations: dict[str, float] = {}
        self._warm: Optional[dict[str, Any]] = None

    def __call__(self, variant: Variant, cycles: Optional[int] = None) -> VariantRun:
        """Run ``variant`` to a periodic state (``cycles``: exactly that many beats)."""
        sim = build_model(variant.case, n_r=self.n_r, n_z=self.n_z)
        try:
            if variant.name != self.baseline and self._warm is not None:
                sim.restore_state(self._warm)
                _settle(sim)
            out = run_periodic_wss(sim, cycles)
        except (SolverDivergence, AxisymmetricDivergence) as exc:
            return VariantRun(variant.name, np.empty(0), np.empty((0, 0, 4)), sim.period, 0,
                              False, error=str(exc))
        if variant.name == self.baseline:
            self._warm = sim.save_state()
        run, self.newton_iterations[variant.name] = out
        return replace(run, name=variant.name)


def _settle(sim: CoupledSimulation, substeps: int = 10) -> None:
    """First step after a warm start in ``substeps`` steps of dt / substeps.

    The switch of viscosity law is a jolt to the Newton iteration (the old level still holds
    the baseline's viscous term); small steps absorb it (the Casson law diverged there at
    6 axial elements and dt = 2 ms otherwise).
    """
    dt = sim.dt
    sim.dt = dt / substeps
    for _ in range(substeps):
        sim.step()
    sim.dt = dt


def _wss_probes(sim: CoupledSimulation) -> list[Optional[tuple[Any, float]]]:
    """(axisymmetric vessel, z [m]) of every probe, None for probes on 1D vessels."""
    out = []
    for p in sim.case.probes:
        v = sim.axi.get(p.vessel)
        out.append(None if v is None else (v, p.at * v.mesh.length))
    return out


def _beat(sim: CoupledSimulation, probes: list) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """One whole beat: times from the beat start (nt,), values (nt, nprobes, 4), iterations."""
    start = sim.clocks[0].beat_start
    t, vals, its = [], [], []
    while True:
        pv = sim.probe_values()
        wss = [np.nan if pr is None else pr[0].at(pr[1], pr[0].wall_shear_stress())
               for pr in probes]
        t.append(max(sim.t - start, 0.0))
        vals.append([tuple(pv[n]) + (w,) for n, w in zip(sim.probe_names, wss)])
        info = sim.step()
        its.append(info.newton_iterations)
        if info.new_beat:
            return np.array(t), np.array(vals), its


def run_periodic_wss(sim: CoupledSimulation, cycles: Optional[int] = None
                     ) -> tuple[VariantRun, float]:
    """Run beat by beat until periodic (case tolerance) or ``cycles`` beats; record WSS too.

    The periodicity test is the 1D runner's :func:`~hemo_ros.patient.runner.cycle_change`
    on p and q. Returns the last beat as a :class:`VariantRun` (values p [Pa], q [m^3/s],
    A [m^2], wss [Pa]; unnamed) and the mean Newton iterations per step.
    """
    s = sim.case.solver
    align_step_to_period(sim)
    fixed = cycles is not None
    n_max, tol = (cycles, 0.0) if fixed else (s.cycles, s.periodic_tol)
    n_min = cycles if fixed else max(s.min_cycles, 2)
    probes, prev, its, err = _wss_probes(sim), None, [], (np.inf, np.inf)
    for k in range(1, n_max + 1):
        t, vals, beat_its = _beat(sim, probes)
        its += beat_its
        rec = CycleRecord(t, vals[..., :3], sim.period)
        err = cycle_change(rec, prev) if prev is not None else (np.inf, np.inf)
        prev = rec
        if k >= n_min and max(err) < tol:
            break
    converged = bool(max(err) < tol)
    return VariantRun('', t, vals, sim.period, k, converged, err), float(np.mean(its))


# ---------------------------------------------------------------------------- WSS outputs
def wss_differences(x: np.ndarray, xb: np.ndarray, mask: np.ndarray) -> dict[str, float]:
    """WSS ``x`` vs baseline ``xb`` [Pa] over ``mask``: dmax, dmean, rms [Pa], rel [-].

    ``rel`` is the window's RMS over the baseline's peak |wss| over the whole beat,
    ``mean_rel`` the change of the window mean relative to the baseline's window mean.
    """
    d = x[mask] - xb[mask]
    rms = float(np.sqrt(np.mean(d ** 2)))
    return {'dmax': float(x[mask].max() - xb[mask].max()), 'dmean': float(d.mean()),
            'rms': rms, 'rel': rms / max(float(np.max(np.abs(xb))), 1e-30),
            'mean_rel': float(d.mean()) / max(abs(float(xb[mask].mean())), 1e-30)}


def _wss_series(result: StudyResult) -> dict[str, dict[str, np.ndarray]]:
    """Series: probe -> variant -> WSS [Pa] at the baseline's phases (axisymmetric probes only)."""
    base = result.runs[result.plan.baseline]
    out: dict[str, dict[str, np.ndarray]] = {}
    for run in ok_runs(result):
        vals = at_baseline_phase(run, base)
        for k, probe in enumerate(result.probes):
            if np.all(np.isfinite(base.values[:, k, WSS])):
                out.setdefault(probe.name, {})[run.name] = vals[:, k, WSS]
    return out


def wss_tables(result: StudyResult, series: dict[str, dict[str, np.ndarray]]) -> list[str]:
    """Report lines: WSS stats per variant and differences per window, per probe."""
    plan, base = result.plan, result.runs[result.plan.baseline]
    its = getattr(plan.runner, 'newton_iterations', {})
    lines = ['', 'mean Newton iterations per step (all models and coupling iterations): '
             + ', '.join(f'{n} {v:.2f}' for n, v in its.items())]
    for probe, by_variant in series.items():
        xb = by_variant[plan.baseline]
        lines += ['', f'wall shear stress at probe {probe} (axisymmetric model, -mu du/dr at '
                  'r = R):', f"  {'variant':<18}{'max':>8}{'min':>8}{'mean':>8}",
                  f"  {'':<18}{'Pa':>8}{'Pa':>8}{'Pa':>8}"]
        for name, x in by_variant.items():
            mark = '*' if name == plan.baseline else ''
            lines.append(f'  {name + mark:<18}{x.max():8.3f}{x.min():8.3f}{x.mean():8.3f}')
        for w in plan.windows:
            mask = w.mask(base.t, base.period)
            lines += [f'  WSS differences to {plan.baseline} over {w.label}:',
                      f"  {'variant':<18}{'dmax':>8}{'dmean':>8}{'rms':>8}{'rms/max':>9}"
                      f"{'dmean/mean':>11}",
                      f"  {'':<18}{'Pa':>8}{'Pa':>8}{'Pa':>8}{'%':>9}{'%':>11}"]
            for name, x in by_variant.items():
                if name == plan.baseline:
                    continue
                d = wss_differences(x, xb, mask)
                lines.append(f'  {name:<18}{d["dmax"]:+8.3f}{d["dmean"]:+8.3f}{d["rms"]:8.3f}'
                             f'{100 * d["rel"]:9.2f}{100 * d["mean_rel"]:+11.2f}')
    return lines


def write_wss_csv(result: StudyResult, series: dict[str, dict[str, np.ndarray]],
                  path: Path) -> None:
    """t, then VARIANT/PROBE/wss [Pa] at the baseline's phases."""
    cols, data = ['t'], [result.runs[result.plan.baseline].t]
    for probe, by_variant in series.items():
        for name, x in by_variant.items():
            cols.append(f'{name}/{probe}/wss')
            data.append(x)
    atomic_savetxt(path, np.column_stack(data), cols)


def plot_wss(result: StudyResult, series: dict[str, dict[str, np.ndarray]],
             path: Path) -> None:
    """PNG: WSS [Pa] (top) and WSS minus the baseline's (bottom) vs time, a column per probe."""
    from hemo_ros.plotting import plt, save_figure
    plan, base = result.plan, result.runs[result.plan.baseline]
    n = max(len(series), 1)
    fig, axes = plt.subplots(2, n, sharex=True, figsize=(4.5 * n + 1.0, 6.0), squeeze=False)
    for k, (probe, by_variant) in enumerate(series.items()):
        xb = by_variant[plan.baseline]
        for name, x in by_variant.items():
            style = dict(color='k', lw=2.0, ls='--') if name == plan.baseline else {}
            axes[0, k].plot(base.t, x, label=name, **style)
            if name != plan.baseline:
                axes[1, k].plot(base.t, x - xb, label=name)
        axes[0, k].set_title(f'{probe}')
        axes[1, k].axhline(0.0, color='0.7', lw=0.6)
        axes[1, k].set_xlabel('time in beat [s]')
        for w in plan.windows:
            if (w.start, w.end) != (0.0, 1.0):
                for ax in axes[:, k]:
                    ax.axvspan(w.start * base.period, w.end * base.period, color='0.9',
                               zorder=0)
    axes[0, 0].set_ylabel('wall shear stress [Pa]')
    axes[1, 0].set_ylabel(f'difference to {plan.baseline} [Pa]')
    axes[0, 0].legend(fontsize='small')
    fig.suptitle(f'{plan.title}: {plan.variants[0].case.name}, wall shear stress')
    save_figure(fig, path)


def wss_outputs(result: StudyResult, prefix: str) -> tuple[list[str], tuple[str, ...]]:
    """``StudyPlan.extras``: WSS tables, ``<prefix>_wss.csv`` and ``<prefix>_wss.png``."""
    series = _wss_series(result)
    csv_path, png_path = Path(prefix + '_wss.csv'), Path(prefix + '_wss.png')
    write_wss_csv(result, series, csv_path)
    plot_wss(result, series, png_path)
    return wss_tables(result, series), (str(csv_path), str(png_path))


def plan(case: Case, vessel: Optional[str] = None, n_r: Optional[int] = None,
         n_z: Optional[int] = None, windows: Optional[tuple[Window, ...]] = None
         ) -> StudyPlan:
    """The axisymmetric rheology study of ``case`` (see the module docstring).

    Parameters
    ----------
    case : Case
    vessel : str, optional
        Vessel to solve axisymmetrically (default :func:`axisymmetric_vessel`).
    n_r, n_z : int, optional
        Its radial / axial elements (default: the case's).
    windows : tuple of Window, optional
        Phase windows of the differences (default: whole beat and diastole of :mod:`.rheology`).
    """
    name = axisymmetric_vessel(case, vessel)
    base = rheology.plan(axisymmetric_case(case, name))
    notes = base.notes + (
        f'vessel {name!r} axisymmetric (viscosity at the local |du/dr|); other vessels 1D '
        '(viscosity at the assumed profile\'s wall shear rate)',
        f'variants after {base.baseline!r} start from its periodic state',)
    return replace(base, study='rheology-axisym',
                   title='Blood-rheology study (axisymmetric model)', notes=notes,
                   windows=base.windows if windows is None else windows,
                   runner=AxisymRunner(base.baseline, n_r, n_z), extras=wss_outputs)
