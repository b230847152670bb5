"""Live time step of a network: cost and accuracy of coarser steps against the case's own.

For a case (default ADAN56, whose own step is 1 ms Crank-Nicolson), runs the case's own
solver settings and each candidate ``--dt`` with ``--scheme`` (default BDF2) from rest to the
periodic state (``run_periodic``), then one more periodic beat, and prints for each:

- compute per simulated second of that beat, as CPU time of this process (``process_time``,
  less disturbed by other load on a shared machine than wall time) and as wall time;
- the largest relative RMS difference over all probes to the case's own run, pressure as a
  fraction of mean pressure and flow as a fraction of peak flow (Boileau et al. 2015 eq 10
  metric, no time shift: ``bench_networks.self_errors``).

This is the measurement behind the live variants of the shipped cases
(``config/cases/adan56_live.yaml``, written by ``python -m hemo_ros.importers.shipped``).

Usage: ``.venv/bin/python bench/bench_live_step.py [--case adan56] [--dt 2e-3 2.5e-3]
[--scheme bdf2]``
"""
import os

for _var in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ[_var] = '1'

import argparse  # noqa: E402
import dataclasses  # noqa: E402
from pathlib import Path  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / 'bench')]

from bench_networks import self_errors  # noqa: E402

from hemo_ros.case import Case, load_case  # noqa: E402
from hemo_ros.oned.simulation import Simulation  # noqa: E402
from hemo_ros.patient.runner import beat_record, run_periodic  # noqa: E402

CASES = ROOT / 'config' / 'cases'


def at_step(case: Case, dt: float, scheme: str) -> Case:
    """The case at ``dt`` [s] snapped to a whole number of steps per beat, with ``scheme``."""
    period = case.inlets[0].period
    dt = period / max(round(period / dt), 1)
    return dataclasses.replace(case, solver=dataclasses.replace(case.solver, dt=dt,
                                                                time_scheme=scheme))


def periodic_beat(case: Case) -> dict:
    """Run to periodic, then time one beat: record, CPU and wall s per simulated s."""
    sim = Simulation(case)
    res = run_periodic(sim)
    c0, w0 = time.process_time(), time.perf_counter()
    rec, its = beat_record(sim, sim.probe_names)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return {'record': rec, 'names': sim.probe_names, 'cycles': res.cycles,
            'converged': res.converged, 'cpu': cpu / rec.period, 'wall': wall / rec.period,
            'newton': float(np.mean(its)), 'dt': sim.dt}


def describe(label: str, out: dict) -> str:
    """One line of figures for a run."""
    state = 'periodic' if out['converged'] else 'NOT periodic'
    return (f'{label}: dt {1e3 * out["dt"]:.4g} ms, {out["cycles"]} beats ({state}), '
            f'{out["newton"]:.2f} Newton it/step, compute {out["cpu"]:.3f} s CPU '
            f'({out["wall"]:.3f} s wall) per simulated s')


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--case', default='adan56', help='shipped case name (config/cases/NAME.yaml)')
    ap.add_argument('--dt', nargs='+', type=float, default=[2e-3, 2.5e-3])
    ap.add_argument('--scheme', choices=('theta', 'bdf2'), default='bdf2')
    args = ap.parse_args()
    case = load_case(CASES / f'{args.case}.yaml')
    s = case.solver
    print(f'{args.case}: {len(case.vessels)} segments, {len(case.probes)} probes; '
          f'load average {os.getloadavg()[0]:.2f}')
    base = periodic_beat(case)
    print(describe(f'own settings ({s.time_scheme}, theta {s.theta:g})', base))
    for dt in args.dt:
        out = periodic_beat(at_step(case, dt, args.scheme))
        p, q = self_errors(out, base)
        print(describe(args.scheme, out) + f'; vs own settings: max RMS p {100 * p:.2f} % of '
              f'mean, q {100 * q:.2f} % of peak')
        sys.stdout.flush()


if __name__ == '__main__':
    main()
