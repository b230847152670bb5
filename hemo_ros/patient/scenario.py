"""Scenario files: timed actions on a running patient, parsed and checked against the case.

A scenario is YAML (SI units)::

    actions:
      - {at: 10, heart_rate: 1.5, ramp: 5}           # factor on the case's heart rate
      - {at: 30, resistance: 2.0}                     # factor on every outlet resistance
      - {at: 40, resistance: {outlets: [d1], factor: 1.5}}
      - {at: 45, stiffness: {vessel: d1, factor: 2.0}}  # or a bare factor: every vessel
      - {at: 50, hemorrhage: {vessel: parent, rate: 5.0e-6}}   # m^3/s; 0 stops it
      - {at: 60, stenosis: {vessel: d1, at: 0.5, length: 0.02, area_reduction: 0.9}}
      - {at: 70, stroke_volume: 0.8}
      - {at: 80, inlet_waveform: flow.txt}            # "t q" rows, as a case's inlets

With a heart (a case with ``circulation``) also::

      - {at: 10, hemorrhage: {compartment: systemic_veins, rate: 1.0e-6}}
      - {at: 20, infusion: {vessel: radial_R, rate: 2.0e-6}}   # volume in, m^3/s; 0 stops
      - {at: 30, contractility: 0.5}                  # or {side: left, factor: 0.5}: E_act
      - {at: 40, valve: {name: aortic, stenosis: 0.6, regurgitation: 0.005}}
    variability: {seed: 1, sdnn: 0.05, lf_hf: 1.5, respiration_rate: 0.25,
                  stroke_volume_amplitude: 0.05}
    baroreflex: {probe: aorta_mid}

Factors are relative to the case (not cumulative). Every value is checked before the run: an
unknown action or key, a negative or unordered time, an unknown vessel, outlet or probe, or a
value out of range is refused with a ``ValueError`` naming the file, the field and the fix.
How actions are applied: :mod:`hemo_ros.patient.scenario_player`.
"""
from __future__ import annotations

from dataclasses import dataclass
import json
from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np
import yaml

from hemo_ros.blocks.waveforms import validate_waveform
from hemo_ros.case import Case, field_error, file_problem, read_yaml, read_yaml_file
from hemo_ros.case.load import MAX_YAML_DEPTH
from hemo_ros.case.schema import MAX_REGURGITATION
from hemo_ros.oned.lesions import Stenosis

ACTIONS = ('heart_rate', 'stroke_volume', 'resistance', 'stiffness', 'hemorrhage', 'stenosis',
           'inlet_waveform', 'infusion', 'contractility', 'valve')
HEART_ACTIONS = ('infusion', 'contractility', 'valve')   # need a case with a circulation
TOP_KEYS = ('actions', 'variability', 'baroreflex')
MAX_FACTOR = 10.0          # factors outside [1/10, 10] of the case are refused as typos
HEART_RATE_RANGE = (0.25, 4.0)
MAX_SINK = 2.0e-3          # haemorrhage rates above 120 l/min are a unit error [m^3/s]
MAX_AREA_REDUCTION = 0.99  # beyond, the Young-Tsai loss exceeds any physiological pressure
MAX_WAVEFORM_FILE_BYTES = 1_000_000   # an inlet_waveform file of a scenario [bytes]
MAX_ACTION_BYTES = 65_536  # one scenario/action message (a 2000-row inline table fits)


@dataclass(frozen=True)
class ResistanceChange:
    """Factor on the resistances of ``outlets`` (vessel names; empty: every outlet)."""

    factor: float
    outlets: tuple[str, ...] = ()


@dataclass(frozen=True)
class StiffnessChange:
    """Factor on the wall moduli of ``vessel`` (None: every vessel)."""

    factor: float
    vessel: Optional[str] = None


@dataclass(frozen=True)
class Hemorrhage:
    """Blood drawn (haemorrhage) or given (infusion) at ``rate`` [m^3/s]; 0 stops it.

    At ``vessel`` or at ``compartment``: exactly one of the two names is set.
    """

    vessel: str
    rate: float
    compartment: str = ''

    @property
    def site(self) -> str:
        """The vessel or compartment."""
        return self.vessel or self.compartment


@dataclass(frozen=True)
class Contractility:
    """Factor on the active elastance E_act of the chambers of ``side`` ('' : both)."""

    factor: float
    side: str = ''


@dataclass(frozen=True)
class ValveLesion:
    """Stenosis (orifice area lost) and regurgitation (leak / open conductance) of a valve."""

    name: str
    stenosis: float = 0.0
    regurgitation: float = 0.0


@dataclass(frozen=True)
class InletWaveform:
    """A new inlet cycle: t [s] from 0, values [m^3/s], period [s]."""

    t: tuple[float, ...]
    values: tuple[float, ...]
    period: float


@dataclass(frozen=True)
class Action:
    """One timed action: ``kind`` in ACTIONS, its value, start ``at`` and ``ramp`` [s].

    ``at`` is None for a live action (applied from the next beat after it arrives).
    """

    kind: str
    value: Any
    at: Optional[float] = None
    ramp: float = 0.0


@dataclass(frozen=True)
class Variability:
    """Seeded beat-to-beat variability (see :mod:`hemo_ros.patient.variability`).

    ``sdnn`` [s] and ``lf_hf`` [-] of the RR intervals (0: none); respiration at
    ``respiration_rate`` [Hz] modulates stroke volume by +-``stroke_volume_amplitude``.
    """

    seed: int = 0
    sdnn: float = 0.0
    lf_hf: float = 1.0
    respiration_rate: float = 0.25
    stroke_volume_amplitude: float = 0.0


@dataclass(frozen=True)
class BaroreflexSettings:
    """Baroreflex on the mean pressure at ``probe`` (see :mod:`hemo_ros.patient.baroreflex`).

    ``set_point`` [Pa]: None takes the beat-mean pressure when the reflex engages, at the
    first beat after ``engage_at`` [s]. Gains are relative (1: Ursino 1998's).
    """

    probe: str
    set_point: Optional[float] = None
    engage_at: float = 10.0
    heart_period_gain: float = 1.0
    resistance_gain: float = 1.0


@dataclass(frozen=True)
class Scenario:
    """A parsed, checked scenario."""

    actions: tuple[Action, ...] = ()
    variability: Optional[Variability] = None
    baroreflex: Optional[BaroreflexSettings] = None
    source: str = '<scenario>'


class _Where:
    """File and field path of a scenario value, for error messages."""

    def __init__(self, file: str, path: str = '') -> None:
        self.file, self.path = file, path

    def sub(self, key: str | int) -> '_Where':
        if isinstance(key, int):
            return _Where(self.file, f'{self.path}[{key}]')
        return _Where(self.file, f'{self.path}.{key}' if self.path else key)

    def fail(self, problem: str, fix: str) -> None:
        raise field_error(self.file, self.path, problem, fix)


def _cut(text: str, limit: int) -> str:
    """``text``, cut to ``limit`` characters (a message can be megabytes long)."""
    return text if len(text) <= limit else f'{text[:limit]}... ({len(text)} characters)'


def _short(value: Any, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters."""
    return _cut(repr(value), limit)


def _mapping(data: Any, where: _Where, allowed: tuple[str, ...],
             required: tuple[str, ...] = ()) -> Mapping:
    if not isinstance(data, Mapping):
        where.fail(f'expected a mapping, got {type(data).__name__} {_short(data)}',
                   f'write it as {{{", ".join(f"{k}: ..." for k in (required or allowed))}}}')
    for key in data:
        if key not in allowed:
            where.sub(str(key)).fail(f'unknown key {key!r}', f'use one of {list(allowed)}')
    for key in required:
        if key not in data:
            where.sub(key).fail('missing', f'add {key}: <value>')
    return data


def _number(data: Mapping, key: str, where: _Where, lo: float, hi: float, unit: str,
            default: Any = None, lo_open: bool = False) -> float:
    w = where.sub(key)
    if key not in data:
        if default is None:
            w.fail('missing', f'add {key}: <number{unit}>')
        return default
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
        w.fail(f'expected a finite number, got {v!r}', f'give a number{unit}')
    if v < lo or v > hi or (lo_open and v == lo):
        bracket = '(' if lo_open else '['
        w.fail(f'{v!r} is out of range', f'give a value in {bracket}{lo:g}, {hi:g}]{unit}')
    return float(v)


def _factor(data: Mapping, key: str, where: _Where, lo: float = 1.0 / MAX_FACTOR,
            hi: float = MAX_FACTOR) -> float:
    return _number(data, key, where, lo, hi, ' (factor on the case)')


def _vessel(data: Mapping, key: str, where: _Where, case: Case) -> str:
    names = [v.name for v in case.vessels]
    name = data.get(key)
    if name not in names:
        where.sub(key).fail(f'unknown vessel {name!r}', f'use one of {names}')
    return str(name)


def _parse_resistance(v: Any, where: _Where, case: Case) -> ResistanceChange:
    d = _mapping(v, where, ('outlets', 'factor'), ('factor',))
    have = [o.vessel for o in case.outlets if o.kind in ('windkessel3', 'resistance')]
    outlets = d.get('outlets', [])
    if not isinstance(outlets, (list, tuple)) or not outlets:
        where.sub('outlets').fail(f'expected a non-empty list of outlet vessels, got {outlets!r}',
                                  f'give e.g. outlets: [{have[0] if have else "d1"}]')
    for k, name in enumerate(outlets):
        if name not in have:
            where.sub('outlets').sub(k).fail(
                f'{name!r} is not a vessel with a windkessel3 or resistance outlet',
                f'use some of {have}')
    return ResistanceChange(_factor(d, 'factor', where), tuple(outlets))


def _parse_stiffness(v: Any, where: _Where, case: Case) -> StiffnessChange:
    d = _mapping(v, where, ('vessel', 'factor'), ('factor',))
    vessel = _vessel(d, 'vessel', where, case) if 'vessel' in d else None
    return StiffnessChange(_factor(d, 'factor', where), vessel)


def _parse_hemorrhage(v: Any, where: _Where, case: Case) -> Hemorrhage:
    d = _mapping(v, where, ('vessel', 'compartment', 'rate'), ('rate',))
    rate = _number(d, 'rate', where, 0.0, MAX_SINK, ' m^3/s')
    if ('vessel' in d) == ('compartment' in d):
        where.fail('give exactly one of vessel and compartment',
                   'write {vessel: NAME, rate: R} or {compartment: NAME, rate: R}')
    if 'vessel' in d:
        return Hemorrhage(_vessel(d, 'vessel', where, case), rate)
    names = [c.name for c in _circulation(case, where).compartments]
    if d['compartment'] not in names:
        where.sub('compartment').fail(f'unknown compartment {d["compartment"]!r}',
                                      f'use one of {names}')
    return Hemorrhage('', rate, str(d['compartment']))


def _circulation(case: Case, where: _Where) -> Any:
    if case.circulation is None:
        where.fail('the case has no heart (no circulation section)',
                   'use a case with a circulation, e.g. config/cases/adult.yaml')
    return case.circulation


def _parse_contractility(d: Mapping, kind: str, where: _Where, case: Case) -> Contractility:
    _circulation(case, where)
    v = d[kind]
    if not isinstance(v, Mapping):
        return Contractility(_factor(d, kind, where))
    w = where.sub(kind)
    m = _mapping(v, w, ('side', 'factor'), ('factor',))
    side = m.get('side', '')
    if side not in ('', 'left', 'right'):
        w.sub('side').fail(f'{side!r} is not a side', 'give side: left or side: right')
    return Contractility(_factor(m, 'factor', w), side)


def _parse_valve(v: Any, where: _Where, case: Case) -> ValveLesion:
    names = [x.name for x in _circulation(case, where).valves]
    d = _mapping(v, where, ('name', 'stenosis', 'regurgitation'), ('name',))
    if d['name'] not in names:
        where.sub('name').fail(f'unknown valve {d["name"]!r}', f'use one of {names}')
    return ValveLesion(str(d['name']),
                       _number(d, 'stenosis', where, 0.0, 0.95, ' (area lost)', default=0.0),
                       _number(d, 'regurgitation', where, 0.0, MAX_REGURGITATION,
                               ' (of the open conductance)', default=0.0))


def _parse_stenosis(v: Any, where: _Where, case: Case) -> Stenosis:
    d = _mapping(v, where, ('vessel', 'at', 'length', 'area_reduction'),
                 ('vessel', 'at', 'length', 'area_reduction'))
    vessel = _vessel(d, 'vessel', where, case)
    length_v = next(x.length for x in case.vessels if x.name == vessel)
    at = _number(d, 'at', where, 0.0, 1.0, ' (fraction of the vessel length)')
    length = _number(d, 'length', where, 0.0, length_v, ' m', lo_open=True)
    if at * length_v - 0.5 * length < -1e-12 or at * length_v + 0.5 * length > length_v + 1e-12:
        where.sub('length').fail(
            f'{length:g} m centred at {at:g} of {vessel!r} ({length_v:g} m) reaches past its '
            'end', 'shorten the stenosis or move its centre so it lies inside the vessel')
    reduction = _number(d, 'area_reduction', where, 0.0, MAX_AREA_REDUCTION,
                        ' (1 - stenosed/normal lumen area)')
    return Stenosis(vessel, at, length, reduction)


def _waveform_file(name: str, where: _Where, base_dir: Optional[Path]) -> Path:
    """The waveform file ``name`` of a scenario: a regular file inside ``base_dir``.

    ``base_dir`` None (an action from a topic): no file at all, only an inline table.
    """
    if base_dir is None:
        where.sub('file').fail(
            f'{name!r}: a live action cannot name a file (the node never opens files for a '
            'topic)', 'send the cycle inline: {"inlet_waveform": {"table": [[t, q], ...]}}')
    folder = base_dir.resolve()
    path = (folder / name).resolve()
    problem = ('outside the folder' if not path.is_relative_to(folder)
               else file_problem(path, MAX_WAVEFORM_FILE_BYTES))
    if problem:
        where.sub('file').fail(
            f'{name!r}: {problem} (waveform files are read from the scenario\'s folder '
            f'{folder} only)', 'put a "t q" text file of one cycle next to the scenario '
            'file and give its name')
    return path


def _parse_waveform(v: Any, where: _Where, base_dir: Optional[Path]) -> InletWaveform:
    d = {'file': v} if isinstance(v, str) else _mapping(v, where, ('file', 'table', 'period'))
    if ('file' in d) == ('table' in d):
        where.fail('give exactly one of file and table',
                   'write inlet_waveform: FILE (t q rows) or {table: [[t, q], ...]}')
    path = _waveform_file(str(d['file']), where, base_dir) if 'file' in d else None
    try:
        arr = (np.loadtxt(path, ndmin=2) if path is not None
               else np.array(d['table'], dtype=float, ndmin=2))
    except (OSError, ValueError, TypeError) as err:
        where.sub('file' if 'file' in d else 'table').fail(
            f'cannot read the waveform: {err}',
            'give a 2-column "t q" text file relative to the scenario file, or a table')
    if arr.ndim != 2 or arr.shape[1] != 2:
        where.fail(f'expected 2 columns (t, q), got shape {arr.shape}', 'give "t q" rows')
    try:
        t, q = validate_waveform(arr[:, 0], arr[:, 1], 'inlet_waveform', MAX_SINK)
    except ValueError as err:
        where.fail(str(err), 'give one cycle from t = 0, times increasing, |q| <= 2e-3 m^3/s')
    period = _number(d, 'period', where, float(t[-1]), 1e3, ' s', default=float(t[-1]))
    return InletWaveform(tuple(t.tolist()), tuple(q.tolist()), period)


def parse_action(data: Any, case: Case, where: _Where, base_dir: Path = Path('.'),
                 live: bool = False) -> Action:
    """One action mapping -> :class:`Action` (``live``: ``at`` optional)."""
    d = _mapping(data, where, ('at', 'ramp') + ACTIONS)
    kinds = [k for k in ACTIONS if k in d]
    if len(kinds) != 1:
        where.fail(f'{"no action" if not kinds else "several actions " + str(kinds)}',
                   f'give exactly one of {list(ACTIONS)} per entry')
    kind = kinds[0]
    at = None
    if 'at' in d or not live:
        at = _number(d, 'at', where, 0.0, np.inf, ' s from the start of the run')
    ramp = _number(d, 'ramp', where, 0.0, np.inf, ' s', default=0.0)
    w = where.sub(kind)
    v = d[kind]
    if kind == 'heart_rate':
        value: Any = _number(d, kind, where, *HEART_RATE_RANGE, ' (factor on the case)')
    elif kind == 'stroke_volume':
        value = _factor(d, kind, where)
    elif kind == 'resistance':
        value = (ResistanceChange(_factor(d, kind, where)) if not isinstance(v, Mapping)
                 else _parse_resistance(v, w, case))
    elif kind == 'stiffness':
        value = (StiffnessChange(_factor(d, kind, where)) if not isinstance(v, Mapping)
                 else _parse_stiffness(v, w, case))
    elif kind in ('hemorrhage', 'infusion'):
        value = _parse_hemorrhage(v, w, case)
    elif kind == 'contractility':
        value = _parse_contractility(d, kind, where, case)
    elif kind == 'valve':
        value = _parse_valve(v, w, case)
    elif kind == 'stenosis':
        value = _parse_stenosis(v, w, case)
    else:
        if ramp:
            where.sub('ramp').fail('an inlet waveform cannot be ramped',
                                   'remove ramp: the new cycle is blended in at the next beat')
        value = _parse_waveform(v, w, None if live else base_dir)
    return Action(kind, value, at, ramp)


def _parse_variability(data: Any, where: _Where) -> Variability:
    d = _mapping(data, where, ('seed', 'sdnn', 'lf_hf', 'respiration_rate',
                               'stroke_volume_amplitude'))
    seed = d.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        where.sub('seed').fail(f'expected a non-negative integer, got {seed!r}', 'give seed: 1')
    return Variability(seed, _number(d, 'sdnn', where, 0.0, 0.3, ' s', default=0.0),
                       _number(d, 'lf_hf', where, 0.05, 20.0, '', default=1.0),
                       _number(d, 'respiration_rate', where, 0.05, 1.0, ' Hz', default=0.25),
                       _number(d, 'stroke_volume_amplitude', where, 0.0, 0.5, ' (fraction)',
                               default=0.0))


def _parse_baroreflex(data: Any, where: _Where, case: Case) -> BaroreflexSettings:
    d = _mapping(data, where, ('probe', 'set_point', 'engage_at', 'heart_period_gain',
                               'resistance_gain'), ('probe',))
    probes = [p.name for p in case.probes]
    if d['probe'] not in probes:
        where.sub('probe').fail(f'unknown probe {d["probe"]!r}', f'use one of {probes}')
    set_point = (None if d.get('set_point') is None
                 else _number(d, 'set_point', where, 1e3, 4e4, ' Pa'))
    return BaroreflexSettings(str(d['probe']), set_point,
                              _number(d, 'engage_at', where, 0.0, np.inf, ' s', default=10.0),
                              _number(d, 'heart_period_gain', where, 0.0, 5.0, '', default=1.0),
                              _number(d, 'resistance_gain', where, 0.0, 5.0, '', default=1.0))


def scenario_from_dict(data: Any, case: Case, source: str = '<scenario>',
                       base_dir: Path = Path('.')) -> Scenario:
    """Check a parsed scenario document against ``case`` and build the :class:`Scenario`."""
    where = _Where(source)
    d = _mapping(data if data is not None else {}, where, TOP_KEYS)
    items = d.get('actions', [])
    if not isinstance(items, list):
        where.sub('actions').fail(f'expected a list, got {type(items).__name__}',
                                  'write actions: [{at: 10, heart_rate: 1.2}, ...]')
    actions = []
    for k, item in enumerate(items):
        a = parse_action(item, case, where.sub('actions').sub(k), base_dir)
        if actions and a.at < actions[-1].at:
            where.sub('actions').sub(k).sub('at').fail(
                f'{a.at:g} s comes before the previous action at {actions[-1].at:g} s',
                'list the actions in time order')
        actions.append(a)
    variability = (_parse_variability(d['variability'], where.sub('variability'))
                   if d.get('variability') is not None else None)
    baro = (_parse_baroreflex(d['baroreflex'], where.sub('baroreflex'), case)
            if d.get('baroreflex') is not None else None)
    return Scenario(tuple(actions), variability, baro, source)


def load_scenario(path: str | Path, case: Case) -> Scenario:
    """Read and check the scenario file ``path`` (waveform files inside its folder)."""
    path = Path(path)
    return scenario_from_dict(read_yaml_file(path, 'scenario file'), case, str(path),
                              path.parent)


def parse_live_action(text: str, case: Case, source: str = 'scenario/action') -> Action:
    """One action from a message (JSON or YAML mapping); ``at`` optional (next beat).

    Data only: at most ``MAX_ACTION_BYTES``, no YAML aliases, nesting at most
    ``MAX_YAML_DEPTH``, an ``inlet_waveform`` only as an inline table (never a file).
    """
    if len(text.encode('utf-8', 'surrogatepass')) > MAX_ACTION_BYTES:
        raise ValueError(f'{source}: {len(text)} characters, more than {MAX_ACTION_BYTES} '
                         'bytes. Fix: send one action; an inlet_waveform table of at most '
                         'about 2000 rows.')
    try:
        data = read_message(text)
    except yaml.YAMLError as err:
        raise ValueError(f'{source}: not valid JSON or YAML: {_cut(str(err), 300)}. Fix: '
                         'send one mapping such as {"resistance": 2.0}.') from err
    return parse_action(data, case, _Where(source), live=True)


def read_message(text: str) -> Any:
    """A message's data, JSON read directly and anything else as YAML.

    ``json.loads`` takes a third of the YAML path's time (14 against 46 us for
    ``{"resistance": 1.01}``). Any other text, and JSON the YAML rules refuse (duplicate
    keys, NaN, nesting deeper than ``MAX_YAML_DEPTH``), goes to
    :func:`~hemo_ros.case.read_yaml`, which refuses it with its message.
    """
    try:
        data = json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_refuse)
    except (ValueError, RecursionError):
        return read_yaml(text)
    return data if _depth(data) <= MAX_YAML_DEPTH else read_yaml(text)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    keys = [k for k, _ in pairs]
    if len(set(keys)) != len(keys):
        raise ValueError('duplicate key')
    return dict(pairs)


def _refuse(constant: str) -> None:
    raise ValueError(constant)


def _depth(data: Any) -> int:
    """Nesting depth of lists and mappings in ``data`` (a scalar: 0), without recursion."""
    deepest, todo = 0, [(data, 1)]
    while todo:
        item, level = todo.pop()
        children = item.values() if isinstance(item, dict) else item \
            if isinstance(item, list) else None
        if children is not None:
            deepest = max(deepest, level)
            todo.extend((c, level + 1) for c in children)
    return deepest


def describe(action: Action) -> str:
    """Short text of an action, for logs: ``resistance x2 (d1)``, ``stenosis d1@0.5 ...``."""
    v = action.value
    if action.kind in ('heart_rate', 'stroke_volume'):
        text = f'{action.kind} x{v:g}'
    elif action.kind == 'resistance':
        text = f'resistance x{v.factor:g}' + (f' ({", ".join(v.outlets)})' if v.outlets else '')
    elif action.kind == 'stiffness':
        text = f'stiffness x{v.factor:g}' + (f' ({v.vessel})' if v.vessel else '')
    elif action.kind in ('hemorrhage', 'infusion'):
        text = f'{action.kind} {v.rate:g} m^3/s ' + ('from ' if action.kind == 'hemorrhage'
                                                     else 'into ') + v.site
    elif action.kind == 'contractility':
        text = f'contractility x{v.factor:g}' + (f' ({v.side})' if v.side else '')
    elif action.kind == 'valve':
        text = f'valve {v.name}: stenosis {v.stenosis:g}, regurgitation {v.regurgitation:g}'
    elif action.kind == 'stenosis':
        text = (f'stenosis {v.vessel}@{v.at:g}, {v.length:g} m, area reduction '
                f'{v.area_reduction:g}')
    else:
        text = f'inlet_waveform ({len(v.t)} samples, period {v.period:g} s)'
    return text + (f' over {action.ramp:g} s' if action.ramp else ' from the next beat')
