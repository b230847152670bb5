"""Physical modifiers of a case: each turns one dimensionless factor into a changed ``Case``.

A virtual subject is the base case with every modifier of the design applied (Charlton et al.
2019, Am. J. Physiol. Heart Circ. Physiol. 317:H1062, vary heart rate, stroke volume, ejection
time, mean pressure through peripheral resistance, PWV through wall stiffness and large-artery
diameter in the same way). A factor of 1 leaves the case as it is. The cardiac modifiers
reshape the inflow table, the others the vessels and outlets; the subject case is validated by
the case loader afterwards (``subject_case``), so a factor that leaves the plausible SI ranges
is refused with the loader's message.
"""
from __future__ import annotations

from dataclasses import replace
from fnmatch import fnmatchcase
from typing import Callable, Mapping, Sequence

import numpy as np

from hemo_ros.blocks.waveforms import PeriodicWaveform
from hemo_ros.case import Case, Inlet, Outlet, Vessel, Wall, case_from_dict, case_to_dict

#: Shortest diastole left after a heart-rate or ejection-time change, as a fraction of the
#: new period: below it the beat would be almost all ejection.
MIN_DIASTOLE = 0.1


def ejection_interval(inlet: Inlet) -> tuple[float, float]:
    """(start, end) [s] of the positive inflow lobe that holds the peak: the ejection."""
    return positive_lobe(np.asarray(inlet.t), np.asarray(inlet.values), inlet.period)


def positive_lobe(t: np.ndarray, q: np.ndarray, period: float) -> tuple[float, float]:
    """(start, end) [s] of the run of positive ``q`` (samples at ``t`` [s]) holding its peak.

    The end is the next sample's time (``period`` [s] after the last sample).
    """
    k = int(np.argmax(q))
    lo, hi = k, k
    while lo > 0 and q[lo - 1] > 0.0:
        lo -= 1
    while hi < q.size - 1 and q[hi + 1] > 0.0:
        hi += 1
    end = float(t[hi + 1]) if hi + 1 < t.size else period
    return float(t[lo]), end


def beat_volume(t: Sequence[float], values: Sequence[float], period: float) -> float:
    """Net inflow per beat [m^3] of a table as the solver interpolates it (periodic PCHIP)."""
    return PeriodicWaveform(np.asarray(t), np.asarray(values), period).mean * period


def warp_inlet(inlet: Inlet, heart_rate: float, ejection_time: float) -> Inlet:
    """Inflow with period T / heart_rate and the ejection lasting ``ejection_time`` x as long.

    Piecewise-linear time map: the table before the ejection is kept, the ejection is
    stretched by ``ejection_time`` and the rest (diastole) fills what remains of the new
    period, so a heart-rate change alone shortens diastole and leaves the ejection as it
    was. The table's net volume per beat is restored afterwards (``inlet.scale``) so that
    stroke volume stays a separate modifier.
    """
    t = np.asarray(inlet.t, dtype=float)
    start, end = ejection_interval(inlet)
    period = inlet.period / heart_rate
    new_end = start + ejection_time * (end - start)
    if period - new_end < MIN_DIASTOLE * period:
        raise ValueError(
            f'heart rate x{heart_rate:g} with ejection time x{ejection_time:g}: the ejection '
            f'({new_end - start:.3g} s from {start:.3g} s) leaves less than '
            f'{100 * MIN_DIASTOLE:g} % of the {period:.3g} s beat for diastole; use smaller '
            'levels')
    new_t = np.interp(t, [0.0, start, end, inlet.period], [0.0, start, new_end, period])
    new_volume = beat_volume(new_t, inlet.values, period)
    keep = beat_volume(t, inlet.values, inlet.period) / new_volume if new_volume else 1.0
    return replace(inlet, t=tuple(new_t), period=period, scale=inlet.scale * keep)


def selected(vessel: Vessel, patterns: Sequence[str]) -> bool:
    """Whether the vessel's name matches one of the shell-style ``patterns`` ('*': all)."""
    return any(fnmatchcase(vessel.name, pat) for pat in patterns)


def scaled_wall(wall: Wall, factor: float) -> Wall:
    """The tube law with every elastic modulus x ``factor`` (wave speed x sqrt(factor))."""
    layers = tuple(replace(la, E=la.E * factor,
                           prony_moduli=tuple(m * factor for m in la.prony_moduli))
                   for la in wall.layers)
    return replace(wall, E=wall.E * factor, k1=wall.k1 * factor, k3=wall.k3 * factor,
                   shear_modulus=wall.shear_modulus * factor,
                   prony_moduli=tuple(m * factor for m in wall.prony_moduli), layers=layers)


def thicker_wall(wall: Wall, factor: float, radius_factor: float = 1.0) -> Wall:
    """The tube law with its wall (and layer) thicknesses x ``factor``.

    A thickness law h(r) = r (a e^{b r} + c e^{d r}) becomes ``factor`` h(r / radius_factor)
    for radii scaled by ``radius_factor``, so every node keeps its h / r when both factors
    are equal.
    """
    layers = tuple(replace(la, thickness=la.thickness * factor) for la in wall.layers)
    distal = None if wall.thickness_distal is None else wall.thickness_distal * factor
    law = wall.thickness_law
    if law:
        a, b, c, d = law
        k = factor / radius_factor
        law = (a * k, b / radius_factor, c * k, d / radius_factor)
    return replace(wall, thickness=wall.thickness * factor, layers=layers,
                   thickness_distal=distal, thickness_law=law)


def stiffness(case: Case, factor: float, vessels: Sequence[str] = ('*',)) -> Case:
    """Wall stiffness: the elastic moduli of the selected vessels x ``factor``."""
    return replace(case, vessels=tuple(
        replace(v, wall=scaled_wall(v.wall, factor)) if selected(v, vessels) else v
        for v in case.vessels))


def diameter(case: Case, factor: float, vessels: Sequence[str] = ('*',)) -> Case:
    """Lumen diameter of the selected vessels x ``factor``, wall thickness with it.

    Keeping h/R keeps the Moens-Korteweg wave speed sqrt(E h / (2 rho R)), so diameter and
    PWV stay separate modifiers, as in Charlton et al. (2019).
    """
    return replace(case, vessels=tuple(
        replace(v, radius_proximal=v.radius_proximal * factor,
                radius_distal=v.radius_distal * factor,
                wall=thicker_wall(v.wall, factor, factor)) if selected(v, vessels) else v
        for v in case.vessels))


def scaled_outlet(outlet: Outlet, factor: float) -> Outlet:
    """Peripheral resistance x ``factor``.

    A Windkessel's total R1 + R2 is scaled with R1 kept (R2 takes the change, so the
    characteristic impedance stays matched to the terminal vessel); a resistance outlet's R1
    is scaled.
    """
    if outlet.kind == 'windkessel3':
        total = factor * (outlet.R1 + outlet.R2)
        if total <= outlet.R1:
            raise ValueError(f'resistance x{factor:g}: outlet {outlet.vessel!r} would need '
                             f'R2 <= 0 (R1 {outlet.R1:.4g} is kept); use a larger level')
        return replace(outlet, R2=total - outlet.R1)
    if outlet.kind == 'resistance':
        return replace(outlet, R1=outlet.R1 * factor)
    return outlet


def resistance(case: Case, factor: float, vessels: Sequence[str] = ('*',)) -> Case:
    """Peripheral resistance of the outlets on the selected vessels x ``factor``."""
    names = {v.name for v in case.vessels if selected(v, vessels)}
    return replace(case, outlets=tuple(scaled_outlet(o, factor) if o.vessel in names else o
                                       for o in case.outlets))


def _prescribed_inflow(case: Case, modifier: str) -> None:
    """Refuse a modifier of the prescribed inflow on a case whose heart sets the flow."""
    if case.circulation is not None:
        raise ValueError(f'{modifier} scales a prescribed inflow; this case has a heart. Fix: '
                         'use the contractility or heart_rate modifier')


def stroke_volume(case: Case, factor: float, vessels: Sequence[str] = ('*',)) -> Case:
    """Inflow per beat x ``factor`` (the waveform's amplitude)."""
    _prescribed_inflow(case, 'stroke_volume')
    return replace(case, inlets=tuple(replace(i, scale=i.scale * factor)
                                      for i in case.inlets))


def heart_rate(case: Case, factor: float, vessels: Sequence[str] = ('*',)) -> Case:
    """Heart rate x ``factor``: period / factor, the ejection kept, diastole shortened.

    With a heart: its period / factor, the activation times x sqrt(1 / factor) (the rule
    of :class:`~hemo_ros.blocks.activation.TwoHill`).
    """
    circ = case.circulation
    if circ is not None:
        s = (1.0 / factor) ** 0.5
        chambers = tuple(replace(c, activation=replace(
            c.activation, t_shift=s * c.activation.t_shift, tau1=s * c.activation.tau1,
            tau2=s * c.activation.tau2)) for c in circ.chambers)
        return replace(case, circulation=replace(circ, period=circ.period / factor,
                                                 chambers=chambers))
    return replace(case, inlets=tuple(warp_inlet(i, factor, 1.0) for i in case.inlets))


def ejection_time(case: Case, factor: float, vessels: Sequence[str] = ('*',)) -> Case:
    """Left-ventricular ejection time x ``factor``, at the same period and stroke volume."""
    _prescribed_inflow(case, 'ejection_time')
    return replace(case, inlets=tuple(warp_inlet(i, 1.0, factor) for i in case.inlets))


def contractility(case: Case, factor: float, vessels: Sequence[str] = ('*',)) -> Case:
    """Active elastance E_act of every heart chamber x ``factor`` (a case with a heart)."""
    if case.circulation is None:
        raise ValueError('contractility needs a case with a heart (circulation). Fix: use '
                         'stroke_volume on a prescribed inflow')
    circ = case.circulation
    return replace(case, circulation=replace(circ, chambers=tuple(
        replace(c, E_act=c.E_act * factor) for c in circ.chambers)))


#: Modifier name (``modifier:`` in a design) -> function(case, factor, vessels) -> case.
MODIFIERS: dict[str, Callable[..., Case]] = {
    'heart_rate': heart_rate, 'stroke_volume': stroke_volume,
    'ejection_time': ejection_time, 'resistance': resistance,
    'stiffness': stiffness, 'diameter': diameter, 'contractility': contractility,
}
#: Modifiers that act on vessels or their outlets and so take a ``vessels:`` selection.
VESSEL_MODIFIERS = ('resistance', 'stiffness', 'diameter')


def subject_case(base: Case, factors: Mapping[str, tuple[str, float, Sequence[str]]]) -> Case:
    """The base case with each (modifier, factor, vessels) applied, then validated.

    Raises ValueError naming the modifier when a factor makes the case implausible.
    """
    case = base
    for name, (modifier, factor, vessels) in factors.items():
        try:
            case = MODIFIERS[modifier](case, factor, vessels)
        except ValueError as exc:
            raise ValueError(f'parameter {name!r}: {exc}') from None
    try:
        return case_from_dict(case_to_dict(case), base.source_path or '<cohort subject>')
    except ValueError as exc:
        raise ValueError(f'subject case with {dict((n, f[1]) for n, f in factors.items())}: '
                         f'{exc}') from None
