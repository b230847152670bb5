"""svOneDSolver's steady stenosis deck side by side: its STENOSIS loss against hemo_ros's.

Runs SimVascular's svOneDSolver (the binary named by SVONED_BIN, built outside this
repository: see bench/bench_svoned.py for the build) on
``../shared/reference/xiao2014_svOneDSolver/svOneD_tube_stenosis_r.in`` (steady 100 cm^3/s
through 3 x 10 cm tubes, the middle one at half the area with the Young-Tsai STENOSIS minor
loss, resistance outlet) and hemo_ros on the same deck imported with its stenosis as a
scenario action (``import_svoned_stenoses``; BDF2, since the near-rigid wall rings under
Crank-Nicolson). Prints the pressure drop across the stenosed segment (minus, for hemo_ros,
the Poiseuille drop of that segment at the unstenosed area, which svOneDSolver replaces by the
loss), the inlet pressure, and the deck's own closed form (130.58 dyn/cm^2).

Usage: SVONED_BIN=/tmp/svoned/build/bin/OneDSolver .venv/bin/python bench/svoned_stenosis.py
"""
import dataclasses
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hemo_ros.case import Probe  # noqa: E402
from hemo_ros.importers.svoned import import_svoned_stenoses  # noqa: E402
from hemo_ros.patient.model import build_model  # noqa: E402
from hemo_ros.patient.scenario import scenario_from_dict  # noqa: E402
from hemo_ros.patient.scenario_player import run_scenario  # noqa: E402

DECK = ROOT.parent / 'shared' / 'reference' / 'xiao2014_svOneDSolver' / 'svOneD_tube_stenosis_r.in'
DYN_CM2 = 0.1      # Pa


def svoned(binary: str) -> tuple[float, float]:
    """(inlet pressure, drop across seg1) [Pa] at svOneDSolver's last saved step."""
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copy(DECK, tmp)
        subprocess.run([binary, DECK.name], cwd=tmp, check=True, capture_output=True)
        p = {s: np.loadtxt(Path(tmp) / f'results_tube_stenosis_r_{s}_pressure.dat', ndmin=2)
             for s in ('seg0', 'seg1')}
    return p['seg0'][0, -1] * DYN_CM2, (p['seg1'][0, -1] - p['seg1'][-1, -1]) * DYN_CM2


def hemo_ros() -> tuple[float, float, float]:
    """(inlet pressure, stenosis loss across seg1, Poiseuille drop of seg1) [Pa], steady."""
    case, actions = import_svoned_stenoses(DECK)
    probes = (Probe('in', 'seg0', 0.0), Probe('s_in', 'seg1', 0.0), Probe('s_out', 'seg1', 1.0))
    case = dataclasses.replace(case, probes=probes, solver=dataclasses.replace(
        case.solver, time_scheme='bdf2'))
    run = run_scenario(build_model(case), scenario_from_dict({'actions': actions}, case), 2.0)
    p, q = run.values[-1, :, 0], run.values[-1, 0, 1]
    v = case.vessels[1]
    poiseuille = 8 * np.pi * case.blood.viscosity * v.length / (np.pi * v.radius_proximal ** 2
                                                                ) ** 2 * q
    return p[0], p[1] - p[2] - poiseuille, poiseuille


def main() -> int:
    binary = os.environ.get('SVONED_BIN')
    if not binary:
        print('SVONED_BIN is not set: build svOneDSolver as bench/bench_svoned.py says, then '
              'SVONED_BIN=/path/to/OneDSolver .venv/bin/python bench/svoned_stenosis.py')
        return 0
    sv_in, sv_drop = svoned(binary)
    hr_in, hr_loss, pois = hemo_ros()
    print(f'closed form (deck comments): stenosis loss {130.5759137 * DYN_CM2:.5f} Pa, '
          f'inlet {10150.68211 * DYN_CM2:.4f} Pa')
    print(f'svOneDSolver: stenosis loss {sv_drop:.5f} Pa, inlet {sv_in:.4f} Pa')
    print(f'hemo_ros    : stenosis loss {hr_loss:.5f} Pa (+ Poiseuille {pois:.5f} Pa kept), '
          f'inlet {hr_in:.4f} Pa')
    print(f'loss: hemo_ros / svOneDSolver - 1 = {hr_loss / sv_drop - 1:+.2e}')
    return 0 if abs(hr_loss / sv_drop - 1) < 1e-3 else 1


if __name__ == '__main__':
    sys.exit(main())
