"""One HDF5 file per virtual subject: its last beat at every probe, and its table row.

Why HDF5 (h5py): the waveforms stay float64 (WFDB stores each signal as 16-bit integers with a
gain, which would quantise flow and area), pressure, flow and area at every probe sit in one
self-describing file with their SI units as attributes, and MATLAB (``h5read``), R and Python
read it without a project-specific reader. Layout::

    /            attrs: subject, status, reason, period [s], compute_seconds, row (JSON)
    /t           (nt,) time from the beat start [s]
    /<probe>/p   (nt,) pressure [Pa];  /<probe>/q flow [m^3/s];  /<probe>/A lumen area [m^2]

A subject that failed has the attributes and no datasets. The file is written under a
temporary name and renamed, so a file that exists is complete: a restarted cohort takes the
row of such a subject from it instead of computing the subject again.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from hemo_ros.patient.runner import CycleRecord

UNITS = {'p': 'Pa', 'q': 'm^3/s', 'A': 'm^2', 'strain': '1', 'sigma_tt': 'Pa',
         'sigma_rr': 'Pa'}


def write_waveforms(path: Path, row: dict, record: Optional[CycleRecord],
                    probes: Sequence[str], compute_seconds: float) -> None:
    """Write a subject's file at ``path`` atomically (``record`` None: attributes only)."""
    import h5py
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    with h5py.File(tmp, 'w') as f:
        f.attrs.update(subject=row['subject'], status=row['status'], reason=row['reason'],
                       compute_seconds=compute_seconds, row=json.dumps(row))
        if record is not None:
            f.attrs['period'] = record.period
            f.create_dataset('t', data=record.t).attrs['units'] = 's'
            for k, name in enumerate(probes):
                for j, fld in enumerate(record.fields):
                    ds = f.create_dataset(f'{name}/{fld}', data=record.values[:, k, j])
                    ds.attrs['units'] = UNITS[fld]
    os.replace(tmp, path)


def read_row(path: Path) -> dict:
    """The table row stored in a subject's file."""
    import h5py
    with h5py.File(path, 'r') as f:
        return json.loads(f.attrs['row'])


def read_waveforms(path: Path) -> tuple[np.ndarray, dict[str, dict[str, np.ndarray]]]:
    """(t [s], {probe: {field: samples}}) of a subject's file (empty for a failed one)."""
    import h5py
    with h5py.File(path, 'r') as f:
        if 't' not in f:
            return np.empty(0), {}
        return f['t'][()], {name: {fld: grp[fld][()] for fld in grp}
                            for name, grp in f.items() if name != 't'}
