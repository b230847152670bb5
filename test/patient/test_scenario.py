"""Scenarios on a running patient: parsing and refusal, actions, stenosis, variability, reflex."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import Probe, load_case
from hemo_ros.importers.svoned import import_svoned_stenoses
from hemo_ros.oned.lesions import young_tsai_loss
from hemo_ros.patient.model import build_model
from hemo_ros.patient.scenario import load_scenario, parse_live_action, scenario_from_dict
from hemo_ros.patient.scenario_player import beat_averages, run_scenario
from hemo_ros.patient.vitals import foot_to_foot_pwv

from cases1d import reference_file

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ROOT / 'config' / 'cases' / 'default.yaml'


def default_case(probes=None):
    case = load_case(DEFAULT)
    return case if probes is None else dataclasses.replace(case, probes=probes)


def play(case, actions, duration, **extra):
    sim = build_model(case)
    run = run_scenario(sim, scenario_from_dict({'actions': actions, **extra}, case), duration)
    return sim, run, beat_averages(run)


def test_heart_rate_ramp_then_resistance_doubling():
    """The issue's scenario: [{at: 10, heart_rate: 1.5, ramp: 5}, {at: 30, resistance: 2}]."""
    case = default_case()
    sim, run, (starts, periods, means) = play(
        case, [{'at': 10, 'heart_rate': 1.5, 'ramp': 5}, {'at': 30, 'resistance': 2.0}], 50.0)
    T0 = case.inlets[0].period
    assert run.t[0] == 0.0 and run.t[-1] == pytest.approx(50.0)   # the whole run from t = 0
    before, after = periods[starts < 10.0], periods[(starts > 15.0)]
    np.testing.assert_allclose(before, T0, rtol=1e-9)
    # beats end on a step: each period is within one step (5 ms) of T0 / 1.5
    np.testing.assert_allclose(after, T0 / 1.5, atol=sim.dt + 1e-9)
    assert abs(np.mean(after[-20:]) - T0 / 1.5) < 0.2 * sim.dt
    # heart rate in between: monotonic ramp
    ramp = periods[(starts >= 10.0) & (starts <= 15.0)]
    assert np.all(np.diff(ramp) < 0) and ramp[0] < T0
    k = run.probe_names.index('aorta_mid')
    p_before = means[(starts > 25.0) & (starts < 30.0 - T0), k, 0].mean()
    p_end = means[-1, k, 0]
    assert p_end >= 1.5 * p_before      # measured 1.97x (37.48 vs 18.97 kPa)


def test_stenosis_on_default_bifurcation():
    """95 % stenosis mid d1 at t = 10: d1's mean flow falls, d2's rises, d1's drop grows."""
    probes = (Probe('d1_in', 'd1', 0.0), Probe('d1_out', 'd1', 1.0), Probe('d1_mid', 'd1', 0.5),
              Probe('d2_mid', 'd2', 0.5))
    stenosis = {'vessel': 'd1', 'at': 0.5, 'length': 0.02, 'area_reduction': 0.95}
    _, run, (starts, _, means) = play(default_case(probes), [{'at': 10, 'stenosis': stenosis}],
                                      25.0)
    pre = means[np.flatnonzero(starts < 10.0)[-1]]
    post = means[-1]
    q_d1, q_d2 = (pre[2, 1], post[2, 1]), (pre[3, 1], post[3, 1])
    drop = (pre[0, 0] - pre[1, 0], post[0, 0] - post[1, 0])
    assert q_d1[1] < 0.97 * q_d1[0]             # measured -6.1 %
    assert q_d2[1] > 1.03 * q_d2[0]             # measured +5.9 %
    assert drop[1] > 100.0 * drop[0]            # measured 4.2 Pa -> 1525 Pa (11 mmHg)


STENOSIS_DECK = 'xiao2014_svOneDSolver/svOneD_tube_stenosis_r.in'


def steady_tube(probes, deck_path=None):
    """The stenosis deck imported (case, stenosis actions), BDF2: the near-rigid wall
    (Olufsen k1 = 1e15 dyn/cm^2) rings undamped under Crank-Nicolson."""
    case, actions = import_svoned_stenoses(deck_path or reference_file(STENOSIS_DECK))
    return dataclasses.replace(case, probes=probes, solver=dataclasses.replace(
        case.solver, time_scheme='bdf2')), actions


def test_stenosis_matches_svonedsolver_steady_deck():
    """svOneD_tube_stenosis_r.in at steady flow against the deck's Young-Tsai closed form.

    The deck's 10 cm seg1 has area S1 = S0/2 with the STENOSIS minor loss. Imported, seg1
    keeps S0 and the stenosis action over its whole length (area_reduction 1 - S1/S0) gives
    the loss. The deck's formula (in its comments): K = 2 (Kv/Re0 + Kt/2 (S0/S1 - 1)^2)
    (S1/S0)^2, dP = K/2 rho (Q/S1)^2, La = 0.83 L + 1.64 D1, Kv = 32 La/D0 (S0/S1)^2,
    Kt = 1.52: 130.58 dyn/cm^2 = 13.058 Pa (svOneDSolver itself: 13.0572 Pa across seg1,
    bench/svoned_stenosis.py).
    """
    probes = (Probe('in', 'seg0', 0.0), Probe('s_in', 'seg1', 0.0), Probe('s_out', 'seg1', 1.0),
              Probe('out', 'seg2', 1.0))
    case, actions = steady_tube(probes)
    st = actions[0]['stenosis']
    assert (st['vessel'], st['at'], st['area_reduction']) == ('seg1', 0.5, 0.5)
    L = case.vessels[1].length
    assert st['length'] == L
    sim = build_model(case)
    run = run_scenario(sim, scenario_from_dict({'actions': actions}, case), 2.0)
    p = run.values[-1, :, 0]
    q = run.values[-1, 0, 1]
    mu, rho = case.blood.viscosity, case.blood.density
    A0 = np.pi * case.vessels[1].radius_proximal ** 2
    A1 = (1.0 - st['area_reduction']) * A0
    D0, D1 = np.sqrt(4 * A0 / np.pi), np.sqrt(4 * A1 / np.pi)
    Kv = 32 * (0.83 * L + 1.64 * D1) / D0 * (A0 / A1) ** 2
    Re0 = D0 * q / A0 / (mu / rho)
    K = 2 * (Kv / Re0 + 1.52 / 2 * (A0 / A1 - 1) ** 2) * (A1 / A0) ** 2
    dp_deck = K / 2 * rho * (q / A1) ** 2
    assert dp_deck == pytest.approx(13.0576, rel=1e-4)       # the deck's 130.5759 dyn/cm^2
    poiseuille = 8 * np.pi * mu * L / A0 ** 2 * q              # each 10 cm segment at S0
    # measured: stenosis drop 13.05756 Pa against 13.05759 (2e-6 relative)
    assert p[1] - p[2] - poiseuille == pytest.approx(dp_deck, rel=1e-4)
    assert young_tsai_loss(q, A0, 1 - A1 / A0, L, mu, rho) == pytest.approx(dp_deck, rel=1e-12)
    # inlet: outlet R q + three Poiseuille segments + the loss (deck: two, its seg1 replaced)
    assert p[0] == pytest.approx(p[3] + 3 * poiseuille + dp_deck, rel=1e-6)


def test_hemorrhage_draws_its_rate_at_steady_flow():
    """At steady flow the outlet carries the inflow minus the haemorrhage, exactly."""
    case, _ = steady_tube((Probe('in', 'seg0', 0.0), Probe('out', 'seg2', 1.0)))
    rate = 1.5e-5
    sim = build_model(case)
    run = run_scenario(sim, scenario_from_dict(
        {'actions': [{'at': 0.0, 'hemorrhage': {'vessel': 'seg1', 'rate': rate}}]}, case), 2.0)
    q_in, q_out = run.values[-1, 0, 1], run.values[-1, 1, 1]
    assert q_in - q_out == pytest.approx(rate, rel=1e-6)


def test_outlet_resistance_and_stiffness_actions():
    """Resistance x3 on d1 alone moves flow to d2; walls 2x stiffer: PWV x sqrt(2)."""
    probes = (Probe('aorta_in', 'parent', 0.0), Probe('d1_mid', 'd1', 0.5),
              Probe('d2_mid', 'd2', 0.5), Probe('d1_out', 'd1', 1.0))
    _, run, (starts, _, means) = play(
        default_case(probes), [{'at': 8, 'resistance': {'outlets': ['d1'], 'factor': 3.0}}], 20.0)
    pre, post = means[np.flatnonzero(starts < 8.0)[-1]], means[-1]
    assert post[1, 1] < 0.8 * pre[1, 1] and post[2, 1] > 1.1 * pre[2, 1]
    # stiffness x2 ramped over 2 s: the tube law at the probe (a node: p and A exact there)
    # is p = p_ref + k (sqrt(A/A0) - 1) with k doubled, and the pulse travels faster
    case = default_case(probes)
    _, run, (starts, periods, _) = play(case, [{'at': 8, 'stiffness': 2.0, 'ramp': 2}], 16.0)
    p, A = run.values[:, 1, 0], run.values[:, 1, 2]
    A0 = np.pi * case.vessels[1].radius_proximal ** 2
    p_ref = case.vessels[1].wall.reference_pressure        # radius given at this pressure
    k = (p - p_ref) / (np.sqrt(A / A0) - 1.0)
    # to the Newton tolerance (newton_tol 1e-6 on the scaled wall-law rows): measured 2e-7
    # (points within 500 Pa of p_ref left out: there k is a ratio of two small numbers)
    far = np.abs(p - p_ref) > 500.0
    np.testing.assert_allclose(k[(run.t > 10.0) & far], 2.0 * k[(run.t < 8.0) & far].mean(),
                               rtol=1e-5)
    distance = case.vessels[0].length + case.vessels[1].length
    transit = []
    for a, T in ((starts[starts < 8.0][-1], periods[0]), (starts[-1], periods[-1])):
        m = (run.t >= a) & (run.t < a + T)
        transit.append(distance / foot_to_foot_pwv(run.t[m], run.values[m, 0, 0],
                                                   run.values[m, 3, 0], distance))
    assert transit[1] < transit[0]


def test_inlet_waveform_and_stroke_volume_actions(tmp_path):
    """A new inlet file (the case's cycle x 1.2) and a stroke-volume factor change the flow."""
    case = default_case((Probe('in', 'parent', 0.0),))
    inlet = case.inlets[0]
    np.savetxt(tmp_path / 'flow.txt', np.column_stack([inlet.t, 1.2 * np.array(inlet.values)]))
    (tmp_path / 's.yaml').write_text('actions:\n  - {at: 3, inlet_waveform: flow.txt}\n'
                                     '  - {at: 9, stroke_volume: 0.5}\n')
    sc = load_scenario(tmp_path / 's.yaml', case)
    sim = build_model(case)
    run = run_scenario(sim, sc, 14.0)
    starts, _, means = beat_averages(run)
    q0 = means[1, 0, 1]       # the inlet probe: flow = the inlet waveform (beat 0 starts at rest)
    q_wave = means[np.flatnonzero(starts < 9.0)[-1], 0, 1]
    assert q_wave == pytest.approx(1.2 * q0, rel=1e-6)
    assert means[-1, 0, 1] == pytest.approx(0.6 * q0, rel=1e-6)


@pytest.mark.parametrize('doc, field', [
    ({'actions': [{'at': 1, 'heartrate': 1.2}]}, 'actions[0].heartrate'),
    ({'actions': [{'at': -1, 'heart_rate': 1.2}]}, 'actions[0].at'),
    ({'actions': [{'at': 5, 'heart_rate': 1.2}, {'at': 2, 'resistance': 2}]}, 'actions[1].at'),
    ({'actions': [{'at': 1, 'heart_rate': 9.0}]}, 'actions[0].heart_rate'),
    ({'actions': [{'at': 1, 'resistance': 0}]}, 'actions[0].resistance'),
    ({'actions': [{'at': 1, 'resistance': {'outlets': ['parent'], 'factor': 2}}]},
     'actions[0].resistance.outlets[0]'),
    ({'actions': [{'at': 1, 'stiffness': {'vessel': 'aorta', 'factor': 2}}]},
     'actions[0].stiffness.vessel'),
    ({'actions': [{'at': 1, 'hemorrhage': {'vessel': 'd1', 'rate': -1e-6}}]},
     'actions[0].hemorrhage.rate'),
    ({'actions': [{'at': 1, 'stenosis': {'vessel': 'd3', 'at': 0.5, 'length': 0.01,
                                         'area_reduction': 0.5}}]}, 'actions[0].stenosis.vessel'),
    ({'actions': [{'at': 1, 'stenosis': {'vessel': 'd1', 'at': 0.5, 'length': 0.01,
                                         'area_reduction': 1.0}}]},
     'actions[0].stenosis.area_reduction'),
    ({'actions': [{'at': 1, 'stenosis': {'vessel': 'd1', 'at': 0.99, 'length': 0.02,
                                         'area_reduction': 0.5}}]}, 'actions[0].stenosis.length'),
    ({'actions': [{'at': 1, 'inlet_waveform': 'missing.txt'}]}, 'actions[0].inlet_waveform.file'),
    ({'actions': [{'at': 1, 'heart_rate': 1.2, 'resistance': 2}]}, 'actions[0]'),
    ({'actions': [{'heart_rate': 1.2}]}, 'actions[0].at'),
    ({'variability': {'sdnn': 2.0}}, 'variability.sdnn'),
    ({'baroreflex': {'probe': 'nowhere'}}, 'baroreflex.probe'),
    ({'action': []}, 'action'),
])
def test_bad_scenarios_are_refused_naming_the_field(doc, field):
    with pytest.raises(ValueError) as err:
        scenario_from_dict(doc, default_case(), 'bad.yaml')
    assert f'bad.yaml: {field}:' in str(err.value) and 'Fix:' in str(err.value)


def test_live_actions_parse_json_and_refuse_bad_ones():
    case = default_case()
    a = parse_live_action('{"resistance": 2.0}', case)
    assert a.kind == 'resistance' and a.value.factor == 2.0 and a.at is None
    assert parse_live_action('{stenosis: {vessel: d1, at: 0.5, length: 0.02, '
                             'area_reduction: 0.5}, ramp: 3}', case).ramp == 3.0
    for bad in ('{"resistance": "two"}', '[1, 2]', '{"resistance": 2.0', '{"pace": 1}'):
        with pytest.raises(ValueError, match='scenario/action'):
            parse_live_action(bad, case)


@pytest.mark.parametrize('text, words', [
    ('[' * 1100 + ']' * 1100, 'nested deeper than'),                 # was a RecursionError
    ('a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n'
     'c: [*b, *b, *b, *b, *b, *b, *b, *b, *b]\n', 'alias *a is not accepted'),   # alias bomb
    ('{"resistance": 2.0, "resistance": 3.0}', "key 'resistance' is given twice"),
    ('{"inlet_waveform": "/etc/hostname"}', 'a live action cannot name a file'),
    ('{"inlet_waveform": {"file": "/dev/zero"}}', 'a live action cannot name a file'),
    ('{"inlet_waveform": {"table": [[0, 1e-4], [0.3, 2e-4], [0.6, 1.5e-4], [1.0, 1e-4]]}, "x": "'
     + 'y' * 70000 + '"}', 'more than 65536 bytes'),
])
def test_live_actions_are_data_only_and_refused_with_a_clear_error(text, words):
    case = default_case()
    with pytest.raises(ValueError, match='scenario/action') as err:
        parse_live_action(text, case)
    assert words in str(err.value) and 'Fix' in str(err.value) and len(str(err.value)) < 2000


def test_an_inline_waveform_table_is_accepted_live():
    table = '[[0, 1e-4], [0.3, 2e-4], [0.6, 1.5e-4], [1.0, 1e-4]]'
    a = parse_live_action(f'{{"inlet_waveform": {{"table": {table}}}}}', default_case())
    assert a.kind == 'inlet_waveform' and a.value.period == 1.0


@pytest.mark.parametrize('name', ['/etc/hostname', '../outside.txt', '/dev/zero', 'sub'])
def test_scenario_waveform_files_come_from_the_scenario_folder_only(tmp_path, name):
    (tmp_path / 'outside.txt').write_text('0 1e-4\n1 1e-4\n')
    folder = tmp_path / 'sc'
    (folder / 'sub').mkdir(parents=True)
    (folder / 's.yaml').write_text(f'actions:\n  - {{at: 1, inlet_waveform: "{name}"}}\n')
    with pytest.raises(ValueError, match=r'actions\[0\]\.inlet_waveform\.file') as err:
        load_scenario(folder / 's.yaml', default_case())
    assert "scenario's folder" in str(err.value)


@pytest.mark.parametrize('content, words', [
    (b'\xff\xfe\x00binary', 'cannot read the scenario file'),
    (b'a: &x [1, 2]\nactions: *x\n', 'alias *x is not accepted'),
])
def test_a_bad_scenario_file_is_named_in_the_error(tmp_path, content, words):
    (tmp_path / 'bad.yaml').write_bytes(content)
    with pytest.raises(ValueError, match='bad.yaml') as err:
        load_scenario(tmp_path / 'bad.yaml', default_case())
    assert words in str(err.value) and len(str(err.value)) < 2000


def test_the_shipped_example_scenario_loads():
    sc = load_scenario(ROOT / 'config' / 'scenarios' / 'exercise_then_bleed.yaml', default_case())
    assert sc.actions and sc.variability is not None and sc.baroreflex is not None


def test_cli_scenario_run_writes_the_whole_run(tmp_path, capsys):
    from hemo_ros.cli import main
    from hemo_ros.io.cycles import read_cycle_csv
    s = tmp_path / 's.yaml'
    s.write_text('actions:\n  - {at: 1.0, resistance: 2.0}\n')
    out = tmp_path / 'run.csv'
    assert main(['run', str(DEFAULT), '--scenario', str(s), '--duration', '3.3',
                 '--out', str(out)]) == 0
    cols, data = read_cycle_csv(out)
    assert cols[:4] == ['t', 'aorta_mid/p', 'aorta_mid/q', 'aorta_mid/A']
    np.testing.assert_allclose(data[:, 0], np.arange(data.shape[0]) * 0.005, atol=1e-9)
    assert data[-1, 0] == pytest.approx(3.3)
    assert 'resistance x2 from the next beat' in capsys.readouterr().err
    s.write_text('actions:\n  - {at: 1.0, resistance: {outlets: [parent], factor: 2}}\n')
    assert main(['run', str(DEFAULT), '--scenario', str(s), '--duration', '3',
                 '--out', str(tmp_path / 'bad.csv')]) == 1
    assert 'actions[0].resistance.outlets[0]' in capsys.readouterr().err
    assert not (tmp_path / 'bad.csv').exists()


def test_coupled_model_plays_scales_and_refuses_lesions(tmp_path, capsys):
    """A network with an axisymmetric vessel: heart rate and resistance play, a stenosis is
    refused before the run (it needs the 1D model's residual terms)."""
    from hemo_ros.cli import main
    cases = ROOT / 'config' / 'cases'
    text = (cases / 'aortic_bifurcation.yaml').read_text().replace(
        '  - name: parent\n', '  - name: parent\n    model: axisymmetric\n'
        '    radial_elements: 4\n', 1)
    case = tmp_path / 'ibif_axi.yaml'
    case.write_text(text)
    (tmp_path / 'data').symlink_to(cases / 'data')
    s = tmp_path / 's.yaml'
    s.write_text('actions:\n  - {at: 0.2, heart_rate: 1.2}\n  - {at: 0.3, resistance: 1.5}\n')
    assert main(['run', str(case), '--scenario', str(s), '--duration', '1.2', '--dt', '5e-3',
                 '--out', str(tmp_path / 'a.csv')]) == 0
    s.write_text('actions:\n  - {at: 0.2, stenosis: {vessel: d1, at: 0.5, length: 0.02, '
                 'area_reduction: 0.5}}\n')
    assert main(['run', str(case), '--scenario', str(s), '--duration', '1.2', '--dt', '5e-3',
                 '--out', str(tmp_path / 'b.csv')]) == 1
    assert 'actions need a 1D network model' in capsys.readouterr().err


def test_live_action_applies_from_the_next_beat():
    """A pushed action (as from scenario/action) waits for the next beat start."""
    from hemo_ros.patient.scenario import Scenario
    from hemo_ros.patient.scenario_player import ScenarioPlayer
    case = default_case()
    sim = build_model(case)
    player = ScenarioPlayer(Scenario(), sim)
    seen = []
    while sim.t < 4.0:
        if abs(sim.t - 2.5) < 1e-9:
            player.push(parse_live_action('{"resistance": 2.0, "ramp": 0}', case))
            player.push(parse_live_action('{"hemorrhage": {"vessel": "d2", "rate": 1e-6}}', case))
        player.before_step()
        seen.append((sim.t, sim.resistance_scales()['d1'], sim.mass_sink.sum()))
        sim.step()
    t, r, sink = map(np.array, zip(*seen))
    boundary = 3 * case.inlets[0].period          # the first beat start after t = 2.5 s
    assert np.all(r[t < boundary - 0.006] == 1.0) and np.all(r[t >= boundary - 1e-9] == 2.0)
    np.testing.assert_allclose(sink[t >= boundary - 1e-9], 1e-6, rtol=1e-12)
    assert np.all(sink[t < boundary - 0.006] == 0.0)


def test_scenario_times_count_from_a_shifted_start():
    """The node shifts a file's times by the model time at going live (after settling)."""
    from hemo_ros.patient.scenario import scenario_from_dict
    from hemo_ros.patient.scenario_player import ScenarioPlayer
    case = default_case()
    sim = build_model(case)
    player = ScenarioPlayer(scenario_from_dict({'actions': [{'at': 0.3, 'resistance': 2.0}]},
                                               case), sim)
    for _ in range(round(1.0 / sim.dt)):          # 1 s of settling, outside the player
        sim.step()
    player.shift_times(sim.t)
    seen = []
    while sim.t < 1.0 + 2 * case.inlets[0].period:
        player.before_step()
        seen.append((sim.t, sim.resistance_scales()['d1']))
        sim.step()
    t, r = map(np.array, zip(*seen))
    assert np.all(r[t < 1.3 - 1e-9] == 1.0)          # not at 0.3 s of model time
    assert r[-1] == 2.0                              # but from the beat after 1.0 + 0.3 s


def test_issue_scenario_with_vitals_csv(tmp_path):
    """The issue's check through the CLI: heart rate x1.5 ramped from 10 s over 5 s, outlet
    resistances doubled at 30 s, 50 s of the default case with --vitals."""
    from hemo_ros.cli import main
    from hemo_ros.io.cycles import read_cycle_csv
    s = tmp_path / 's.yaml'
    s.write_text('actions: [{at: 10, heart_rate: 1.5, ramp: 5}, {at: 30, resistance: 2.0}]\n')
    vit = tmp_path / 'v.csv'
    assert main(['run', str(DEFAULT), '--scenario', str(s), '--duration', '50',
                 '--out', str(tmp_path / 'run.csv'), '--vitals', str(vit)]) == 0
    cols, v = read_cycle_csv(vit)
    col = {c: v[:, i] for i, c in enumerate(cols)}
    rate0 = 1.0 / load_case(DEFAULT).inlets[0].period
    start, hr, mean = col['t_start'], col['heart_rate'], col['aorta_mid/mean']
    assert hr[start < 10.0] == pytest.approx(rate0, rel=1e-6)
    # after the ramp every beat is 1.5x (to the 5 ms step a beat is rounded to)
    assert hr[(start > 16.0) & (start < 30.0)] == pytest.approx(1.5 * rate0, rel=0.01)
    before = mean[(start > 20.0) & (col['t_end'] < 30.0)][-1]
    assert mean[start > 45.0].min() >= 1.5 * before
    # each row is its beat of the run CSV: extremes to round-off
    rcols, run = read_cycle_csv(tmp_path / 'run.csv')
    p = run[:, rcols.index('aorta_mid/p')]
    for row in range(0, len(start), 7):
        m = (run[:, 0] >= start[row] - 1e-9) & (run[:, 0] < col['t_end'][row] - 1e-9)
        assert col['aorta_mid/systolic'][row] == pytest.approx(p[m].max(), rel=1e-12)
        assert col['aorta_mid/diastolic'][row] == pytest.approx(p[m].min(), rel=1e-12)


@pytest.mark.parametrize('text', [
    '{"resistance": 1.01}', '{"hemorrhage": {"vessel": "cca", "rate": 1e-6}, "at": 2}',
    '{"inlet_waveform": {"t": [0, 0.5, 1], "values": [0, 1e-5, 0]}}', '7.0e5', '"x"',
    '{"rate": NaN}', 'resistance: 2', '{"a": 1, "a": 2}', '[' * 40 + ']' * 40,
    '[' * 3000 + ']' * 3000, '{"a": [1, {"b": [2, 3]}]}'])
def test_a_message_reads_as_the_yaml_loader_reads_it(text):
    """The JSON fast path of scenario/action gives the YAML loader's data, or its refusal."""
    import yaml

    from hemo_ros.case import read_yaml
    from hemo_ros.patient.scenario import read_message
    try:
        expected = read_yaml(text)
    except yaml.YAMLError as err:
        with pytest.raises(type(err)):
            read_message(text)
        return
    assert read_message(text) == expected
