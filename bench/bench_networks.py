"""Real-time factor and profile of the 1D network solver on the benchmark networks, one core.

For each case (Boileau 2015 benchmark 4 aortic bifurcation, the Matthys 2007 37-artery
network, ADAN56) and each time step in ``--dt`` (default 1, 2, 5 ms):

1. run from rest to the periodic state (``run_periodic`` with the case's tolerance, 1e-3)
   and time it (time-to-periodic, cycles, mean Newton iterations, sim.factorisations);
2. time one more, periodic beat: the real-time factor (simulated s / wall s) of live use;
3. accuracy: the bifurcation against the 3D reference (B3D_*, Boileau 2015 supplementary
   data, ../shared/reference) at the three sites, as relative RMS errors after the best
   time shift (``hemo_ros.validation.rms_errors``); the other networks against their own
   run at the smallest dt (self-convergence, same metric, no shift).

Threads are limited to one (OMP/OpenBLAS/MKL) before numpy is imported.

The step is one compiled call (hemo_ros/oned/kernels.py); whole-process figures of
``hemo-sim run`` are in bench/bench_realtime.py.

Usage: PYTHONPATH=. .venv/bin/python bench/bench_networks.py [--cases aortic_bifurcation
       matthys37 adan56] [--dt 1e-3 2e-3 5e-3] [--bif-elements 9 4] [--repeats 3]
"""
import os

for _var in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS',
             'NUMEXPR_NUM_THREADS', 'VECLIB_MAXIMUM_THREADS'):
    os.environ[_var] = '1'

import argparse  # noqa: E402
import dataclasses  # noqa: E402
from pathlib import Path  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hemo_ros.case import Case, load_case  # noqa: E402
from hemo_ros.oned.simulation import Simulation  # noqa: E402
from hemo_ros.patient.runner import beat_record, run_periodic  # noqa: E402
from hemo_ros.validation import rms_errors  # noqa: E402

CASES = ROOT / 'config' / 'cases'
IBIF = ROOT.parent / 'shared' / 'reference' / 'boileau2015_ibif'
B3D = {'aorta_mid': 'B3D_AortaMid.txt', 'junction': 'B3D_Junction.txt',
       'iliac_mid': 'B3D_IliacMid.txt'}


SCHEME = 'bdf2'


def with_settings(case: Case, dt: float, elements: int | None = None) -> Case:
    """The case at time step ``dt`` [s] and, optionally, ``elements`` per vessel.

    ``dt`` is snapped to period / round(period / dt): with a non-integer number of steps per
    beat (Matthys 2007: T = 0.821 s, 410.5 steps at 2 ms) the beats alternate between two
    step phases and the cycle-to-cycle change stalls near 0.7 % of peak flow, so the run
    never counts as periodic.
    """
    period = case.inlets[0].period
    dt = period / max(round(period / dt), 1)
    vessels = case.vessels
    if elements is not None:
        vessels = tuple(dataclasses.replace(v, elements=elements) for v in vessels)
    return dataclasses.replace(case, vessels=vessels,
                               solver=dataclasses.replace(case.solver, dt=dt,
                                                          time_scheme=SCHEME))


def time_beat(sim: Simulation, repeats: int):
    """Step one periodic beat ``repeats`` times from the same saved state.

    The fastest wall time is the least disturbed by other load on the shared machine.
    """
    state = sim.save_state()
    best = np.inf
    for _ in range(repeats):
        sim.restore_state(state)
        f0 = sim.factorisations
        t0 = time.perf_counter()
        rec, its = beat_record(sim, sim.probe_names)
        wall = time.perf_counter() - t0
        if wall < best:
            best, nfact = wall, sim.factorisations - f0
    return rec, best, its, nfact


def run_case(case: Case, repeats: int) -> dict:
    """Run to periodic and time one beat; return figures and the last beat."""
    sim = Simulation(case)
    t0 = time.perf_counter()
    res = run_periodic(sim)
    t_periodic = time.perf_counter() - t0
    sim_periodic, fact_periodic = sim.t, sim.factorisations
    rec, wall, its, nfact = time_beat(sim, repeats)
    beat = {'rtf': rec.period / wall, 'step_ms': 1e3 * wall / len(its),
            'newton': float(np.mean(its)), 'factorisations': nfact, 'steps': len(its)}
    return {'sim': sim, 'result': res, 'record': rec, 'names': sim.probe_names,
            'ndofs': sim.ndofs, 't_periodic': t_periodic, 'sim_periodic': sim_periodic,
            'fact_periodic': fact_periodic, 'beat': beat}


def reference_errors(out: dict, period: float) -> dict[str, tuple[float, float]]:
    """(pressure, flow) RMS errors of the bifurcation probes against the 3D reference."""
    rec, names = out['record'], out['names']
    errs = {}
    for probe, fname in B3D.items():
        d = np.loadtxt(IBIF / fname)
        k = names.index(probe)
        e = rms_errors(rec.t, rec.values[:, k, 0], rec.values[:, k, 1], d[:, 0], 1e3 * d[:, 1],
                       1e-6 * d[:, 2], period)
        errs[probe] = (e.pressure, e.flow)
    return errs


def self_errors(out: dict, base: dict) -> tuple[float, float]:
    """Largest (pressure, flow) RMS difference to the base run over all probes (no shift)."""
    p_err = q_err = 0.0
    rb, ro = base['record'], out['record']
    for k in range(len(base['names'])):
        e = rms_errors(ro.t, ro.values[:, k, 0], ro.values[:, k, 1], rb.t, rb.values[:, k, 0],
                       rb.values[:, k, 1], rb.period, max_shift=0.0)
        p_err, q_err = max(p_err, e.pressure), max(q_err, e.flow)
    return p_err, q_err


def report(label: str, case: Case, dt: float, out: dict) -> None:
    """Print the speed figures of one run."""
    res, b = out['result'], out['beat']
    state = 'periodic' if res.converged else 'NOT periodic'
    print(f'\n== {label}: dt = {1e3 * dt:g} ms, {len(case.vessels)} vessels, '
          f'{sum(v.elements for v in case.vessels)} elements, {out["ndofs"]} DOFs')
    print(f'   to periodic: {res.cycles} cycles ({state}, last change p {res.errors[-1][0]:.1e}'
          f' q {res.errors[-1][1]:.1e}), {out["t_periodic"]:.1f} s wall for '
          f'{out["sim_periodic"]:.2f} s simulated '
          f'(RTF {out["sim_periodic"] / out["t_periodic"]:.2f}),'
          f' {res.newton_iterations:.2f} Newton it/step, {out["fact_periodic"]} factorisations')
    print(f'   periodic beat: REAL-TIME FACTOR {b["rtf"]:.2f}  ({b["step_ms"]:.3f} ms/step, '
          f'{b["steps"]} steps, {b["newton"]:.2f} Newton it/step, '
          f'{b["factorisations"]} factorisations)')


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--cases', nargs='+', default=['aortic_bifurcation', 'matthys37', 'adan56'])
    ap.add_argument('--dt', nargs='+', type=float, default=[1e-3, 2e-3, 5e-3])
    ap.add_argument('--bif-elements', nargs='+', type=int, default=[None],
                    help='elements per vessel for the bifurcation (default: the case file)')
    ap.add_argument('--repeats', type=int, default=3,
                    help='time the periodic beat this many times (fastest is reported)')
    ap.add_argument('--scheme', choices=('theta', 'bdf2'), default='bdf2',
                    help='time scheme (default bdf2, the live default)')
    ap.add_argument('--markdown', help='write the summary into this page (docs/benchmarks.md)')
    args = ap.parse_args()
    global SCHEME
    SCHEME = args.scheme
    summary = []
    for name in args.cases:
        base_case = load_case(CASES / f'{name}.yaml')
        grid = args.bif_elements if name == 'aortic_bifurcation' else [None]
        for elements in grid:
            base = None
            for dt in sorted(args.dt):
                case = with_settings(base_case, dt, elements)
                label = name + (f' ({elements} el/vessel)' if elements else '')
                out = run_case(case, args.repeats)
                report(label, case, dt, out)
                acc_label = ''
                if name == 'aortic_bifurcation' and IBIF.exists():
                    errs = reference_errors(out, case.inlets[0].period)
                    print('   vs 3D (B3D): ' + ', '.join(
                        f'{k} p {100 * p:.2f}% q {100 * q:.2f}%' for k, (p, q) in errs.items()))
                    acc = max(max(p for p, _ in errs.values()), max(q for _, q in errs.values()))
                    acc_label = f'max vs 3D {100 * acc:.2f}%; '
                if base is not None:
                    p, q = self_errors(out, base)
                    print(f'   vs dt = {1e3 * sorted(args.dt)[0]:g} ms: max RMS diff p '
                          f'{100 * p:.2f}% of mean, q {100 * q:.2f}% of peak')
                    acc_label += f'vs finest dt p {100 * p:.2f}% q {100 * q:.2f}%'
                else:
                    acc_label += 'finest dt'
                base = base or out
                summary.append((label, dt, out['beat']['rtf'], out['beat']['newton'], acc_label))
                sys.stdout.flush()
    print('\n== summary (one core): case, dt, real-time factor of a periodic beat, '
          'Newton it/step, accuracy')
    for label, dt, rtf, newton, acc in summary:
        print(f'   {label:36s} dt {1e3 * dt:3g} ms  RTF {rtf:7.2f}  Newton {newton:4.2f}  {acc}')
    print('   goals: ADAN56 >= 1x real time, aortic bifurcation >= 20x')
    if args.markdown:
        from tables import write_section
        write_section(args.markdown, 'bench_networks', f'Networks, 1D model ({SCHEME})',
                      'bench/bench_networks.py --dt ' + ' '.join(f'{d:g}' for d in args.dt),
                      ('case', 'dt', 'real-time factor', 'Newton/step', 'accuracy'),
                      [(label, f'{1e3 * dt:g} ms', f'{rtf:.2f}', f'{newton:.2f}', acc)
                       for label, dt, rtf, newton, acc in summary])


if __name__ == '__main__':
    main()
