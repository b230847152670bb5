"""`hemo-sim run CASE --scenario S.yaml --duration SECONDS`: the whole run from t = 0.

Kept apart from :mod:`hemo_ros.cli` so the run command only dispatches here.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Callable

from hemo_ros.case import Case, load_case
from hemo_ros.cli_bedside import bedside_recorder, write_bedside
from hemo_ros.cli_checks import (
    IMPLAUSIBLE,
    check_run_outputs,
    positive_seconds,
    report_implausible,
)
from hemo_ros.io.cycles import write_cycle_csv
from hemo_ros.io.vitals import write_vitals_csv
from hemo_ros.patient.model import Model
from hemo_ros.patient.runner import CycleRecord, PeriodicResult
from hemo_ros.patient.vitals import BeatMonitor


def add_scenario_arguments(run: argparse.ArgumentParser) -> None:
    """The ``--scenario`` and ``--duration`` options of ``hemo-sim run``."""
    run.add_argument('--scenario', help='scenario file (YAML): timed actions, variability, '
                     'baroreflex; --out then holds the whole run from t = 0')
    run.add_argument('--duration', type=positive_seconds,
                     help='simulated time [s] of a scenario run (required with --scenario)')


def cmd_run_scenario(args: argparse.Namespace, with_overrides: Callable[..., Case]) -> int:
    """Run ``args.case`` for ``args.duration`` s playing ``args.scenario``; CSV of every step.

    Exit status: 0 done, 1 bad input (raised as ValueError), 2 a step diverged: what was
    computed up to the start of that beat is written all the same, marked partial;
    4 (``IMPLAUSIBLE``) written, but outside the plausibility bands.
    """
    from hemo_ros.patient.memory import check_memory, samples_bytes
    from hemo_ros.patient.model import build_model
    from hemo_ros.patient.plausibility import record_problems
    from hemo_ros.patient.scenario import Scenario, load_scenario
    from hemo_ros.patient.scenario_player import run_scenario
    if args.duration is None:
        raise ValueError('--duration: give the simulated time [s] of the scenario run, e.g. '
                         '--duration 60')
    if args.model != '1d' or args.cycles is not None:
        raise ValueError('--scenario/--duration: not with --model axisymmetric or --cycles')
    case = with_overrides(load_case(args.case), args.dt, args.probe)
    out = Path(args.out or f'{case.name}_scenario.csv')
    check_run_outputs(args, out)
    columns = 3 * len(case.probes) + 2 * len(case.circulation.probes if case.circulation else ())
    check_memory(samples_bytes(args.duration, case.solver.dt, columns),
                 f'--duration {args.duration:g}: every step of {len(case.probes)} probes',
                 'a shorter --duration, or a larger --dt')
    scenario = load_scenario(args.scenario, case) if args.scenario else Scenario()
    late = [a for a in scenario.actions if a.at > args.duration]
    if late:
        print(f'hemo-sim: note: {len(late)} action(s) after --duration {args.duration:g} s '
              f'(the first at {late[0].at:g} s) will not run', file=sys.stderr)
    sim = build_model(case)
    monitor = BeatMonitor(sim, case) if args.vitals else None
    v = scenario.variability
    bedside = bedside_recorder(args, sim, case.name, v.respiration_rate if v else None)
    t0 = sim.t

    def sample(model: Model) -> None:
        if model.t > t0:                             # the monitors took the first sample
            for m in (monitor, bedside):
                if m is not None:
                    m.after_step()
    run = run_scenario(sim, scenario, args.duration, on_sample=sample,
                       log=lambda text: print(f'scenario: {text}', file=sys.stderr),
                       keep_partial=True)
    t_end = float(run.t[-1])
    if run.diverged:
        print(f'hemo-sim: step diverged: {run.diverged}; PARTIAL result: writing the '
              f'{t_end:g} s up to the start of the beat that diverged', file=sys.stderr)
    else:
        print(f'{args.duration:g} s simulated, {run.beats} beats, '
              f'{run.player.applied_actions} actions; mean Newton iterations '
              f'{run.newton_iterations:.2f}', file=sys.stderr)
    record = CycleRecord(run.t, run.values, sim.period)
    write_cycle_csv(out, PeriodicResult(record, run.probe_names, run.beats, converged=True))
    print(f'wrote {out}' + (f' (partial: 0..{t_end:g} s)' if run.diverged else ''),
          file=sys.stderr)
    beats = monitor.pop() if monitor is not None else []
    if monitor is not None:
        beats = [b for b in beats if b.t_end <= t_end + 1e-9] if run.diverged else beats
        print(write_vitals_csv(args.vitals, monitor.probes, beats), file=sys.stderr)
    write_bedside(args, bedside, case.name)
    if run.diverged:
        return 2
    return IMPLAUSIBLE if report_implausible(record_problems(run.values, run.probe_names),
                                             beats) else 0


def import_svoned_with_scenario(deck: str, scenario: str) -> Case:
    """Import an svOneDSolver deck; its STENOSIS losses go to the scenario file ``scenario``."""
    import yaml

    from hemo_ros.importers.svoned import import_svoned_stenoses
    case, actions = import_svoned_stenoses(deck)
    path = Path(scenario)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f'# STENOSIS minor losses of {Path(deck).name} (hemo-sim import-svoned)\n'
                    + yaml.safe_dump({'actions': actions}, sort_keys=False))
    print(f'wrote {path} ({len(actions)} stenosis actions)', file=sys.stderr)
    return case
