"""svZeroDSolver's closed loop, imported and run by hemo-sim, against svZeroDSolver itself.

The deck (test/data/svzerod/, Regazzoni et al. 2022 parameters) is run by the ``svzerodsolver``
command of svzerod 3.2 and by ``hemo-sim import-svzerod`` + ``hemo-sim run --cycles 3`` from the
same initial state over the same instants. Tolerance 0.5 % RMS of each signal's range (the
issue's): two second-order integrators (generalized-alpha there, BDF2 here) at the deck's 1 ms
step, measured to agree within 0.013 % on pressures and volumes and 0.4 % on the aortic-valve
flow, whose opening and closing are the stiffest instants.
"""
from __future__ import annotations

import csv
import json
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np
import pytest

from hemo_ros.case import case_from_dict, load_case
from hemo_ros.cli import main
from hemo_ros.importers.svzerod import import_svzerod, svzerod_case_dict
from hemo_ros.patient.model import build_model

DECK = Path(__file__).parents[1] / 'data' / 'svzerod' / 'closed_loop_two_hill.json'
SVZEROD = shutil.which('svzerodsolver', path=str(Path(sys.executable).parent))
TOLERANCE = 0.5          # [% of the signal's range], RMS over the last beat

#: (svZeroDSolver output name, hemo-sim column)
PAIRS = (('pressure:LV:AV', 'LV/p'), ('Vc:LV', 'LV/V'), ('pressure:AV:AR_SYS', 'AR_SYS/p'),
         ('flow:AV:AR_SYS', 'AR_SYS/q'), ('Vc:RV', 'RV/V'), ('pressure:PV:AR_PUL', 'AR_PUL/p'))


def _svzerod_result(tmp_path: Path) -> dict[str, np.ndarray]:
    out = tmp_path / 'svzerod.csv'
    subprocess.run([SVZEROD, str(DECK), str(out)], check=True, capture_output=True)
    series: dict[str, list] = {}
    with open(out) as f:
        for row in csv.DictReader(f):
            series.setdefault(row['name'], []).append((float(row['time']), float(row['y'])))
    return {k: np.array(v) for k, v in series.items()}


@pytest.mark.skipif(SVZEROD is None, reason='svzerodsolver (svzerod 3.2) is not installed')
def test_closed_loop_matches_svzerodsolver(tmp_path):
    ref = _svzerod_result(tmp_path)
    case, out = tmp_path / 'loop.yaml', tmp_path / 'loop.csv'
    assert main(['import-svzerod', str(DECK), '-o', str(case)]) == 0
    assert main(['run', str(case), '--cycles', '3', '--out', str(out),
                 '--probe', 'LV', '--probe', 'AR_SYS']) == 0
    with open(out) as f:
        header = f.readline().strip().split(',')
    data = np.loadtxt(out, delimiter=',', skiprows=1)
    assert {'LV/p', 'LV/V', 'AR_SYS/p', 'AR_SYS/q'} <= set(header)
    for name, column in PAIRS:
        t, y = ref[name][:, 0], ref[name][:, 1]
        ours = np.interp(t, data[:, 0], data[:, header.index(column)])
        rms = 100.0 * np.sqrt(np.mean((ours - y) ** 2)) / np.ptp(y)
        assert rms < TOLERANCE, f'{column} vs {name}: {rms:.3f} % RMS of range'


def test_import_maps_blocks_nodes_and_initial_state():
    deck = json.loads(DECK.read_text())
    case = import_svzerod(DECK)
    circ = case.circulation
    valves = {v.name: (v.upstream, v.downstream) for v in circ.valves}
    assert valves == {'MV': ('LA', 'LV'), 'AV': ('LV', 'AR_SYS'), 'TV': ('RA', 'RV'),
                      'PV': ('RV', 'AR_PUL')}
    comps = {c.name: c for c in circ.compartments}
    assert comps['AR_SYS'].downstream == 'VEN_SYS' and comps['VEN_SYS'].downstream == 'RA'
    ic = deck['initial_condition']
    assert comps['AR_SYS'].initial_pressure == ic['pressure:AV:AR_SYS']
    assert comps['AR_SYS'].initial_flow == ic['flow:AR_SYS:J0']
    lv = next(c for c in circ.chambers if c.name == 'LV')
    assert lv.initial_volume == ic['Vc:LV'] and lv.side == 'left'
    period = deck['simulation_parameters']['cardiac_period']
    assert case.solver.dt == pytest.approx(period / 688)


def test_dumped_case_loads_back_equal(tmp_path):
    case = import_svzerod(DECK)
    out = tmp_path / 'loop.yaml'
    assert main(['import-svzerod', str(DECK), '-o', str(out)]) == 0
    again = load_case(out)
    assert again.circulation == case.circulation and again.solver == case.solver


def test_closed_loop_conserves_blood_volume():
    """No sink: chamber + compartment volume constant to round-off over 100 beats."""
    model = build_model(import_svzerod(DECK))
    v0 = model.blood_volume()
    drift = 0.0
    for _ in range(100 * 688):
        model.step()
        drift = max(drift, abs(model.blood_volume() - v0))
    assert drift < 1e-9 * v0


@pytest.mark.parametrize('change, field', [
    ({'type': 'ResistanceBC'}, 'boundary_conditions'),
    ({'activation': 'half_cosine'}, 'activation_function.type'),
])
def test_unsupported_deck_is_refused_naming_the_field(tmp_path, change, field):
    deck = json.loads(DECK.read_text())
    if 'type' in change:
        deck['boundary_conditions'] = [{'bc_name': 'OUT', 'bc_type': 'RESISTANCE'}]
    else:
        deck['chambers'][0]['activation_function']['type'] = change['activation']
    path = tmp_path / 'deck.json'
    path.write_text(json.dumps(deck))
    with pytest.raises(ValueError, match=field.replace('.', r'\.')):
        svzerod_case_dict(path)


def _heart_on_bifurcation(**change) -> dict:
    """The deck's heart and lungs feeding the 3-vessel aortic bifurcation of default.yaml."""
    from hemo_ros.case import read_yaml
    d = read_yaml((Path(__file__).parents[2] / 'config' / 'cases' / 'default.yaml').read_text())
    circ = svzerod_case_dict(DECK)['circulation']
    circ['compartments'] = [c for c in circ['compartments'] if c['name'] != 'AR_SYS']
    circ['valves'][1]['downstream'] = 'parent'
    circ.update(drain='VEN_SYS', probes=['LV', 'VEN_SYS'])
    d.pop('inlets')
    for o in d['outlets']:
        o.update(R1=1.0e7, R2=1.9e8, C=3.4e-9)
    d.update(circulation=circ, **change)
    return d


@pytest.mark.parametrize('change, field', [
    ({'outlets': [{'vessel': 'd1', 'type': 'resistance', 'R1': 1e8},
                  {'vessel': 'd2', 'type': 'windkessel3', 'R1': 1e7, 'R2': 1.9e8, 'C': 3e-9}]},
     r"outlets\[0\] \(name 'd1'\)\.type"),
    ({'inlets': [{'vessel': 'parent', 'type': 'flow', 'table': [[0, 0], [0.5, 1e-4],
                                                              [0.7, 0], [1.1, 0]]}]},
     'takes no inlets'),
])
def test_heart_case_refuses_open_boundaries(change, field):
    with pytest.raises(ValueError, match=field):
        case_from_dict(_heart_on_bifurcation(**change))


def test_heart_and_arteries_conserve_blood_volume_over_100_beats():
    """Heart, lungs, veins and a 1D tree in one system: total volume constant over 100 beats.

    The 1D vessels' ends are not exactly conservative (their mass rows become characteristic
    compatibility rows), so the bound is the discretisation's, measured at 5.4e-6 ml over
    5 beats at 5 ms BDF2 on 1.42 l: 1e-3 ml over 100 beats.
    """
    d = _heart_on_bifurcation()
    d['solver'].update(dt=0.005, time_scheme='bdf2', initial_pressure=9000.0)
    model = build_model(case_from_dict(d))
    v0, worst = model.blood_volume(), 0.0
    steps = round(100 * model.period / model.dt)
    for _ in range(steps):
        model.step()
        worst = max(worst, abs(model.blood_volume() - v0))
    assert model.beat_index >= 99
    assert worst < 1.0e-9, f'volume drifted by {worst * 1e6:.2e} ml'
