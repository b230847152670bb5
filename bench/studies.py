"""Run the comparison studies on the shipped cases and write their reports to docs/studies.md.

Each study runs one case in variants to a periodic state (``hemo-sim compare STUDY CASE``,
:mod:`hemo_ros.studies`) and reports, per probe, pressure [mmHg] and flow [ml/s] of each
variant and its differences to the baseline. The CSV and PNG of every study go to
``results/studies/``.

    .venv/bin/python bench/studies.py --markdown docs/studies.md [--only walls ...]
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')

from hemo_ros.case import load_case  # noqa: E402
from hemo_ros.studies import run_study  # noqa: E402
from hemo_ros.studies.profiles_axisym import compare_profiles_with_axisym  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / 'config' / 'cases'
OUT = ROOT / 'results' / 'studies'
RUNS = (('profiles', 'common_carotid', None), ('profiles', 'aortic_bifurcation', None),
        ('walls', 'common_carotid', None), ('walls', 'aortic_bifurcation', None),
        ('rheology', 'common_carotid', None), ('rheology-axisym', 'common_carotid', None),
        ('profiles-axisym', 'common_carotid', 'mid'))


def report(study: str, case_name: str, probe) -> str:
    """The text report of one study (as ``hemo-sim compare`` prints it)."""
    case = load_case(CASES / f'{case_name}.yaml')
    if study == 'profiles-axisym':
        return compare_profiles_with_axisym(case, probe).table()
    return run_study(study, case, probe=probe, out_prefix=str(OUT / f'{case_name}_{study}'))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--markdown', help='write the reports into this page (docs/studies.md)')
    ap.add_argument('--only', nargs='+', help='studies to run (default: all)')
    args = ap.parse_args()
    for study, case_name, probe in RUNS:
        if args.only and study not in args.only:
            continue
        t0 = time.perf_counter()
        text = report(study, case_name, probe)
        wall = time.perf_counter() - t0
        print(f'== {study} on {case_name} ({wall:.0f} s)\n{text}\n', flush=True)
        if args.markdown:
            from tables import write_block
            kept = '\n'.join(line for line in text.splitlines()
                              if not line.startswith('wrote '))     # local output paths
            write_block(args.markdown, f'{study}-{case_name}',
                        f'{study}: {case_name} ({wall:.0f} s)',
                        f'hemo-sim compare {study} config/cases/{case_name}.yaml'
                        + (f' --probe-name {probe}' if probe else ''), kept)


if __name__ == '__main__':
    main()
