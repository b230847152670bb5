"""Memory a model or a run will take, estimated before anything is allocated.

A case that would not fit is refused with the estimate and the limit instead of being
killed by the kernel half-way (issue 26: ``elements: 1000000000`` was OOM-killed at 17.8 GB
with no message). The per-element figures are the peak resident set sizes measured with
``/usr/bin/time -f %M hemo-sim run config/cases/common_carotid.yaml --cycles 1`` at two
mesh sizes, the slope rounded up:

* 1D network: 2000 and 20000 elements in the vessel, 94.5 and 270 MB: 9.7 kB per element;
* axisymmetric vessel (``--model axisymmetric --n-r --n-z``): n_r x n_z = 8 x 13 and 8 x 200,
  197 and 259 MB (41 kB per element); 32 x 13 and 32 x 200, 207 and 362 MB (26 kB).

The limit is the memory the kernel reports available (``MemAvailable`` of /proc/meminfo)
less a margin; where it cannot be read, nothing is refused.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

from hemo_ros.case import Case

BASE_BYTES = 250e6               # interpreter, numpy, scipy, numba and the compiled step [B]
BYTES_PER_1D_ELEMENT = 12e3      # measured 9.7 kB, see the module docstring [B]
BYTES_PER_AXISYM_ELEMENT = 48e3  # measured 26-41 kB per (radial x axial) element [B]
AVAILABLE_FRACTION = 0.8         # of MemAvailable a run may plan to take


def available_bytes(meminfo: Path = Path('/proc/meminfo')) -> Optional[float]:
    """Memory the kernel can give a new process without swapping [B], or None if unknown."""
    try:
        for line in meminfo.read_text().splitlines():
            if line.startswith('MemAvailable:'):
                return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return None


def model_bytes(case: Case, n_r: Optional[int] = None, n_z: Optional[int] = None,
                vessel: Optional[str] = None) -> float:
    """Estimated peak memory [B] of the model of ``case``.

    ``n_r``, ``n_z`` and ``vessel``: the axisymmetric model of one vessel (``hemo-sim run
    --model axisymmetric``); otherwise every vessel of ``model: axisymmetric`` counts with
    its own ``radial_elements`` and the rest as 1D elements.
    """
    total = BASE_BYTES
    for v in case.vessels:
        one = n_r is not None and (vessel is None or v.name == vessel)
        if one or (n_r is None and v.model == 'axisymmetric'):
            radial = n_r if one else v.radial_elements
            total += BYTES_PER_AXISYM_ELEMENT * radial * (n_z or v.elements)
        elif n_r is None:
            total += BYTES_PER_1D_ELEMENT * v.elements
    return total


def check_memory(need: float, what: str, fix: str,
                 available: Optional[float] = None) -> None:
    """Refuse a run that needs ``need`` bytes when less is available.

    Raises
    ------
    ValueError
        ``'<what>: needs about X GB, more than the Y GB this machine has available. Fix: ...'``
    """
    free = available_bytes() if available is None else available
    if free is None or need <= AVAILABLE_FRACTION * free:
        return
    raise ValueError(f'{what}: needs about {need / 1e9:.1f} GB, more than the '
                     f'{AVAILABLE_FRACTION * free / 1e9:.1f} GB this machine has available '
                     f'({AVAILABLE_FRACTION:.0%} of MemAvailable). Fix: {fix}')


def check_case_memory(case: Case, available: Optional[float] = None, **axisym: int) -> None:
    """:func:`check_memory` of :func:`model_bytes`, naming the case file and its meshes."""
    what = f'{case.source_path or "<dict>"}: vessels[*].elements'
    if axisym.get('n_r') is not None:
        what += ' x --n-r'
    check_memory(model_bytes(case, **axisym), what,
                 'use fewer elements (about 1 cm each is the usual 1D mesh), or a machine '
                 'with more memory', available)


def samples_bytes(duration: float, dt: float, columns: int) -> float:
    """Memory [B] of a run that keeps every step.

    ``duration / dt`` rows of ``columns`` float64 values, twice: the rows as they grow and
    the array they become.
    """
    return 2.0 * 8.0 * (duration / dt + 1.0) * (columns + 1)
