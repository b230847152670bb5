"""Sensitivity of ADAN56 (Boileau et al. 2015 benchmark 6) to the benchmark's three definitions.

Runs ``config/cases/adan56.yaml`` (total-pressure junctions, alpha = 1 with Poiseuille
friction, eq 17 thickness at the local radius) and variants that undo one definition at a
time, or all three (the case before issue 24), to the periodic state; then compares each
variant's last beat with the benchmark-definitions run at the 12 output sites of the
benchmark, with Boileau (2015) eqs 10-11: pressure RMS relative pointwise, flow RMS relative
to the peak, no time shift. The benchmark's published solution is not in ../shared/reference,
so this measures how much each definition moves the result, not the error.

Usage: PYTHONPATH=. .venv/bin/python bench/adan56_definitions.py [--dt 1e-3]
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
sys.path.insert(0, str(ROOT))

from hemo_ros.case import Case, load_case  # noqa: E402
from hemo_ros.oned.simulation import Simulation  # noqa: E402
from hemo_ros.patient.runner import run_periodic  # noqa: E402
from hemo_ros.validation import boileau_errors  # noqa: E402

#: The 12 sites of the benchmark's FV output files (openBF's plot script order).
SITES = ('aortic_arch_I', 'thoracic_aorta_III', 'abdominal_aorta_V', 'common_carotid_R',
         'renal_R', 'common_iliac_R', 'internal_carotid_R', 'radial_R', 'internal_iliac_R',
         'posterior_interosseous_R', 'femoral_R_I', 'anterior_tibial_R')


def static_junctions(case: Case) -> Case:
    """Static-pressure continuity at the junctions."""
    return dataclasses.replace(case, solver=dataclasses.replace(
        case.solver, junction_pressure='static'))


def profile_alpha(case: Case) -> Case:
    """The Poiseuille profile's own alpha = 4/3 (coupled to its friction)."""
    return dataclasses.replace(case, vessels=tuple(
        dataclasses.replace(v, profile=dataclasses.replace(v.profile, alpha=None))
        for v in case.vessels))


def mean_radius_thickness(case: Case) -> Case:
    """Eq 17 once per vessel, at its mean radius, held constant along it."""
    return dataclasses.replace(case, vessels=tuple(
        dataclasses.replace(v, wall=dataclasses.replace(v.wall, thickness_law=()))
        for v in case.vessels))


VARIANTS = {
    'static junctions': static_junctions,
    'alpha 4/3 (profile own)': profile_alpha,
    'h at the mean radius': mean_radius_thickness,
    'all three undone (before)': lambda c: mean_radius_thickness(
        profile_alpha(static_junctions(c))),
}


def last_beat(case: Case, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Times [s], probe values (nt, 12, 2) [Pa, m^3/s] of the periodic beat, its period."""
    case = dataclasses.replace(case, solver=dataclasses.replace(case.solver, dt=dt))
    t0 = time.perf_counter()
    res = run_periodic(Simulation(case))
    names = list(res.probe_names)
    k = [names.index(f'{s}_mid') for s in SITES]
    print(f'  {res.cycles} beats, converged {res.converged}, {time.perf_counter() - t0:.0f} s',
          file=sys.stderr)
    return res.last.t, res.last.values[:, k, :2], case.inlets[0].period


def compare(ref: tuple, run: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Pressure and flow RMS [%] of ``run`` against ``ref`` at the 12 sites."""
    t_ref, v_ref, period = ref
    t, v, _ = run
    out = np.array([[boileau_errors(t, v[:, i, j], t_ref, v_ref[:, i, j], period, 0.0,
                                    pressure=(j == 0)).rms for j in (0, 1)]
                    for i in range(len(SITES))])
    return 100.0 * out[:, 0], 100.0 * out[:, 1]


def site_table(run: tuple) -> str:
    """Markdown table of pressure [kPa] and flow [ml/s] figures of ``run`` at the 12 sites."""
    _, v, _ = run
    rows = ['| site | P sys | P dia | P mean | Q max | Q min | Q mean |',
            '| --- | --- | --- | --- | --- | --- | --- |']
    for i, site in enumerate(SITES):
        p, q = v[:, i, 0] * 1e-3, v[:, i, 1] * 1e6
        rows.append(f'| {site} | {p.max():.2f} | {p.min():.2f} | {p.mean():.2f} | '
                    f'{q.max():.2f} | {q.min():.2f} | {q.mean():.2f} |')
    return '\n'.join(rows) + '\n'


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--dt', type=float, default=1e-3)
    args = ap.parse_args(argv)
    case = load_case(ROOT / 'config' / 'cases' / 'adan56.yaml')
    print('benchmark definitions', file=sys.stderr)
    ref = last_beat(case, args.dt)
    print(site_table(ref))
    print(f'ADAN56 at dt = {args.dt:g} s: RMS change [%] against the run with the benchmark\'s '
          'three definitions (pressure pointwise / flow to its peak), 12 sites\n')
    print('| variant | worst pressure | worst flow | site of worst pressure |')
    print('| --- | --- | --- | --- |')
    for label, make in VARIANTS.items():
        print(label, file=sys.stderr)
        ep, eq = compare(ref, last_beat(make(case), args.dt))
        print(f'| {label} | {ep.max():.2f} | {eq.max():.2f} | {SITES[int(ep.argmax())]} |')
        print('  ' + ', '.join(f'{s} {p:.2f}/{q:.2f}' for s, p, q in zip(SITES, ep, eq)),
              file=sys.stderr)


if __name__ == '__main__':
    main()
