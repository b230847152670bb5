"""Interventions on a settled patient: play a scenario from its resting state, read the vitals.

:class:`SettledPatient` runs a case with a heart to its periodic state once, then plays any
number of scenarios from that same state (each starting at scenario time 0 there), returning
the per-beat vitals of :class:`~hemo_ros.patient.vitals.BeatMonitor`. The resting ranges of
:data:`RESTING` are those an adult at rest is expected within; ``docs/validation.md`` gives
the source of each (``bench/validate_patient.py`` writes that table).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from hemo_ros.case import load_case
from hemo_ros.patient.model import build_model
from hemo_ros.patient.runner import run_periodic
from hemo_ros.patient.scenario import scenario_from_dict
from hemo_ros.patient.scenario_player import ScenarioPlayer
from hemo_ros.patient.vitals import BeatMonitor, BeatVitals
from hemo_ros.units import MMHG

ML, L_MIN = 1e-6, 1e-3 / 60.0

#: (vital, low, high [SI], source) of a resting adult
RESTING = (
    ('heart_rate', 60 / 60.0, 80 / 60.0, 'resting adult, issue range (AHA normal 60-100 /min)'),
    ('cardiac_output', 4.5 * L_MIN, 6.5 * L_MIN, 'Guyton & Hall, Textbook of Medical '
     'Physiology, 13th ed. (2016), ch. 20: about 5 l/min at rest'),
    ('stroke_volume', 60 * ML, 100 * ML, 'Guyton & Hall (2016) ch. 9: about 70 ml'),
    ('ejection_fraction', 0.55, 0.70, 'Lang et al. 2015, J. Am. Soc. Echocardiogr. 28:1 '
     '(normal LVEF 52-72 % men, 54-74 % women)'),
    ('end_diastolic_volume', 100 * ML, 160 * ML, 'Guyton & Hall (2016) ch. 9: 110-120 ml; '
     'Maceira et al. 2006, J. Cardiovasc. Magn. Reson. 8:417'),
    ('brachial/systolic', 105 * MMHG, 135 * MMHG, 'Williams et al. 2018 ESC/ESH guidelines, '
     'Eur. Heart J. 39:3021 (optimal to normal BP)'),
    ('brachial/diastolic', 60 * MMHG, 85 * MMHG, 'Williams et al. 2018 (as above)'),
    ('brachial/mean', 85 * MMHG, 105 * MMHG, 'Guyton & Hall (2016) ch. 15: mean about 93 mmHg'),
    ('central_venous_pressure', 2 * MMHG, 8 * MMHG, 'Magder 2006, Crit. Care Med. 34:2224; '
     'right atrial pressure 0-8 mmHg'),
    ('mean_pulmonary_artery_pressure', 10 * MMHG, 20 * MMHG, 'Kovacs et al. 2009, Eur. '
     'Respir. J. 34:888 (14.0 +- 3.3 mmHg at rest)'),
    ('blood_volume', 4.5e-3, 5.5e-3, 'Nadler et al. 1962, Surgery 51:224 (about 70 ml/kg)'),
)


def vital(v: BeatVitals, name: str) -> float:
    """A beat's vital by its ``--vitals`` column name (e.g. 'brachial/mean', 'stroke_volume')."""
    if '/' in name:
        probe, kind = name.split('/')
        return getattr(v, kind)[probe]
    return v.heart[name] if name in v.heart else getattr(v, name)


class SettledPatient:
    """A case with a heart, run to its periodic state once (see the module docstring)."""

    def __init__(self, case_path: str | Path) -> None:
        self.case = load_case(case_path)
        self.model = build_model(self.case)
        if getattr(self.model, 'circuit', None) is None:
            raise ValueError(f'{case_path}: a settled patient needs a case with a heart')
        run_periodic(self.model)
        self.state = self.model.save_state()
        self.rest = self.play({}, 2)[-1]

    def play(self, scenario: dict[str, Any], beats: int) -> list[BeatVitals]:
        """Vitals of ``beats`` beats from the settled state under ``scenario``.

        The scenario's t = 0 is the settled state; the case's resistances, heart rate,
        contractility, valves and sinks are restored first.
        """
        m = self.model
        m.restore_state(self.state)
        for name in m.circuit.compartments:
            m.circuit.set_sink(name, 0.0)
        if hasattr(m, 'mass_sink'):
            m.mass_sink[:] = 0.0
        m.set_resistance_scale(1.0)
        m.apply_pending_changes()
        m.set_heart_rate_scale(1.0)
        m.circuit.set_contractility(1.0)
        for v in self.case.circulation.valves:
            m.circuit.set_valve(v.name, v.stenosis, v.regurgitation)
        player = ScenarioPlayer(scenario_from_dict(scenario, self.case), m)
        player.shift_times(m.t)
        monitor = BeatMonitor(m, self.case)
        out: list[BeatVitals] = []
        while len(out) < beats:
            player.before_step()
            m.step()
            monitor.after_step()
            out += monitor.pop()
        return out
