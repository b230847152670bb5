"""Blood-rheology study: Newtonian vs shear-thinning laws with the defaults of blood.py.

Variants: the case's Newtonian blood (baseline), a Newtonian blood at the Cho & Kensey (1991)
high-shear viscosity 3.45 mPa s (the asymptote of the shear-thinning laws, so that the
effect of shear thinning can be told from that of a different high-shear viscosity), and the
Carreau, Carreau-Yasuda, power-law, Casson and Cross laws with the default parameters of
:mod:`hemo_ros.laws.blood` (Cho & Kensey 1991). In the 1D model the viscosity is
taken at the wall shear rate of the assumed velocity profile (the effective friction of
:mod:`hemo_ros.laws.profiles`), an approximation that ignores the radial viscosity
variation.

Diastole: the thesis finds the non-Newtonian differences in diastole, when the flow and the
shear rate are low. Here diastole is the phase window t/T in [0.6, 1.0) of the beat, t from
the start of the inlet waveform's cycle (DIASTOLE below): the last 40 % of the beat. For the
Boileau common carotid inflow the systolic flow pulse (peak at 0.18 T) has fallen to its
post-systolic minimum at 0.60 T, so the window holds the late-diastolic run-off.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from hemo_ros.case import Blood, Case
from hemo_ros.laws.blood import MU_INF_CHO_KENSEY, blood_from_case
from hemo_ros.studies.common import FULL_BEAT, StudyPlan, Variant, Window

DIASTOLE = Window('diastole', 0.6, 1.0)
MODELS = ('carreau', 'carreau_yasuda', 'power_law', 'casson', 'cross')
SHEAR_RATES = (1.0, 10.0, 100.0, 1000.0)   # [1/s], for the viscosity table of the notes


def with_blood(case: Case, model: str, viscosity: float | None = None) -> Case:
    """``case`` with blood law ``model`` (default parameters), Newtonian ``viscosity`` [Pa s]."""
    mu = case.blood.viscosity if viscosity is None else viscosity
    return replace(case, blood=Blood(case.blood.density, mu, model, ()))


def _viscosity_note(variant: Variant) -> str:
    mu = blood_from_case(variant.case.blood).viscosity(np.array(SHEAR_RATES))
    rates = ', '.join(f'{m * 1e3:.2f}' for m in mu)
    return f'{variant.name}: viscosity at shear rates {SHEAR_RATES} 1/s = {rates} mPa s'


def plan(case: Case) -> StudyPlan:
    """The rheology study of ``case`` (see the module docstring)."""
    mu = case.blood.viscosity
    variants = [Variant('newtonian', with_blood(case, 'newtonian'),
                        f'Newtonian, mu = {mu * 1e3:g} mPa s (the case)'),
                Variant('newtonian_mu_inf', with_blood(case, 'newtonian', MU_INF_CHO_KENSEY),
                        f'Newtonian, mu = {MU_INF_CHO_KENSEY * 1e3:g} mPa s (Cho & Kensey '
                        'high-shear limit)')]
    variants += [Variant(m, with_blood(case, m), f'{m}, defaults of blood.py (Cho & Kensey '
                         '1991)') for m in MODELS]
    return StudyPlan('rheology', 'Blood-rheology study', tuple(variants), 'newtonian',
                     windows=(FULL_BEAT, DIASTOLE),
                     notes=tuple(_viscosity_note(v) for v in variants))
