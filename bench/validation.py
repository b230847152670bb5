"""Validation against the 3D references of Boileau et al. (2015); writes docs/validation.md.

Runs the shipped cases to a periodic state and compares the midpoint (or junction) waveforms
with the 3D fluid-structure reference solutions in ``../shared/reference`` (RMS error of
pressure as a fraction of its mean and of flow as a fraction of its peak, after the best time
shift within +-0.1 s: :func:`hemo_ros.validation.rms_errors`, the metric of the tests). The
same comparisons, with acceptance bounds, are tests: test_validation_cca.py,
test_axisym_carotid.py, test_coupled.py.

    .venv/bin/python bench/validation.py --markdown docs/validation.md
"""
from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')

import numpy as np  # noqa: E402

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.solver import build_model  # noqa: E402
from hemo_ros.solver.axisym.carotid import LENGTH, PERIOD, carotid_vessel, run_cycles  # noqa: E402
from hemo_ros.solver.runner import run_periodic  # noqa: E402
from hemo_ros.validation import rms_errors  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / 'config' / 'cases'
REF = ROOT.parent / 'shared' / 'reference'
B3D_IBIF = {'aorta_mid': 'B3D_AortaMid.txt', 'junction': 'B3D_Junction.txt',
            'iliac_mid': 'B3D_IliacMid.txt'}


def _b3d(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    d = np.loadtxt(REF / name)
    return d[:, 0], d[:, 1] * 1e3, d[:, 2] * 1e-6        # s, kPa -> Pa, ml/s -> m^3/s


def _fmt(err) -> str:
    return f'p {100 * err.pressure:.2f} %, q {100 * err.flow:.2f} % ({1e3 * err.shift:.0f} ms)'


def one_d(case_name: str, probes: dict[str, str], dt=None, axisymmetric=()):
    """RMS errors of the shipped case at ``probes`` (probe -> reference file)."""
    case = load_case(CASES / f'{case_name}.yaml')
    if dt is not None:
        case = dataclasses.replace(case, solver=dataclasses.replace(case.solver, dt=dt))
    if axisymmetric:
        case = dataclasses.replace(case, vessels=tuple(
            dataclasses.replace(v, model='axisymmetric') if v.name in axisymmetric else v
            for v in case.vessels))
    res = run_periodic(build_model(case), tol=1e-4, cycles=25)
    period = case.inlets[0].period
    out = {}
    for probe, ref in probes.items():
        v = res.last.values[:, res.probe_names.index(probe)]
        out[probe] = rms_errors(res.last.t, v[:, 0], v[:, 1], *_b3d(ref), period=period)
    return out, res.cycles


def axisymmetric_carotid():
    """The axisymmetric carotid of test_axisym_carotid.py (8 x 8 elements, dt = 2 ms)."""
    t_in, q_in = np.loadtxt(REF / 'boileau2015_cca' / 'openBF_cca_inlet.dat').T
    out = run_cycles(carotid_vessel(t_in, q_in, n_r=8, n_z=8, dt=2e-3), 6, LENGTH / 2)
    return rms_errors(out['t'], out['p'], out['q'],
                      *_b3d('boileau2015_cca/B3D_commoncarotid.txt'), period=PERIOD)


def published_fv_carotid():
    """The benchmark's published 1D finite-volume solution, same metric (for comparison)."""
    fv = np.loadtxt(REF / 'boileau2015_cca' / 'FV_carotid.dat')[-int(round(PERIOD / 1e-3)):]
    tf = fv[:, 0] % PERIOD
    order = np.argsort(tf)
    return rms_errors(tf[order], fv[order, 1] * 1e3, fv[order, 2] * 1e-6,
                      *_b3d('boileau2015_cca/B3D_commoncarotid.txt'), period=PERIOD)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--markdown', help='write the table into this page (docs/validation.md)')
    ap.add_argument('--coupled', action='store_true',
                    help='also the bifurcation with an axisymmetric parent (minutes)')
    args = ap.parse_args()
    if not REF.exists():
        raise SystemExit(f'reference data not found in {REF}')
    cca = {'mid': 'boileau2015_cca/B3D_commoncarotid.txt'}
    ibif = {k: f'boileau2015_ibif/{v}' for k, v in B3D_IBIF.items()}
    runs = [('common carotid, 1D (shipped case, CN 1 ms)', lambda: one_d('common_carotid', cca)),
            ('common carotid, 1D, dt = 5 ms', lambda: one_d('common_carotid', cca, dt=5e-3)),
            ('aortic bifurcation, 1D (shipped case)', lambda: one_d('aortic_bifurcation', ibif)),
            ('common carotid, axisymmetric (8 x 8, 2 ms)',
             lambda: ({'mid': axisymmetric_carotid()}, 6)),
            ('common carotid, published 1D finite volumes (Boileau 2015)',
             lambda: ({'mid': published_fv_carotid()}, '-'))]
    if args.coupled:
        runs.append(('aortic bifurcation, axisymmetric parent coupled to 1D daughters',
                     lambda: one_d('aortic_bifurcation', ibif, axisymmetric=('parent',))))
    rows = []
    for label, run in runs:
        t0 = time.perf_counter()
        errs, cycles = run()
        wall = time.perf_counter() - t0
        for probe, err in errs.items():
            rows.append((label, probe, f'{100 * err.pressure:.2f} %', f'{100 * err.flow:.2f} %',
                         f'{1e3 * err.shift:.0f} ms', cycles, f'{wall:.0f} s'))
            print(f'{label:60s} {probe:10s} {_fmt(err)}')
    if args.markdown:
        from tables import write_section
        write_section(args.markdown, 'validation-3d', 'Against the 3D references',
                      'bench/validation.py' + (' --coupled' if args.coupled else ''),
                      ('model and case', 'probe', 'pressure RMS / mean', 'flow RMS / peak',
                       'best shift', 'beats', 'wall time'), rows,
                      ['Reference: 3D FSI solutions of Boileau et al. (2015), Int. J. Numer. '
                       'Meth. Biomed. Eng. 31:e02732 (B3D_*.txt). Acceptance in the tests: '
                       'pressure <= 2 %, flow <= 5 %.'])


if __name__ == '__main__':
    main()
