"""Import SimVascular svOneDSolver input decks (``.in``, cgs units) as hemo_ros cases.

Card layout (svOneDSolver ``cvOneDOptionsLegacySerializer.cxx``, legacy text format):

* ``NODE name x y z``; ``JOINT name node inletList outletList``;
  ``JOINTINLET name n seg...`` and ``JOINTOUTLET name n seg...`` (segment IDs).
* ``SEGMENT name id length nelems inNode outNode Ain Aout Qinit material lossType
  branchAngle upstreamSeg branchSeg boundaryType dataTable`` (17 fields).
* ``DATATABLE name LIST`` ... ``ENDDATATABLE``: (time, value) pairs.
* ``MATERIAL name OLUFSEN rho mu pRef exponent k1 k2 k3`` or
  ``MATERIAL name LINEAR rho mu pRef exponent EHR``.
* ``SOLVEROPTIONS dt saveEvery maxSteps quadPoints inletTable inletType tol useIV useStab``.

Unit conversion to SI: cm -> m (x 0.01), cm^2 -> m^2 (x 1e-4), cm^3/s -> m^3/s (x 1e-6),
dyn/cm^2 -> Pa (x 0.1), g/cm^3 -> kg/m^3 (x 1000), poise -> Pa s (x 0.1),
dyn s/cm^5 -> Pa s/m^3 (x 1e5), cm^5/dyn -> m^3/Pa (x 1e-5), Olufsen k2 1/cm -> 1/m (x 100).

Conversion choices, also stated in each case's description:

* Radii r = sqrt(A/pi) from the segment areas; ``nelems`` linear elements become
  ceil(nelems / 2) quadratic ones (the same number of nodes).
* OLUFSEN material -> ``olufsen`` wall (svOneDSolver's law p = pRef + 4/3 (k1 exp(k2 r0) + k3)
  (1 - sqrt(A0/A)), our poisson 0.5 giving the 4/3); LINEAR with EHR -> ``olufsen`` with
  k1 = k2 = 0, k3 = EHR (svOneDSolver multiplies EHR by 4/3 too). ``exponent`` -> polynomial
  profile gamma (2 = Poiseuille), with svOneDSolver's own momentum-flux coefficient written
  out (alpha = (N + 2)/(N + 1)) and static-pressure joints.
* RESISTANCE table (t, R[, t, Pd]) -> ``resistance`` R1 = R, venous_pressure = Pd (default 0).
  RCR table (t, Rp, t, C, t, Rd[, t, Pd]) -> ``windkessel3``.
* PRESSURE outlet with a constant table -> ``resistance`` with R1 = 0 and
  venous_pressure = that pressure (so p = p_out is imposed at the outlet).
* A constant inlet FLOW table (steady test) -> a constant inlet sampled at 5 points, period =
  the table's last time. Otherwise period = the table's last time.
* Cycles = ceil(maxSteps dt / period), dt from SOLVEROPTIONS.

Unsupported features (minor losses such as STENOSIS, inlet types other than FLOW, outlet
types other than RESISTANCE/RCR/PRESSURE, COUPLING, time-varying outlet pressure) raise a
``ValueError`` naming the card and keyword.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional

import numpy as np

from hemo_ros.case import Case, case_from_dict

CM = 1.0e-2            # m
CM2 = 1.0e-4           # m^2
CM3_S = 1.0e-6         # m^3/s
DYN_CM2 = 0.1          # Pa
POISE = 0.1            # Pa s
G_CM3 = 1.0e3          # kg/m^3
RES_CGS = 1.0e5        # Pa s/m^3 per dyn s/cm^5
CAP_CGS = 1.0e-5       # m^3/Pa per cm^5/dyn

_CARD_LENGTHS = {'MODEL': (2, 2), 'NODE': (5, 5), 'JOINT': (5, 5), 'SEGMENT': (17, 17),
                 'SOLVEROPTIONS': (10, 10), 'MATERIAL': (8, 10), 'OUTPUT': (2, 3),
                 'JOINTINLET': (3, 999), 'JOINTOUTLET': (3, 999), 'DATATABLE': (3, 3)}


class _Deck:
    """Cards of one deck: lists of (line number, tokens) by keyword, tables by name."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.cards: dict[str, list[tuple[int, list[str]]]] = {k: [] for k in _CARD_LENGTHS}
        self.tables: dict[str, np.ndarray] = {}

    def fail(self, line: int, problem: str, fix: str) -> None:
        raise ValueError(f'{self.path}: line {line}: {problem}. Fix: {fix}.')

    def table(self, name: str, line: int) -> np.ndarray:
        if name not in self.tables:
            self.fail(line, f'DATATABLE {name!r} is not defined', 'add DATATABLE ' + name)
        return self.tables[name]


def _tokens(line: str) -> list[str]:
    return line.replace(',', ' ').split()


def _read_table(deck: _Deck, lines: list[str], i: int, head: list[str]) -> int:
    values: list[float] = []
    start = i
    while i < len(lines):
        tok = _tokens(lines[i])
        i += 1
        if tok and tok[0].upper() == 'ENDDATATABLE':
            break
        try:
            values += [float(x) for x in tok]
        except ValueError:
            deck.fail(i, f'DATATABLE {head[1]} has no ENDDATATABLE before this line',
                      'close the table with ENDDATATABLE')
    else:
        deck.fail(start, f'DATATABLE {head[1]} has no ENDDATATABLE', 'close the table')
    deck.tables[head[1]] = np.array(values, dtype=float)
    return i


def _parse(path: Path) -> _Deck:
    deck = _Deck(path)
    lines = path.read_text().splitlines()
    i = 0
    while i < len(lines):
        tok, n = _tokens(lines[i]), i + 1
        i += 1
        if not tok or tok[0].startswith('#'):
            continue
        key = tok[0].upper()
        if key not in _CARD_LENGTHS:
            deck.fail(n, f'card {tok[0]!r} is not supported by this importer',
                      f"use only {', '.join(_CARD_LENGTHS)}")
        lo, hi = _CARD_LENGTHS[key]
        if not lo <= len(tok) <= hi:
            deck.fail(n, f'{key} has {len(tok) - 1} fields, expected {lo - 1}..{hi - 1}',
                      'check the card against the svOneDSolver input file guide')
        if key == 'DATATABLE':
            i = _read_table(deck, lines, i, tok)
        deck.cards[key].append((n, tok))
    return deck


def _materials(deck: _Deck) -> dict[str, dict]:
    mats = {}
    for n, tok in deck.cards['MATERIAL']:
        kind = tok[2].upper()
        rho, mu, pref, exponent = (float(x) for x in tok[3:7])
        if kind == 'OLUFSEN' and len(tok) == 10:
            k1, k2, k3 = (float(x) for x in tok[7:10])
        elif kind == 'LINEAR' and len(tok) == 8:
            k1, k2, k3 = 0.0, 0.0, float(tok[7])
        else:
            deck.fail(n, f'MATERIAL {tok[1]}: type {tok[2]!r} with {len(tok) - 3} values is '
                      'not supported', 'use OLUFSEN (7 values) or LINEAR (5 values)')
        mats[tok[1]] = {'line': n, 'blood': (rho * G_CM3, mu * POISE), 'gamma': exponent,
                        'wall': {'type': 'olufsen', 'k1': k1 * DYN_CM2, 'k2': k2 / CM,
                                 'k3': k3 * DYN_CM2, 'poisson': 0.5,
                                 'reference_pressure': pref * DYN_CM2}}
    return mats


def _pairs(values: np.ndarray) -> np.ndarray:
    return values.reshape(-1, 2)


def _outlet(deck: _Deck, n: int, tok: list[str]) -> dict | None:
    kind, name = tok[15].upper(), tok[1]
    if kind == 'NOBOUND':
        return None
    vals = _pairs(deck.table(tok[16], n))[:, 1]
    if kind == 'RESISTANCE':
        pd = vals[1] if vals.size > 1 else 0.0
        return {'vessel': name, 'type': 'resistance', 'R1': vals[0] * RES_CGS,
                'venous_pressure': pd * DYN_CM2}
    if kind == 'RCR':
        if vals.size < 3:
            deck.fail(n, f'SEGMENT {name}: RCR table {tok[16]} needs Rp, C, Rd',
                      'give three (t, value) rows')
        pd = vals[3] if vals.size > 3 else 0.0
        return {'vessel': name, 'type': 'windkessel3', 'R1': vals[0] * RES_CGS,
                'C': vals[1] * CAP_CGS, 'R2': vals[2] * RES_CGS, 'venous_pressure': pd * DYN_CM2}
    if kind == 'PRESSURE':
        if np.ptp(vals) != 0.0:
            deck.fail(n, f'SEGMENT {name}: a time-varying PRESSURE outlet is not supported',
                      'give a constant outlet pressure')
        return {'vessel': name, 'type': 'resistance', 'R1': 0.0,
                'venous_pressure': vals[0] * DYN_CM2}
    deck.fail(n, f'SEGMENT {name}: boundary type {tok[15]!r} is not supported',
              'use NOBOUND, RESISTANCE, RCR or PRESSURE')


def _stenosis(deck: _Deck, n: int, tok: list[str], stenoses: Optional[list]) -> list[str]:
    """A STENOSIS segment at its upstream segment's area, its loss as a scenario action.

    svOneDSolver's STENOSIS minor loss (Young-Tsai, ``N_MinorLoss``) takes A0 from the end
    of the upstream segment and A1 from this one; here the segment keeps A0 and the action
    ``stenosis`` over its whole length gives the loss (added to its Poiseuille friction,
    where svOneDSolver replaces that friction by the loss when the loss is larger).
    """
    name = tok[1]
    if stenoses is None:
        deck.fail(n, f'SEGMENT {name}: loss type STENOSIS is a scenario action in hemo_ros',
                  'import with `hemo-sim import-svoned DECK -o CASE --scenario S.yaml`')
    up = [t for _, t in deck.cards['SEGMENT'] if t[6] == tok[5]]
    if len(up) != 1 or tok[7] != tok[8]:
        deck.fail(n, f'SEGMENT {name}: a STENOSIS segment needs one upstream segment and equal '
                  'inlet and outlet areas', 'give it a constant area after one segment')
    a0, a1 = float(up[0][8]), float(tok[7])
    if not 0.0 < a1 < a0:
        deck.fail(n, f'SEGMENT {name}: STENOSIS area {a1:g} is not below the upstream {a0:g}',
                  'give the stenosed segment the smaller area')
    stenoses.append({'at': 0.0, 'stenosis': {'vessel': name, 'at': 0.5,
                                             'length': float(tok[3]) * CM,
                                             'area_reduction': 1.0 - a1 / a0}})
    return tok[:7] + [up[0][8], up[0][8]] + tok[9:11] + ['NONE'] + tok[12:]


def _segment(deck: _Deck, n: int, tok: list[str], mats: dict[str, dict],
             stenoses: Optional[list] = None) -> dict:
    name = tok[1]
    if tok[11].upper() == 'STENOSIS':
        tok = _stenosis(deck, n, tok, stenoses)
    if tok[11].upper() != 'NONE':
        deck.fail(n, f'SEGMENT {name}: loss type {tok[11]!r} is not supported (no minor-loss '
                  'model)', 'use loss type NONE (or STENOSIS)')
    if tok[10] not in mats:
        deck.fail(n, f'SEGMENT {name}: MATERIAL {tok[10]!r} is not defined',
                  'add the MATERIAL card')
    mat = mats[tok[10]]
    a_in, a_out = float(tok[7]) * CM2, float(tok[8]) * CM2
    return {'name': name, 'source': tok[5], 'target': tok[6], 'length': float(tok[3]) * CM,
            'radius_proximal': math.sqrt(a_in / math.pi),
            'radius_distal': math.sqrt(a_out / math.pi),
            'elements': max(1, math.ceil(int(tok[4]) / 2)),
            'profile': svoned_profile(mat['gamma']), 'wall': dict(mat['wall'])}


def svoned_profile(exponent: float) -> dict:
    """The profile of svOneDSolver's exponent N [-], written out as the case's profile mapping.

    Flux (1 + delta) Q^2/S, delta = 1/(1 + N), friction 2 pi nu (N + 2)
    (``cvOneDMaterial.h``): the polynomial profile's own.
    """
    return {'type': 'polynomial', 'gamma': exponent,
            'alpha': (exponent + 2.0) / (exponent + 1.0)}


def _check_joints(deck: _Deck) -> None:
    """JOINTINLET/JOINTOUTLET segment lists must meet at one node of the SEGMENT graph."""
    segs = {int(t[2]): (t[1], t[5], t[6]) for _, t in deck.cards['SEGMENT']}
    lists = {t[1]: (n, [int(x) for x in t[3:]])
             for n, t in deck.cards['JOINTINLET'] + deck.cards['JOINTOUTLET']}
    for n, tok in deck.cards['JOINT']:
        for side, idx in (('inlet', 3), ('outlet', 4)):
            if tok[idx] not in lists:
                deck.fail(n, f'JOINT {tok[1]}: {side} list {tok[idx]!r} is not defined',
                          'add the JOINTINLET/JOINTOUTLET card')
        ids = lists[tok[3]][1] + lists[tok[4]][1]
        unknown = [i for i in ids if i not in segs]
        if unknown:
            deck.fail(n, f'JOINT {tok[1]}: unknown segment IDs {unknown}', 'list SEGMENT IDs')
        nodes = {segs[i][2] for i in lists[tok[3]][1]} | {segs[i][1] for i in lists[tok[4]][1]}
        if len(nodes) != 1:
            deck.fail(n, f'JOINT {tok[1]}: its segments do not meet at one node ({nodes})',
                      'make inNode/outNode of the segments agree with the joint lists')


def _inlet(deck: _Deck, vessels: list[dict]) -> tuple[dict, float]:
    n, tok = deck.cards['SOLVEROPTIONS'][0]
    if tok[6].upper() != 'FLOW':
        deck.fail(n, f'SOLVEROPTIONS: inlet type {tok[6]!r} is not supported',
                  'use a FLOW inlet (hemo_ros inlets prescribe flow or velocity)')
    targets = {v['target'] for v in vessels}
    first = [v['name'] for v in vessels if v['source'] not in targets]
    if len(first) != 1:
        deck.fail(n, f'expected one inlet segment, found {first}', 'give a tree with one root')
    tq = _pairs(deck.table(tok[5], n))
    period = float(tq[-1, 0])
    t, q = tq[:, 0], tq[:, 1] * CM3_S
    if np.ptp(q) == 0.0:
        t, q = np.linspace(0.0, period, 5), np.full(5, q[0])
    return {'vessel': first[0], 'type': 'flow', 'period': period,
            'table': np.column_stack([t, q]).tolist()}, period


def _solver(deck: _Deck, period: float) -> dict:
    tok = deck.cards['SOLVEROPTIONS'][0][1]
    dt, steps = float(tok[1]), float(tok[3])
    cycles = max(1, math.ceil(steps * dt / period - 1e-9))
    return {'dt': dt, 'cycles': cycles, 'min_cycles': min(2, cycles),
            'junction_pressure': 'static'}


def _blood(deck: _Deck, mats: dict[str, dict]) -> dict:
    values = {m['blood'] for m in mats.values()}
    if len(values) != 1:
        deck.fail(min(m['line'] for m in mats.values()) if mats else 1,
                  f'the materials give {len(values)} different blood densities/viscosities',
                  'use one density and viscosity for the whole network')
    rho, mu = values.pop()
    return {'density': rho, 'viscosity': mu}


def svoned_case_dict(path: str | Path, stenoses: Optional[list] = None) -> dict[str, Any]:
    """The SI case-file mapping of an svOneDSolver deck; see :func:`import_svoned`.

    With a list ``stenoses``, STENOSIS segments are accepted and their losses appended to it
    as scenario actions (:mod:`hemo_ros.patient.scenario`).
    """
    deck = _parse(Path(path))
    if not deck.cards['SOLVEROPTIONS']:
        deck.fail(1, 'no SOLVEROPTIONS card', 'add SOLVEROPTIONS (it names the inlet table)')
    mats = _materials(deck)
    segs = deck.cards['SEGMENT']
    vessels = [_segment(deck, n, tok, mats, stenoses) for n, tok in segs]
    outlets = [o for o in (_outlet(deck, n, tok) for n, tok in segs) if o is not None]
    _check_joints(deck)
    inlet, period = _inlet(deck, vessels)
    model = deck.cards['MODEL'][0][1][1] if deck.cards['MODEL'] else Path(path).stem
    return {'name': model.rstrip('_'), 'description': _description(Path(path)),
            'blood': _blood(deck, mats), 'solver': _solver(deck, period),
            'vessels': vessels, 'inlets': [inlet], 'outlets': outlets}


def _description(path: Path) -> str:
    return (f'Imported from the svOneDSolver deck {path.name} by hemo_ros.importers.svoned '
            '(cgs -> SI). Radii from areas r = sqrt(A/pi); ceil(nelems/2) quadratic elements; '
            'OLUFSEN/LINEAR materials as olufsen walls; PRESSURE outlets as resistance 0 with '
            'venous_pressure = the outlet pressure; a constant inlet table as a constant '
            'inlet with period = its last time. svOneDSolver\'s definitions: momentum flux '
            '(1 + delta) Q^2/S with delta = 1/(1 + N) (profile alpha (N + 2)/(N + 1)), friction '
            '2 pi nu (N + 2) of the profile exponent N, static-pressure continuity at joints, '
            'no wall thickness (stiffness from Olufsen\'s law of the local radius).')


def import_svoned(path: str | Path) -> Case:
    """Convert an svOneDSolver ``.in`` deck (cgs) to a validated :class:`Case` (SI).

    Parameters
    ----------
    path : str or Path
        The deck.

    Returns
    -------
    Case
        The converted case; conversion choices are stated in ``Case.description``.

    Raises
    ------
    ValueError
        Unsupported cards or keywords (named with their line), or an invalid converted case.
    """
    return case_from_dict(svoned_case_dict(path), source=str(path))


def import_svoned_stenoses(path: str | Path) -> tuple[Case, list[dict]]:
    """:func:`import_svoned` for a deck with STENOSIS segments: the case and the actions.

    The actions (``{at: 0, stenosis: {...}}``, one per STENOSIS segment) form the
    ``actions`` list of a scenario file for the case.
    """
    stenoses: list[dict] = []
    return case_from_dict(svoned_case_dict(path, stenoses), source=str(path)), stenoses
