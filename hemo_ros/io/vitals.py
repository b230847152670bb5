"""The per-beat vitals CSV of ``hemo-sim run --vitals`` (no ROS needed).

One row per beat, columns :func:`~hemo_ros.patient.vitals.vitals_columns`: ``beat, t_start,
t_end, heart_rate, stroke_volume, cardiac_output``, with a heart the columns of
:data:`~hemo_ros.patient.vitals.HEART_COLUMNS`, then ``<probe>/systolic,
<probe>/diastolic, <probe>/mean`` per probe, SI units (s, Hz, m^3, m^3/s, Pa).
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from hemo_ros.io.cycles import atomic_savetxt
from hemo_ros.patient.vitals import BeatVitals, vitals_columns
from hemo_ros.units import MMHG


def write_vitals_csv(path: Path | str, probes: Sequence[str],
                     beats: Sequence[BeatVitals]) -> str:
    """Write one row per beat of ``beats`` (columns ``vitals_columns(probes)``).

    Returns a one-line summary (file, beats, the last beat in clinical units) to print.
    """
    cols = vitals_columns(probes, bool(beats) and bool(beats[0].heart))
    data = np.array([b.row(probes) for b in beats], dtype=float).reshape(len(beats), len(cols))
    atomic_savetxt(Path(path), data, cols)
    return f'wrote {path} ({len(beats)} beats)' + (
        f'; last beat: {describe(beats[-1], probes)}' if beats else '')


def describe(v: BeatVitals, probes: Sequence[str]) -> str:
    """A beat's vitals in clinical units: HR [1/min], SV [ml], CO [l/min], p [mmHg], PWV."""
    text = (f'HR {60 * v.heart_rate:.1f} /min, SV {v.stroke_volume * 1e6:.1f} ml, '
            f'CO {v.cardiac_output * 6e4:.2f} l/min')
    if v.heart:
        h = v.heart
        text += (f", EF {100 * h['ejection_fraction']:.0f} %, EDV "
                 f"{h['end_diastolic_volume'] * 1e6:.0f} ml, CVP "
                 f"{h['central_venous_pressure'] / MMHG:.1f} mmHg, mPAP "
                 f"{h['mean_pulmonary_artery_pressure'] / MMHG:.1f} mmHg, blood volume "
                 f"{h['blood_volume'] * 1e3:.2f} l")
    for n in probes:
        text += (f', {n} {v.systolic[n] / MMHG:.0f}/{v.diastolic[n] / MMHG:.0f} '
                 f'({v.mean[n] / MMHG:.0f}) mmHg')
    return text + (f', PWV {v.pwv:.2f} m/s' if v.pwv is not None else '')
