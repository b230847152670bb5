"""Real-time factor of the axisymmetric model on the common carotid, against the 1D model.

Simulated seconds per wall-clock second (> 1 is faster than real time) over one beat in the
periodic regime (after two warm-up beats), on the shipped case
config/cases/common_carotid.yaml built by hemo_ros.axisym.case.axisym_from_case. The
reference resolution is the one that meets the Womersley accuracy of test/axisym/test_axisym.py
(8 radial elements graded 2 toward the wall: profile < 0.5 %, WSS < 1 % for alpha <= 15);
the carotid's alpha is 3.7. Rows vary the axial elements, the time step, the Newton
tolerance and full vs modified Newton. Then the cost of one factorisation with the
default (COLAMD) ordering and with a banded DOF order (section by section) is shown, and
the 1D model on the same case. One core: OMP/OPENBLAS threads are set to 1 before numpy
loads. The compiled pieces of the step (hemo_ros.axisym.kernels) are timed next to
the numpy reference assembly. Run: ``PYTHONPATH=. .venv/bin/python bench/bench_axisym.py``.
"""
import os

for _v in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_v, '1')

import dataclasses  # noqa: E402
from pathlib import Path  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.sparse.linalg import splu  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
CASE = ROOT / 'config' / 'cases' / 'common_carotid.yaml'

from hemo_ros.axisym.case import axisym_from_case  # noqa: E402
from hemo_ros.case import load_case  # noqa: E402


def time_axisym(case, n_z, dt, tol, reuse=True, n_r=8):
    """(real-time factor, Newton iterations/step, factorisations/step, unknowns)."""
    v = axisym_from_case(case, n_r=n_r, n_z=n_z, dt=dt, newton_tol=tol)
    v.reuse_jacobian = reuse
    nsteps = int(round(1.1 / dt))
    for _ in range(2 * nsteps):   # warm-up: two beats, past the cold start
        v.step()
    its, f0, t0 = 0, v.factorizations, time.perf_counter()
    for _ in range(nsteps):
        its += v.step()
    wall = time.perf_counter() - t0
    return 1.1 / wall, its / nsteps, (v.factorizations - f0) / nsteps, v.n


def banded_order(v):
    """DOF permutation section by section (u of z-node b, p_b, R_b), Windkessel last."""
    m = v.mesh
    order = [np.concatenate([m.section_nodes(b), [v.iP + b, v.iR + b]]) for b in range(m.n_zn)]
    return np.concatenate(order + [np.arange(v.iC, v.n)])


def time_factorisations(case, repeat=200):
    v = axisym_from_case(case, n_r=8, n_z=8, dt=2e-3)
    for _ in range(50):
        v.step()
    J = v._residual_jacobian(v.x, jac=True)[1]
    perm = banded_order(v)
    Jb = J[perm][:, perm].tocsc()
    rows, cols = Jb.nonzero()
    res = {'bandwidth (banded order)': int(np.max(np.abs(rows - cols)))}
    for name, mat, spec in (('splu COLAMD', J, 'COLAMD'), ('splu NATURAL, banded', Jb, 'NATURAL')):
        t0 = time.perf_counter()
        for _ in range(repeat):
            lu = splu(mat, permc_spec=spec)
        res[name] = (time.perf_counter() - t0) / repeat * 1e3
        res[name + ' fill'] = lu.L.nnz + lu.U.nnz
    timed = {'numpy residual + tangent (oracle)': lambda: v._residual_jacobian(v.x, jac=True),
             'numpy residual (oracle)': lambda: v._residual_jacobian(v.x, jac=False),
             'compiled residual + tangent': lambda: v._kernel.evaluate(v.x),
             'compiled residual': lambda: v._residual(v.x),
             'compiled refactorisation': lambda: v._refactor(v.x),
             'compiled solve': lambda: v._kernel.solve(v.x)}
    for name, fn in timed.items():
        fn()
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        res[name] = (time.perf_counter() - t0) / repeat * 1e3
    res['compiled LU fill'] = int(v._kernel.lu[4].size + v._kernel.lu[7].size)
    return res


def time_1d(case, dt):
    from hemo_ros.oned.simulation import Simulation
    sim = Simulation(dataclasses.replace(case, solver=dataclasses.replace(case.solver, dt=dt)))
    nsteps = int(round(sim.period / dt))
    for _ in range(2 * nsteps):
        sim.step()
    t0 = time.perf_counter()
    for _ in range(nsteps):
        sim.step()
    return sim.period / (time.perf_counter() - t0)


def main():
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--markdown', help='write the table into this page (docs/benchmarks.md)')
    args = ap.parse_args()
    table = []
    case = load_case(CASE)
    print('axisymmetric common carotid (shipped case), n_r = 8 graded 2, Crank-Nicolson')
    print(f'{"n_z":>4} {"dt [s]":>7} {"tol":>6} {"Newton":>9} {"unknowns":>8} '
          f'{"its/step":>8} {"LU/step":>8} {"real-time factor":>16}')
    rows = ((8, 2e-3, 1e-6, True), (8, 2e-3, 1e-8, True), (8, 2e-3, 1e-8, False),
            (13, 2e-3, 1e-6, True), (8, 1e-3, 1e-6, True), (13, 1e-3, 1e-6, True))
    rtf_ref = None
    for n_z, dt, tol, reuse in rows:
        rtf, its, lus, n = time_axisym(case, n_z, dt, tol, reuse)
        rtf_ref = rtf if rtf_ref is None else rtf_ref
        print(f'{n_z:>4} {dt:>7.0e} {tol:>6.0e} {"modified" if reuse else "full":>9} {n:>8d} '
              f'{its:>8.2f} {lus:>8.3f} {rtf:>16.2f}')
        table.append((f'8 x {n_z}', f'{1e3 * dt:g} ms', f'{tol:.0e}',
                      'modified' if reuse else 'full', n, f'{its:.2f}', f'{lus:.3f}',
                      f'{rtf:.2f}'))
    print('one tangent of the n_z = 8 model [ms] / factor fill:')
    for k, val in time_factorisations(case).items():
        print(f'  {k:>28}: {val:.3f}' if isinstance(val, float) else f'  {k:>28}: {val}')
    for dt in (1e-3, 2e-3):
        rtf1 = time_1d(case, dt)
        print(f'1D model, same case, dt = {dt:g} s: real-time factor {rtf1:.2f}; axisymmetric '
              f'(n_z = 8, dt = 2 ms, tol 1e-6) / 1D speed ratio {rtf_ref / rtf1:.2f}')
    if args.markdown:
        from tables import write_section
        write_section(args.markdown, 'bench_axisym', 'Common carotid, axisymmetric model',
                      'bench/bench_axisym.py', ('elements (r x z)', 'dt', 'Newton tol',
                                                'Newton', 'unknowns', 'Newton/step',
                                                'LU/step', 'real-time factor'), table)


if __name__ == '__main__':
    main()
