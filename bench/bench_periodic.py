"""Beats to a periodic state for every shipped case, before and after the faster start.

Before: a uniform pressure at rest (mean inflow x parallel outlet resistance) and plain beat
after beat stepping. After: the steady solution at the mean inflow as the initial state and
Aitken extrapolation of the beat-start state (hemo_ros.oned.periodic_start). Both stop at
the case's own periodicity tolerance (largest change between beats at equal phase, relative
to the mean pressure and the peak flow). With ``--truth`` the last beat of each run is also
compared with a run to 3e-6 (plain stepping), the distance still left to the periodic state
(largest pressure difference / mean pressure, flow difference / peak flow); the cases listed
in ``--truth`` only, since that run takes many beats.

    .venv/bin/python bench/bench_periodic.py [--cases NAME ...] [--dt 5e-3]
        [--truth aortic_bifurcation common_carotid] [--markdown docs/benchmarks.md]
"""
from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'bench'))

import numpy as np  # noqa: E402
from tables import write_section  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.patient import build_model  # noqa: E402
from hemo_ros.patient.runner import run_periodic  # noqa: E402
from hemo_ros.validation import periodic_resample  # noqa: E402

CASES = ROOT / 'config' / 'cases'
MAX_BEATS = 60
# The reference run: plain stepping to 3e-6 (the carotid and upper aorta level off at 1-2e-6,
# the Newton tolerance's noise), at most 100 beats.
TRUTH_TOL, TRUTH_BEATS = 3e-6, 100


def _run(case, faster: bool, tol: float | None = None):
    """(result, wall time [s]) of one run to the periodic state."""
    sim = build_model(case)
    if not faster and hasattr(sim, 'beat_extrapolator'):
        sim.reset(steady=False)
    t0 = time.perf_counter()
    res = run_periodic(sim, cycles=MAX_BEATS, tol=tol, accelerate=faster)
    return res, time.perf_counter() - t0


def _distance(res, truth) -> str:
    """Largest difference of the last beats, at equal phase (pressure, flow)."""
    period = truth.last.period
    out = []
    for j in (0, 1):
        ours = res.last.values[:, :, j]
        theirs = np.stack([periodic_resample(truth.last.t, truth.last.values[:, k, j], period,
                                             res.last.t) for k in range(ours.shape[1])], 1)
        scale = np.mean(theirs) if j == 0 else np.maximum(np.max(np.abs(theirs), 0), 1e-30)
        out.append(np.max(np.abs(ours - theirs) / scale))
    return f'p {out[0]:.1e}, q {out[1]:.1e}'


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--cases', nargs='+',
                    default=sorted(p.stem for p in CASES.glob('*.yaml')))
    ap.add_argument('--dt', type=float, help='time step for every case [s] (default: its own)')
    ap.add_argument('--truth', nargs='*', default=[],
                    help='cases also compared with a run to 3e-6 (slow)')
    ap.add_argument('--markdown', help='write the table into this page (docs/benchmarks.md)')
    args = ap.parse_args()
    rows = []
    for name in args.cases:
        case = load_case(CASES / f'{name}.yaml')
        if args.dt:
            case = dataclasses.replace(case, solver=dataclasses.replace(case.solver, dt=args.dt))
        truth = run_periodic(build_model(case), cycles=TRUTH_BEATS, tol=TRUTH_TOL,
                             accelerate=False) \
            if name in args.truth else None
        cells = []
        for faster in (False, True):
            res, wall = _run(case, faster)
            beats = f'{res.cycles}' + ('' if res.converged else ' (not periodic)')
            left = _distance(res, truth) if truth is not None else '-'
            cells.append((beats, f'{wall:.1f} s', left))
            print(f'{name:22s} {"after" if faster else "before":6s} beats {beats:16s} '
                  f'{wall:6.1f} s  left {left}', flush=True)
        rows.append((name, f'{case.solver.dt * 1e3:g} ms', case.solver.periodic_tol,
                     *cells[0], *cells[1]))
    if args.markdown:
        cmd = 'bench/bench_periodic.py' + (f' --dt {args.dt:g}' if args.dt else '') + (
            ' --truth ' + ' '.join(args.truth) if args.truth else '')
        write_section(args.markdown, 'periodic', 'Beats to a periodic state', cmd,
                      ('case', 'dt', 'tolerance', 'beats before', 'time before',
                       'left to periodic before', 'beats after', 'time after',
                       'left to periodic after'), rows,
                      ['Before: uniform pressure at rest, plain stepping. After: steady start '
                       'at the mean inflow and Aitken extrapolation of the beat-start state '
                       '(hemo_ros/oned/periodic_start.py). "left to periodic": the last '
                       'beat against a plain run to 3e-6 (cases given to --truth).'])


if __name__ == '__main__':
    main()
