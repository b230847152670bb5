"""Result files of one beat: the CSV of ``hemo-sim run`` and the axisymmetric profiles (.npz).

No ROS needed. The CSV columns are t, then NAME/p, NAME/q, NAME/A per probe (SI units),
plus NAME/strain, NAME/sigma_tt, NAME/sigma_rr with wall stresses and NAME/wss for the
axisymmetric model.
"""
from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import TYPE_CHECKING, Sequence
import warnings

import numpy as np

if TYPE_CHECKING:
    from hemo_ros.axisym.case import AxisymCycle


def atomic_savetxt(path: Path, data: np.ndarray, cols: Sequence[str]) -> None:
    """Write ``data`` as CSV with header ``cols`` via a .part file renamed into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + '.part')
    np.savetxt(tmp, data, delimiter=',', header=','.join(cols), comments='', fmt='%.10g')
    os.replace(tmp, path)


def write_axisym_csv(path: Path | str, cycle: AxisymCycle) -> None:
    """Write the last beat: t, then NAME/p, NAME/q, NAME/A, NAME/wss per probe (SI)."""
    cols, blocks = ['t'], [cycle.t]
    for name in cycle.probe_names:
        s = cycle.at_probe(name)
        cols += [f'{name}/{k}' for k in ('p', 'q', 'A', 'wss')]
        blocks += [s['p'], s['q'], s['A'], s['wss']]
    atomic_savetxt(Path(path), np.column_stack(blocks), cols)


def save_cycle(path: Path | str, cycle: AxisymCycle) -> None:
    """Save every field of ``cycle`` to a NumPy .npz file (for ``plot_profiles`` later)."""
    d = dataclasses.asdict(cycle)
    d['probe_names'] = np.array(cycle.probe_names)
    d['errors'] = np.array(cycle.errors, dtype=float).reshape(-1, 2)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, 'wb') as f:
        np.savez(f, **d)


def load_cycle(path: Path | str) -> AxisymCycle:
    """Read a cycle written by :func:`save_cycle`."""
    # Local import: a 1D run does not need the axisymmetric package (~20 ms more to import).
    from hemo_ros.axisym.case import AxisymCycle
    with np.load(path) as f:
        d = {k: f[k] for k in f.files}
    d['probe_names'] = tuple(str(n) for n in d['probe_names'])
    d['errors'] = [tuple(e) for e in d['errors']]
    for k in ('period', 'newton_iterations'):
        d[k] = float(d[k])
    d['cycles'], d['converged'] = int(d['cycles']), bool(d['converged'])
    return AxisymCycle(**d)


def write_cycle_csv(path: Path, result) -> None:
    """Write the last beat as CSV, atomically.

    Columns: t, then NAME/p, NAME/q, NAME/A per probe (and with wall stresses NAME/strain,
    NAME/sigma_tt, NAME/sigma_rr), then BLOCK/p, BLOCK/V per probed chamber and BLOCK/p,
    BLOCK/q per probed compartment, SI units.
    """
    last = result.last
    cols = ['t'] + [f'{n}/{k}' for n in result.probe_names for k in last.fields]
    v = last.values                                         # (nt, nprobes, 3)
    parts = [last.t, v.reshape(v.shape[0], -1)]
    if last.blocks:
        cols += [f'{n}/{k}' for n, fields in zip(last.blocks, last.block_fields) for k in fields]
        parts.append(last.block_values.reshape(v.shape[0], -1))
    data = np.column_stack(parts)
    atomic_savetxt(Path(path), data, cols)


def read_cycle_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Columns and data of a CSV written by ``write_cycle_csv``.

    Raises
    ------
    ValueError
        Naming the file: not readable as text, no data rows, or rows that do not match the
        header.
    """
    fix = 'Fix: give a CSV written by hemo-sim run'
    try:
        with open(path) as f:
            header = f.readline().strip().split(',')
        with warnings.catch_warnings():           # 'input contained no data': said below
            warnings.simplefilter('ignore', UserWarning)
            data = np.loadtxt(path, delimiter=',', skiprows=1, ndmin=2)
    except (UnicodeDecodeError, ValueError) as err:
        raise ValueError(f'{path}: not a numeric CSV: {str(err)[:200]}. {fix}') from None
    if data.shape[0] == 0:
        raise ValueError(f'{path}: no data rows (header only). {fix} that finished')
    if data.shape[1] != len(header):
        raise ValueError(f'{path}: {data.shape[1]} values per row, {len(header)} columns in '
                         f'the header. {fix}')
    return header, data
