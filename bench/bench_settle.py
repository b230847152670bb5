"""Cost of hemo_node's settled start: beats and wall time to the periodic state, per case.

For each case: the model built as the node builds it, run beat after beat at its own dt until
the cycle-to-cycle change is below ``solver.periodic_tol`` (what ``settle:=true`` does before
the node publishes, ``hemo_ros/ros/settling.py``), the first beat's systolic pressure at the
first probe against the settled beat's (the start-up transient the node no longer shows), and
what the per-beat vitals cost the solver thread: ``BeatMonitor.after_step`` per step against
the step itself.

Run: ``.venv/bin/python bench/bench_settle.py [--cases default common_carotid ...]
[--markdown docs/benchmarks.md]``.
"""
import argparse
from pathlib import Path
import sys
import time

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.patient.model import build_model  # noqa: E402
from hemo_ros.patient.runner import run_periodic  # noqa: E402
from hemo_ros.patient.vitals import BeatMonitor  # noqa: E402
from hemo_ros.units import MMHG  # noqa: E402

sys.path.insert(0, str(REPO / 'bench'))
from tables import machine, write_section  # noqa: E402

CASES = ('default', 'common_carotid', 'upper_thoracic_aorta', 'matthys37', 'adan56')


def settle(name: str) -> list:
    """One table row: case, dt, beats, wall s, simulated s, first vs settled systolic."""
    case = load_case(REPO / 'config' / 'cases' / f'{name}.yaml')
    sim = build_model(case)
    monitor = BeatMonitor(sim, case)
    t0 = time.perf_counter()
    res = run_periodic(sim, observer=monitor, align=False)
    wall = time.perf_counter() - t0
    beats = monitor.pop()
    probe = sim.probe_names[0]
    first, last = beats[0].systolic[probe] / MMHG, beats[-1].systolic[probe] / MMHG
    step_us = wall / round(sim.t / sim.dt) * 1e6
    return [name, f'{sim.dt:g}', f"{res.cycles}{'' if res.converged else ' (not periodic)'}",
            f'{wall:.2f}', f'{sim.t:.1f}', f'{probe}: {first:.1f} / {last:.1f}',
            f'{monitor_cost(monitor):.1f} / {step_us:.0f}']


def monitor_cost(monitor: BeatMonitor, n: int = 2000) -> float:
    """Wall time of one ``after_step`` [us] (the same state sampled ``n`` times)."""
    t0 = time.perf_counter()
    for _ in range(n):
        monitor.after_step()
    return (time.perf_counter() - t0) / n * 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--cases', nargs='+', default=list(CASES))
    ap.add_argument('--markdown', help='write the table into this docs page')
    args = ap.parse_args()
    header = ['case', 'dt [s]', 'settling beats', 'wall [s]', 'simulated [s]',
              'systolic, first / settled beat [mmHg]', 'vitals / step [us]']
    rows = []
    for name in args.cases:
        rows.append(settle(name))
        print(' | '.join(rows[-1]), flush=True)
    if args.markdown:
        write_section(args.markdown, 'bench_settle', 'Settled start of hemo_node',
                      '.venv/bin/python bench/bench_settle.py --markdown docs/benchmarks.md',
                      header, rows, [f'Machine: {machine()}. Settling runs before the node '
                                     'publishes (`settle:=true`); the wall time is what a '
                                     'start adds.'])
    return 0


if __name__ == '__main__':
    sys.exit(main())
