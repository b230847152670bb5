"""Load and validate a case file: YAML -> the frozen :class:`~hemo_ros.case.schema.Case`.

``load_case(path)`` reads, validates and builds a :class:`Case`; ``case_from_dict`` does the
same for an already parsed mapping. Every rejected input raises a ``ValueError`` whose
message names the file, the field path (``vessels[2] (name 'd1').wall.E``) and the fix
(:func:`field_error`). The keys, units and defaults are those of :mod:`hemo_ros.case.schema`
(listed in ``docs/case-file.md``). Checks that only a model can make (a tube law's or a blood
law's own parameter constraints) run when the solver builds the model
(:func:`hemo_ros.patient.model.check_models`), with the same message form.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import difflib
import math
from pathlib import Path
import re
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence

import numpy as np
import yaml

from hemo_ros.case.schema import (
    ACTIVATION_KEYS,
    BLOOD_MODEL_NAMES,
    BLOOD_PARAMETERS,
    BOILEAU_THICKNESS_LAW,
    CHAMBER_KEYS,
    CIRCULATION_KEYS,
    COMPARTMENT_KEYS,
    COMPLIANCE_RANGE,
    DENSITY_RANGE,
    DT_MAX_FRACTION,
    DT_MIN,
    E_RANGE,
    HEART_SIDES,
    INLET_KEYS,
    INLET_TYPES,
    JUNCTION_PRESSURES,
    LAYER_KEYS,
    LENGTH_MAX,
    MAX_ELEMENTS,
    MAX_RADIAL_ELEMENTS,
    MAX_REGURGITATION,
    NAME_PATTERN,
    OUTLET_KEYS,
    OUTLET_TYPES,
    PERIODIC_TOL,
    PROBE_KEYS,
    PROFILE_TYPES,
    RADIUS_RANGE,
    REFERENCE_PRESSURE_RANGE,
    RESISTANCE_RANGE,
    SOLVER_KEYS,
    THICKNESS_LAW_KEYS,
    THICKNESS_RANGE,
    TIME_SCHEMES,
    TOP_KEYS,
    VALVE_KEYS,
    VESSEL_KEYS,
    VESSEL_MODELS,
    VISCOSITY_RANGE,
    WALL_DEFAULTS,
    WALL_KEYS,
    WALL_TYPES,
    Activation,
    Blood,
    Case,
    Chamber,
    Circulation,
    Compartment,
    Inlet,
    Outlet,
    Probe,
    Profile,
    SolverSettings,
    Valve,
    Vessel,
    Wall,
    WallLayer,
)


def field_error(file: str, path: str, problem: str, fix: str) -> ValueError:
    """The ValueError for an invalid case field: file, field path, problem and fix."""
    return ValueError(f'{file}: {path or "<top level>"}: {problem}. Fix: {fix}.')


# ---------------------------------------------------------------------------------------
# Validation helpers
# ---------------------------------------------------------------------------------------

_REQUIRED = object()



@dataclass(frozen=True)
class _Ctx:
    """Where a value sits: the file and the field path, for error messages."""

    file: str
    path: str = ''

    def sub(self, key: str | int, label: str = '') -> '_Ctx':
        """Context of child ``key`` (a mapping key or a list index)."""
        if isinstance(key, int):
            part = f'[{key}]' + (f' (name {label!r})' if label else '')
            return _Ctx(self.file, self.path + part)
        return _Ctx(self.file, f'{self.path}.{key}' if self.path else key)

    def fail(self, problem: str, fix: str) -> None:
        """Raise the ValueError for this field: file, field path, problem and fix."""
        raise field_error(self.file, self.path, problem, fix)


def _did_you_mean(word: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(word).replace(' ', '_'), list(choices), n=1,
                                      cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ''


def _mapping(data: Any, ctx: _Ctx) -> Mapping:
    if not isinstance(data, Mapping):
        ctx.fail(f'expected a mapping of keys, got {type(data).__name__} {data!r}',
                 'write "key: value" entries')
    return data


def _check_keys(data: Any, allowed: Sequence[str], ctx: _Ctx,
                required: Sequence[str] = ()) -> Mapping:
    """Reject keys not in ``allowed`` (with a did-you-mean) and missing ``required`` keys."""
    data = _mapping(data, ctx)
    for key in data:
        if key not in allowed:
            ctx.sub(str(key)).fail(f'unknown key{_did_you_mean(key, allowed)}',
                                   f"use one of: {', '.join(allowed)}")
    for key in required:
        if key not in data:
            ctx.sub(key).fail('required field is missing', f'add {key}: <value>')
    return data


def _absent(data: Mapping, key: str, c: _Ctx, default: Any, fix: str) -> bool:
    """True if ``key`` is absent and has a default; refuses it (with ``fix``) if required."""
    if key in data:
        return False
    if default is _REQUIRED:
        c.fail('required field is missing', fix)
    return True


def _number(data: Mapping, key: str, ctx: _Ctx, default: Any = _REQUIRED,
            check: Optional[Callable[[float, _Ctx], None]] = None) -> Any:
    """A finite float ``data[key]`` (``default`` if absent), validated by ``check``."""
    c = ctx.sub(key)
    if _absent(data, key, c, default, f'add {key}: <number>'):
        return default
    value = data[key]
    if isinstance(value, str) and _FLOAT.match(value):
        c.fail(f'{value!r} was read as text, not a number (YAML 1.1 needs a decimal point '
               'and a signed exponent)', "write it as e.g. 7.0e+5, or read the file with "
               "hemo_ros.case.load_case")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        c.fail(f'expected a number, got {value!r}', 'give a plain number in SI units')
    if not math.isfinite(value):
        c.fail(f'{value!r} is not finite', 'give a finite number')
    if check is not None:
        check(float(value), c)
    return float(value)


def _integer(data: Mapping, key: str, ctx: _Ctx, default: Any = _REQUIRED,
             minimum: int = 1) -> Any:
    c = ctx.sub(key)
    if _absent(data, key, c, default, f'add {key}: <integer>'):
        return default
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, int):
        c.fail(f'expected an integer, got {value!r}', 'give a whole number')
    if value < minimum:
        c.fail(f'{value} is below the minimum {minimum}', f'give an integer >= {minimum}')
    return value


def _choice(data: Mapping, key: str, ctx: _Ctx, choices: Sequence[str],
            default: Any = _REQUIRED) -> str:
    c = ctx.sub(key)
    if _absent(data, key, c, default, f"add {key}: one of {', '.join(choices)}"):
        return default
    value = data[key]
    if value not in choices:
        c.fail(f'{value!r} is not supported{_did_you_mean(value, choices)}',
               f"use one of: {', '.join(choices)}")
    return value


def _text(data: Mapping, key: str, ctx: _Ctx, default: Any = _REQUIRED) -> str:
    c = ctx.sub(key)
    if _absent(data, key, c, default, f'add {key}: <text>'):
        return default
    value = data[key]
    if not isinstance(value, str) or (default is _REQUIRED and not value.strip()):
        c.fail(f'expected a non-empty string, got {value!r}', 'give a name in quotes')
    return value


_NAME = re.compile(NAME_PATTERN)


def name_problem(value: str) -> str:
    """'' if ``value`` can name a case or a probe, else why not.

    A case name becomes a file name, a probe name a CSV column and a ROS name token.
    """
    if _NAME.fullmatch(value):
        return ''
    return (f'{value!r} may hold only letters, digits, _ . - (no path separator, comma, '
            'quote, space or newline) and must not start with . or -')


def _name(data: Mapping, key: str, ctx: _Ctx) -> str:
    value = _text(data, key, ctx)
    problem = name_problem(value)
    if problem:
        ctx.sub(key).fail(problem, 'rename it, e.g. aorta_mid')
    return value


def time_step_problem(dt: float, periods: Sequence[float]) -> str:
    """'' if ``dt`` [s] is a usable time step for inlets of these periods [s], else why not."""
    if not (math.isfinite(dt) and dt >= DT_MIN):
        return f'dt = {dt!r} s is not a finite time step of at least {DT_MIN:g} s'
    for i, period in enumerate(periods):
        if dt > DT_MAX_FRACTION * period:
            return (f'dt = {dt!r} s is longer than {DT_MAX_FRACTION:g} of the period of '
                    f'inlets[{i}] ({period!r} s): fewer than {1 / DT_MAX_FRACTION:g} steps '
                    'per beat')
    return ''


def _flag(data: Mapping, key: str, ctx: _Ctx, default: bool) -> bool:
    value = data.get(key, default)
    if not isinstance(value, bool):
        ctx.sub(key).fail(f'expected true or false, got {value!r}', 'write true or false')
    return value


def _node_id(data: Mapping, key: str, ctx: _Ctx) -> str:
    c = ctx.sub(key)
    if key not in data:
        c.fail('required field is missing', f'add {key}: <graph node id>')
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, str)) or value == '':
        c.fail(f'expected an integer or string node id, got {value!r}',
               'give a node id such as 1 or "heart"')
    return str(value)


def _positive(value: float, ctx: _Ctx) -> None:
    if value <= 0.0:
        ctx.fail(f'{value!r} must be positive', 'give a value > 0')


def _non_negative(value: float, ctx: _Ctx) -> None:
    if value < 0.0:
        ctx.fail(f'{value!r} must not be negative', 'give a value >= 0')


def _in_range(lo: float, hi: float, unit: str, hint: str) -> Callable[[float, _Ctx], None]:
    """A check that ``lo <= value <= hi``; ``hint`` explains the likely unit mistake."""
    def check(value: float, ctx: _Ctx) -> None:
        if not lo <= value <= hi:
            ctx.fail(f'{value!r} {unit} is outside the plausible range {lo:g}..{hi:g} {unit}',
                     hint)
    return check


def _radius_check(value: float, ctx: _Ctx) -> None:
    _positive(value, ctx)
    if value > RADIUS_RANGE[1]:
        ctx.fail(f'{value!r} m is larger than {RADIUS_RANGE[1]} m (this looks like mm)',
                 'give the radius in metres, e.g. 3 mm -> 3.0e-3')
    if value < RADIUS_RANGE[0]:
        ctx.fail(f'{value!r} m is smaller than {RADIUS_RANGE[0]} m',
                 'give the radius in metres, e.g. 3 mm -> 3.0e-3')


def _length_check(value: float, ctx: _Ctx) -> None:
    _positive(value, ctx)
    if value > LENGTH_MAX:
        ctx.fail(f'{value!r} m is longer than {LENGTH_MAX} m (this looks like mm or cm)',
                 'give the length in metres, e.g. 12.6 cm -> 0.126')


def _resistance_check(value: float, ctx: _Ctx) -> None:
    _non_negative(value, ctx)
    if value > 0.0:
        _in_range(*RESISTANCE_RANGE, 'Pa s/m^3',
                  'give resistances in Pa s/m^3 (1 dyn s/cm^5 = 1e5 Pa s/m^3)')(value, ctx)


# ---------------------------------------------------------------------------------------
# Section parsers
# ---------------------------------------------------------------------------------------

def _parse_blood(data: Any, ctx: _Ctx) -> Blood:
    d = _check_keys(data if data is not None else {},
                    ('density', 'viscosity', 'model', 'parameters'), ctx)
    density = _number(d, 'density', ctx, Blood.density, _in_range(
        *DENSITY_RANGE, 'kg/m^3', 'give the density in kg/m^3 (1.06 g/cm^3 -> 1060)'))
    viscosity = _number(d, 'viscosity', ctx, Blood.viscosity, _in_range(
        *VISCOSITY_RANGE, 'Pa s', 'give the viscosity in Pa s (4 mPa s or 0.04 P -> 4.0e-3)'))
    model = _choice(d, 'model', ctx, BLOOD_MODEL_NAMES, 'newtonian')
    c = ctx.sub('parameters')
    raw = _check_keys(d.get('parameters') or {}, BLOOD_PARAMETERS[model], c)
    params = tuple((str(k), _number(raw, k, c)) for k in raw)
    return Blood(density, viscosity, model, params)


def _parse_solver(data: Any, ctx: _Ctx) -> SolverSettings:
    d = _check_keys(data if data is not None else {}, SOLVER_KEYS, ctx)
    s = SolverSettings()
    theta = _in_range(0.5, 1.0, '', 'use theta between 0.5 (Crank-Nicolson) and 1 (Euler)')
    cycles = _integer(d, 'cycles', ctx, s.cycles)
    min_cycles = _integer(d, 'min_cycles', ctx, min(s.min_cycles, cycles))
    if min_cycles > cycles:
        ctx.sub('min_cycles').fail(f'{min_cycles} exceeds cycles = {cycles}',
                                   'make min_cycles <= cycles')
    initial = d.get('initial_pressure')
    if initial is not None:
        initial = _number(d, 'initial_pressure', ctx, check=_in_range(
            *REFERENCE_PRESSURE_RANGE, 'Pa', 'give the pressure in Pa (1 mmHg = 133.3 Pa)'))
    pressure_tol = d.get('periodic_pressure_tol')
    if pressure_tol is not None:
        pressure_tol = _number(d, 'periodic_pressure_tol', ctx, check=_positive)
    return SolverSettings(
        dt=_number(d, 'dt', ctx, s.dt, _positive),
        theta=_number(d, 'theta', ctx, s.theta, theta),
        cycles=cycles, min_cycles=min_cycles,
        periodic_tol=_number(d, 'periodic_tol', ctx, s.periodic_tol, _positive),
        periodic_pressure_tol=pressure_tol,
        newton_tol=_number(d, 'newton_tol', ctx, s.newton_tol, _positive),
        max_newton=_integer(d, 'max_newton', ctx, s.max_newton),
        junction_pressure=_choice(d, 'junction_pressure', ctx, JUNCTION_PRESSURES, 'static'),
        time_scheme=_choice(d, 'time_scheme', ctx, TIME_SCHEMES, 'theta'),
        initial_pressure=initial,
        reuse_jacobian=_flag(d, 'reuse_jacobian', ctx, s.reuse_jacobian))


def _parse_profile(data: Any, ctx: _Ctx) -> Profile:
    d = _mapping(data, ctx)
    kind = _choice(d, 'type', ctx, PROFILE_TYPES, 'polynomial')
    alpha = _number(d, 'alpha', ctx, None, _in_range(
        1.0, 2.0, '', 'give the momentum-flux coefficient alpha = <u^2>/<u>^2: 1 for a flat '
        'profile, 4/3 for Poiseuille flow'))
    if kind != 'polynomial':
        _check_keys(d, ('type', 'alpha'), ctx)
        return Profile(kind, 2.0 if kind == 'parabolic' else Profile.gamma, alpha)
    _check_keys(d, ('type', 'gamma', 'alpha'), ctx)
    return Profile(kind, _number(d, 'gamma', ctx, Profile.gamma, _positive), alpha)


_WALL_CHECKS: dict[str, Callable[[float, _Ctx], None]] = {
    'E': _in_range(*E_RANGE, 'Pa', "give Young's modulus in Pa, e.g. 700 kPa -> 7.0e5"),
    'thickness': _in_range(*THICKNESS_RANGE, 'm',
                           'give the wall thickness in metres, e.g. 0.3 mm -> 3.0e-4'),
    'thickness_distal': _in_range(*THICKNESS_RANGE, 'm',
                                  'give the distal wall thickness in metres, e.g. 0.3 mm -> '
                                  '3.0e-4'),
    'poisson': _in_range(1.0e-3, 0.5, '', 'give a Poisson ratio in (0, 0.5]; 0.5 is '
                         'incompressible'),
    'reference_pressure': _in_range(
        *REFERENCE_PRESSURE_RANGE, 'Pa', 'give the pressure at which the radius is measured '
        'in Pa (1 mmHg = 133.3 Pa, 1 dyn/cm^2 = 0.1 Pa)'),
    'wall_viscosity': _non_negative, 'tau_sigma': _non_negative, 'tau_epsilon': _non_negative,
    'shear_modulus': _non_negative,
    'jm': _positive, 'k1': _non_negative, 'k3': _non_negative,
}


def _numbers(d: Mapping, key: str, ctx: _Ctx, check: Callable[[float, _Ctx], None],
             default: Any = _REQUIRED) -> tuple[float, ...]:
    """A list of finite numbers ``d[key]`` as a tuple, each validated by ``check``."""
    if key not in d and default is not _REQUIRED:
        return default
    items = d.get(key)
    if not isinstance(items, list):
        ctx.sub(key).fail(f'expected a list of numbers, got {items!r}', f'write {key}: [...]')
    return tuple(_number({key: x}, key, ctx.sub(key).sub(i), check=check)
                 for i, x in enumerate(items))


def _wall_fields(d: Mapping, keys: Sequence[str], ctx: _Ctx,
                 defaults: Optional[Mapping[str, Any]] = None) -> dict[str, Any]:
    """Parse the numeric (and list) fields ``keys`` of a wall or wall layer mapping."""
    out: dict[str, Any] = {}
    defaults = {**WALL_DEFAULTS, **(defaults or {})}
    for key in keys:
        default = defaults.get(key, _REQUIRED)
        if key in ('prony_moduli', 'prony_rates'):
            chk = _non_negative if key == 'prony_moduli' else _positive
            out[key] = _numbers(d, key, ctx, chk, default)
        elif key == 'layers':
            out[key] = _parse_layers(d, ctx)
        elif key == 'thickness_law':
            out[key] = _parse_thickness_law(d, ctx)
        else:
            out[key] = _number(d, key, ctx, default, _WALL_CHECKS.get(key))
    if len(out.get('prony_moduli', ())) != len(out.get('prony_rates', ())):
        ctx.sub('prony_rates').fail('prony_moduli and prony_rates differ in length',
                                    'give one rate [1/s] per modulus [Pa]')
    if out.get('tau_epsilon', 0.0) > out.get('tau_sigma', 0.0):
        ctx.sub('tau_epsilon').fail('tau_epsilon exceeds tau_sigma',
                                    'give tau_sigma >= tau_epsilon (Fung 1993, sec. 2.11)')
    return out


def _parse_layers(d: Mapping, ctx: _Ctx) -> tuple[WallLayer, ...]:
    items = d.get('layers')
    if not isinstance(items, list) or len(items) not in (1, 2):
        ctx.sub('layers').fail(f'expected a list of 1 or 2 layers, got {items!r}',
                               'list the layers innermost first (media, adventitia)')
    layers = []
    for i, item in enumerate(items):
        c = ctx.sub('layers').sub(i)
        layer = _check_keys(item, LAYER_KEYS, c, required=('thickness', 'E'))
        layers.append(WallLayer(**_wall_fields(layer, LAYER_KEYS, c)))
    return tuple(layers)


def _merge(defaults: Mapping, own: Any, ctx: _Ctx) -> dict:
    """``own`` over ``defaults``; defaults of another wall/profile type are not merged."""
    own = dict(_mapping(own if own is not None else {}, ctx))
    if 'type' in own and 'type' in defaults and own['type'] != defaults['type']:
        return own
    return {**defaults, **own}


def _parse_thickness_law(d: Mapping, ctx: _Ctx) -> tuple[float, ...]:
    """``thickness_law: {a, b, c, d}`` as the tuple (a, b, c, d); () if absent."""
    if 'thickness_law' not in d:
        return ()
    c = ctx.sub('thickness_law')
    law = _check_keys(d['thickness_law'], THICKNESS_LAW_KEYS, c, required=THICKNESS_LAW_KEYS)
    return tuple(_number(law, k, c) for k in THICKNESS_LAW_KEYS)


def _parse_wall(data: Mapping, radii: tuple[float, float], ctx: _Ctx) -> Wall:
    kind = _choice(data, 'type', ctx, WALL_TYPES, 'linear_elastic')
    d = _check_keys(data, ('type',) + WALL_KEYS[kind], ctx)
    # Gent: E is optional (the law takes G = E / 3 when shear_modulus is not given).
    defaults = {'E': 0.0} if kind == 'gent' else {}
    if 'thickness_law' in d:
        for key in ('thickness', 'thickness_distal'):
            if key in d:
                ctx.sub(key).fail('both thickness_law and a thickness value are given',
                                  'give either thickness_law (h at the local radius) or '
                                  'thickness [, thickness_distal]')
        defaults['thickness'] = 0.0
    wall = Wall(kind, **_wall_fields(d, WALL_KEYS[kind], ctx, defaults))
    if wall.thickness_law:
        _check_thickness_law(wall, radii, ctx.sub('thickness_law'))
        wall = replace(wall, thickness=float(wall.thickness_at(0.5 * sum(radii), 0.5)))
    if kind == 'olufsen':
        _check_olufsen(wall, 0.5 * sum(radii), ctx)
    return wall


def _check_thickness_law(w: Wall, radii: tuple[float, float], ctx: _Ctx) -> None:
    lo, hi = THICKNESS_RANGE
    for r in radii:
        h = float(w.thickness_at(r, 0.0))
        if not lo <= h <= hi:
            ctx.fail(f'h = {h:g} m at radius {r:g} m is outside the plausible range '
                     f'{lo:g}..{hi:g} m', 'give b and d in 1/m (Boileau 2015 eq 17: '
                     f'a, b, c, d = {", ".join(f"{x:g}" for x in BOILEAU_THICKNESS_LAW)})')


def _check_olufsen(w: Wall, radius: float, ctx: _Ctx) -> None:
    if w.k1 > 0.0 and -100.0 < w.k2 < 0.0:
        ctx.sub('k2').fail(f'{w.k2!r} 1/m looks like 1/cm (Olufsen 2000: -22.53 1/cm)',
                           'give k2 in 1/m: multiply a 1/cm value by 100')
    if w.k1 * math.exp(w.k2 * radius) + w.k3 <= 0.0:
        ctx.fail('k1 exp(k2 r) + k3 is not positive at the vessel radius',
                 'give k1 >= 0, k3 >= 0 with at least one positive')


def _parse_radii(d: Mapping, ctx: _Ctx) -> tuple[float, float]:
    has_taper = 'radius_proximal' in d or 'radius_distal' in d
    if 'radius' in d and has_taper:
        ctx.sub('radius').fail('both radius and radius_proximal/radius_distal are given',
                               'give either radius (uniform) or both tapering radii')
    if 'radius' in d:
        r = _number(d, 'radius', ctx, check=_radius_check)
        return r, r
    if not has_taper:
        ctx.sub('radius').fail('required field is missing',
                               'add radius: <m> (or radius_proximal and radius_distal)')
    return (_number(d, 'radius_proximal', ctx, check=_radius_check),
            _number(d, 'radius_distal', ctx, check=_radius_check))


def _parse_elements(d: Mapping, length: float, ctx: _Ctx) -> int:
    if ('elements' in d) == ('element_length' in d):
        ctx.sub('elements').fail('give exactly one of elements and element_length',
                                 'add elements: <int> or element_length: <m>')
    if 'elements' in d:
        n = _integer(d, 'elements', ctx)
    else:
        h = _number(d, 'element_length', ctx, check=_positive)
        n = max(1, math.ceil(length / h - 1e-9))
    if n > MAX_ELEMENTS:
        ctx.sub('elements' if 'elements' in d else 'element_length').fail(
            f'{n} elements in one vessel is more than the limit {MAX_ELEMENTS} (1e6 elements '
            'need about 8 GB)', 'use element_length of about 1 mm or more; 10-100 elements '
            'per vessel are usual')
    return n


def _parse_vessel(data: Any, index: int, defaults: Mapping, ctx: _Ctx) -> Vessel:
    raw = _mapping(data, ctx.sub(index))
    name = raw.get('name') if isinstance(raw.get('name'), str) else ''
    c = ctx.sub(index, name)
    d = _check_keys(raw, VESSEL_KEYS, c, required=('name', 'source', 'target', 'length'))
    name = _text(d, 'name', c)
    length = _number(d, 'length', c, check=_length_check)
    r0, r1 = _parse_radii(d, c)
    profile = _parse_profile(_merge(defaults['profile'], d.get('profile'), c.sub('profile')),
                             c.sub('profile'))
    wall = _parse_wall(_merge(defaults['wall'], d.get('wall'), c.sub('wall')), (r0, r1),
                       c.sub('wall'))
    h = (max(wall.thickness, wall.thickness_distal or 0.0)
         + sum(layer.thickness for layer in wall.layers))
    if h >= min(r0, r1):
        c.sub('wall').sub('layers' if wall.layers else 'thickness').fail(
            f'{h!r} m is not thinner than the lumen radius {min(r0, r1)!r} m',
            'give the wall thickness in metres, usually about a tenth of the radius')
    source, target = _node_id(d, 'source', c), _node_id(d, 'target', c)
    if source == target:
        c.sub('target').fail(f'source and target are the same node {source!r} (a self-loop)',
                             'give the vessel two different end nodes')
    model = _choice(d, 'model', c, VESSEL_MODELS, '1d')
    n_r = _integer(d, 'radial_elements', c, Vessel.radial_elements)
    if not 1 <= n_r <= MAX_RADIAL_ELEMENTS:
        c.sub('radial_elements').fail(f'{n_r} is outside 1..{MAX_RADIAL_ELEMENTS}',
                                      'use 4 to 16 radial elements')
    return Vessel(name, length, r0, r1, _parse_elements(d, length, c), source, target,
                  wall, profile, model, n_r)


MAX_TABLE_FILE_BYTES = 1_000_000      # an inlet table file [bytes]
MAX_YAML_FILE_BYTES = 10_000_000      # a case or scenario file [bytes]


def file_problem(path: Path, max_bytes: int) -> str:
    """'' if ``path`` is a regular file of at most ``max_bytes``, else what is wrong with it.

    A device such as /dev/zero would otherwise be read forever.
    """
    try:
        if not path.is_file():
            return 'not a regular file' if path.exists() else 'no such file'
        size = path.stat().st_size
    except OSError as err:
        return str(err)
    return f'{size} bytes, more than {max_bytes}' if size > max_bytes else ''


def _read_table(data: Mapping, ctx: _Ctx, base_dir: Path) -> np.ndarray:
    if ('file' in data) == ('table' in data):
        ctx.sub('table').fail('give exactly one of file and table',
                              'add file: <path relative to the case file> or table: [[t, q]]')
    if 'file' in data:
        path = base_dir / _text(data, 'file', ctx)
        problem = file_problem(path, MAX_TABLE_FILE_BYTES)
        if problem:
            ctx.sub('file').fail(f'cannot read {str(path)!r}: {problem}', 'give a path, '
                                 'relative to the case file, to a 2-column text file "t value"')
        try:
            arr = np.loadtxt(path, ndmin=2)
        except (OSError, ValueError) as err:
            ctx.sub('file').fail(f'cannot read {str(path)!r}: {err}',
                                 'give a path, relative to the case file, to a 2-column '
                                 'text file "t value"')
        c = ctx.sub('file')
    else:
        c = ctx.sub('table')
        try:
            arr = np.array(data['table'], dtype=float, ndmin=2)
        except (TypeError, ValueError):
            c.fail('expected a list of [t, value] pairs', 'write table: [[0.0, q0], ...]')
    if arr.ndim != 2 or arr.shape[1] != 2:
        c.fail(f'expected 2 columns (t, value), got shape {arr.shape}',
               'give one "t value" pair per row')
    return arr


def _check_waveform(arr: np.ndarray, ctx: _Ctx) -> None:
    t = arr[:, 0]
    if len(t) < 4:
        ctx.fail(f'only {len(t)} samples', 'give at least 4 (t, value) samples of one cycle')
    if not np.all(np.isfinite(arr)):
        row = int(np.argmin(np.all(np.isfinite(arr), axis=1)))
        ctx.fail(f'row {row} is not finite: {arr[row].tolist()}', 'remove or fix that row')
    if t[0] != 0.0:
        ctx.fail(f'the first time is {float(t[0])!r}, not 0',
                 'shift the times so the cycle starts at t = 0')
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        ctx.fail(f'times are not increasing at row {i} (t = {float(t[i - 1])!r} then '
                 f'{float(t[i])!r})',
                 'sort the rows by time and remove duplicate times')


def _inlet_period(d: Mapping, arr: np.ndarray, ctx: _Ctx) -> float:
    t, v = arr[:, 0], arr[:, 1]
    if 'period' in d:
        period = _number(d, 'period', ctx, check=_positive)
        if period < t[-1]:
            ctx.sub('period').fail(f'{period!r} s is shorter than the table ({float(t[-1])!r} s)',
                                   'give one cycle in the table, period >= its last time')
        return period
    peak = float(np.max(np.abs(v)))
    if abs(v[-1] - v[0]) > PERIODIC_TOL * peak:
        ctx.sub('period').fail(
            f'period is omitted but the first value {float(v[0])!r} and last value '
            f'{float(v[-1])!r} differ '
            f'by more than {PERIODIC_TOL:.0%} of the peak {peak!r} (not one closed cycle)',
            'add period: <s> (the table then wraps from its last time to the period), or end '
            'the table with the first value at t = period')
    return float(t[-1])


def _parse_inlet(data: Any, index: int, ctx: _Ctx, base_dir: Path) -> Inlet:
    c = ctx.sub(index)
    d = _check_keys(data, INLET_KEYS, c,
                    required=('vessel',))
    arr = _read_table(d, c, base_dir)
    _check_waveform(arr, c.sub('file' if 'file' in d else 'table'))
    scale = _number(d, 'scale', c, 1.0)
    if scale <= 0.0:
        c.sub('scale').fail(f'scale is {scale!r}: 0 switches the inlet off, a negative one '
                            'reverses the flow (negative pressures)', 'give a scale > 0')
    return Inlet(_text(d, 'vessel', c), tuple(arr[:, 0].tolist()), tuple(arr[:, 1].tolist()),
                 _inlet_period(d, arr, c), _choice(d, 'type', c, INLET_TYPES, 'flow'), scale)


def _parse_outlet(data: Any, index: int, ctx: _Ctx) -> Outlet:
    c = ctx.sub(index)
    kind = _choice(_mapping(data, c), 'type', c, OUTLET_TYPES, 'windkessel3')
    d = _check_keys(data, OUTLET_KEYS[kind], c, required=('vessel',))
    vessel = _text(d, 'vessel', c)
    if kind == 'non_reflecting':
        return Outlet(vessel, kind)
    p_ven = _number(d, 'venous_pressure', c, 0.0, _in_range(
        *REFERENCE_PRESSURE_RANGE, 'Pa', 'give the pressure in Pa (1 mmHg = 133.3 Pa)'))
    R1 = _number(d, 'R1', c, check=_resistance_check)
    if kind == 'resistance':
        return Outlet(vessel, kind, R1=R1, venous_pressure=p_ven)
    C = _number(d, 'C', c, check=_in_range(
        *COMPLIANCE_RANGE, 'm^3/Pa', 'give the compliance in m^3/Pa (1 cm^5/dyn = 1e-5 m^3/Pa)'))
    R2 = _number(d, 'R2', c, check=_resistance_check)
    _positive(R2, c.sub('R2'))
    return Outlet(vessel, kind, R1=R1, C=C, R2=R2, venous_pressure=p_ven)


def _parse_probe(data: Any, index: int, ctx: _Ctx) -> Probe:
    c = ctx.sub(index)
    d = _check_keys(data, PROBE_KEYS, c, required=PROBE_KEYS)
    at = _number(d, 'at', c, check=_in_range(0.0, 1.0, '', 'give at as a fraction 0..1 of '
                                             'the vessel length'))
    return Probe(_name(d, 'name', c), _text(d, 'vessel', c), at)


def _parse_pwv_probes(data: Mapping, ctx: _Ctx) -> tuple[str, ...]:
    items = data.get('pwv_probes')
    if items is None:
        return ()
    if (not isinstance(items, list) or len(items) != 2
            or not all(isinstance(x, str) for x in items) or items[0] == items[1]):
        ctx.sub('pwv_probes').fail(f'expected two different probe names, got {items!r}',
                                   'give pwv_probes: [near_probe, far_probe]')
    return tuple(items)


def _check_pwv_probes(case: Case, ctx: _Ctx) -> None:
    names = [p.name for p in case.probes]
    for i, name in enumerate(case.pwv_probes):
        if name not in names:
            ctx.sub('pwv_probes').sub(i).fail(
                f'unknown probe {name!r}{_did_you_mean(name, names)}',
                'name a probe listed under probes')


def _parse_list(data: Mapping, key: str, ctx: _Ctx, parse: Callable[[Any, int], Any],
                required: bool = True) -> tuple:
    items = data.get(key)
    if items is None and not required:
        return ()
    if not isinstance(items, list) or (required and not items):
        ctx.sub(key).fail(f'expected a non-empty list, got {items!r}',
                          f'add {key}: with at least one "- ..." entry')
    return tuple(parse(item, i) for i, item in enumerate(items))


def _parse_activation(data: Any, ctx: _Ctx) -> Activation:
    d = _check_keys(data, ACTIVATION_KEYS, ctx, required=ACTIVATION_KEYS)
    t_shift = _number(d, 't_shift', ctx, check=_non_negative)
    tau1, tau2, m1, m2 = (_number(d, k, ctx, check=_positive) for k in ACTIVATION_KEYS[1:])
    return Activation(t_shift, tau1, tau2, m1, m2)


_ELASTANCE = _in_range(1.0e5, 1.0e10, 'Pa/m^3', 'give elastances in Pa/m^3 (1 mmHg/ml = '
                       '1.333e8 Pa/m^3)')
_VOLUME = _in_range(0.0, 5.0e-3, 'm^3', 'give volumes in m^3 (1 ml = 1e-6 m^3)')


def _parse_chamber(data: Any, index: int, ctx: _Ctx) -> Chamber:
    c = ctx.sub(index)
    d = _check_keys(data, CHAMBER_KEYS, c, required=CHAMBER_KEYS[:-1])
    return Chamber(_text(d, 'name', c), _number(d, 'E_pass', c, check=_ELASTANCE),
                   _number(d, 'E_act', c, check=_ELASTANCE),
                   _number(d, 'V_rest', c, check=_VOLUME),
                   _parse_activation(d['activation'], c.sub('activation')),
                   _number(d, 'initial_volume', c, check=_VOLUME),
                   _choice(d, 'side', c, HEART_SIDES, 'left'))


def _fraction_below_one(value: float, ctx: _Ctx) -> None:
    if not 0.0 <= value < 1.0:
        ctx.fail(f'{value!r} is outside 0 <= s < 1', 'give a fraction, e.g. 0.5')


def _parse_valve(data: Any, index: int, ctx: _Ctx) -> Valve:
    c = ctx.sub(index)
    d = _check_keys(data, VALVE_KEYS, c, required=VALVE_KEYS[:5])
    R_min = _number(d, 'R_min', c, check=_resistance_check)
    _positive(R_min, c.sub('R_min'))
    R_max = _number(d, 'R_max', c, check=_resistance_check)
    if R_max <= R_min:
        c.sub('R_max').fail(f'R_max {R_max!r} is not above R_min {R_min!r}',
                            'give the closed resistance R_max > R_min')
    return Valve(_text(d, 'name', c), _text(d, 'upstream', c), _text(d, 'downstream', c),
                 R_min, R_max, _number(d, 'stenosis', c, 0.0, _fraction_below_one),
                 _number(d, 'regurgitation', c, 0.0, _in_range(
                     0.0, MAX_REGURGITATION, '', 'give the leak as a fraction of the open '
                     'conductance, e.g. 0.005 (a severe regurgitation)')))


def _parse_compartment(data: Any, index: int, ctx: _Ctx) -> Compartment:
    c = ctx.sub(index)
    d = _check_keys(data, COMPARTMENT_KEYS, c, required=('name', 'downstream', 'R', 'C'))
    name = _text(d, 'name', c)
    R = _number(d, 'R', c, check=_resistance_check)
    _positive(R, c.sub('R'))
    return Compartment(name, _text(d, 'upstream', c, name), _text(d, 'downstream', c), R,
                       _number(d, 'C', c, check=_in_range(*COMPLIANCE_RANGE, 'm^3/Pa',
                                                          'give the compliance in m^3/Pa')),
                       _number(d, 'L', c, 0.0, _non_negative), _number(d, 'V0', c, 0.0, _VOLUME),
                       _number(d, 'initial_pressure', c, 0.0, _in_range(
                           *REFERENCE_PRESSURE_RANGE, 'Pa', 'give the pressure in Pa')),
                       _number(d, 'initial_flow', c, 0.0))


def _parse_circulation(data: Any, ctx: _Ctx) -> Optional[Circulation]:
    if data is None:
        return None
    d = _check_keys(data, CIRCULATION_KEYS, ctx, required=('period', 'chambers', 'valves'))
    return Circulation(
        _number(d, 'period', ctx, check=_in_range(0.2, 3.0, 's', 'give the heart period in s')),
        _parse_list(d, 'chambers', ctx, lambda x, i: _parse_chamber(x, i, ctx.sub('chambers'))),
        _parse_list(d, 'valves', ctx, lambda x, i: _parse_valve(x, i, ctx.sub('valves'))),
        _parse_list(d, 'compartments', ctx,
                    lambda x, i: _parse_compartment(x, i, ctx.sub('compartments')), False),
        _text(d, 'drain', ctx, ''), _number(d, 'peripheral_volume', ctx, 0.0, _VOLUME),
        _number(d, 'valve_smoothing', ctx, 1.0, _in_range(1e-3, 100.0, 'Pa',
                                                          'give a width in Pa, e.g. 1.0')),
        _block_probes(d, ctx))


def _block_probes(data: Mapping, ctx: _Ctx) -> tuple[str, ...]:
    items = data.get('probes') or []
    if not isinstance(items, list) or not all(isinstance(x, str) and x for x in items):
        ctx.sub('probes').fail(f'expected a list of block names, got {items!r}',
                               'give probes: [LV, AR_SYS] (chambers or compartments)')
    return tuple(items)


def _check_heart_ports(case: Case, ctx: _Ctx) -> None:
    """1D vessels join the circulation at valve-fed roots and Windkessel outlets only."""
    vessels = {v.name: v for v in case.vessels}
    targets = {v.target for v in case.vessels}
    for i, valve in enumerate(case.circulation.valves):
        c = ctx.sub('circulation').sub('valves').sub(i, valve.name)
        if valve.upstream in vessels:
            c.sub('upstream').fail(f'{valve.upstream!r} is a 1D vessel',
                                   'a valve takes blood from a chamber or compartment')
        root = vessels.get(valve.downstream)
        if root is not None and root.source in targets:
            c.sub('downstream').fail(f'vessel {root.name!r} is fed by another vessel',
                                     'a valve feeds the proximal end of a root vessel')
    for i, outlet in enumerate(case.outlets):
        if outlet.kind != 'windkessel3':
            ctx.sub('outlets').sub(i, outlet.vessel).sub('type').fail(
                f'{outlet.kind!r} in a case with a heart',
                'give every outlet type: windkessel3 (it empties into circulation.drain)')


def _check_circulation(case: Case, ctx: _Ctx) -> None:
    """Every valve and compartment end names a node: a chamber, a compartment or a vessel."""
    circ = case.circulation
    if circ is None:
        return
    names = [x.name for x in circ.chambers + circ.valves + circ.compartments]
    _check_unique(names, ctx, 'circulation block')
    probed = {c.name for c in circ.chambers + circ.compartments}
    for i, name in enumerate(circ.probes):
        if name not in probed:
            ctx.sub('probes').sub(i).fail(f'unknown block {name!r}{_did_you_mean(name, probed)}',
                                          'name a chamber or a compartment')
    nodes = ({c.name for c in circ.chambers} | {c.upstream for c in circ.compartments}
             | {v.name for v in case.vessels})
    for key, items in (('valves', circ.valves), ('compartments', circ.compartments)):
        for i, item in enumerate(items):
            for end in ('upstream', 'downstream'):
                node = getattr(item, end)
                if node not in nodes:
                    ctx.sub(key).sub(i, item.name).sub(end).fail(
                        f'unknown node {node!r}{_did_you_mean(node, nodes)}',
                        'name a chamber, a compartment (its upstream node) or a 1D vessel')
    if case.vessels and circ.drain not in nodes - {v.name for v in case.vessels}:
        ctx.sub('drain').fail(f'drain {circ.drain!r} is not a chamber or compartment node',
                              'name the systemic venous compartment the outlets empty into')
    if case.inlets:
        ctx.fail('a case with a circulation has a heart: it takes no inlets',
                 'remove inlets: (the aortic valve feeds the root vessel)')


# ---------------------------------------------------------------------------------------
# Cross-checks: names and graph topology
# ---------------------------------------------------------------------------------------

def _check_unique(names: Sequence[str], ctx: _Ctx, what: str) -> None:
    seen: set[str] = set()
    for i, name in enumerate(names):
        if name in seen:
            ctx.sub(i, name).sub('name').fail(f'duplicate {what} name {name!r}',
                                              f'give every {what} a unique name')
        seen.add(name)


def _check_references(items: Sequence[Any], names: Sequence[str], ctx: _Ctx) -> None:
    for i, item in enumerate(items):
        if item.vessel not in names:
            ctx.sub(i).sub('vessel').fail(
                f'unknown vessel {item.vessel!r}{_did_you_mean(item.vessel, names)}',
                'name a vessel listed under vessels')


def _node_ends(vessels: Sequence[Vessel]) -> dict[str, list[tuple[str, str]]]:
    """Graph node id -> [(vessel name, 'source' | 'target'), ...]."""
    ends: dict[str, list[tuple[str, str]]] = {}
    for v in vessels:
        ends.setdefault(v.source, []).append((v.name, 'source'))
        ends.setdefault(v.target, []).append((v.name, 'target'))
    return ends


def _check_boundaries(items: Sequence[Any], vessels: Mapping[str, Vessel],
                      ends: Mapping[str, list], end: str, ctx: _Ctx) -> None:
    """Each inlet (outlet) must sit alone at the free source (target) end of its vessel."""
    used: set[str] = set()
    for i, item in enumerate(items):
        c = ctx.sub(i).sub('vessel')
        if item.vessel in used:
            c.fail(f'vessel {item.vessel!r} has two {ctx.path}', 'keep one entry per vessel')
        used.add(item.vessel)
        node = getattr(vessels[item.vessel], end)
        others = [n for n, _ in ends[node] if n != item.vessel]
        if others:
            c.fail(f'the {end} node {node!r} of {item.vessel!r} is a junction with {others}',
                   f'put {ctx.path} only at a free vessel end ({end} end of a terminal vessel)')


def _check_free_ends(vessels: Sequence[Vessel], ends: Mapping[str, list], inlets: set[str],
                     outlets: set[str], ctx: _Ctx) -> None:
    for node, members in ends.items():
        if len(members) > 1:
            continue
        name, end = members[0]
        if (end == 'source' and name not in inlets) or (end == 'target' and name not in outlets):
            i = [v.name for v in vessels].index(name)
            what = 'inlet' if end == 'source' else 'outlet'
            ctx.sub(i, name).sub(end).fail(
                f'the {end} end (node {node!r}) is free: no other vessel and no {what} there',
                f'add an {what} for vessel {name!r} or connect another vessel to node {node!r}')


def _check_connected(vessels: Sequence[Vessel], ctx: _Ctx) -> None:
    adjacent: dict[str, set[str]] = {}
    for v in vessels:
        adjacent.setdefault(v.source, set()).add(v.target)
        adjacent.setdefault(v.target, set()).add(v.source)
    start = vessels[0].source
    seen, todo = {start}, [start]
    while todo:
        for nxt in adjacent[todo.pop()] - seen:
            seen.add(nxt)
            todo.append(nxt)
    apart = [v.name for v in vessels if v.source not in seen]
    if apart:
        ctx.fail(f'the network is disconnected: {apart} are not connected to '
                 f'{vessels[0].name!r}', 'connect all vessels into one network or split the '
                 'case into several files')


def _check_topology(case: Case, ctx: _Ctx) -> None:
    names = [v.name for v in case.vessels]
    _check_unique(names, ctx.sub('vessels'), 'vessel')
    _check_unique([p.name for p in case.probes], ctx.sub('probes'), 'probe')
    for key in ('inlets', 'outlets', 'probes'):
        _check_references(getattr(case, key), names, ctx.sub(key))
    by_name = {v.name: v for v in case.vessels}
    ends = _node_ends(case.vessels)
    _check_boundaries(case.inlets, by_name, ends, 'source', ctx.sub('inlets'))
    _check_boundaries(case.outlets, by_name, ends, 'target', ctx.sub('outlets'))
    fed = {v.downstream for v in case.circulation.valves} if case.circulation else set()
    _check_free_ends(case.vessels, ends, {i.vessel for i in case.inlets} | fed,
                     {o.vessel for o in case.outlets}, ctx.sub('vessels'))
    _check_connected(case.vessels, ctx.sub('vessels'))
    _check_pwv_probes(case, ctx)
    problem = time_step_problem(case.solver.dt, [i.period for i in case.inlets])
    if problem:
        ctx.sub('solver').sub('dt').fail(problem, 'give dt in seconds, e.g. 1.0e-3')


# ---------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------

def case_from_dict(data: Any, source: str = '<dict>',
                   base_dir: Optional[str | Path] = None) -> Case:
    """Validate a parsed case mapping and build the frozen :class:`Case`.

    Parameters
    ----------
    data : mapping
        The case, with the keys of ``docs/case-file.md`` (SI units).
    source : str
        File name used in error messages and stored as ``Case.source_path``.
    base_dir : str or Path, optional
        Directory that relative inlet ``file:`` paths start from; default: the directory
        of ``source`` if it is a path, else the current directory.

    Returns
    -------
    Case

    Raises
    ------
    ValueError
        On the first invalid field; the message names ``source``, the field path and the fix.
    """
    ctx = _Ctx(source)
    heart = isinstance(data, Mapping) and data.get('circulation') is not None
    d = _check_keys(data, TOP_KEYS, ctx,
                    required=('name',) if heart else ('name', 'vessels', 'inlets', 'outlets'))
    if base_dir is None:
        base_dir = Path(source).parent if not source.startswith('<') else Path.cwd()
    defaults = {'wall': dict(_mapping(d.get('wall_defaults') or {}, ctx.sub('wall_defaults'))),
                'profile': dict(_mapping(d.get('profile_defaults') or {},
                                         ctx.sub('profile_defaults')))}
    vessels_ctx = ctx.sub('vessels')
    case = Case(
        name=_name(d, 'name', ctx),
        blood=_parse_blood(d.get('blood'), ctx.sub('blood')),
        vessels=_parse_list(d, 'vessels', ctx,
                            lambda x, i: _parse_vessel(x, i, defaults, vessels_ctx), not heart),
        inlets=_parse_list(d, 'inlets', ctx,
                           lambda x, i: _parse_inlet(x, i, ctx.sub('inlets'), Path(base_dir)),
                           not heart),
        outlets=_parse_list(d, 'outlets', ctx,
                            lambda x, i: _parse_outlet(x, i, ctx.sub('outlets')), not heart),
        circulation=_parse_circulation(d.get('circulation'), ctx.sub('circulation')),
        probes=_parse_list(d, 'probes', ctx, lambda x, i: _parse_probe(x, i, ctx.sub('probes')),
                           required=False),
        pwv_probes=_parse_pwv_probes(d, ctx),
        solver=_parse_solver(d.get('solver'), ctx.sub('solver')),
        description=_text(d, 'description', ctx, ''),
        source_path=source if not source.startswith('<') else '')
    _check_circulation(case, ctx.sub('circulation'))
    if case.circulation is not None:
        _check_heart_ports(case, ctx)
    if case.vessels:
        _check_topology(case, ctx)
    return case


# YAML 1.2 floats: PyYAML's YAML 1.1 resolver reads 7.0e5 or 1e-3 as strings.
_FLOAT = re.compile(r'''^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)(?:[eE][-+]?[0-9]+)?$''')


MAX_YAML_DEPTH = 32          # nesting of mappings and lists in any YAML or JSON read


class _NoDuplicates:
    """Constructor mix-in: a key given twice in one mapping is an error (not: the last wins)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                continue                 # refused by SafeConstructor below
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    'while reading a mapping', node.start_mark,
                    f'key {key!r} is given twice (first {seen[key]}); remove one of them',
                    key_node.start_mark)
            seen[key] = f'line {key_node.start_mark.line + 1}'
        return super().construct_mapping(node, deep)


class _Loader(_NoDuplicates, yaml.SafeLoader):
    """Safe YAML loader that also reads exponent floats without a sign or a point."""


class _FastLoader(_NoDuplicates, getattr(yaml, 'CSafeLoader', yaml.SafeLoader)):
    """:class:`_Loader` on libyaml's C parser: ~10x faster, but its errors quote no excerpt."""


for _loader in (_Loader, _FastLoader):
    _loader.add_implicit_resolver('tag:yaml.org,2002:float',
                                  re.compile(r'''^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)'''
                                             r'''[eE][-+]?[0-9]+$'''), list('-+0123456789.'))


class YamlRefused(yaml.composer.ComposerError):
    """Valid YAML that is not accepted: an alias, or nesting too deep."""


def _check_structure(text: str, max_depth: int, loader: type) -> None:
    """Refuse aliases and nesting deeper than ``max_depth``, before anything is built.

    An alias (``*name``) lets a few hundred bytes expand to gigabytes; both are seen in the
    parser's events.
    """
    depth = 0
    for event in yaml.parse(text, Loader=loader):
        if isinstance(event, yaml.AliasEvent):
            raise YamlRefused(
                None, None, f'alias *{event.anchor} is not accepted (anchors and aliases can '
                'expand a small file into gigabytes); write the value out', event.start_mark)
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > max_depth:
                raise YamlRefused(
                    None, None, f'nested deeper than {max_depth} mappings or lists; flatten '
                    'the document', event.start_mark)
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1


def read_yaml(text: str, max_depth: int = MAX_YAML_DEPTH) -> Any:
    """Parse YAML ``text`` safely, reading 7.0e5-style exponent floats as numbers.

    Raises ``yaml.YAMLError`` for invalid YAML, an alias, a duplicate key or nesting deeper
    than ``max_depth``.
    """
    try:
        _check_structure(text, max_depth, _FastLoader)
        return yaml.load(text, Loader=_FastLoader)
    except YamlRefused:
        raise
    except yaml.YAMLError:
        # Parse again in pure Python for the error: its message quotes the offending line.
        _check_structure(text, max_depth, _Loader)
        return yaml.load(text, Loader=_Loader)


def read_yaml_file(path: Path, what: str = 'case file') -> Any:
    """Parse YAML file ``path``; ValueError naming the file and the fix if it cannot."""
    problem = file_problem(path, MAX_YAML_FILE_BYTES)
    if problem:
        raise ValueError(f'{path}: cannot read the {what}: {problem}. Fix: give the path of a '
                         f'YAML {what}.')
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f'{path}: cannot read the {what}: {err}. Fix: give the path of an '
                         f'existing YAML {what}.') from err
    try:
        return read_yaml(text)
    except yaml.YAMLError as err:
        raise ValueError(f'{path}: not valid YAML: {err}. Fix: correct the YAML syntax at the '
                         'position shown.') from err


def load_case(path: str | Path) -> Case:
    """Read, validate and build the :class:`Case` in YAML file ``path``.

    Inlet ``file:`` paths are relative to the case file. Raises ``ValueError`` naming the
    file, the field and the fix for any invalid input (see :func:`case_from_dict`).
    """
    path = Path(path)
    return case_from_dict(read_yaml_file(path), str(path), path.parent)
