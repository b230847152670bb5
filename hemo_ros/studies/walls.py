"""Wall study: linear elastic vs Kelvin-Voigt vs standard linear solid vs two-layer wall.

Each vessel's viscoelastic walls are built from its own linear elastic wall by
:func:`hemo_ros.laws.wall_presets.viscoelastic_variant`: loss angle 15 degrees at
the heart rate omega = 2 pi / T (Avolio 1980, Med. Biol. Eng. Comput. 18:709-718);
Kelvin-Voigt phi = E tan(15 deg) / omega; SLS relaxation times whose loss tangent peaks at
omega; two layers with the media : adventitia thickness 2 : 1 and moduli 8 : 5 of Holzapfel,
Gasser & Ogden (2000, J. Elasticity 61:1-48), media SLS and adventitia Prony branches. For the
common carotid these are exactly the parameters of the wall-model tests. The SLS and two-layer
moduli are scaled so that their storage stiffness at omega equals the elastic wall's (the
elastic E of these benchmarks is a dynamic modulus, fitted to the wave speed): the variants
then differ from the elastic baseline by their dissipation and dispersion, not by a stiffer
wall. The report lists each wall's storage stiffness and loss tangent at omega, and the wall
work (loop integral of p dA per beat, zero for an elastic wall).
"""
from __future__ import annotations

from dataclasses import replace
import math

from hemo_ros.case import Case, Vessel, Wall
from hemo_ros.laws.wall_presets import (
    dynamic_stiffness,
    elastic_stiffness,
    viscoelastic_variant,
)
from hemo_ros.studies.common import StudyPlan, Variant

KINDS = (
    ('elastic', 'linear_elastic', "the case's linear elastic wall"),
    ('kelvin_voigt', 'kelvin_voigt', 'Kelvin-Voigt, phi = E tan(15 deg) / omega'),
    ('sls', 'sls', 'standard linear solid, tan(delta) = tan(15 deg) peaking at omega'),
    ('two_layer', 'two_layer', 'thick media (SLS) + adventitia (Prony) wall'),
)


def mean_radius(v: Vessel) -> float:
    """Mean reference radius of a (possibly tapered) vessel [m]."""
    return 0.5 * (v.radius_proximal + v.radius_distal)


def vessel_wall(v: Vessel, kind: str, period: float) -> Wall:
    """Wall of ``kind`` for vessel ``v`` (its own wall for 'linear_elastic')."""
    if kind == 'linear_elastic':
        return v.wall
    return viscoelastic_variant(kind, v.wall, mean_radius(v), period)


def _with_walls(case: Case, kind: str, period: float) -> Case:
    return replace(case, vessels=tuple(replace(v, wall=vessel_wall(v, kind, period))
                                       for v in case.vessels))


def _notes(variants: list[Variant], period: float) -> tuple[str, ...]:
    """Storage stiffness / elastic stiffness and loss tangent at omega, per vessel and wall."""
    omega, seen, notes = 2.0 * math.pi / period, {}, []
    for var in variants:
        for v in var.case.vessels:
            key = (v.wall, mean_radius(v))
            if key in seen:
                continue
            k1, k2 = dynamic_stiffness(v.wall, mean_radius(v), omega)
            seen[key] = True
            ref = elastic_stiffness(next(x for x in variants[0].case.vessels
                                         if x.name == v.name).wall, mean_radius(v))
            notes.append(f"{var.name} wall of {v.name}: storage stiffness at the heart rate "
                         f"{k1 / ref:.4f} x elastic, loss tangent {k2 / k1:.3f}")
    return tuple(notes)


def plan(case: Case) -> StudyPlan:
    """The wall study of ``case`` (see the module docstring)."""
    bad = [v.name for v in case.vessels if v.wall.kind != 'linear_elastic']
    if bad:
        raise ValueError(f'walls study: vessels {bad} do not have linear_elastic walls; the '
                         'viscoelastic variants are built from E and h of an elastic wall. '
                         'Fix: give the case linear_elastic walls')
    period = case.inlets[0].period
    variants = [Variant(name, case if kind == 'linear_elastic' else
                        _with_walls(case, kind, period), text) for name, kind, text in KINDS]
    return StudyPlan('walls', 'Wall-model study', tuple(variants), 'elastic',
                     notes=_notes(variants, period), wall_work=True)
