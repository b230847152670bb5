"""Case files: shipped cases load, malformed input names its field, dump/load round-trips.

The error tests assert that the message names the file, the field path and a fix, which is
the contract of docs/case-file.md; the shipped-case tests compare with values stated in the
papers (Boileau et al. 2015, Xiao et al. 2014) as quoted in shared/reference/README.md.
"""
import copy
from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import Blood, case_from_dict, dump_case, load_case, read_yaml, without_source

ROOT = Path(__file__).resolve().parents[2]
CASES = sorted((ROOT / 'config' / 'cases').glob('*.yaml'))


def _table(period=1.0, n=8):
    t = np.linspace(0.0, period, n + 1)
    q = 5e-6 + 3e-6 * np.sin(2 * np.pi * t / period)
    return np.column_stack([t, q]).tolist()


def _vessel(name, source, target, radius=3e-3):
    return {'name': name, 'source': source, 'target': target, 'length': 0.1,
            'radius': radius, 'elements': 10,
            'wall': {'type': 'linear_elastic', 'E': 7.0e5, 'thickness': 3.0e-4}}


def _wk(vessel):
    return {'vessel': vessel, 'type': 'windkessel3', 'R1': 6.8e7, 'C': 3.7e-10, 'R2': 3.1e9}


def single():
    return {'name': 'single', 'vessels': [_vessel('cca', 1, 2)],
            'inlets': [{'vessel': 'cca', 'table': _table()}], 'outlets': [_wk('cca')],
            'probes': [{'name': 'mid', 'vessel': 'cca', 'at': 0.5}]}


def bifurcation():
    return {'name': 'bif', 'vessels': [_vessel('parent', 1, 2, 7.6e-3), _vessel('d1', 2, 3),
                                       _vessel('d2', 2, 4)],
            'inlets': [{'vessel': 'parent', 'table': _table()}],
            'outlets': [_wk('d1'), _wk('d2')]}


# ---- shipped cases ---------------------------------------------------------------------

def test_cases_are_shipped():
    names = {p.stem for p in CASES}
    assert {'common_carotid', 'upper_thoracic_aorta', 'aortic_bifurcation', 'default',
            'adan56', 'adan56_live', 'matthys37', 'circle_of_willis'} <= names


@pytest.mark.parametrize('path', CASES, ids=[p.stem for p in CASES])
def test_shipped_case_loads(path):
    case = load_case(path)
    assert case.source_path == str(path)
    assert case.vessels and (case.inlets or case.circulation) and case.outlets and case.probes
    for inlet in case.inlets:
        assert inlet.t[0] == 0.0 and inlet.period == inlet.t[-1]
        # one closed cycle: first and last samples agree (the tables are periodic)
        assert inlet.values[0] == pytest.approx(inlet.values[-1], rel=1e-9)
    assert case.description


@pytest.mark.parametrize('path', CASES, ids=[p.stem for p in CASES])
def test_shipped_case_round_trip(path, tmp_path):
    case = load_case(path)
    out = tmp_path / path.name
    dump_case(case, out)
    assert without_source(load_case(out)) == without_source(case)


def _mean_flow(case):
    t, q = np.array(case.inlets[0].t), np.array(case.inlets[0].values)
    return np.trapezoid(q, t) / case.inlets[0].period


@pytest.mark.parametrize('name, mean, period', [
    # Mean inflow and period quoted in shared/reference/README.md (Boileau 2015 benchmarks):
    # CCA 6.50 ml/s (T = 1.1 s), iliac bifurcation 7.985 ml/s (T = 1.1 s). Resampling the
    # piecewise-linear source on 256 intervals changes the mean by far less than the 0.2 %
    # tolerance (the quoted values have 3-4 digits).
    ('common_carotid', 6.50e-6, 1.1), ('aortic_bifurcation', 7.985e-6, 1.1),
    ('default', 7.985e-6, 1.1)])
def test_benchmark_inflow(name, mean, period):
    case = load_case(ROOT / 'config' / 'cases' / f'{name}.yaml')
    assert case.inlets[0].period == pytest.approx(period)
    assert _mean_flow(case) == pytest.approx(mean, rel=2e-3)


def test_common_carotid_paper_values():
    case = load_case(ROOT / 'config' / 'cases' / 'common_carotid.yaml')
    (v,) = case.vessels
    assert (v.length, v.radius_proximal, v.wall.thickness, v.wall.E) == (0.126, 3e-3, 3e-4, 7e5)
    assert v.profile.gamma == 2.0 and v.wall.reference_pressure == 1.09e4
    o = case.outlets[0]
    assert (o.R1, o.C, o.R2) == (2.4875e8, 1.7529e-10, 1.8697e9)


def test_bifurcation_probes_match_reference_files():
    case = load_case(ROOT / 'config' / 'cases' / 'aortic_bifurcation.yaml')
    probes = {p.name: (p.vessel, p.at) for p in case.probes}
    assert probes == {'aorta_mid': ('parent', 0.5), 'junction': ('parent', 1.0),
                      'iliac_mid': ('d1', 0.5)}


# ---- valid inputs ----------------------------------------------------------------------

def test_defaults_and_element_length():
    d = single()
    del d['probes']
    v = d['vessels'][0]
    del v['elements']
    v['element_length'] = 0.03          # 0.1 m / 0.03 m -> 4 elements
    case = case_from_dict(d)
    assert case.probes == ()            # no probes unless the file lists them
    assert case.vessels[0].elements == 4
    assert case.blood == Blood() and case.vessels[0].wall.poisson == 0.5
    assert case.vessels[0].source == '1' and case.solver.theta == 0.5


def test_wall_and_profile_defaults_merge():
    d = bifurcation()
    d['wall_defaults'] = {'type': 'linear_elastic', 'reference_pressure': 1.0e4,
                          'thickness': 5e-4}
    d['profile_defaults'] = {'type': 'polynomial', 'gamma': 2}
    del d['vessels'][1]['wall']['thickness']
    d['vessels'][2]['profile'] = {'type': 'flat'}
    case = case_from_dict(d)
    assert [v.wall.reference_pressure for v in case.vessels] == [1e4] * 3
    assert case.vessels[1].wall.thickness == 5e-4 and case.vessels[0].wall.thickness == 3e-4
    assert [v.profile.kind for v in case.vessels] == ['polynomial', 'polynomial', 'flat']


def test_inlet_file_is_relative_to_case_file(tmp_path):
    (tmp_path / 'data').mkdir()
    table = np.array(_table(1.1))
    np.savetxt(tmp_path / 'data' / 'q.dat', table, header='t [s] Q [m^3/s]')
    d = single()
    d['inlets'] = [{'vessel': 'cca', 'file': 'data/q.dat'}]
    path = tmp_path / 'sub.yaml'
    dump = copy.deepcopy(d)
    path.write_text(repr(dump).replace("'", '"'))     # JSON-like flow YAML
    case = load_case(path)
    np.testing.assert_allclose(case.inlets[0].values, table[:, 1], rtol=1e-15)
    assert case.inlets[0].period == pytest.approx(1.1)


def test_explicit_period_wraps_open_table():
    d = single()
    d['inlets'][0]['table'] = [[0.0, 1e-6], [0.2, 9e-6], [0.5, 3e-6], [0.8, 2e-6]]
    d['inlets'][0]['period'] = 1.0
    assert case_from_dict(d).inlets[0].period == 1.0


def test_exponent_floats_without_sign_are_numbers(tmp_path):
    assert read_yaml('x: [7.0e5, 1e-3, 2.4875e8, 5]')['x'] == [7.0e5, 1e-3, 2.4875e8, 5]


def test_round_trip_of_every_model(tmp_path):
    d = bifurcation()
    d['vessels'][0].update(radius_proximal=8e-3, radius_distal=7e-3)
    del d['vessels'][0]['radius']
    d['vessels'][1]['wall'] = {'type': 'olufsen', 'k1': 2e6, 'k2': -2252.67, 'k3': 8.65e4,
                               'reference_pressure': 1e4}
    d['vessels'][2]['wall'] = {'type': 'two_layer', 'layers': [
        {'thickness': 2e-4, 'E': 5e5, 'prony_moduli': [1e5], 'prony_rates': [20.0]},
        {'thickness': 1e-4, 'E': 1e6}]}
    d['vessels'][2]['profile'] = {'type': 'parabolic'}
    d['outlets'][1] = {'vessel': 'd2', 'type': 'resistance', 'R1': 1e8, 'venous_pressure': 500}
    d['blood'] = {'model': 'carreau', 'parameters': {'relaxation_time': 3.0}}
    d['solver'] = {'dt': 5e-4, 'theta': 0.6, 'junction_pressure': 'total',
                   'initial_pressure': 1.0e4}
    case = case_from_dict(d)
    dump_case(case, tmp_path / 'c.yaml')
    assert without_source(load_case(tmp_path / 'c.yaml')) == case
    d['outlets'][1] = {'vessel': 'd2', 'type': 'non_reflecting'}
    case = case_from_dict(d)
    dump_case(case, tmp_path / 'd.yaml')
    assert without_source(load_case(tmp_path / 'd.yaml')) == case


# ---- malformed inputs: (base, mutation, substrings the message must contain) --------------

def _set(path, value):
    def mutate(d):
        node = d
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return mutate


def _delete(path):
    def mutate(d):
        node = d
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return mutate


def _rename(path, new):
    def mutate(d):
        node = d
        for key in path[:-1]:
            node = node[key]
        node[new] = node.pop(path[-1])
    return mutate


V0 = ('vessels', 0)
W0 = ('vessels', 0, 'wall')
T0 = ('inlets', 0, 'table')
CCA = "vessels[0] (name 'cca')"

BAD = [
    ('top-typo', single, _rename(('vessels',), 'vesels'), ['vesels', "did you mean 'vessels'"]),
    ('missing-name', single, _delete(('name',)), ['name', 'required']),
    ('vessel-typo', single, _rename(V0 + ('length',), 'lenght'),
     [f'{CCA}.lenght', "did you mean 'length'"]),
    ('missing-length', single, _delete(V0 + ('length',)), [f'{CCA}.length', 'required']),
    ('radius-mm', single, _set(V0 + ('radius',), 3.0), [f'{CCA}.radius', 'looks like mm']),
    ('radius-tiny', single, _set(V0 + ('radius',), 3e-6), [f'{CCA}.radius', 'metres']),
    ('radius-negative', single, _set(V0 + ('radius',), -3e-3), [f'{CCA}.radius', 'positive']),
    ('length-cm', single, _set(V0 + ('length',), 12.6), [f'{CCA}.length', 'metres']),
    ('length-zero', single, _set(V0 + ('length',), 0.0), [f'{CCA}.length', 'positive']),
    ('E-kPa', single, _set(W0 + ('E',), 700.0), [f'{CCA}.wall.E', 'in Pa']),
    ('E-nan', single, _set(W0 + ('E',), float('nan')), [f'{CCA}.wall.E', 'not finite']),
    ('E-inf', single, _set(W0 + ('E',), float('inf')), [f'{CCA}.wall.E', 'not finite']),
    ('E-text', single, _set(W0 + ('E',), 'stiff'), [f'{CCA}.wall.E', 'expected a number']),
    ('E-yaml11', single, _set(W0 + ('E',), '7.0e5'), [f'{CCA}.wall.E', 'read as text']),
    ('E-missing', single, _delete(W0 + ('E',)), [f'{CCA}.wall.E', 'required']),
    ('h-mm', single, _set(W0 + ('thickness',), 0.3), [f'{CCA}.wall.thickness', 'metres']),
    ('h-distal-mm', single, _set(W0 + ('thickness_distal',), 0.3),
     [f'{CCA}.wall.thickness_distal', 'metres']),
    ('h-law-and-h', single, _set(W0 + ('thickness_law',), {'a': 0.2802, 'b': -505.3,
                                                            'c': 0.1324, 'd': -11.14}),
     [f'{CCA}.wall.thickness', 'both thickness_law']),
    ('h-law-percent', single, lambda d: (d['vessels'][0]['wall'].pop('thickness'), _set(
        W0 + ('thickness_law',), {'a': 28.02, 'b': -505.3, 'c': 0.1324, 'd': -11.14})(d)),
     [f'{CCA}.wall.thickness_law', 'outside the plausible range', '-505.3']),
    ('h-law-key', single, lambda d: (d['vessels'][0]['wall'].pop('thickness'), _set(
        W0 + ('thickness_law',), {'a': 0.2802, 'b': -505.3, 'c': 0.1324})(d)),
     [f'{CCA}.wall.thickness_law.d', 'required']),
    ('alpha-low', single, _set(V0 + ('profile',), {'type': 'polynomial', 'alpha': 0.5}),
     [f'{CCA}.profile.alpha', 'momentum-flux']),
    ('poisson', single, _set(W0 + ('poisson',), 0.7), [f'{CCA}.wall.poisson', '0.5']),
    ('pref-cgs', single, _set(W0 + ('reference_pressure',), 1.0e5),
     [f'{CCA}.wall.reference_pressure', 'dyn/cm^2']),
    ('wall-type', single, _set(W0 + ('type',), 'linear'),
     [f'{CCA}.wall.type', "did you mean 'linear_elastic'"]),
    ('wall-key', single, _set(W0 + ('k1',), 1.0), [f'{CCA}.wall.k1', 'unknown key']),
    ('olufsen-k2-cm', single, _set(W0[:2] + ('wall',), {'type': 'olufsen', 'k1': 2e6,
                                                       'k2': -22.53, 'k3': 8.65e4}),
     [f'{CCA}.wall.k2', '1/cm']),
    ('prony-lengths', single, _set(W0[:2] + ('wall',), {
        'type': 'prony', 'E': 7e5, 'thickness': 3e-4, 'prony_moduli': [1e5, 2e5],
        'prony_rates': [10.0]}), [f'{CCA}.wall.prony_rates', 'length']),
    ('sls-times', single, _set(W0[:2] + ('wall',), {
        'type': 'sls', 'E': 7e5, 'thickness': 3e-4, 'tau_sigma': 0.01, 'tau_epsilon': 0.1}),
     [f'{CCA}.wall.tau_epsilon', 'tau_sigma']),
    ('layers', single, _set(W0[:2] + ('wall',), {'type': 'two_layer', 'layers': []}),
     [f'{CCA}.wall.layers', 'layers']),
    ('layer-E', single, _set(W0[:2] + ('wall',), {'type': 'two_layer', 'layers': [
        {'thickness': 2e-4, 'E': 5.0}]}), [f'{CCA}.wall.layers[0].E', 'in Pa']),
    ('profile-type', single, _set(V0 + ('profile',), {'type': 'parabolik'}),
     [f'{CCA}.profile.type', "did you mean 'parabolic'"]),
    ('profile-gamma', single, _set(V0 + ('profile',), {'type': 'flat', 'gamma': 9}),
     [f'{CCA}.profile.gamma', 'unknown key']),
    ('both-radii', single, _set(V0 + ('radius_distal',), 2e-3), [f'{CCA}.radius', 'either']),
    ('half-taper', single, lambda d: d['vessels'][0].update(radius_proximal=3e-3) or
     d['vessels'][0].pop('radius'), [f'{CCA}.radius_distal', 'required']),
    ('both-elements', single, _set(V0 + ('element_length',), 0.01),
     [f'{CCA}.elements', 'exactly one']),
    ('no-elements', single, _delete(V0 + ('elements',)), [f'{CCA}.elements', 'exactly one']),
    ('zero-elements', single, _set(V0 + ('elements',), 0), [f'{CCA}.elements', 'minimum']),
    ('float-elements', single, _set(V0 + ('elements',), 2.5), [f'{CCA}.elements', 'integer']),
    ('node-float', single, _set(V0 + ('source',), 1.5), [f'{CCA}.source', 'node id']),
    ('self-loop', single, _set(V0 + ('target',), 1), [f'{CCA}.target', 'self-loop']),
    ('density-cgs', single, _set(('blood',), {'density': 1.06}), ['blood.density', 'kg/m^3']),
    ('viscosity', single, _set(('blood',), {'viscosity': 4.0}), ['blood.viscosity', 'Pa s']),
    ('blood-model', single, _set(('blood',), {'model': 'carreau_yasuda_x'}),
     ['blood.model', "did you mean 'carreau_yasuda'"]),
    ('blood-param', single,
     _set(('blood',), {'model': 'carreau', 'parameters': {'relaxation_tim': 1}}),
     ['blood.parameters.relaxation_tim', "did you mean 'relaxation_time'"]),
    ('theta', single, _set(('solver',), {'theta': 0.3}), ['solver.theta', 'Crank-Nicolson']),
    ('dt-negative', single, _set(('solver',), {'dt': -1e-3}), ['solver.dt', 'positive']),
    ('dt-period', single, _set(('solver',), {'dt': 2.0}), ['solver.dt', 'period']),
    ('min-cycles', single, _set(('solver',), {'cycles': 3, 'min_cycles': 5}),
     ['solver.min_cycles', 'cycles']),
    ('junction', single, _set(('solver',), {'junction_pressure': 'stat'}),
     ['solver.junction_pressure', "did you mean 'static'"]),
    ('flag', single, _set(('solver',), {'reuse_jacobian': 'yes'}),
     ['solver.reuse_jacobian', 'true or false']),
    ('table-decreasing', single, _set(T0, [[0, 1e-6], [0.5, 2e-6], [0.4, 3e-6], [1, 1e-6]]),
     ['inlets[0].table', 'not increasing at row 2']),
    ('table-duplicate-t', single, _set(T0, [[0, 1e-6], [0.5, 2e-6], [0.5, 3e-6], [1, 1e-6]]),
     ['inlets[0].table', 'not increasing']),
    ('table-start', single, _set(T0, [[0.1, 1e-6], [0.5, 2e-6], [0.7, 3e-6], [1, 1e-6]]),
     ['inlets[0].table', 'starts at t = 0']),
    ('table-nan', single, _set(T0, [[0, 1e-6], [0.5, float('nan')], [0.7, 3e-6], [1, 1e-6]]),
     ['inlets[0].table', 'row 1 is not finite']),
    ('table-short', single, _set(T0, [[0, 1e-6], [0.5, 2e-6], [1, 1e-6]]),
     ['inlets[0].table', 'at least 4']),
    ('table-columns', single, _set(T0, [[0, 1e-6, 3], [0.5, 2e-6, 3]]),
     ['inlets[0].table', '2 columns']),
    ('table-open', single, _set(T0, [[0, 1e-6], [0.2, 9e-6], [0.5, 3e-6], [1, 2e-6]]),
     ['inlets[0].period', 'not one closed cycle']),
    ('period-short', single, _set(('inlets', 0, 'period'), 0.5),
     ['inlets[0].period', 'shorter than the table']),
    ('table-and-file', single, _set(('inlets', 0, 'file'), 'q.dat'),
     ['inlets[0].table', 'exactly one']),
    ('inlet-file', single, lambda d: d['inlets'][0].update(file='nope.dat') or
     d['inlets'][0].pop('table'), ['inlets[0].file', 'cannot read']),
    ('inlet-type', single, _set(('inlets', 0, 'type'), 'pressure'),
     ['inlets[0].type', 'flow, velocity']),
    ('inlet-scale', single, _set(('inlets', 0, 'scale'), 0.0), ['inlets[0].scale', '> 0']),
    ('inlet-scale-negative', single, _set(('inlets', 0, 'scale'), -1.0),
     ['inlets[0].scale', 'reverses the flow']),
    ('wall-thicker-than-radius', single, _set(V0 + ('wall', 'thickness'), 4e-3),
     [f'{CCA}.wall.thickness', 'not thinner than the lumen radius']),
    ('inlet-vessel', single, _set(('inlets', 0, 'vessel'), 'ccaa'),
     ['inlets[0].vessel', "did you mean 'cca'"]),
    ('outlet-vessel', single, _set(('outlets', 0, 'vessel'), 'cc'), ['outlets[0].vessel']),
    ('probe-vessel', single, _set(('probes', 0, 'vessel'), 'aorta'),
     ['probes[0].vessel', 'unknown vessel']),
    ('probe-at', single, _set(('probes', 0, 'at'), 1.5), ['probes[0].at', 'fraction']),
    ('probe-dup', single, lambda d: d['probes'].append(dict(d['probes'][0])),
     ["probes[1] (name 'mid').name", 'duplicate']),
    ('outlet-type', single, _set(('outlets', 0, 'type'), 'windkessel'),
     ['outlets[0].type', "did you mean 'windkessel3'"]),
    ('outlet-cgs-R', single, _set(('outlets', 0, 'R1'), 681.23),
     ['outlets[0].R1', 'dyn s/cm^5']),
    ('outlet-cgs-C', single, _set(('outlets', 0, 'C'), 3.6664e-5), ['outlets[0].C', 'cm^5/dyn']),
    ('outlet-R2', single, _delete(('outlets', 0, 'R2')), ['outlets[0].R2', 'required']),
    ('outlet-key', single, lambda d: d['outlets'].__setitem__(
        0, {'vessel': 'cca', 'type': 'resistance', 'R1': 1e8, 'C': 1e-10}),
     ['outlets[0].C', 'unknown key']),
    ('no-inlets', single, _set(('inlets',), []), ['inlets', 'non-empty']),
    ('no-outlets', single, _set(('outlets',), []), ['outlets', 'non-empty']),
    ('duplicate-vessel', bifurcation, _set(('vessels', 2, 'name'), 'd1'),
     ["vessels[2] (name 'd1').name", 'duplicate']),
    ('free-end', bifurcation, lambda d: d['outlets'].pop(),
     ["vessels[2] (name 'd2').target", 'free', 'add an outlet']),
    ('free-source', bifurcation, _set(('vessels', 2, 'source'), 5),
     ["vessels[2] (name 'd2').source", 'free']),
    ('inlet-at-junction', bifurcation, _set(('inlets', 0, 'vessel'), 'd1'),
     ['inlets[0].vessel', 'junction']),
    ('outlet-at-junction', bifurcation, _set(('outlets', 0, 'vessel'), 'parent'),
     ['outlets[0].vessel', 'junction']),
    ('two-outlets', bifurcation, _set(('outlets', 1, 'vessel'), 'd1'),
     ['outlets[1].vessel', 'two']),
    ('disconnected', bifurcation, lambda d: (
        d['vessels'].append(_vessel('x', 7, 8)), d['inlets'].append(
            {'vessel': 'x', 'table': _table()}), d['outlets'].append(_wk('x'))),
     ['vessels', 'disconnected']),
    # issue 26: names that leave the output folder or break a CSV; dt and sizes that hang
    ('name-path', single, _set(('name',), '../../etc/x'), ['name', 'no path separator']),
    ('probe-comma', single, _set(('probes', 0, 'name'), 'a,b'), ['probes[0].name', 'comma']),
    ('probe-newline', single, _set(('probes', 0, 'name'), 'a\nb'), ['probes[0].name']),
    ('dt-tiny', single, _set(('solver',), {'dt': 1e-12}), ['solver.dt', 'at least 1e-06 s']),
    ('dt-inf', single, _set(('solver',), {'dt': float('inf')}), ['solver.dt']),
    ('dt-beat', single, _set(('solver',), {'dt': 0.5}), ['solver.dt', 'steps per beat']),
    ('elements-huge', single, _set(V0 + ('elements',), 1_000_000_000),
     [f'{CCA}.elements', 'more than the limit 20000']),
    ('element-length-tiny', single, lambda d: d['vessels'][0].pop('elements') and
     d['vessels'][0].update(element_length=1e-7), [f'{CCA}.element_length', 'limit']),
]


@pytest.mark.parametrize('base, mutate, expected', [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_malformed_case_names_field_and_fix(base, mutate, expected):
    d = base()
    mutate(d)
    with pytest.raises(ValueError) as info:
        case_from_dict(d, source='bad.yaml')
    message = str(info.value)
    assert message.startswith('bad.yaml: ') and 'Fix: ' in message
    for text in expected:
        assert text in message


def test_load_case_names_the_file(tmp_path):
    path = tmp_path / 'typo.yaml'
    dump_case(case_from_dict(single()), path)
    path.write_text(path.read_text().replace('thickness:', 'thicknes:'))
    with pytest.raises(ValueError, match=r"typo\.yaml: vessels\[0\] \(name 'cca'\)"
                                         r"\.wall\.thicknes: unknown key \(did you mean "
                                         r"'thickness'\?\)"):
        load_case(path)


def test_load_case_yaml_syntax_error(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('name: x\nvessels: [unclosed\n')
    with pytest.raises(ValueError, match=r'broken\.yaml: not valid YAML') as err:
        load_case(path)
    # libyaml parses, but the error comes from the pure-Python parser: it quotes the line.
    assert 'line 2' in str(err.value) and 'vessels: [unclosed' in str(err.value)


def test_missing_case_file(tmp_path):
    with pytest.raises(ValueError, match='cannot read the case file'):
        load_case(tmp_path / 'absent.yaml')


@pytest.mark.parametrize('content, words', [
    (b'\xff\xfe\x00\x01binary', 'cannot read the case file'),      # no file name before
    (b'name: a\nname: b\n', "key 'name' is given twice"),          # the last one won before
])
def test_unreadable_or_ambiguous_case_file_is_named(tmp_path, content, words):
    path = tmp_path / 'bad.yaml'
    path.write_bytes(content)
    with pytest.raises(ValueError) as err:
        load_case(path)
    assert str(path) in str(err.value) and words in str(err.value)


def test_an_inlet_file_that_is_a_device_is_refused_not_read_forever(tmp_path):
    d = single()
    d['inlets'][0].pop('table')
    d['inlets'][0]['file'] = '/dev/zero'                              # hung before
    with pytest.raises(ValueError, match=r'inlets\[0\]\.file: .*not a regular file'):
        case_from_dict(d, source='bad.yaml')
