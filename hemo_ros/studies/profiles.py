"""Velocity-profile study: flat (boundary layer), parabolic (gamma 2), polynomial gamma 9.

The 1D model's a priori profile fixes the momentum-flux coefficient delta and the friction
K_R (:mod:`hemo_ros.laws.profiles`): flat delta = 1 with a Stokes layer of thickness
sqrt(nu T / 2 pi) (Olufsen et al. 2000); parabolic delta = 4/3, K_R = 8 pi nu; gamma 9
delta = 1.1, K_R = 22 pi nu (Alastruey et al. 2011, fitted to in-vivo data). Every vessel
of the case gets the same profile. The baseline is the case's own profile: the variant it
equals (parabolic and polynomial gamma 2 are the same), or an extra variant 'case'.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Sequence

from hemo_ros.case import Case, Profile
from hemo_ros.studies.common import StudyPlan, Variant

PROFILES = (
    ('flat', Profile('flat'), 'plug flow, Stokes boundary layer sqrt(nu T / 2 pi), delta 1'),
    ('parabolic', Profile('parabolic'), 'Poiseuille, gamma 2: delta 4/3, K_R 8 pi nu'),
    ('gamma9', Profile('polynomial', 9.0), 'polynomial gamma 9: delta 1.1, K_R 22 pi nu'),
)


def profile_key(p: Profile) -> tuple:
    """Key equal for profiles with equal 1D coefficients (parabolic = polynomial gamma 2)."""
    if p.kind == 'flat':
        return ('flat',)
    return ('polynomial', 2.0 if p.kind == 'parabolic' else float(p.gamma))


def _uniform(profiles: Sequence[Profile]) -> tuple | None:
    keys = {profile_key(p) for p in profiles}
    return keys.pop() if len(keys) == 1 else None


def with_profile(case: Case, profile: Profile) -> Case:
    """``case`` with ``profile`` in every vessel."""
    return replace(case, vessels=tuple(replace(v, profile=profile) for v in case.vessels))


def plan(case: Case) -> StudyPlan:
    """The profile study of ``case`` (see the module docstring)."""
    variants = [Variant(name, with_profile(case, prof), text) for name, prof, text in PROFILES]
    own = _uniform([v.profile for v in case.vessels])
    matches = [name for name, prof, _ in PROFILES if profile_key(prof) == own]
    if matches:
        baseline = matches[0]
    else:
        baseline = 'case'
        variants.insert(0, Variant('case', case, "the case's own profiles"))
    return StudyPlan('profiles', 'Velocity-profile study', tuple(variants), baseline)
