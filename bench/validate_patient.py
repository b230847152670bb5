"""The resting adult against published ranges, and its responses to interventions.

    .venv/bin/python bench/validate_patient.py [--markdown docs/validation.md] [--hemorrhage]

Rest: ``config/cases/adult.yaml`` run to its periodic state, the vitals of one beat against
the ranges of :data:`hemo_ros.studies.patient.RESTING` (each with its source). Responses, on
``adult_live.yaml`` from its settled state (the figures the tests of ``test/patient/test_adult.py``
bound): all resistances x2, 500 ml infused over 20 s, contractility x0.5, heart rate x1.25.
With ``--hemorrhage``, also 35 % of the blood volume bled from the systemic veins over 10
minutes with and without the baroreflex (about 10 minutes of compute), compared with the
ATLS classes (American College of Surgeons, ATLS Student Course Manual, 9th ed. 2012,
Table 3-1: class I < 15 % lost, heart rate < 100 /min, systolic pressure normal; class II
15-30 %, 100-120 /min, normal; class III 30-40 %, 120-140 /min, decreased).
"""
from __future__ import annotations

import argparse
from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tables import write_section  # noqa: E402

from hemo_ros.studies.patient import RESTING, SettledPatient, vital  # noqa: E402
from hemo_ros.units import MMHG  # noqa: E402

CASES = Path(__file__).resolve().parents[1] / 'config' / 'cases'
#: vital -> (clinical unit, factor from SI)
UNITS = {'heart_rate': ('/min', 60.0), 'cardiac_output': ('l/min', 6e4),
         'stroke_volume': ('ml', 1e6), 'ejection_fraction': ('%', 100.0),
         'end_diastolic_volume': ('ml', 1e6), 'blood_volume': ('l', 1e3)}
RESPONSES = (
    ('all resistances x2', {'actions': [{'at': 0.0, 'resistance': 2.0}]}, 25),
    ('500 ml infused over 20 s', {'actions': [
        {'at': 0.0, 'infusion': {'compartment': 'systemic_veins', 'rate': 25e-6}},
        {'at': 20.0, 'infusion': {'compartment': 'systemic_veins', 'rate': 0.0}}]}, 45),
    ('contractility x0.5', {'actions': [{'at': 0.0, 'contractility': 0.5}]}, 20),
    ('heart rate x1.25', {'actions': [{'at': 0.0, 'heart_rate': 1.25}]}, 20),
)
SHOWN = ('heart_rate', 'stroke_volume', 'cardiac_output', 'ejection_fraction',
         'end_diastolic_volume', 'brachial/mean')


def clinical(name: str, value: float) -> str:
    """``value`` [SI] of vital ``name`` in clinical units, as text."""
    unit, factor = UNITS.get(name, ('mmHg', 1.0 / MMHG))
    return f'{value * factor:.3g} {unit}'


def rest_rows(patient: SettledPatient) -> list[list[str]]:
    """One row per resting vital: value, range, within, source."""
    rows = []
    for name, lo, hi, source in RESTING:
        v = vital(patient.rest, name)
        rows.append([name, clinical(name, v), f'{clinical(name, lo)} - {clinical(name, hi)}',
                     'yes' if lo <= v <= hi else '**no**', source])
    return rows


def response_rows(patient: SettledPatient) -> list[list[str]]:
    """Each intervention's last beat against the resting one, as percent changes."""
    rows = []
    for label, scenario, beats in RESPONSES:
        after = patient.play(scenario, beats)[-1]
        rows.append([label, *(f'{100 * (vital(after, k) / vital(patient.rest, k) - 1):+.1f} %'
                              for k in SHOWN)])
    return rows


def hemorrhage_rows(patient: SettledPatient) -> list[list[str]]:
    """35 % bled over 600 s: heart rate and systolic pressure as the loss passes 15, 30 %."""
    bv = vital(patient.rest, 'blood_volume')
    rows = []
    for reflex in (True, False):
        scenario = {'actions': [{'at': 0.0, 'hemorrhage': {
            'compartment': 'systemic_veins', 'rate': 0.35 * bv / 600.0}}]}
        if reflex:
            scenario['baroreflex'] = {'probe': 'aortic_root', 'engage_at': 0.0}
        beats = patient.play(scenario, round(700 * patient.rest.heart_rate * 1.5))
        for lost in (0.15, 0.30):
            v = next(b for b in beats if 1 - vital(b, 'blood_volume') / bv >= lost)
            rows.append(['on' if reflex else 'off', f'{100 * lost:.0f} %',
                         clinical('heart_rate', v.heart_rate),
                         clinical('brachial/systolic', vital(v, 'brachial/systolic')),
                         clinical('brachial/mean', vital(v, 'brachial/mean'))])
    return rows


def main() -> int:
    """Run the checks, print the tables, optionally write them into a page."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--markdown', help='write the tables into this page (docs/validation.md)')
    ap.add_argument('--hemorrhage', action='store_true', help='also the 10-minute bleed')
    args = ap.parse_args()
    command = 'bench/validate_patient.py' + (' --hemorrhage' if args.hemorrhage else '')
    sections = [
        ('patient-rest', 'Resting adult (config/cases/adult.yaml)',
         ['vital', 'simulated', 'range', 'within', 'source of the range'],
         rest_rows(SettledPatient(CASES / 'adult.yaml')))]
    live = SettledPatient(CASES / 'adult_live.yaml')
    sections.append(('patient-responses', 'Adult responses (adult_live.yaml, last beat vs rest)',
                     ['intervention', *SHOWN], response_rows(live)))
    if args.hemorrhage:
        sections.append(('patient-hemorrhage', 'Haemorrhage of 35 % over 10 min, vs ATLS',
                         ['baroreflex', 'lost', 'heart rate', 'systolic', 'mean'],
                         hemorrhage_rows(live)))
    for key, title, header, rows in sections:
        print(f'## {title}')
        for row in [header, *rows]:
            print(' | '.join(row))
        if args.markdown:
            write_section(args.markdown, key, title, command, header, rows)
    return 0


if __name__ == '__main__':
    sys.exit(main())
