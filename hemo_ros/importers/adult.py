"""``config/cases/adult.yaml``: the ADAN56 arteries with a heart, lungs and veins, at rest.

The 1D arteries, their 31 three-element Windkessels and the wall and blood data are those of
``adan56.yaml`` (Boileau et al. 2015 benchmark 6, after Blanco et al. 2015), the walls' law
made exponential (:data:`WALL_KIND`). Its prescribed aortic inflow is replaced by a heart:
four two-Hill elastance chambers and four valves with the parameters of Regazzoni et al.
2022 (Comput. Methods Appl. Mech. Eng. 373:113268, Table 2, as svZeroDSolver's
``closed_loop_two_hill`` deck gives them), their activation times rescaled
from its 87 /min to this patient's rate by sqrt(RR) (Bazett 1920); the pulmonary arteries,
pulmonary veins and systemic veins are Regazzoni's CRL compartments, every Windkessel drains
into the systemic veins; the chambers and compartments start from the periodic state of the
case (:func:`settled_start`). Unstressed volumes follow the partition of Ursino 1998
(Am. J. Physiol. 275:H1733): systemic veins about 2.5 l, the peripheral beds of the
Windkessels 0.6 l, pulmonary veins 0.12 l and capillaries 0.12 l. Two calibrations, each
stated in the case: all Windkessel resistances x ``R_SCALE`` (resting mean pressure; the
benchmark's own resistances were set for its 6.7 l/min inflow) and the initial systemic venous
pressure (the stressed volume, which sets the filling).
"""
from __future__ import annotations

from pathlib import Path
import sys
from typing import Any, Optional

import numpy as np

PERIOD = 0.875                    # heart period [s] (68.6 /min): whole steps at 1 and 3.125 ms
HEART_RATE = 60.0 / PERIOD        # [1/min]
BASE_PERIOD = 0.689655            # Regazzoni 2022's heart period [s] (87 /min)
R_SCALE = 1.10                    # Windkessel resistances x this (resting mean pressure)
P_ARTERIAL = 12.0e3               # initial arterial and Windkessel pressure [Pa]
P_VENOUS = 1200.0                 # initial systemic venous pressure [Pa]
V0_VENOUS = 2.5e-3                # unstressed volume of the systemic veins [m^3]
V0_PERIPHERAL = 0.6e-3            # unstressed volume of the Windkessel beds [m^3]
V0_PULMONARY_VEINS = 0.12e-3      # [m^3]
V0_PULMONARY_ARTERIES = 0.12e-3   # [m^3] (arteries and capillaries)

#: Regazzoni 2022 chambers: E_pass, E_act [Pa/m^3], V_rest, initial volume [m^3], side,
#: activation (t_shift, tau1, tau2 [s] at 87 /min; m1, m2).
ATRIUM = (0.025, 0.07586206896551724, 0.12413793103448276, 1.32, 13.1)
VENTRICLE = (0.207, 0.18551724137931036, 0.31172413793103454, 1.32, 27.4)
CHAMBERS = {
    'LA': (20449931.0, 26660000.0, 4.0e-6, 56.0e-6, 'left', ATRIUM),
    'LV': (12605372.0, 333878537.0, 1.9763060505362944e-06, 81.0e-6, 'left', VENTRICLE),
    'RA': (4932281.0, 7999343.0, 4.0e-6, 89.0e-6, 'right', ATRIUM),
    'RV': (5406837.0, 65719659.0, 5.431634509432495e-05, 119.0e-6, 'right', VENTRICLE),
}
#: Arterial walls: Hayashi's exponential pressure-diameter law (hemo_ros.laws.wall.
#: ExponentialTubeLaw) with the benchmark's E, h and reference pressure, so each vessel has the
#: benchmark's stiffness at 10 kPa and stiffens with pressure as arteries do (wave speed ~
#: sqrt(p)); the benchmark's linear law changes the wave speed by a few per cent only.
WALL_KIND = 'exponential'
#: BDF2 (L-stable): Crank-Nicolson rings at the steep front of ejection, which the walls'
#: stiffening at systolic pressure sharpens until Newton stalls (at t = 0.47 s, dt 1 ms).
TIME_SCHEME = 'bdf2'
#: Newton iterations allowed per step: a leaking aortic valve closing against the stiffened
#: arteries takes up to 14 (measured, severe regurgitation, with a fresh tangent each time).
MAX_NEWTON = 20
R_VALVE_OPEN, R_VALVE_CLOSED = 666600.0, 6666000000.0     # [Pa s/m^3], Regazzoni 2022


def _chamber(name: str, scale: float) -> dict[str, Any]:
    E_pass, E_act, V_rest, V_init, side, (t_shift, tau1, tau2, m1, m2) = CHAMBERS[name]
    return {'name': name, 'E_pass': E_pass, 'E_act': E_act, 'V_rest': V_rest,
            'initial_volume': V_init, 'side': side,
            'activation': {'t_shift': scale * t_shift, 'tau1': scale * tau1,
                           'tau2': scale * tau2, 'm1': m1, 'm2': m2}}


def circulation(root: str) -> dict[str, Any]:
    """Heart, lungs and veins feeding 1D vessel ``root`` and draining ``systemic_veins``."""
    period = PERIOD
    scale = float(np.sqrt(period / BASE_PERIOD))
    valves = [('mitral', 'LA', 'LV'), ('aortic', 'LV', root), ('tricuspid', 'RA', 'RV'),
              ('pulmonary', 'RV', 'pulmonary_arteries')]
    return {
        'period': period,
        'chambers': [_chamber(n, scale) for n in CHAMBERS],
        'valves': [{'name': n, 'upstream': u, 'downstream': d, 'R_min': R_VALVE_OPEN,
                    'R_max': R_VALVE_CLOSED} for n, u, d in valves],
        'compartments': [
            {'name': 'systemic_veins', 'downstream': 'RA', 'R': 8506913.0, 'C': 4.5004e-07,
             'L': 66661.1, 'V0': V0_VENOUS, 'initial_pressure': P_VENOUS},
            {'name': 'pulmonary_arteries', 'downstream': 'pulmonary_veins', 'R': 4266316.0,
             'C': 7.5006e-08, 'L': 66661.1, 'V0': V0_PULMONARY_ARTERIES,
             'initial_pressure': 2000.0},
            {'name': 'pulmonary_veins', 'downstream': 'LA', 'R': 4666283.0, 'C': 1.2001e-07,
             'L': 66661.1, 'V0': V0_PULMONARY_VEINS, 'initial_pressure': 1500.0}],
        'drain': 'systemic_veins',
        'peripheral_volume': V0_PERIPHERAL,
        'probes': ['LV', 'LA', 'RV', 'RA', 'systemic_veins', 'pulmonary_arteries'],
    }


PROBES = [('aortic_root', 'aortic_arch_I', 0.0), ('brachial', 'brachial_R', 0.5),
          ('radial', 'radial_R', 0.9), ('femoral', 'femoral_R_I', 0.5)]


def adult_case(adan56: dict[str, Any]) -> dict[str, Any]:
    """The adult patient's case mapping from the ``adan56.yaml`` mapping."""
    d = dict(adan56)
    root = d.pop('inlets')[0]['vessel']
    d['name'] = 'adult'
    d['outlets'] = [{**o, 'R1': R_SCALE * o['R1'], 'R2': R_SCALE * o['R2']}
                    for o in d['outlets']]
    d['vessels'] = [{**v, 'wall': {**v['wall'], 'type': WALL_KIND}} for v in d['vessels']]
    d['probes'] = [{'name': n, 'vessel': v, 'at': a} for n, v, a in PROBES] + d['probes']
    d['circulation'] = circulation(root)
    d['solver'] = {**d.get('solver', {}), 'initial_pressure': P_ARTERIAL, 'cycles': 30,
                   'time_scheme': TIME_SCHEME, 'max_newton': MAX_NEWTON}
    d['description'] = (
        f'A resting adult ({HEART_RATE:.1f} /min): the ADAN56 arteries of adan56.yaml with a '
        'heart, lungs and veins in one implicit system (hemo_ros.importers.adult, whose '
        "docstring gives the source of every value); arterial walls follow Hayashi's "
        'exponential law with the benchmark stiffness at its reference pressure. '
        'Calibration: Windkessel resistances x '
        f'{R_SCALE:g}, initial systemic venous pressure {P_VENOUS:g} Pa. ' + d['description'])
    return d


#: The live variant for the node: its solver settings and what they cost in accuracy.
LIVE_SOLVER = {'dt': 3.125e-3, 'time_scheme': 'bdf2'}
LIVE_NOTE = ('Live variant of adult.yaml for the hemo_ros node: dt = 3.125 ms instead of '
             '1 ms (both BDF2). ')


def settled_start(d: dict[str, Any], source: Path) -> dict[str, Any]:
    """``d`` with the chambers' and compartments' initial values of its periodic state.

    The case is run to periodicity once (the heart and the 1D arteries from rest at
    ``P_ARTERIAL``) and the state at the start of its last beat becomes the initial one of
    the lumped parts, so that a run (and the node's settled start) needs a few beats instead
    of the tens the venous pool takes to fill from its initial pressure. The stressed volume
    changes by what the arteries hold above or below ``P_ARTERIAL``.
    """
    from hemo_ros.case import case_from_dict
    from hemo_ros.patient.model import build_model
    from hemo_ros.patient.runner import run_periodic
    model = build_model(case_from_dict(d, source=str(source), base_dir=source.parent))
    run_periodic(model, cycles=60)
    circuit, x = model.circuit, model.x
    out = dict(d, circulation=dict(d['circulation']))
    circ = out['circulation']
    circ['chambers'] = [dict(c, initial_volume=float(x[circuit.chambers[c['name']].V]))
                        for c in circ['chambers']]
    circ['compartments'] = [
        dict(c, initial_pressure=float(x[circuit.compartments[c['name']].p]),
             initial_flow=float(x[circuit.compartments[c['name']].q]))
        for c in circ['compartments']]
    return out


def write_adult(cases_dir: Path) -> None:
    """Write ``adult.yaml`` and ``adult_live.yaml`` from ``adan56.yaml`` in ``cases_dir``."""
    from hemo_ros.importers.shipped import read_yaml, write_generated
    d = adult_case(read_yaml((cases_dir / 'adan56.yaml').read_text()))
    d = settled_start(d, cases_dir / 'adult.yaml')
    head = ('# adult: generated by `python -m hemo_ros.importers.adult` from adan56.yaml\n'
            '# (heart, lungs and veins added; see description). SI units.\n')
    write_generated(d, cases_dir / 'adult.yaml', cases_dir, head)
    live = {**d, 'name': 'adult_live', 'description': LIVE_NOTE + d['description'],
            'solver': {**d['solver'], **LIVE_SOLVER}}
    head = ('# adult_live: generated by `python -m hemo_ros.importers.adult` from adan56.yaml\n'
            '# (live step for the node, see description). SI units.\n')
    write_generated(live, cases_dir / 'adult_live.yaml', cases_dir, head)


def main(argv: Optional[list[str]] = None) -> int:
    """Write config/cases/adult.yaml (or into the folder given)."""
    args = sys.argv[1:] if argv is None else argv
    from hemo_ros.importers.shipped import REPO
    write_adult(Path(args[0]) if args else REPO / 'config' / 'cases')
    return 0


if __name__ == '__main__':
    sys.exit(main())
