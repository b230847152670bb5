"""Per-step cost of the axisymmetric carotid at the shipped mesh (``axisym_from_case`` defaults).

The shipped case config/cases/common_carotid.yaml at its own dt (1 ms, Crank-Nicolson),
n_r = 8 graded 2, the case's 13 axial elements: two beats of warm-up, then ``--repeats``
blocks of ``--steps`` steps; the minimum over the blocks of the CPU time (process time,
robust on a shared machine) and of the wall time per step, and the real-time factor
dt / (time per step). One core: OMP/OPENBLAS threads are set to 1 before numpy loads.
Run: ``PYTHONPATH=. .venv/bin/python bench/bench_axisym_step.py``; put another source tree
first on PYTHONPATH to time it in the same conditions.
"""
import os

for _v in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_v, '1')

import argparse  # noqa: E402
from pathlib import Path  # noqa: E402
import time  # noqa: E402

CASE = Path(__file__).resolve().parents[1] / 'config' / 'cases' / 'common_carotid.yaml'


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=int, default=300)
    ap.add_argument('--repeats', type=int, default=5)
    args = ap.parse_args()
    from hemo_ros.axisym.case import axisym_from_case
    from hemo_ros.case import load_case
    v = axisym_from_case(load_case(CASE))
    warm = int(round(2 * 1.1 / v.dt))
    for _ in range(warm):
        v.step()
    cpu, wall, its = [], [], 0
    for _ in range(args.repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        for _ in range(args.steps):
            its += v.step()
        cpu.append((time.process_time() - c0) / args.steps)
        wall.append((time.perf_counter() - w0) / args.steps)
    c, w = min(cpu), min(wall)
    print(f'{Path(__import__("hemo_ros").__file__).parent}: {v.n} unknowns, dt {v.dt:g} s, '
          f'{its / (args.steps * args.repeats):.2f} Newton iterations/step, '
          f'{v.factorizations} factorisations')
    print(f'per step: CPU {c * 1e6:.0f} us (real-time factor {v.dt / c:.2f}), '
          f'wall {w * 1e6:.0f} us (real-time factor {v.dt / w:.2f})')


if __name__ == '__main__':
    main()
