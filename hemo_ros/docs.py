"""Generate ``docs/case-file.md``, the case-file reference, from the schema and the validator.

Defaults come from the dataclasses of :mod:`hemo_ros.case.schema`; the error for a bad value
is the message the validator gives when it is fed that value (:func:`hemo_ros.case.case_from_dict`,
then :func:`hemo_ros.patient.model.check_models` for the checks only a model can make). Only
the unit and the one-line meaning of a key are written here; ``test/package/test_docs.py`` checks
that every key of the schema has them and that the committed page equals this output.

    .venv/bin/python -m hemo_ros.docs docs/case-file.md
"""
from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
import sys
from typing import Any, Optional, Sequence

from hemo_ros.case import schema
from hemo_ros.case.load import case_from_dict
from hemo_ros.patient.model import check_models
from hemo_ros.patient.plausibility import bands_markdown

#: A minimal valid case; each row below changes one value of it.
BASE: dict[str, Any] = {
    'name': 'example',
    'blood': {'density': 1060.0, 'viscosity': 4.0e-3},
    'solver': {'dt': 1.0e-3},
    'vessels': [{'name': 'cca', 'source': 1, 'target': 2, 'length': 0.126, 'radius': 3.0e-3,
                 'elements': 13,
                 'wall': {'type': 'linear_elastic', 'E': 7.0e5, 'thickness': 3.0e-4}}],
    'inlets': [{'vessel': 'cca', 'table': [[0.0, 5e-6], [0.3, 2e-5], [0.6, 6e-6],
                                           [1.1, 5e-6]]}],
    'outlets': [{'vessel': 'cca', 'type': 'windkessel3', 'R1': 2.5e8, 'C': 1.75e-10,
                 'R2': 1.87e9}],
    'probes': [{'name': 'mid', 'vessel': 'cca', 'at': 0.5}],
}
WALLS: dict[str, dict[str, Any]] = {
    'linear_elastic': {'E': 7.0e5, 'thickness': 3.0e-4},
    'exponential': {'E': 7.0e5, 'thickness': 3.0e-4, 'reference_pressure': 1.0e4},
    'olufsen': {'k1': 2.0e6, 'k2': -2253.0, 'k3': 8.65e4},
    'kelvin_voigt': {'E': 7.0e5, 'thickness': 3.0e-4, 'wall_viscosity': 3.0e3},
    'sls': {'E': 7.0e5, 'thickness': 3.0e-4, 'tau_sigma': 0.05, 'tau_epsilon': 0.03},
    'prony': {'E': 7.0e5, 'thickness': 3.0e-4, 'prony_moduli': [1.0e5],
              'prony_rates': [10.0]},
    'two_layer': {'layers': [{'thickness': 2.0e-4, 'E': 7.0e5},
                             {'thickness': 1.0e-4, 'E': 3.0e5}]},
    'gent': {'E': 7.0e5, 'jm': 2.0, 'thickness': 3.0e-4},
}

_ACT = {'t_shift': 0.2, 'tau1': 0.19, 'tau2': 0.31, 'm1': 1.32, 'm2': 27.4}
#: A minimal valid lumped loop (left heart and two compartments); heart rows change it.
HEART: dict[str, Any] = {
    'name': 'loop',
    'circulation': {
        'period': 0.8,
        'chambers': [{'name': 'LA', 'E_pass': 2.0e7, 'E_act': 2.7e7, 'V_rest': 4e-6,
                      'initial_volume': 6e-5, 'activation': dict(_ACT, t_shift=0.0)},
                     {'name': 'LV', 'E_pass': 1.3e7, 'E_act': 3.3e8, 'V_rest': 2e-6,
                      'initial_volume': 8e-5, 'activation': _ACT}],
        'valves': [{'name': 'mitral', 'upstream': 'LA', 'downstream': 'LV', 'R_min': 6.7e5,
                    'R_max': 6.7e9},
                   {'name': 'aortic', 'upstream': 'LV', 'downstream': 'arteries',
                    'R_min': 6.7e5, 'R_max': 6.7e9}],
        'compartments': [{'name': 'arteries', 'downstream': 'veins', 'R': 1.0e8, 'C': 7e-9,
                          'initial_pressure': 1.0e4},
                         {'name': 'veins', 'downstream': 'LA', 'R': 5e6, 'C': 5e-7,
                          'initial_pressure': 1.0e3}]},
}
C = ('circulation',)
CH, VA, CO = C + ('chambers', 1), C + ('valves', 1), C + ('compartments', 0)
V, W, P = ('vessels', 0), ('vessels', 0, 'wall'), ('vessels', 0, 'profile')
# (section, key, unit, meaning, where the value goes, a bad value); a wall row's ``where``
# starts with the wall kind it needs.
ROWS: list[tuple[str, str, str, str, tuple, Any]] = [
    ('top level', 'name', '', 'case name (default output file name): letters, digits, _ . -',
     (), '../x'),
    ('top level', 'description', '', 'free text', (), 3),
    ('top level', 'wall_defaults', '', 'wall keys merged into every vessel (same type)', (),
     'stiff'),
    ('top level', 'profile_defaults', '', 'profile keys merged into every vessel', (), 9),
    ('top level', 'pwv_probes', '', 'two probe names [near, far], far downstream of near on '
     'one path from the inlet: foot-to-foot pulse wave velocity between them', (), ['x']),
    ('blood', 'density', 'kg/m^3', 'blood density', ('blood',), 1.06),
    ('blood', 'viscosity', 'Pa s', 'dynamic viscosity (Newtonian law)', ('blood',), 4.0),
    ('blood', 'model', '', f"viscosity law: {', '.join(schema.BLOOD_MODEL_NAMES)}", ('blood',),
     'carreau_yasuda_x'),
    ('blood', 'parameters', 'SI', 'parameters of the law (names: table below)',
     ('blood', 'parameters'), {'model': 'carreau', 'parameters': {'mu_0': -1.0}}),
    ('solver', 'dt', 's', 'time step', ('solver',), 2.0),
    ('solver', 'theta', '', 'theta of the theta rule (0.5 Crank-Nicolson, 1 Euler)',
     ('solver',), 0.3),
    ('solver', 'time_scheme', '', f"{', '.join(schema.TIME_SCHEMES)}", ('solver',), 'rk4'),
    ('solver', 'cycles', '', 'largest number of beats', ('solver',), 0),
    ('solver', 'min_cycles', '', 'beats before periodicity is judged', ('solver',), 50),
    ('solver', 'periodic_tol', '', 'relative beat-to-beat change that ends a run', ('solver',),
     0.0),
    ('solver', 'periodic_pressure_tol', 'Pa', 'absolute beat-to-beat pressure change that ends '
     'a run instead (openBF convergence_tolerance)', ('solver',), -133.3),
    ('solver', 'newton_tol', '', 'scaled Newton residual tolerance', ('solver',), -1e-6),
    ('solver', 'max_newton', '', 'Newton iterations per step', ('solver',), 0),
    ('solver', 'junction_pressure', '', f"{', '.join(schema.JUNCTION_PRESSURES)} pressure "
     'continuity at junctions', ('solver',), 'dynamic'),
    ('solver', 'initial_pressure', 'Pa', 'starting pressure (default: from the outlets)',
     ('solver',), 1.0e6),
    ('solver', 'reuse_jacobian', '', 'modified Newton: keep the factorised tangent',
     ('solver',), 'yes'),
    ('vessels[]', 'name', '', 'unique vessel name', V, ''),
    ('vessels[]', 'source', '', 'graph node id of the proximal end', V, 2),
    ('vessels[]', 'target', '', 'graph node id of the distal end', V, None),
    ('vessels[]', 'length', 'm', 'vessel length', V, 12.6),
    ('vessels[]', 'radius', 'm', 'lumen radius at the wall reference pressure', V, 3.0),
    ('vessels[]', 'radius_proximal', 'm', 'tapering: radius at z = 0 (with radius_distal)', V,
     3.0),
    ('vessels[]', 'radius_distal', 'm', 'tapering: radius at z = length', V, 3.0),
    ('vessels[]', 'elements', '', 'quadratic elements (or element_length), at most '
     f'{schema.MAX_ELEMENTS}', V, 0),
    ('vessels[]', 'element_length', 'm', 'element size (instead of elements)', V, -0.01),
    ('vessels[]', 'profile', '', 'assumed velocity profile: type (polynomial, parabolic, '
     'flat), gamma, alpha (keys below)', V, {'type': 'cone'}),
    ('vessels[]', 'wall', '', f"tube law: type ({', '.join(schema.WALL_TYPES)}) and its keys",
     V, {'type': 'rubber'}),
    ('vessels[]', 'model', '', f"{', '.join(schema.VESSEL_MODELS)}", V, '3d'),
    ('vessels[]', 'radial_elements', '', 'axisymmetric model: elements across the radius', V,
     100),
    ('profile', 'type', '', f"{', '.join(schema.PROFILE_TYPES)}: sets the friction K_R and, "
     'unless alpha is given, the momentum-flux coefficient (table below)', P, 'cone'),
    ('profile', 'gamma', '', 'polynomial: order of u = U (g+2)/g (1 - (r/R)^g)', P, -2.0),
    ('profile', 'alpha', '', 'momentum-flux (Coriolis) coefficient <u^2>/<u>^2 instead of '
     "the profile's own; the friction stays the profile's", P, 0.5),
    ('wall', 'E', 'Pa', "Young's modulus", ('linear_elastic',) + W, 700.0),
    ('wall', 'thickness', 'm', 'wall thickness h (at z = 0 with thickness_distal)',
     ('linear_elastic',) + W, 0.3),
    ('wall', 'thickness_distal', 'm', 'h at z = length, linear in z between',
     ('linear_elastic',) + W, 0.3),
    ('wall', 'thickness_law', 'SI', 'h = r (a e^{b r} + c e^{d r}) at the local reference '
     'radius r [m] (keys a, b [1/m], c, d [1/m]; Boileau 2015 eq 17: '
     f"{', '.join(f'{x:g}' for x in schema.BOILEAU_THICKNESS_LAW)}); instead of thickness",
     ('linear_elastic',) + W, {'a': 28.02, 'b': -505.3, 'c': 0.1324, 'd': -11.14}),
    ('wall', 'poisson', '', 'Poisson ratio', ('linear_elastic',) + W, 0.7),
    ('wall', 'reference_pressure', 'Pa', 'pressure at which the radius is given',
     ('linear_elastic',) + W, 1.0e5),
    ('wall', 'k1', 'Pa', 'olufsen: k1', ('olufsen',) + W, -1.0),
    ('wall', 'k2', '1/m', 'olufsen: k2', ('olufsen',) + W, -22.53),
    ('wall', 'k3', 'Pa', 'olufsen: k3', ('olufsen',) + W, -1.0),
    ('wall', 'wall_viscosity', 'Pa s', 'kelvin_voigt: wall viscosity phi',
     ('kelvin_voigt',) + W, -1.0),
    ('wall', 'tau_sigma', 's', 'sls: relaxation time at constant stress', ('sls',) + W, -1.0),
    ('wall', 'tau_epsilon', 's', 'sls: relaxation time at constant strain', ('sls',) + W, 0.0),
    ('wall', 'prony_moduli', 'Pa', 'prony: Maxwell-element moduli E_n', ('prony',) + W,
     [1e5, 2e5]),
    ('wall', 'prony_rates', '1/s', 'prony: relaxation rates beta_n', ('prony',) + W, [0.0]),
    ('wall', 'layers', '', 'two_layer: 1 or 2 layers, innermost first (keys below)',
     ('two_layer',) + W, []),
    ('wall', 'shear_modulus', 'Pa', 'gent: shear modulus G (default E / 3)', ('gent',) + W,
     -1.0),
    ('wall', 'jm', '', 'gent: limiting extensibility J_m', ('gent',) + W, 0.0),
    ('wall.layers[]', 'thickness', 'm', 'layer thickness', ('two_layer',) + W + ('layers', 0),
     0.2),
    ('wall.layers[]', 'E', 'Pa', "layer's relaxed Young's modulus",
     ('two_layer',) + W + ('layers', 0), 7.0e9),
    ('wall.layers[]', 'poisson', '', 'layer Poisson ratio', ('two_layer',) + W + ('layers', 0),
     0.6),
    ('wall.layers[]', 'tau_sigma', 's', 'SLS relaxation time (0: elastic)',
     ('two_layer',) + W + ('layers', 0), -0.1),
    ('wall.layers[]', 'tau_epsilon', 's', 'SLS relaxation time (0: elastic)',
     ('two_layer',) + W + ('layers', 0), 0.1),
    ('wall.layers[]', 'prony_moduli', 'Pa', 'Maxwell-element moduli',
     ('two_layer',) + W + ('layers', 0), [-1.0]),
    ('wall.layers[]', 'prony_rates', '1/s', 'their relaxation rates',
     ('two_layer',) + W + ('layers', 0), [1.0, 2.0]),
    ('inlets[]', 'vessel', '', 'vessel whose source end is the inlet', ('inlets', 0), 'aorta'),
    ('inlets[]', 'type', '', f"{', '.join(schema.INLET_TYPES)} (m^3/s or m/s)", ('inlets', 0),
     'pressure'),
    ('inlets[]', 'file', '', 'two-column text file "t value", relative to the case file',
     ('inlets', 0), 'missing.dat'),
    ('inlets[]', 'table', 's, m^3/s', 'inline [[t, value], ...] of one cycle from t = 0',
     ('inlets', 0), [[0.1, 1e-6], [0.2, 2e-6], [0.3, 1e-6], [0.4, 1e-6]]),
    ('inlets[]', 'period', 's', 'cardiac period (default: the last time of a closed table)',
     ('inlets', 0), 0.5),
    ('inlets[]', 'scale', '', 'factor on the values', ('inlets', 0), 0.0),
    ('outlets[]', 'vessel', '', 'vessel whose target end is the outlet', ('outlets', 0), 'x'),
    ('outlets[]', 'type', '', f"{', '.join(schema.OUTLET_TYPES)}", ('outlets', 0), 'wk2'),
    ('outlets[]', 'R1', 'Pa s/m^3', 'proximal (characteristic) resistance', ('outlets', 0),
     2.5e3),
    ('outlets[]', 'C', 'm^3/Pa', 'compliance', ('outlets', 0), 1.75e-3),
    ('outlets[]', 'R2', 'Pa s/m^3', 'distal resistance', ('outlets', 0), 0.0),
    ('outlets[]', 'venous_pressure', 'Pa', 'pressure behind the outlet', ('outlets', 0), 1e6),
    ('probes[]', 'name', '', 'unique probe name (a CSV column and ROS name): letters, '
     'digits, _ . -', ('probes', 0), 'a,b'),
    ('probes[]', 'vessel', '', 'vessel of the probe', ('probes', 0), 'x'),
    ('probes[]', 'at', '', 'position as a fraction of the vessel length', ('probes', 0), 50.0),
    ('circulation', 'period', 's', 'heart period at which the activations are given', C, 5.0),
    ('circulation', 'chambers', '', 'time-varying elastance chambers (keys below)', C, []),
    ('circulation', 'valves', '', 'valves between nodes (keys below)', C, 'mitral'),
    ('circulation', 'compartments', '', 'lumped vessels: C at the upstream node, R and L on',
     C, 3),
    ('circulation', 'drain', '', 'node every 1D Windkessel outlet empties into (a case with '
     'vessels)', C, 5),
    ('circulation', 'peripheral_volume', 'm^3', 'unstressed volume of the Windkessel beds', C,
     -1.0),
    ('circulation', 'valve_smoothing', 'Pa', 'pressure width of the valves\' smoothed switch', C,
     0.0),
    ('circulation', 'probes', '', 'chambers and compartments hemo-sim run records', C, ['RV']),
    ('circulation.chambers[]', 'name', '', 'node name (LV, LA, RV, RA name the monitor sites)',
     CH, ''),
    ('circulation.chambers[]', 'E_pass', 'Pa/m^3', 'passive elastance', CH, 1.0),
    ('circulation.chambers[]', 'E_act', 'Pa/m^3', 'active elastance at the activation peak', CH,
     1e12),
    ('circulation.chambers[]', 'V_rest', 'm^3', 'volume at zero pressure', CH, -1e-6),
    ('circulation.chambers[]', 'activation', '', 'two-Hill activation (keys below)', CH, {}),
    ('circulation.chambers[]', 'initial_volume', 'm^3', 'volume at t = 0', CH, 0.08),
    ('circulation.chambers[]', 'side', '', 'left or right heart (contractility actions)', CH,
     'middle'),
    ('chambers[].activation', 't_shift', 's', 'onset within the beat', CH + ('activation',),
     -0.1),
    ('chambers[].activation', 'tau1', 's', 'contraction time constant', CH + ('activation',),
     0.0),
    ('chambers[].activation', 'tau2', 's', 'relaxation time constant', CH + ('activation',),
     -1.0),
    ('chambers[].activation', 'm1', '', 'contraction steepness', CH + ('activation',), 0.0),
    ('chambers[].activation', 'm2', '', 'relaxation steepness', CH + ('activation',), -2.0),
    ('circulation.valves[]', 'name', '', 'valve name (scenario valve actions)', VA, ''),
    ('circulation.valves[]', 'upstream', '', 'node the valve takes blood from', VA, 'atrium'),
    ('circulation.valves[]', 'downstream', '', 'node it feeds (a chamber, compartment or the '
     'root vessel)', VA, 'aorta'),
    ('circulation.valves[]', 'R_min', 'Pa s/m^3', 'open resistance', VA, 0.0),
    ('circulation.valves[]', 'R_max', 'Pa s/m^3', 'closed resistance (> R_min)', VA, 1.0e5),
    ('circulation.valves[]', 'stenosis', '', 'orifice area lost (R_min / (1 - s)^2)', VA, 1.0),
    ('circulation.valves[]', 'regurgitation', '', 'backflow conductance / open conductance',
     VA, 2.0),
    ('circulation.compartments[]', 'name', '', 'compartment name', CO, ''),
    ('circulation.compartments[]', 'upstream', '', 'its inlet node (default: its name)', CO, 4),
    ('circulation.compartments[]', 'downstream', '', 'node it empties into', CO, 'nowhere'),
    ('circulation.compartments[]', 'R', 'Pa s/m^3', 'resistance', CO, -1.0),
    ('circulation.compartments[]', 'C', 'm^3/Pa', 'compliance at the upstream node', CO, 1.0),
    ('circulation.compartments[]', 'L', 'Pa s^2/m^3', 'inertance', CO, -1.0),
    ('circulation.compartments[]', 'V0', 'm^3', 'unstressed volume', CO, -1.0),
    ('circulation.compartments[]', 'initial_pressure', 'Pa', 'pressure at t = 0', CO, 1e7),
    ('circulation.compartments[]', 'initial_flow', 'm^3/s', 'flow at t = 0', CO, 'fast'),
]
KEYS_OF = {
    'top level': ('name', 'description', 'wall_defaults', 'profile_defaults', 'pwv_probes'),
    'blood': ('density', 'viscosity', 'model', 'parameters'),
    'solver': schema.SOLVER_KEYS,
    'vessels[]': schema.VESSEL_KEYS,
    'profile': ('type', 'gamma', 'alpha'),
    'wall': tuple(dict.fromkeys(k for keys in schema.WALL_KEYS.values() for k in keys)),
    'wall.layers[]': schema.LAYER_KEYS,
    'inlets[]': schema.INLET_KEYS,
    'outlets[]': schema.OUTLET_KEYS['windkessel3'],
    'probes[]': schema.PROBE_KEYS,
    'circulation': schema.CIRCULATION_KEYS,
    'circulation.chambers[]': schema.CHAMBER_KEYS,
    'chambers[].activation': schema.ACTIVATION_KEYS,
    'circulation.valves[]': schema.VALVE_KEYS,
    'circulation.compartments[]': schema.COMPARTMENT_KEYS,
}
DATACLASS_OF = {'blood': schema.Blood, 'solver': schema.SolverSettings,
                'profile': schema.Profile,
                'vessels[]': schema.Vessel, 'wall': schema.Wall,
                'wall.layers[]': schema.WallLayer, 'inlets[]': schema.Inlet,
                'outlets[]': schema.Outlet, 'circulation': schema.Circulation,
                'circulation.chambers[]': schema.Chamber,
                'chambers[].activation': schema.Activation,
                'circulation.valves[]': schema.Valve,
                'circulation.compartments[]': schema.Compartment}
FIELD_OF = {('inlets[]', 'type'): 'kind', ('outlets[]', 'type'): 'kind',
            ('profile', 'type'): 'kind',
            ('vessels[]', 'profile'): None, ('vessels[]', 'wall'): None}


def default(section: str, key: str) -> str:
    """The default of ``key`` as text ('required' if the key has none)."""
    if section == 'wall':
        return (repr(schema.WALL_DEFAULTS[key])
                if key in schema.WALL_DEFAULTS and (section, key) not in SPECIAL
                else _special_default(section, key))
    if section == 'wall.layers[]' and key in ('thickness', 'E'):
        return 'required'
    cls = DATACLASS_OF.get(section)
    name = FIELD_OF.get((section, key), key)
    fields = {f.name: f for f in dataclasses.fields(cls)} if cls else {}
    f = fields.get(name)
    if f is None or (section, key) in SPECIAL or (f.default is dataclasses.MISSING
                                                  and f.default_factory is dataclasses.MISSING):
        return _special_default(section, key)
    value = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    return '-' if value == () else repr(value)


def _special_default(section: str, key: str) -> str:
    return SPECIAL.get((section, key), 'required')


#: Defaults that are not a dataclass field's default (rules of the parser).
SPECIAL = {
    ('top level', 'description'): "''",
    ('top level', 'wall_defaults'): '{}',
    ('top level', 'profile_defaults'): '{}',
    ('top level', 'pwv_probes'): '[] (none)',
    ('vessels[]', 'profile'): '{type: polynomial, gamma: 9.0}',
    ('vessels[]', 'wall'): '{type: linear_elastic} (E, thickness required)',
    ('vessels[]', 'elements'): 'one of elements, element_length',
    ('vessels[]', 'element_length'): 'one of elements, element_length',
    ('vessels[]', 'radius'): 'required (or both tapering radii)',
    ('vessels[]', 'radius_proximal'): 'radius',
    ('vessels[]', 'radius_distal'): 'radius',
    ('inlets[]', 'file'): 'one of file, table',
    ('inlets[]', 'table'): 'one of file, table',
    ('inlets[]', 'period'): 'last time of the table',
    ('inlets[]', 'scale'): '1.0',
    ('wall', 'E'): 'required (gent: 0, then G = shear_modulus)',
    ('wall', 'thickness'): 'required (unless thickness_law)',
    ('wall', 'thickness_distal'): 'thickness (uniform)',
    ('wall', 'thickness_law'): '- (none)',
    ('profile', 'alpha'): "the profile's own",
    ('outlets[]', 'R1'): 'required (not for non_reflecting)',
    ('outlets[]', 'C'): 'required (windkessel3)',
    ('outlets[]', 'R2'): 'required (windkessel3)',
    ('circulation', 'compartments'): '[]',
    ('circulation', 'drain'): "'' (required with vessels)",
    ('circulation', 'probes'): '[]',
    ('circulation.compartments[]', 'upstream'): 'its name',
}


#: What each profile combination means (the ``profile`` keys above).
PROFILE_TABLE = [
    '## profile: friction and momentum-flux coefficient', '',
    'The momentum equation is dq/dt + d(alpha q^2/A)/dz + (A/rho) dp/dz = -K_R q/A',
    '(nu = mu / rho). `alpha` sets the momentum-flux coefficient apart from the friction,',
    'which always comes from `type` (and `gamma`).', '',
    '| profile | alpha | K_R | what it is |', '| --- | --- | --- | --- |',
    '| `{type: polynomial, gamma: g}` | (g+2)/(g+1) | 2 pi nu (g+2) | Smith et al. 2002; '
    'g = 9: in-vivo fit, alpha 1.1, K_R 22 pi nu (Alastruey et al. 2011) |',
    '| `{type: parabolic}` (g = 2) | 4/3 | 8 pi nu | Poiseuille flow, consistent |',
    '| `{type: polynomial, gamma: 2, alpha: 1.0}` | 1 | 8 pi nu | Poiseuille friction with '
    'a flat momentum flux: benchmark 6 of Boileau et al. 2015 (ADAN56), openBF |',
    '| `{type: polynomial, gamma: g, alpha: 1.0}` | 1 | 2 pi nu (g+2) | openBF with '
    '`gamma_profile: g` (its flux is Q^2/A) |',
    '| `{type: flat}` | 1 | 2 sqrt(pi) nu sqrt(A) / d, d = sqrt(nu T / 2 pi) | plug flow with '
    'a Stokes boundary layer (Olufsen et al. 2000) |',
    '| `{type: flat, alpha: a}` | a | as flat | boundary-layer friction, another flux |', '']


def _put(data: dict, where: Sequence, key: str, value: Any) -> dict:
    """Copy of ``data`` with ``value`` at ``where`` + ``key``; a wall row selects its kind."""
    data = copy.deepcopy(data)
    if where and where[0] in WALLS:
        data['vessels'][0]['wall'] = {'type': where[0], **copy.deepcopy(WALLS[where[0]])}
        where = where[1:]
    if key == 'parameters':
        data['blood'].update(value)
        return data
    node = data
    for part in where:
        node = node.setdefault(part, {}) if isinstance(part, str) else node[part]
    if key in ('radius_proximal', 'radius_distal'):
        node.pop('radius', None)
        node.update(radius_proximal=3.0e-3, radius_distal=3.0e-3)
    if key == 'element_length':
        node.pop('elements', None)
    if key == 'file':
        node.pop('table', None)
    if key == 'thickness_law':
        node.pop('thickness', None)
    node[key] = value
    return data


def error_for(where: Sequence, key: str, value: Any) -> Optional[str]:
    """The message the validator (then the model check) gives for ``value`` at ``key``."""
    base = HEART if tuple(where[:1]) == C else BASE
    try:
        check_models(case_from_dict(_put(base, where, key, value), 'case.yaml',
                                    base_dir=Path('.')))
    except ValueError as err:
        return str(err)
    return None


def _cell(text: str) -> str:
    return text.replace('|', '\\|').replace('\n', ' ')


def case_file_markdown() -> str:
    """The text of ``docs/case-file.md``."""
    out = [
        '# Case-file reference',
        '',
        'Generated by `.venv/bin/python -m hemo_ros.docs docs/case-file.md` from the schema',
        '(`hemo_ros/case/schema.py`) and the validator (`hemo_ros/case/load.py`, then',
        "`hemo_ros/patient/model.py: check_models` for a model's own constraints); do not edit.",
        '`test/package/test_docs.py` fails when this page and the code disagree.',
        '',
        'A case is one YAML file in SI units (m, s, kg, Pa, m^3/s), read once by',
        '`hemo_ros.case.load_case` into frozen dataclasses. Unknown keys are refused with a',
        'did-you-mean; every error names the file, the field path and the fix. The last column',
        'is the message for the bad value shown, in a copy of a minimal valid case called',
        '`case.yaml` (vessel `cca`).',
        '',
    ]
    for section in KEYS_OF:
        out += [f'## {section}', '', '| key | unit | default | meaning | bad value -> error |',
                '| --- | --- | --- | --- | --- |']
        for sec, key, unit, meaning, where, bad in ROWS:
            if sec != section:
                continue
            err = error_for(where, key, bad)
            out.append(f'| `{key}` | {unit or "-"} | {_cell(default(sec, key))} | '
                       f'{_cell(meaning)} | `{_cell(repr(bad))}`: {_cell(err or "accepted")} |')
        out.append('')
    out += ['## blood.parameters by model', '', '| model | parameters |', '| --- | --- |']
    out += [f"| `{m}` | {', '.join(f'`{p}`' for p in ps) or '- (uses blood.viscosity)'} |"
            for m, ps in schema.BLOOD_PARAMETERS.items()]
    out += ['', 'Their defaults are the Cho & Kensey (1991) values of the classes in',
            '`hemo_ros/laws/blood.py`.', '']
    out += PROFILE_TABLE
    out += ['## wall keys by type', '',
            '| type | keys |', '| --- | --- |']
    out += [f"| `{k}` | {', '.join(f'`{x}`' for x in keys)} |"
            for k, keys in schema.WALL_KEYS.items()]
    out += ['', '## outlet keys by type', '', '| type | keys |', '| --- | --- |']
    out += [f"| `{k}` | {', '.join(f'`{x}`' for x in keys)} |"
            for k, keys in schema.OUTLET_KEYS.items()]
    out += ['', '## A case with a heart', '',
            'With a `circulation` section the case has a heart: `inlets` are refused (the valve',
            'whose `downstream` is a vessel feeds that root vessel), every outlet is a',
            '`windkessel3` emptying into the node `drain`, and `vessels` and `outlets` may be',
            'left out (a lumped loop, e.g. from `hemo-sim import-svzerod`). A node is a chamber,',
            "a compartment's upstream node or a root vessel. The rows above change the minimal",
            'loop `hemo_ros.docs.HEART` (chambers LA, LV; valves mitral, aortic; compartments',
            'arteries, veins). Sources of the shipped values: `hemo_ros/importers/adult.py`.',
            '', '## Topology', '',
            'Checked after the sections: unique vessel and probe names; inlets, outlets and',
            'probes name existing vessels; an inlet (outlet) sits alone at the free source',
            '(target) end of its vessel; every free end has an inlet or an outlet; the network',
            'is connected; no self-loops; `solver.dt` is smaller than every inlet period.', '']
    out += ['## Plausibility bands', '',
            'A run that converges outside these bands is no physiological state (a sign or unit',
            'slip, a haemorrhage larger than the inflow): `hemo-sim run` writes it, says',
            '`IMPLAUSIBLE` with the values and exits with status 4; the node withholds the',
            "beat's vitals and reports it on `/diagnostics` (WARN). Sources:",
            '`hemo_ros/patient/plausibility.py`.', '', *bands_markdown(), '']
    return '\n'.join(out)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write the case-file reference to the path given (default docs/case-file.md)."""
    args = list(sys.argv[1:] if argv is None else argv)
    path = Path(args[0] if args else 'docs/case-file.md')
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(case_file_markdown())
    print(f'wrote {path}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
