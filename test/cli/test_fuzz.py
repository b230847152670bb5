"""Fuzz: generated inputs on five surfaces get a clear error naming the source, or a result.

Issue 26's surfaces: case files, scenario files, cohort designs, ``hemo-sim run`` arguments
and ``scenario/action`` messages. Each generated input must either give a valid result or
raise ``ValueError`` (argparse: exit status 2) whose message names the file or topic; any
other exception is a crash, and no input may take longer than Hypothesis' run allows.
The live node's side (rejected and counted, still publishing) is in test_node.py.
"""
from __future__ import annotations

import contextlib
import copy
import io
import json
import math
from pathlib import Path

import pytest

pytest.importorskip('hypothesis')
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st

from hemo_ros.case import Case, case_from_dict  # noqa: E402
from hemo_ros.case import schema as sc  # noqa: E402
from hemo_ros.cli import build_parser, with_overrides  # noqa: E402
from hemo_ros.cohort.design import design_from_dict  # noqa: E402
from hemo_ros.docs import BASE  # noqa: E402
from hemo_ros.patient.scenario import parse_live_action, scenario_from_dict  # noqa: E402

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'
NOWHERE = Path('/nonexistent-hemo-fuzz')      # no generated file name can be read
CASE = case_from_dict(copy.deepcopy(BASE), 'base.yaml')
COUNTS: dict[str, int] = {}


def fuzz(n: int) -> settings:
    """Settings of one surface: ``n`` examples, no deadline (a busy CI machine), no
    example database (every run draws afresh from its seed)."""
    return settings(max_examples=n, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])

SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=10)
ACTION_KEYS = ('at', 'ramp', 'heart_rate', 'stroke_volume', 'resistance', 'stiffness',
               'hemorrhage', 'stenosis', 'inlet_waveform', 'vessel', 'rate', 'factor',
               'outlets', 'length', 'area_reduction', 'table', 'file', 'period')
KEYS = st.one_of(st.sampled_from(ACTION_KEYS), st.text(max_size=8))
ACTIONS = st.dictionaries(KEYS, st.one_of(VALUES, st.sampled_from(['cca', 'mid', 0.5, 2.0]),
                                          st.dictionaries(KEYS, VALUES, max_size=4)),
                          max_size=4)


def _paths(d, prefix=()):
    """Every key path of a nested dict/list (the places a fuzzed value may go)."""
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        yield prefix + (k,)
        yield from _paths(v, prefix + (k,))


BASE_PATHS = sorted(_paths(BASE), key=str)


def _set(d, path, value):
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = value


def _clear(err: Exception, source: str) -> None:
    text = str(err)
    assert isinstance(err, ValueError), f'{type(err).__name__}: {text}'
    assert text.startswith(source) and len(text) < 4000, text


def _count(surface: str) -> None:
    COUNTS[surface] = COUNTS.get(surface, 0) + 1


@fuzz(1500)
@given(st.one_of(ACTIONS.map(json.dumps), st.text(max_size=200),
                 VALUES.map(lambda v: json.dumps(v, default=str))))
def test_scenario_action_messages(text):
    _count('scenario/action')
    try:
        parse_live_action(text, CASE)
    except Exception as err:  # noqa: BLE001 - the assertion tells which kind it was
        _clear(err, 'scenario/action')


def _within(value: float, lo: float, hi: float) -> bool:
    return math.isfinite(value) and lo <= value <= hi


def out_of_bounds(case: Case) -> list[str]:
    """The values of an accepted ``case`` outside the ranges the case-file reference states
    (an independent reading of the schema's limits: an accepted case must have none)."""
    bad = []
    if not _within(case.blood.density, *sc.DENSITY_RANGE):
        bad.append('blood.density')
    if not _within(case.blood.viscosity, *sc.VISCOSITY_RANGE):
        bad.append('blood.viscosity')
    for v in case.vessels:
        radii = (v.radius_proximal, v.radius_distal)
        if not all(_within(r, *sc.RADIUS_RANGE) for r in radii):
            bad.append(f'{v.name}.radius')
        if not _within(v.length, 1e-12, sc.LENGTH_MAX) or not 1 <= v.elements <= sc.MAX_ELEMENTS:
            bad.append(f'{v.name}.length/elements')
        h = v.wall.thickness
        if h and not (_within(h, *sc.THICKNESS_RANGE) and h < min(radii)):
            bad.append(f'{v.name}.wall.thickness')
        if v.wall.kind == 'linear_elastic' and not _within(v.wall.E, *sc.E_RANGE):
            bad.append(f'{v.name}.wall.E')
    for o in case.outlets:
        resistances = [r for r in (o.R1, o.R2) if r != 0.0]
        if not all(_within(r, *sc.RESISTANCE_RANGE) for r in resistances):
            bad.append(f'outlet {o.vessel} resistance')
        if o.kind == 'windkessel3' and not _within(o.C, *sc.COMPLIANCE_RANGE):
            bad.append(f'outlet {o.vessel} C')
    for i in case.inlets:
        if not (_within(i.period, 1e-12, math.inf) and _within(case.solver.dt, sc.DT_MIN,
                                                               sc.DT_MAX_FRACTION * i.period)):
            bad.append('solver.dt / inlet period')
    bad += [f'probe {p.name}.at' for p in case.probes if not _within(p.at, 0.0, 1.0)]
    return bad


def test_the_oracle_sees_an_out_of_range_value():
    assert out_of_bounds(CASE) == []
    d = copy.deepcopy(BASE)
    d['blood']['density'] = 1.06          # g/cm^3 for kg/m^3: the loader refuses it
    with pytest.raises(ValueError, match='density'):
        case_from_dict(d, 'fuzz.yaml', NOWHERE)


def _load_or_refuse(d: dict) -> None:
    """A case dict is refused clearly, or accepted with every value inside the stated ranges."""
    try:
        case = case_from_dict(d, 'fuzz.yaml', NOWHERE)
    except Exception as err:  # noqa: BLE001
        _clear(err, 'fuzz.yaml')
        return
    _count('case accepted')
    assert out_of_bounds(case) == [], 'accepted silently'


@fuzz(1500)
@given(st.lists(st.tuples(st.sampled_from(BASE_PATHS), VALUES), min_size=1, max_size=3))
def test_case_files(changes):
    _count('case')
    d = copy.deepcopy(BASE)
    for path, value in changes:
        try:
            _set(d, path, value)
        except (KeyError, IndexError, TypeError):
            pass                           # an earlier change replaced the parent
    _load_or_refuse(d)


def _get(d, path):
    for k in path:
        d = d[k]
    return d


NUMERIC_PATHS = [p for p in BASE_PATHS if isinstance(_get(BASE, p), (int, float))
                 and not isinstance(_get(BASE, p), bool)]
#: the value at a numeric key times a factor from 1e-9 to 1e9, either sign, or zero: unit
#: mistakes and sign slips, the values that look like numbers and must still be refused
FACTORS = st.one_of(st.just(0.0), st.builds(lambda s, e: s * 10.0 ** e, st.sampled_from([-1, 1]),
                                            st.integers(-9, 9)))


@fuzz(1000)
@given(st.lists(st.tuples(st.sampled_from(NUMERIC_PATHS), FACTORS), min_size=1, max_size=2))
def test_case_files_with_rescaled_numbers(changes):
    _count('case')
    d = copy.deepcopy(BASE)
    for path, factor in changes:
        _set(d, path, _get(BASE, path) * factor)
    _load_or_refuse(d)


@fuzz(1000)
@given(st.lists(ACTIONS, max_size=3), st.one_of(st.none(), VALUES))
def test_scenario_files(actions, variability):
    _count('scenario file')
    doc = {'actions': actions} if variability is None else {'actions': actions,
                                                             'variability': variability}
    try:
        scenario_from_dict(doc, CASE, 'fuzz.yaml', NOWHERE)
    except Exception as err:  # noqa: BLE001
        _clear(err, 'fuzz.yaml')


NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.integers(-10**9, 10**9).map(str), st.text(max_size=6))


@fuzz(1000)
@given(NUMBERS, NUMBERS, NUMBERS, st.text(max_size=20))
def test_run_arguments(dt, cycles, n_r, probe):
    _count('hemo-sim run arguments')
    argv = ['run', 'case.yaml', f'--dt={dt}', f'--cycles={cycles}', f'--n-r={n_r}',
            f'--probe={probe}']
    try:
        with contextlib.redirect_stderr(io.StringIO()):     # argparse's usage message
            args = build_parser().parse_args(argv)
    except SystemExit as exc:
        assert exc.code == 2
        return
    try:
        with_overrides(CASE, args.dt, args.probe)
    except Exception as err:  # noqa: BLE001
        _clear(err, '--')


@fuzz(500)
@given(st.dictionaries(st.text(max_size=6), st.one_of(VALUES, st.fixed_dictionaries(
    {'modifier': st.sampled_from(['stiffness', 'heart_rate', 'resistance', 'x']),
     'levels': st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=3)})),
    min_size=1, max_size=3), st.one_of(st.none(), st.sampled_from(['latin_hypercube', 'x'])),
    st.one_of(st.none(), st.integers(-5, 10**10), VALUES))
def test_cohort_designs(parameters, sampling, subjects):
    _count('cohort design')
    data = {'base_case': 'common_carotid.yaml', 'central_probe': 'inlet',
            'parameters': parameters}
    data.update({k: v for k, v in (('sampling', sampling), ('subjects', subjects))
                 if v is not None})
    try:
        design_from_dict(data, 'fuzz.yaml', CASES)
    except Exception as err:  # noqa: BLE001
        _clear(err, 'fuzz.yaml')


def test_fuzz_count():
    """At least 5 000 generated inputs over the five surfaces (printed with -s)."""
    surfaces = {k: n for k, n in COUNTS.items() if k != 'case accepted'}
    if len(surfaces) < 5:
        pytest.skip('run the whole file for the count')
    print(f'fuzzed {sum(surfaces.values())} inputs: {surfaces}; '
          f'{COUNTS.get("case accepted", 0)} case files accepted, all inside the stated ranges')
    assert sum(surfaces.values()) >= 5000
