"""Cost of a time step with each wall model on the common carotid case, relative to elastic.

Runs config/cases/common_carotid.yaml (Boileau 2015 benchmark 2) with its linear elastic wall
replaced by each issue-5 model (parameters of test/wall_params.py: Avolio's 15-degree loss
angle, Holzapfel's media/adventitia split), warms up for 0.2 s of simulated time, then times
``--rounds`` chunks of 100 steps per model, interleaved between the models. Prints the
wall-clock time per step (minimum over chunks), Newton iterations per step and the ratio to
the elastic wall (goal: <= 1.5; the median ratio too), and the cost of the tube-law calls
alone (pressure per Newton iteration + update per step).

Usage: PYTHONPATH=. .venv/bin/python bench/bench_walls.py [--rounds 11]
"""
import argparse
from dataclasses import replace
from pathlib import Path
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
sys.path.insert(0, str(ROOT))

from wall_params import wall  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.oned.simulation import Simulation  # noqa: E402

KINDS = ('linear_elastic', 'kelvin_voigt', 'sls', 'prony', 'two_layer', 'gent')


def case_with(kind):
    case = load_case(ROOT / 'config' / 'cases' / 'common_carotid.yaml')
    return replace(case, vessels=tuple(replace(v, wall=wall(kind)) for v in case.vessels))


def time_steps(sims, chunk, rounds):
    """Round-robin over the models, ``chunk`` steps at a time; min and median per chunk.

    Interleaving keeps slow phases of the shared machine from favouring one model; the
    minimum over rounds is the least disturbed estimate of the cost.
    """
    times = {k: [] for k in sims}
    iters = {k: 0 for k in sims}
    for _ in range(rounds):
        for kind, sim in sims.items():
            t0 = time.perf_counter()
            for _ in range(chunk):
                iters[kind] += sim.step().newton_iterations
            times[kind].append((time.perf_counter() - t0) / chunk)
    return {k: (min(v), float(np.median(v)), iters[k] / (chunk * rounds))
            for k, v in times.items()}


def time_law(sim, iters_per_step, steps=200, rounds=10):
    """Tube-law calls alone per step: pressure each Newton iteration, then the update."""
    walls, dt = sim.walls, sim.dt
    A = sim.fields()[:, 0]
    saved = walls.snapshot()
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(steps):
            for _ in range(max(1, round(iters_per_step))):
                walls.pressure(A, dt)
            walls.commit(A, dt)
        best = min(best, (time.perf_counter() - t0) / steps)
    walls.state = saved
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=11, help='chunks of 100 steps per model')
    parser.add_argument('--markdown', help='write the table into this page (docs/benchmarks.md)')
    args = parser.parse_args()
    sims = {kind: Simulation(case_with(kind)) for kind in KINDS}
    dt = sims['linear_elastic'].dt
    for sim in sims.values():                    # warm-up: 0.2 s, past the start-up
        for _ in range(int(round(0.2 / dt))):
            sim.step()
    rows = time_steps(sims, 100, args.rounds)
    law = {k: time_law(sims[k], rows[k][2]) for k in KINDS}
    base, base_med, base_law = rows['linear_elastic'][0], rows['linear_elastic'][1], \
        law['linear_elastic']
    print(f'common carotid, {sims["linear_elastic"].mesh.nnodes} nodes, dt = {dt:g} s, '
          f'{args.rounds} x 100 steps per model, interleaved')
    print(f'{"wall":16s} {"ms/step":>8s} {"newton":>7s} {"ratio":>6s} {"ratio(med)":>10s} '
          f'{"law us/step":>12s} {"law ratio":>9s}')
    for kind in KINDS:
        t, t_med, it = rows[kind]
        print(f'{kind:16s} {1e3 * t:8.3f} {it:7.2f} {t / base:6.2f} {t_med / base_med:10.2f} '
              f'{1e6 * law[kind]:12.1f} {law[kind] / base_law:9.2f}')
    worst = max(rows[k][0] / base for k in KINDS if k != 'linear_elastic')
    if args.markdown:
        from tables import write_section
        write_section(args.markdown, 'bench_walls', 'Wall models, 1D common carotid',
                      'bench/bench_walls.py', ('wall', 'ms/step', 'Newton/step',
                                               'step cost / elastic'),
                      [(k, f'{1e3 * rows[k][0]:.3f}', f'{rows[k][2]:.2f}',
                        f'{rows[k][0] / base:.2f}') for k in KINDS])
    print(f'worst step-cost ratio vs elastic (min over chunks): {worst:.2f} (goal <= 1.5): '
          f'{"met" if worst <= 1.5 else "NOT met"}')


if __name__ == '__main__':
    main()
