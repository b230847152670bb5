"""Cost of a non-Newtonian axisymmetric step relative to a Newtonian one, on the carotid.

The shipped common carotid (config/cases/common_carotid.yaml) built by
hemo_ros.axisym.case.axisym_from_case at its default resolution (8 radial x 13 axial
elements, dt = 1 ms, modified Newton, tolerance 1e-6) with each blood law of
hemo_ros.laws.blood at its Cho & Kensey (1991) defaults. Every law starts from the
same Newtonian state after two beats (the Casson law cannot start from rest: see
hemo_ros/studies/rheology_axisym.py), runs one beat to adapt, and is timed over the next
beat (best of ``--repeat`` beats). Printed per law: wall time per step, ratio to the
Newtonian step (goal <= 1.5), Newton iterations and factorisations per step; ``--full``
also times full Newton (reuse_jacobian=False). One core: OMP/OPENBLAS threads are set to 1
before numpy loads. Run: ``PYTHONPATH=. .venv/bin/python bench/bench_rheology_axisym.py``.
"""
import os

for _v in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_v, '1')

import argparse  # noqa: E402
from pathlib import Path  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
CASE = ROOT / 'config' / 'cases' / 'common_carotid.yaml'

from hemo_ros.axisym.case import axisym_from_case  # noqa: E402
from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.studies.rheology import MODELS, with_blood  # noqa: E402

PERIOD = 1.1   # [s], the carotid inflow of Boileau et al. (2015)


def time_beat(vessel, steps):
    """(wall seconds per step, Newton iterations per step, factorisations per step)."""
    its, f0, t0 = 0, vessel.factorizations, time.perf_counter()
    for _ in range(steps):
        its += vessel.step()
    return (time.perf_counter() - t0) / steps, its / steps, (vessel.factorizations - f0) / steps


def measure(case, model, warm, steps, repeat, reuse):
    v = axisym_from_case(with_blood(case, model))
    v.reuse_jacobian = reuse
    v.restore_state(warm)
    for _ in range(steps):          # one beat to adapt to the law
        v.step()
    runs = [time_beat(v, steps) for _ in range(repeat)]
    return min(runs, key=lambda r: r[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeat', type=int, default=1, help='timed beats per law (best of)')
    ap.add_argument('--full', action='store_true', help='also time full Newton')
    args = ap.parse_args()
    case = load_case(CASE)
    steps = int(round(PERIOD / case.solver.dt))
    base = axisym_from_case(with_blood(case, 'newtonian'))
    for _ in range(2 * steps):
        base.step()
    warm = base.save_state()
    modes = [('modified Newton', True)] + ([('full Newton', False)] if args.full else [])
    for label, reuse in modes:
        print(f'{label}: carotid {base.mesh.n_r} x {base.mesh.n_z} elements, '
              f'dt = {case.solver.dt * 1e3:g} ms, {steps} steps per beat')
        print(f"{'law':<16}{'ms/step':>9}{'ratio':>7}{'Newton it':>11}{'LU/step':>9}")
        ref = None
        for model in ('newtonian',) + MODELS:
            sec, its, lu = measure(case, model, warm, steps, args.repeat, reuse)
            ref = sec if ref is None else ref
            print(f'{model:<16}{1e3 * sec:9.3f}{sec / ref:7.2f}{its:11.2f}{lu:9.3f}')


if __name__ == '__main__':
    main()
