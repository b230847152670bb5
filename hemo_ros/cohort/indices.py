"""Indices of one virtual subject from its last beat: the columns of ``subjects.csv``.

Per probe systolic, diastolic, mean and pulse pressure [Pa]; the augmentation index [%] at
the design's central probe; ``pwv`` [m/s] between the case's ``pwv_probes``; heart rate [Hz],
stroke volume [m^3] (the inflow per beat the subject's case prescribes, or with a heart the
net flow at the central probe) and cardiac output
[m^3/s]. The pressures and the PWV come from :mod:`hemo_ros.patient.vitals`, the code that
reports a live patient's vitals.
"""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from hemo_ros.case import Case
from hemo_ros.cohort.modifiers import beat_volume, ejection_interval, positive_lobe
from hemo_ros.patient.runner import CycleRecord
from hemo_ros.patient.vitals import augmentation_index, beat_vitals, pwv_pair, wave_foot

PROBE_INDICES = ('systolic', 'diastolic', 'mean', 'pulse_pressure')
SCALAR_INDICES = ('augmentation_index', 'pwv', 'heart_rate', 'stroke_volume', 'cardiac_output')


def index_columns(probes: Sequence[str]) -> list[str]:
    """``<probe>/systolic`` ... ``<probe>/pulse_pressure`` per probe, then the scalars."""
    return [f'{n}/{k}' for n in probes for k in PROBE_INDICES] + list(SCALAR_INDICES)


def stroke_volume(case: Case) -> float:
    """Inflow per beat [m^3] the case prescribes: every inlet's interpolated table."""
    return sum(i.scale * beat_volume(i.t, i.values, i.period) for i in case.inlets)


#: A beat re-cut for wave-foot analysis starts this fraction of the period before the
#: reference pressure's minimum.
LEAD = 0.1


def from_diastole(t: np.ndarray, period: float, pressures: dict[str, np.ndarray],
                  ref: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The periodic beat re-cut to start in late diastole (before ``ref``'s minimum).

    The recorded beat starts with the inflow, but at a higher heart rate the pressure
    minimum, and a distal wave's foot, can fall at its very end; foot detection
    (:func:`hemo_ros.patient.vitals.wave_foot`) needs the upstroke after the minimum.
    Returns times from the new start [s], uniform as the record's, and the re-cut signals.
    """
    n = t.size
    k0 = (int(np.argmin(pressures[ref])) - int(round(LEAD * n))) % n
    order = np.roll(np.arange(n), -k0)
    return (t[order] - t[k0]) % period, {k: v[order] for k, v in pressures.items()}


def upstroke_foot(t: np.ndarray, p: np.ndarray) -> Optional[float]:
    """Foot [s] of a beat that starts in diastole, from its samples up to the systolic peak.

    Cut at the peak so that a steeper rise after the dicrotic notch (seen in the shipped
    networks' central waves) is not taken for the upstroke.
    """
    stop = int(np.argmax(p)) + 1
    return wave_foot(t[:stop], p[:stop]) if stop >= 3 else None


def pwv(case: Case, t: np.ndarray, period: float,
        pressures: dict[str, np.ndarray]) -> Optional[float]:
    """Foot-to-foot PWV [m/s] between the case's ``pwv_probes``, or None.

    The path length is that of :func:`hemo_ros.patient.vitals.pwv_pair` (the extra way from
    the inlet to the far probe); the feet are found on the beat re-cut to start in diastole.
    """
    pair = pwv_pair(case)
    if pair is None:
        return None
    near, far, length = pair
    tr, pr = from_diastole(t, period, pressures, near)
    feet = upstroke_foot(tr, pr[near]), upstroke_foot(tr, pr[far])
    if feet[0] is None or feet[1] is None or feet[1] <= feet[0]:
        return None
    return length / (feet[1] - feet[0])


def central_aix(ejection: float, t: np.ndarray, period: float, p: np.ndarray
                ) -> Optional[float]:
    """Augmentation index [%] of pressure ``p`` [Pa], searched over the ejection.

    The window runs from the wave's foot for as long as the ejection lasts (``ejection``
    [s]).
    """
    t, p = from_diastole(t, period, {'p': p}, 'p')
    p = p['p']
    foot = upstroke_foot(t, p)
    return augmentation_index(t, p, None if foot is None else foot + ejection)


def ejection(case: Case, record: CycleRecord, central: int) -> tuple[float, float]:
    """(ejection time [s], stroke volume [m^3]) of a subject's beat.

    With a prescribed inflow, those of its first inlet's table (all inlets for the volume);
    with a heart, those of the flow at the ``central`` probe, the aortic root: its positive
    lobe and its net volume over the beat.
    """
    if case.inlets:
        start, end = ejection_interval(case.inlets[0])
        return end - start, stroke_volume(case)
    q = record.values[:, central, 1]
    start, end = positive_lobe(record.t, q, record.period)
    return end - start, float(np.mean(q) * record.period)


def subject_indices(case: Case, record: CycleRecord, probes: Sequence[str],
                    central: str) -> dict[str, float]:
    """Index columns of one subject from its last beat ``record`` (probes in ``probes``).

    Missing values (no clear wave foot, no shoulder) are NaN.
    """
    t = record.t
    p = {n: record.values[:, k, 0] for k, n in enumerate(probes)}
    ejection_time, sv = ejection(case, record, list(probes).index(central))
    v = beat_vitals(0, t, record.period, p, np.full(t.size, sv / record.period))
    row: dict[str, float] = {}
    for n in probes:
        row.update({f'{n}/systolic': v.systolic[n], f'{n}/diastolic': v.diastolic[n],
                    f'{n}/mean': v.mean[n], f'{n}/pulse_pressure': v.systolic[n] - v.diastolic[n]})
    aix = central_aix(ejection_time, t, record.period, p[central])
    velocity = pwv(case, t, record.period, p)
    row.update(augmentation_index=np.nan if aix is None else float(aix),
               pwv=np.nan if velocity is None else velocity, heart_rate=v.heart_rate,
               stroke_volume=v.stroke_volume, cardiac_output=v.cardiac_output)
    return row
