"""The shipped example scenario on the default case, beat by beat: the figure of docs/scenarios.md.

Runs ``config/scenarios/exercise_then_bleed.yaml`` for 90 s from rest and plots, per beat,
the heart rate, the systolic / mean / diastolic pressure at ``aorta_mid`` and the stroke
volume (inflow integrated over the beat), with the actions marked. Prints the per-beat
figures quoted in the docs.

Usage: .venv/bin/python bench/plot_scenario.py [-o docs/scenario_example.png]
"""
import argparse
import dataclasses
from pathlib import Path
import sys

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hemo_ros.case import Probe, load_case  # noqa: E402
from hemo_ros.patient.model import build_model  # noqa: E402
from hemo_ros.patient.scenario import describe, load_scenario  # noqa: E402
from hemo_ros.patient.scenario_player import beat_averages, run_scenario  # noqa: E402
from hemo_ros.plotting import plt, save_figure  # noqa: E402
from hemo_ros.units import MMHG  # noqa: E402

CASE = ROOT / 'config' / 'cases' / 'default.yaml'
SCENARIO = ROOT / 'config' / 'scenarios' / 'exercise_then_bleed.yaml'


def per_beat(run, starts, periods, k):
    """Systolic, diastolic pressure [Pa] at probe ``k`` for each beat."""
    out = []
    for a, T in zip(starts, periods):
        m = (run.t >= a - 1e-9) & (run.t < a + T - 1e-9)
        out.append((run.values[m, k, 0].max(), run.values[m, k, 0].min()))
    return np.array(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('-o', '--out', default=str(ROOT / 'docs' / 'scenario_example.png'))
    ap.add_argument('--duration', type=float, default=90.0)
    args = ap.parse_args()
    case = load_case(CASE)
    case = dataclasses.replace(case, probes=case.probes + (Probe('inlet', 'parent', 0.0),))
    scenario = load_scenario(SCENARIO, case)
    run = run_scenario(build_model(case), scenario, args.duration)
    starts, periods, means = beat_averages(run)
    k, kin = run.probe_names.index('aorta_mid'), run.probe_names.index('inlet')
    sd = per_beat(run, starts, periods, k)
    sv = means[:, kin, 1] * periods
    fig, (a1, a2, a3) = plt.subplots(3, 1, sharex=True, figsize=(9, 7.5))
    a1.step(starts, 60.0 / periods, where='post')
    a1.set_ylabel('heart rate [1/min]')
    for y, label in ((sd[:, 0], 'systolic'), (means[:, k, 0], 'mean'), (sd[:, 1], 'diastolic')):
        a2.step(starts, y / MMHG, where='post', label=label)
    a2.set_ylabel('aorta_mid [mmHg]')
    a2.legend(fontsize='small', ncol=3)
    a3.step(starts, sv * 1e6, where='post')
    a3.set_ylabel('stroke volume [ml]')
    a3.set_xlabel('time [s]')
    labels: dict[float, list[str]] = {}
    for a in scenario.actions:
        labels.setdefault(a.at, []).append(describe(a).split(' from')[0].split(' over')[0])
    for at, text in labels.items():
        for ax in (a1, a2, a3):
            ax.axvline(at, color='0.8', lw=0.8, zorder=0)
        a1.annotate('\n'.join(text), (at, 0.98), xycoords=('data', 'axes fraction'),
                    rotation=90, va='top', ha='right', fontsize=6)
    fig.suptitle(f'{SCENARIO.name} on {CASE.name}, beat by beat')
    out = save_figure(fig, args.out, dpi=110)
    for t in (9.0, 30.0, 49.0, 69.0, 89.0):
        i = int(np.searchsorted(starts, t)) - 1
        print(f'beat at {starts[i]:6.2f} s: HR {60 / periods[i]:5.1f}/min, '
              f'{sd[i, 0] / MMHG:5.1f}/{sd[i, 1] / MMHG:5.1f} ({means[i, k, 0] / MMHG:5.1f}) '
              f'mmHg, SV {sv[i] * 1e6:5.1f} ml')
    print(f'wrote {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
