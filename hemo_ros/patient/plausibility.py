"""Plausibility bands: states no living circulation shows, reported instead of passed as normal.

A run can converge to numbers no patient has: an inlet ``scale: -1`` gave -130/-83 mmHg, a
haemorrhage larger than the inflow -102/-169 mmHg, ``stroke_volume: 10`` with ``heart_rate:
4`` 3218 mmHg, and pulse wave velocities of 55-83 m/s came with them (issue 26). Each band
below is wide enough for every physiological and pathological state the shipped cases and
scenarios model, and each value outside it is a model or input error:

* **arterial pressure** at a probe, -10..350 mmHg (gauge): arterial pressure does not fall
  below atmospheric in a living patient (a collapsed lumen is the model's sign of it), and
  350 mmHg is above the diastolic and near the systolic peaks recorded intra-arterially in
  maximal weight lifting, 480/350 mmHg (MacDougall et al. 1985, J Appl Physiol 58:785);
* **mean inflow** of a beat (stroke volume) at least 0: a heart or an inlet that pumps
  backwards on average is a sign error;
* **pulse wave velocity** 1..30 m/s: carotid-femoral PWV is 4-20 m/s from youth to old age
  with hypertension (Reference Values for Arterial Stiffness' Collaboration 2010, Eur Heart
  J 31:2338); 1 m/s is below the thinnest-walled vessels modelled and 30 m/s above the
  stiffest.

:func:`record_problems` checks a beat of probe samples (``hemo-sim run``), :func:`beat_problems`
the vitals of a beat (the CLI's ``--vitals`` and the node's ``vitals/*`` topics).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hemo_ros.patient.vitals import BeatVitals
from hemo_ros.units import MMHG


@dataclass(frozen=True)
class Band:
    """An accepted range [lo, hi] of one quantity, in SI, with its display unit."""

    name: str
    lo: float
    hi: float
    unit: str
    scale: float = 1.0          # SI per display unit

    def problem(self, where: str, value: float) -> str:
        """'' inside the band, else what is outside and by how much, in display units."""
        if self.lo <= value <= self.hi:
            return ''
        band = (f'below the plausible minimum {self.lo / self.scale:g}' if np.isinf(self.hi)
                else f'outside the plausible {self.lo / self.scale:g}..{self.hi / self.scale:g}')
        return f'{where}: {self.name} {value / self.scale:.4g} {self.unit} {band} {self.unit}'


PRESSURE = Band('arterial pressure', -10.0 * MMHG, 350.0 * MMHG, 'mmHg', MMHG)
STROKE_VOLUME = Band('mean inflow per beat (stroke volume)', 0.0, np.inf, 'ml', 1e-6)
PWV = Band('pulse wave velocity', 1.0, 30.0, 'm/s')
BANDS = (PRESSURE, STROKE_VOLUME, PWV)


def record_problems(values: np.ndarray, probe_names: Sequence[str]) -> list[str]:
    """Probes whose pressure leaves :data:`PRESSURE`.

    ``values`` (nt, nprobes, fields) holds the pressure [Pa] in field 0; NaN is outside.
    """
    out = []
    for k, name in enumerate(probe_names):
        p = values[:, k, 0]
        for value in (np.nan if np.isnan(p).any() else p.min(), p.max()):
            text = PRESSURE.problem(f'probe {name!r}', float(value))
            if text:
                out.append(text)
                break
    return out


def beat_problems(vitals: BeatVitals) -> list[str]:
    """What of a beat's vitals is implausible (no repeats)."""
    out = [STROKE_VOLUME.problem(f'beat {vitals.beat}', vitals.stroke_volume)]
    for name in vitals.systolic:
        for value in (vitals.systolic[name], vitals.diastolic[name]):
            out.append(PRESSURE.problem(f'beat {vitals.beat}, probe {name!r}', value))
    if vitals.pwv is not None:
        out.append(PWV.problem(f'beat {vitals.beat}', vitals.pwv))
    return list(dict.fromkeys(text for text in out if text))


def bands_markdown() -> list[str]:
    """The table of the bands for the case-file reference."""
    rows = ['| quantity | plausible band |', '| --- | --- |']
    for b in BANDS:
        lo = f'{b.lo / b.scale:g}'
        band = f'at least {lo}' if np.isinf(b.hi) else f'{lo} .. {b.hi / b.scale:g}'
        rows.append(f'| {b.name} | {band} {b.unit} |')
    return rows
