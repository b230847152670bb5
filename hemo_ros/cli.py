"""`hemo-sim`: the offline simulator and case tools (no ROS needed).

Sub-commands: run, plot, compare, profiles-plot, import-openbf, import-svoned, export, recover.
"""
from __future__ import annotations

import argparse
import dataclasses
import gc
import math
from pathlib import Path
import sys
from typing import TYPE_CHECKING, Any, Optional, Sequence

from hemo_ros.case import (
    MAX_ELEMENTS,
    MAX_RADIAL_ELEMENTS,
    Case,
    Probe,
    load_case,
    name_problem,
    time_step_problem,
)
from hemo_ros.cli_bedside import bedside_recorder, write_bedside
from hemo_ros.cli_checks import (
    IMPLAUSIBLE,
    check_output_dir,
    check_outputs,
    check_run_outputs,
    int_in,
    positive_seconds,
    report_implausible,
)
from hemo_ros.cli_scenario import add_scenario_arguments
from hemo_ros.io.cycles import read_cycle_csv, write_cycle_csv
from hemo_ros.units import MMHG

if TYPE_CHECKING:
    import numpy as np

    from hemo_ros.patient.runner import PeriodicResult

#: Exit status of ``hemo-sim run`` when the beat cap came before periodicity (result written).
NOT_PERIODIC = 3
MAX_CYCLES = 100_000          # --cycles


def parse_probe(text: str) -> Probe | str:
    """Parse NAME=VESSEL@FRACTION into a Probe; a bare NAME is a chamber or compartment."""
    if '=' not in text and '@' not in text and text.strip():
        return text.strip()
    try:
        name, rest = text.split('=', 1)
        vessel, at = rest.rsplit('@', 1)
        return Probe(name.strip(), vessel.strip(), float(at))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"probe '{text}' must look like NAME=VESSEL@FRACTION, e.g. mid=cca@0.5, or name a "
            'chamber or compartment, e.g. LV') from None


def with_block_probes(case: Case, blocks: Sequence[str]) -> Case:
    """Case whose circulation also records ``blocks`` (default: all, if it has no vessels)."""
    circ = case.circulation
    if circ is None:
        if blocks:
            raise ValueError(f'--probe {blocks[0]}: the case has no circulation; give '
                             'NAME=VESSEL@FRACTION')
        return case
    known = [c.name for c in circ.chambers + circ.compartments]
    for name in blocks:
        if name not in known:
            raise ValueError(f'--probe {name}: no chamber or compartment {name!r} (have {known})')
    probes = tuple(dict.fromkeys(circ.probes + tuple(blocks)))
    if not probes and not case.vessels:
        probes = tuple(known)
    return dataclasses.replace(case, circulation=dataclasses.replace(circ, probes=probes))


def with_overrides(case: Case, dt: Optional[float], probes: Sequence[Probe | str]) -> Case:
    """Case with a new time step and extra probes (default: every vessel's midpoint).

    A probe given as a bare name is a 0D block of the circulation (:func:`with_block_probes`).
    """
    case = with_block_probes(case, [p for p in probes if isinstance(p, str)])
    probes = [p for p in probes if not isinstance(p, str)]
    names = {v.name for v in case.vessels}
    taken = {p.name for p in case.probes}
    for p in probes:
        problem = name_problem(p.name)
        if problem:
            raise ValueError(f'--probe {p.name!r}: the name {problem}. Fix: give a name such '
                             'as aorta_mid')
        if p.name in taken:
            raise ValueError(f"--probe {p.name}: the case (or an earlier --probe) already has "
                             f'a probe {p.name!r}. Fix: give the new probe another name')
        taken.add(p.name)
        if p.vessel not in names:
            raise ValueError(f"--probe {p.name}: no vessel '{p.vessel}' (have {sorted(names)})")
        if not 0.0 <= p.at <= 1.0:
            raise ValueError(f'--probe {p.name}: fraction {p.at} must be within 0..1')
    all_probes = tuple(case.probes) + tuple(probes)
    if not all_probes:
        all_probes = tuple(Probe(f'{v.name}_mid', v.name, 0.5) for v in case.vessels)
    if dt is not None:
        problem = time_step_problem(dt, [i.period for i in case.inlets])
        if problem:
            raise ValueError(f'--dt: {problem}. Fix: give a time step in seconds between '
                             '1e-6 and a tenth of the beat, e.g. --dt 1e-3')
    solver = case.solver if dt is None else dataclasses.replace(case.solver, dt=dt)
    return dataclasses.replace(case, probes=all_probes, solver=solver)


def _progress(k: int, n: int, err: tuple[float, float]) -> None:
    print(f'cycle {k} of at most {n}: periodicity change p {err[0]:.2e}, q {err[1]:.2e}',
          file=sys.stderr)


def cmd_run(args: argparse.Namespace) -> int:
    """Run a case to a periodic state (or a fixed number of beats) and write the last beat.

    Exit status: 0 done, 2 diverged (the last whole beat written), 3 the beat cap came before
    periodicity, 4 (``IMPLAUSIBLE``) written but outside the plausibility bands.
    """
    if args.scenario or args.duration is not None:
        from hemo_ros.cli_scenario import cmd_run_scenario
        return cmd_run_scenario(args, with_overrides)
    if args.model == 'axisymmetric':
        if getattr(args, 'wfdb', None):
            raise ValueError('--wfdb needs the network model: drop --model axisymmetric')
        if args.vitals:
            raise ValueError('--vitals needs the network model: drop --model axisymmetric '
                             '(a case with an axisymmetric vessel gives vitals with --model 1d)')
        return cmd_run_axisymmetric(args)
    from hemo_ros.numerics.newton import SolverDivergence
    from hemo_ros.patient.model import build_model
    from hemo_ros.patient.plausibility import record_problems
    from hemo_ros.patient.runner import Observers, run_periodic
    from hemo_ros.patient.vitals import BeatMonitor
    case = with_overrides(load_case(args.case), args.dt, args.probe)
    out = Path(args.out or f'{case.name}.csv')
    check_run_outputs(args, out)
    sim = build_model(case)
    fixed = args.cycles is not None
    monitor = BeatMonitor(sim, case) if args.vitals else None
    bedside = bedside_recorder(args, sim, case.name)
    try:
        result = run_periodic(sim, cycles=args.cycles, tol=0.0 if fixed else None,
                              min_cycles=args.cycles, progress=_progress,
                              wall_stress=args.wall_stress,
                              observer=Observers(monitor, bedside))
    except SolverDivergence as exc:
        return write_partial(args, exc, out, monitor, bedside, case.name)
    write_cycle_csv(out, result)
    print(f'{result.cycles} beats: mean Newton iterations {result.newton_iterations:.2f}; '
          f'dt {sim.dt:.6g} s ({round(sim.period / sim.dt)} steps per beat)', file=sys.stderr)
    print(run_summary(result, fixed, out), file=sys.stderr)
    beats = monitor.pop() if monitor is not None else []
    if monitor is not None:
        from hemo_ros.io.vitals import write_vitals_csv
        print(write_vitals_csv(args.vitals, monitor.probes, beats), file=sys.stderr)
    write_bedside(args, bedside, case.name)
    if report_implausible(record_problems(result.last.values, result.probe_names), beats):
        return IMPLAUSIBLE
    return 0 if (result.converged or fixed) else NOT_PERIODIC


def write_partial(args: argparse.Namespace, exc: Exception, out: Path, monitor: Any,
                  bedside: Any, name: str) -> int:
    """A diverged periodic run: write the last whole beat and what the monitors hold; 2."""
    partial = getattr(exc, 'partial', None)
    if partial is None:
        print(f'hemo-sim: step diverged in the first beat, nothing written: {exc}',
              file=sys.stderr)
        return 2
    write_cycle_csv(out, partial)
    print(f'hemo-sim: step diverged: {exc}; PARTIAL result: wrote beat {partial.cycles}, the '
          f'last whole one, to {out}', file=sys.stderr)
    if monitor is not None:
        from hemo_ros.io.vitals import write_vitals_csv
        print(write_vitals_csv(args.vitals, monitor.probes, monitor.pop()), file=sys.stderr)
    write_bedside(args, bedside, name)
    return 2


def run_summary(result: 'PeriodicResult', fixed: bool, out: Path) -> str:
    """What ``hemo-sim run`` did, in words: periodic, the beats asked for, or the beat cap."""
    p_err, q_err = result.errors[-1]
    change = f'last beat-to-beat change p {p_err:.2e}, q {q_err:.2e} (relative)'
    if fixed:
        return (f'ran the {result.cycles} beats asked for (--cycles); {change}; '
                f'wrote the last beat to {out}')
    if result.converged:
        return (f'periodic after {result.cycles} beats ({result.criterion}); {change}; '
                f'wrote the last beat to {out}')
    return (f"NOT periodic: stopped at the case's cap of {result.cycles} beats "
            f'(solver.cycles) before reaching {result.criterion}; still changing: '
            f'{result.worst}; {change}. Wrote the last beat to {out} anyway; for a periodic '
            "result raise solver.cycles (or give --cycles N) or relax the case's tolerance")


def cmd_plot(args: argparse.Namespace) -> int:
    """Plot pressure [mmHg] and flow [ml/s] of every probe in a run CSV."""
    from hemo_ros.plotting import plt, save_figure
    png = Path(args.out or Path(args.csv).with_suffix('.png'))
    check_outputs([('-o', png)], [Path(args.csv)])
    cols, data = read_cycle_csv(Path(args.csv))
    if args.pv_loop:
        return plot_pv_loop(cols, data, args.out or Path(args.csv).with_suffix('.pv.png'))
    names = [c[:-2] for c in cols if c.endswith('/p')]
    fig, (ax_p, ax_q) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for n in names:
        ax_p.plot(data[:, 0], data[:, cols.index(f'{n}/p')] / MMHG, label=n)
        if f'{n}/q' in cols:
            ax_q.plot(data[:, 0], data[:, cols.index(f'{n}/q')] * 1e6, label=n)
    ax_p.set_ylabel('pressure [mmHg]')
    ax_q.set_ylabel('flow [ml/s]')
    ax_q.set_xlabel('time in cycle [s]')
    ax_p.legend(fontsize='small')
    out = save_figure(fig, png, dpi=120)
    print(f'wrote {out}', file=sys.stderr)
    return 0


def plot_pv_loop(cols: list[str], data: 'np.ndarray', out: Path | str,
                 chamber: str = 'LV') -> int:
    """Draw ``chamber``'s pressure-volume loop [mmHg, ml] from run-CSV columns; write ``out``."""
    from hemo_ros.plotting import plt, save_figure
    if f'{chamber}/V' not in cols:
        raise ValueError(f'--pv-loop: the CSV has no {chamber}/V column; run the case with '
                         f'--probe {chamber} (a case with a heart)')
    p = data[:, cols.index(f'{chamber}/p')] / MMHG
    V = data[:, cols.index(f'{chamber}/V')] * 1e6
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(list(V) + [V[0]], list(p) + [p[0]], color='C3')
    ax.set_xlabel(f'{chamber} volume [ml]')
    ax.set_ylabel(f'{chamber} pressure [mmHg]')
    ax.set_title(f'{chamber} pressure-volume loop: stroke volume {V.max() - V.min():.0f} ml, '
                 f'EF {100 * (V.max() - V.min()) / V.max():.0f} %', fontsize='small')
    written = save_figure(fig, out, dpi=120)
    print(f'wrote {written}', file=sys.stderr)
    return 0


def cmd_import(args: argparse.Namespace) -> int:
    """Convert an openBF, svOneDSolver or svZeroDSolver case into a hemo_ros case file."""
    from hemo_ros.case import dump_case
    if args.command == 'import-svzerod':
        from hemo_ros.importers.svzerod import import_svzerod
        case = import_svzerod(args.source)
        dump_case(case, args.output)
        print(f'wrote {args.output} ({len(case.circulation.chambers)} chambers, '
              f'{len(case.circulation.compartments)} compartments)', file=sys.stderr)
        return 0
    if args.command == 'import-openbf':
        from hemo_ros.importers.openbf import import_openbf
        case = import_openbf(args.source, args.inlet)
    elif args.scenario:
        from hemo_ros.cli_scenario import import_svoned_with_scenario
        case = import_svoned_with_scenario(args.source, args.scenario)
    else:
        from hemo_ros.importers.svoned import import_svoned
        case = import_svoned(args.source)
    dump_case(case, args.output)
    print(f'wrote {args.output} ({len(case.vessels)} vessels)', file=sys.stderr)
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Run one case in variants (velocity profiles, wall models or blood models) and compare."""
    case = load_case(args.case)
    if args.study == 'profiles-axisym':
        return _compare_profiles_axisym(case, args)
    from hemo_ros.studies import run_study
    report = run_study(args.study, case, probe=args.probe_name, out_prefix=args.out,
                       dt=args.dt)
    print(report)
    return 0


def _compare_profiles_axisym(case: Case, args: argparse.Namespace) -> int:
    """1D with each assumed profile vs the axisymmetric model of a single vessel."""
    from hemo_ros.studies.profiles_axisym import (
        compare_profiles_with_axisym,
        plot_profile_comparison,
    )
    probe = args.probe_name or (case.probes[0].name if case.probes else None)
    if probe is None:
        raise ValueError('compare profiles-axisym: the case has no probe; give --probe-name '
                         'or add probes to the case')
    comparison = compare_profiles_with_axisym(case, probe, dt_axisym=args.dt)
    print(comparison.table())
    out = Path(args.out or f'{case.name}_profiles_axisym').with_suffix('.png')
    plot_profile_comparison(comparison, out)
    print(f'wrote {out}', file=sys.stderr)
    return 0


def cmd_run_axisymmetric(args: argparse.Namespace) -> int:
    """`hemo-sim run --model axisymmetric`: run, write the CSV and the profiles (.npz).

    Uses ``args.case``, ``args.dt``, ``args.cycles``, ``args.probe``, ``args.out`` (as
    ``hemo-sim run``) and ``args.vessel``, ``args.n_r``, ``args.n_z`` when present. The
    profiles go next to the CSV as ``<out>.profiles.npz`` for ``hemo-sim profiles-plot``.
    Exit status: 0 done, 2 a step did not converge, 3 the beat cap came before periodicity
    (the last beat is written all the same).
    """
    from hemo_ros.axisym.case import DEFAULT_N_R, run_case_axisymmetric
    from hemo_ros.io.cycles import save_cycle, write_axisym_csv
    from hemo_ros.patient.memory import check_case_memory
    case = with_overrides(load_case(args.case), args.dt, args.probe)
    out = Path(args.out or f'{case.name}.csv')
    npz = out.with_name(out.name + '.profiles.npz')
    check_run_outputs(args, out, ('--out (profiles)', npz))
    fixed = args.cycles is not None
    n_r, vessel = getattr(args, 'n_r', None) or DEFAULT_N_R, getattr(args, 'vessel', None)
    check_case_memory(case, n_r=n_r, n_z=getattr(args, 'n_z', None), vessel=vessel)
    try:
        cycle = run_case_axisymmetric(
            case, vessel, n_r=n_r, n_z=getattr(args, 'n_z', None), cycles=args.cycles,
            progress=lambda k, n, e: print(f'cycle {k} of at most {n}: periodicity change p '
                                           f'{e[0]:.2e}, q {e[1]:.2e}', file=sys.stderr))
    except RuntimeError as exc:
        print(f'hemo-sim: axisymmetric step diverged, nothing written: {exc}', file=sys.stderr)
        return 2
    state = ('the beats asked for (--cycles)' if fixed else 'periodic' if cycle.converged
             else "NOT periodic: stopped at the case's cap (solver.cycles); the last beat is "
                  'written anyway')
    print(f'{cycle.cycles} cycles, {state}; mean Newton iterations '
          f'{cycle.newton_iterations:.2f}', file=sys.stderr)
    write_axisym_csv(out, cycle)
    save_cycle(npz, cycle)
    print(f'wrote {out} and {npz}', file=sys.stderr)
    return 0 if (cycle.converged or fixed) else NOT_PERIODIC


def cmd_profiles_plot(args: argparse.Namespace) -> int:
    """`hemo-sim profiles-plot SOURCE`: u(r) over a beat as PNG.

    ``args.source`` is a ``.profiles.npz`` written by ``run --model axisymmetric`` (plotted
    directly) or a case file (run first with ``args.cycles``/``args.dt``/``args.n_r``);
    ``args.out`` the PNG (default next to the source), ``args.phases`` the instants (8).
    """
    from hemo_ros.axisym.case import DEFAULT_N_R, run_case_axisymmetric
    from hemo_ros.io.cycles import load_cycle
    from hemo_ros.plotting import plot_profiles
    src = Path(args.source)
    if src.suffix == '.npz':
        cycle = load_cycle(src)
    else:
        cycle = run_case_axisymmetric(load_case(src), getattr(args, 'vessel', None),
                                      n_r=getattr(args, 'n_r', None) or DEFAULT_N_R,
                                      dt=getattr(args, 'dt', None),
                                      cycles=getattr(args, 'cycles', None))
    out = Path(getattr(args, 'out', None) or src.with_name(src.name.split('.')[0] +
                                                          '_profiles.png'))
    plot_profiles(cycle, out, phases=getattr(args, 'phases', None) or 8)
    print(f'wrote {out}', file=sys.stderr)
    return 0


def _export_window(args: argparse.Namespace) -> Optional[tuple[float, float]]:
    """(start, end) [s] of ``--start``/``--end``, None for the whole log; ValueError if bad."""
    if args.start is None and args.end is None:
        return None
    start = 0.0 if args.start is None else args.start
    end = math.inf if args.end is None else args.end
    if not (math.isfinite(start) and start >= 0.0 and end > start):
        raise ValueError(f'--start {start:g} / --end {end:g}: need 0 <= start < end (seconds '
                         'after the network description, as in the tables)')
    return start, end


def cmd_export(args: argparse.Namespace) -> int:
    """Export an MCAP log (closed or not) to CSV files and PNG plots."""
    from hemo_ros.io.export import export_mcap
    from hemo_ros.io.mcap_recover import read_mcap
    out_dir = Path(args.out_dir or Path(args.mcap).with_suffix(''))
    check_output_dir('--out-dir', out_dir)
    window = _export_window(args)
    if window is not None and args.format == 'wfdb':
        raise ValueError('--start/--end: only with --format csv (a WFDB record is the whole log)')
    found = read_mcap(args.mcap)
    print(f'hemo-sim export: {len(found.messages)} messages read from {args.mcap}',
          file=sys.stderr)
    if not found.complete:
        print(f'hemo-sim export: {found.report()}', file=sys.stderr)
    if args.format == 'wfdb':
        from hemo_ros.bedside.log_record import export_wfdb
        hea = export_wfdb(found, out_dir, Path(args.mcap).stem, args.probe)
        print(f'wrote WFDB record {hea}', file=sys.stderr)
        return 0
    if args.probe:
        raise ValueError('--probe: only with --format wfdb (the CSV export has every probe)')
    written = export_mcap(found, out_dir, window,
                          lambda text: print(f'hemo-sim export: {text}', file=sys.stderr))
    print(f'wrote {len(written)} files to {out_dir}', file=sys.stderr)
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    """Rewrite an unclosed or truncated MCAP as a complete, indexed file."""
    from hemo_ros.io.mcap_recover import read_mcap, write_indexed
    check_outputs([('-o', Path(args.out))], [Path(args.mcap)])
    found = read_mcap(args.mcap)
    print(f'hemo-sim recover: {found.report()}', file=sys.stderr)
    if not found.messages:
        print(f'hemo-sim recover: nothing to write: no complete message in {args.mcap}',
              file=sys.stderr)
        return 1
    out = write_indexed(found, args.out)
    print(f'wrote {out}: {len(found.messages)} messages, indexed, with a summary',
          file=sys.stderr)
    return 0


def cmd_cohort(args: argparse.Namespace) -> int:
    """Run a virtual cohort on Dask; exit status 0 when every subject has a row."""
    from hemo_ros.cohort.design import load_design
    from hemo_ros.cohort.run import run_cohort
    check_output_dir('--out', Path(args.out))
    summary = run_cohort(load_design(args.design), args.out, args.workers, args.scheduler)
    print(f'{summary.total} subjects ({summary.computed} computed now, {summary.resumed} '
          f'before): {summary.statuses}; {summary.seconds:.1f} s; table in '
          f'{Path(args.out) / "subjects.csv"}', file=sys.stderr)
    return 0


def cmd_cohort_plot(args: argparse.Namespace) -> int:
    """Plot a cohort's index distributions and physiological relations."""
    from hemo_ros.cohort.plot import plot_cohort
    print(f'wrote {plot_cohort(args.dir, args.out)}', file=sys.stderr)
    return 0


def add_cohort_commands(sub: argparse._SubParsersAction) -> None:
    """`cohort` and `cohort-plot` sub-commands."""
    co = sub.add_parser('cohort', help='run a virtual cohort (parameter sweep) on Dask')
    co.add_argument('design', metavar='DESIGN.yaml',
                    help='cohort design (YAML), e.g. config/cohorts/demo.yaml')
    co.add_argument('--out', required=True, metavar='DIR',
                    help='directory for subjects.csv and waveforms/ (run again to resume)')
    co.add_argument('--workers', type=int, metavar='N',
                    help='local cluster: worker processes (default: one per core)')
    co.add_argument('--scheduler', metavar='ADDRESS',
                    help='address of a running Dask scheduler, tcp://HOST:PORT')
    co.set_defaults(func=cmd_cohort)
    cp = sub.add_parser('cohort-plot', help='plot the indices of a cohort directory')
    cp.add_argument('dir', metavar='DIR', help='directory written by hemo-sim cohort')
    cp.add_argument('-o', '--out', help='PNG file (default: DIR/cohort.png)')
    cp.set_defaults(func=cmd_cohort_plot)


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of `hemo-sim`."""
    ap = argparse.ArgumentParser(prog='hemo-sim', description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest='command', required=True)
    add_cohort_commands(sub)
    run = sub.add_parser('run', help='simulate a case and write its last cycle as CSV')
    run.add_argument('case', help='case file (YAML)')
    run.add_argument('--cycles', type=int_in(1, MAX_CYCLES),
                     help='run exactly N beats (default: until periodic)')
    run.add_argument('--dt', type=positive_seconds, help='time step [s]')
    run.add_argument('--probe', type=parse_probe, action='append', default=[],
                     help='extra probe NAME=VESSEL@FRACTION, or the name of a chamber (columns '
                          'NAME/p, NAME/V) or compartment (NAME/p, NAME/q) (repeatable)')
    run.add_argument('--out', help='CSV file (default: <case name>.csv)')
    run.add_argument('--vitals', metavar='FILE.csv',
                     help='also write per-beat vitals, one row per beat (SI): beat, t_start, '
                          't_end, heart_rate, stroke_volume, cardiac_output, then '
                          '<probe>/systolic, /diastolic, /mean')
    run.add_argument('--wfdb', metavar='DIR',
                     help='also write a WFDB record of the run from t = 0 into DIR: ECG lead '
                          'II (500 Hz, mV), ABP (radial arterial line, 125 Hz, mmHg), PLETH '
                          '(PPG, 125 Hz, NU), NAME/p and NAME/q of each --probe, and the R '
                          'peaks in DIR/<case>.atr')
    run.add_argument('--wall-stress', action='store_true',
                     help='add NAME/strain, NAME/sigma_tt, NAME/sigma_rr columns [-, Pa, Pa]')
    run.add_argument('--model', choices=('1d', 'axisymmetric'), default='1d',
                     help='1D network model, or the axisymmetric model of one vessel '
                          '(adds NAME/wss columns and <out>.profiles.npz)')
    run.add_argument('--vessel', help='axisymmetric: the vessel (default: the only one)')
    run.add_argument('--n-r', type=int_in(1, MAX_RADIAL_ELEMENTS),
                     help='axisymmetric: radial elements (default 8)')
    run.add_argument('--n-z', type=int_in(1, MAX_ELEMENTS),
                     help="axisymmetric: axial elements (default: the case's)")
    add_scenario_arguments(run)
    run.set_defaults(func=cmd_run)
    prof = sub.add_parser('profiles-plot', help='plot axisymmetric velocity profiles u(r) '
                          'over a beat (from a .profiles.npz or by running a case)')
    prof.add_argument('source', help='.profiles.npz from run --model axisymmetric, or a case')
    prof.add_argument('-o', '--out', help='PNG file')
    prof.add_argument('--phases', type=int_in(1, 360), default=8,
                      help='instants in the beat (8)')
    prof.add_argument('--dt', type=positive_seconds)
    prof.add_argument('--cycles', type=int_in(1, MAX_CYCLES))
    prof.add_argument('--n-r', type=int_in(1, MAX_RADIAL_ELEMENTS))
    prof.add_argument('--vessel')
    prof.set_defaults(func=cmd_profiles_plot)
    plot = sub.add_parser('plot', help='plot a run CSV (pressure in mmHg, flow in ml/s)')
    plot.add_argument('csv')
    plot.add_argument('-o', '--out', help='PNG file (default: next to the CSV)')
    plot.add_argument('--pv-loop', action='store_true',
                      help="draw the left ventricle's pressure-volume loop instead (needs the "
                           'LV/p, LV/V columns of run --probe LV)')
    plot.set_defaults(func=cmd_plot)
    for name in ('import-openbf', 'import-svoned', 'import-svzerod'):
        imp = sub.add_parser(name, help=f'convert a case ({name[7:]}) into a hemo_ros case')
        imp.add_argument('source')
        if name == 'import-openbf':
            imp.add_argument('--inlet', help='inlet file (default: the one the yaml names)')
        elif name == 'import-svoned':
            imp.add_argument('--scenario', help='write the STENOSIS minor losses as a '
                             'scenario file (stenosis actions at t = 0)')
        imp.add_argument('-o', '--output', required=True, help='case file to write')
        imp.set_defaults(func=cmd_import, inlet=None, scenario=None)
    comp = sub.add_parser('compare', help='compare velocity profiles, wall or blood models')
    comp.add_argument('study', choices=('profiles', 'walls', 'rheology', 'rheology-axisym',
                                        'profiles-axisym'))
    comp.add_argument('case')
    comp.add_argument('--probe-name', help='probe to compare (default: all)')
    comp.add_argument('--dt', type=positive_seconds, help='time step [s]')
    comp.add_argument('--out', default=None, help='output prefix for CSV and PNG '
                      '(default: <case>_<study>)')
    comp.set_defaults(func=cmd_compare)
    exp = sub.add_parser('export', help='export an MCAP log to CSV and PNG')
    exp.add_argument('mcap')
    exp.add_argument('--out-dir', default=None,
                     help='directory (default: the file name without .mcap)')
    exp.add_argument('--format', choices=('csv', 'wfdb'), default='csv',
                     help='csv: tables and plots of every topic (default); wfdb: one WFDB '
                          'record <log name>.hea of the bedside monitor (II, ABP, PLETH, R '
                          'peaks in .atr)')
    exp.add_argument('--probe', action='append', default=[], metavar='NAME',
                     help='wfdb: add the pressure of probe NAME as NAME/p [mmHg] (repeatable)')
    exp.add_argument('--start', type=float, default=None, metavar='S',
                     help='csv: export only from S seconds on (the tables\' time: since the '
                          'network description); default: the start')
    exp.add_argument('--end', type=float, default=None, metavar='S',
                     help='csv: export only up to S seconds; default: the end')
    exp.set_defaults(func=cmd_export)
    rec = sub.add_parser('recover', help='rewrite an unclosed or truncated MCAP as a complete, '
                         'indexed file')
    rec.add_argument('mcap')
    rec.add_argument('-o', '--out', required=True, help='MCAP file to write')
    rec.set_defaults(func=cmd_recover)
    return ap


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of `hemo-sim`; bad input ends with a message and exit status 1."""
    console = argv is None   # the console script; an in-process caller (a test) keeps its gc
    if console:
        # The ~100k objects of the imported modules live until exit: frozen, the full
        # collections of a run and the interpreter's at exit skip them (~0.15 s of a run).
        gc.freeze()
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as exc:     # bad input, or a file that cannot be used
        print(f'hemo-sim: {exc}', file=sys.stderr)
        return 1
    finally:
        if console:
            gc.freeze()   # and what the command left: the process ends next (~25 ms)


if __name__ == '__main__':
    sys.exit(main())
