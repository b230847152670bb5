"""Speed of the 1D solver on the single-vessel benchmarks (one core; figures, not tests).

Prints the real-time factor (simulated s per wall s) of the Boileau common carotid and
upper thoracic aorta at the resolutions the validation tests use, for Crank-Nicolson at
1 ms and BDF2 at 5 ms, the Newton iterations and factorisations per step, the cost of a
shear-thinning step relative to a Newtonian one (issue 7's 1.5x budget), and where the
time of a step goes.

    OMP_NUM_THREADS=1 .venv/bin/python bench/bench_1d.py [--markdown docs/benchmarks.md]
"""
import argparse
import cProfile
import dataclasses
import os
from pathlib import Path
import pstats
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.oned.simulation import Simulation  # noqa: E402

CASES = Path(__file__).resolve().parents[1] / 'config' / 'cases'
GROUPS = {
    'splu': 'factorisation (splu)', 'solve': 'triangular solves',
    'residual_rows': 'Galerkin residual', '_integrands': 'Galerkin residual',
    '_at_points': 'Galerkin residual', '_newtonian_friction': 'Galerkin residual',
    'old_terms': 'Galerkin residual', 'jacobian_values': 'Galerkin tangent',
    '_matrix': 'Galerkin tangent', '_spatial_jacobian': 'Galerkin tangent',
    'residual': 'boundary rows', 'values': 'boundary rows',
    '_kinetic': 'boundary rows', '_char': 'boundary rows',
    'pressure': 'tube law', 'elastic_pressure': 'tube law', 'elastic_slope': 'tube law',
    'commit': 'tube law', 'update_state': 'tube law',
    '_residual': 'Newton driver', '_iterate': 'Newton driver', '_newton': 'Newton driver',
    'step': 'Newton driver', '_context': 'Newton driver', '_commit': 'Newton driver',
    '_scheme': 'Newton driver', 'snapshot': 'inlet clock', 'value': 'inlet clock',
    'at_phase': 'inlet clock', 'advance_to': 'inlet clock', 'value_in_beat': 'inlet clock',
}


def variant(name, dt, scheme, blood_model='newtonian'):
    case = load_case(CASES / f'{name}.yaml')
    solver = dataclasses.replace(case.solver, dt=dt, time_scheme=scheme)
    blood = dataclasses.replace(case.blood, model=blood_model)
    return dataclasses.replace(case, solver=solver, blood=blood)


def measure(case, seconds=1.1, warmup=0.3, repeats=3):
    """Best-of-``repeats`` real-time factor over ``seconds`` of simulated time."""
    sim = Simulation(case)
    while sim.t < warmup:
        sim.step()
    best, iters, facts = 0.0, 0.0, 0.0
    for _ in range(repeats):
        f0, n, its = sim.factorisations, 0, 0
        t0 = time.perf_counter()
        t_start = sim.t
        while sim.t < t_start + seconds / repeats:
            its += sim.step().newton_iterations
            n += 1
        wall = time.perf_counter() - t0
        best = max(best, (sim.t - t_start) / wall)
        iters, facts = its / n, (sim.factorisations - f0) / n
    return best, iters, facts, sim


def profile(sim, steps=300):
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(steps):
        sim.step()
    prof.disable()
    stats = pstats.Stats(prof)
    total = stats.total_tt
    rows = {}
    for (file, _, func), (_, _, tt, _, _) in stats.stats.items():
        key = GROUPS.get(func)
        if key is None:
            key = 'numpy/scipy internals' if 'site-packages' in file else 'other'
        rows[key] = rows.get(key, 0.0) + tt
    print(f'  profile over {steps} steps ({1e3 * total / steps:.3f} ms per step):')
    for key, tt in sorted(rows.items(), key=lambda kv: -kv[1]):
        print(f'    {key:28s} {100 * tt / total:5.1f} %')


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--markdown', help='write the tables into this page (docs/benchmarks.md)')
    args = ap.parse_args()
    print('case                    scheme        dt     RTF   Newton/step  factorisations/step')
    rows, blood = [], []
    for name in ('common_carotid', 'upper_thoracic_aorta'):
        for dt, scheme in ((1e-3, 'theta'), (5e-3, 'bdf2')):
            rtf, its, facts, sim = measure(variant(name, dt, scheme))
            print(f'{name:23s} {scheme:6s} {dt * 1e3:6.1f} ms {rtf:6.2f} {its:9.2f} '
                  f'{facts:14.3f}')
            rows.append((name, scheme, f'{dt * 1e3:g} ms', sim.mesh.nnodes, f'{rtf:.2f}',
                         f'{its:.2f}', f'{facts:.3f}'))
    print('\nshear-thinning step cost relative to Newtonian (carotid, 1 ms, CN):')
    base = measure(variant('common_carotid', 1e-3, 'theta'))[0]
    for model in ('power_law', 'carreau', 'carreau_yasuda', 'cross', 'casson'):
        rtf = measure(variant('common_carotid', 1e-3, 'theta', model))[0]
        print(f'  {model:15s} {base / rtf:5.2f} x')
        blood.append((model, f'{base / rtf:.2f}'))
    if args.markdown:
        from tables import write_section
        write_section(args.markdown, 'bench_1d', 'Single vessels, 1D model',
                      'bench/bench_1d.py', ('case', 'scheme', 'dt', 'nodes',
                                            'real-time factor', 'Newton/step', 'LU/step'), rows)
        write_section(args.markdown, 'bench_1d_blood', 'Shear-thinning blood, 1D model',
                      'bench/bench_1d.py', ('law (common carotid, CN 1 ms)',
                                            'step cost / Newtonian'), blood)
    _, _, _, sim = measure(variant('common_carotid', 1e-3, 'theta'), repeats=1)
    profile(sim)


if __name__ == '__main__':
    main()
