"""Validate hemo_node's input messages (no ROS needed: any object with the message's fields).

The messages themselves are built in :mod:`hemo_ros.ros.messages` and encoded in
:mod:`hemo_ros.io.cdr`.

Layouts
-------
- segment arrays: ``std_msgs/Float64MultiArray`` with one dim ``node`` (size = stride = nnodes),
  values in SI (Pa or m^3/s), ordered by axial position (see the ``network`` description);
- inlet waveform: ``std_msgs/Float64MultiArray`` 2 x N, dims ``channel`` (size 2, stride 2N:
  row 0 time [s] from 0 to the period, row 1 flow [m^3/s]) and ``sample`` (size N, stride N);
- velocity profile (axisymmetric vessels): the same 2 x N layout, row 0 radius r [m] from
  the axis to the wall, row 1 axial velocity u(r) [m/s].
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from hemo_ros.oned.simulation import MAX_INLET_FLOW

# Physical plausibility limits for streamed or uploaded inlet flow. A resting adult's peak
# ascending-aortic flow is about 5e-4 m^3/s and the cardiac period about 0.6-1.2 s (e.g. the
# inflow of Alastruey et al. 2012, J. Biomech. 45:2511, and Xiao, Alastruey & Figueroa 2014,
# Int. J. Numer. Meth. Biomed. Eng. 30:204). Bounds are generous multiples of those figures;
# the flow limit MAX_INLET_FLOW is the solver's own, so the node and the solver agree.
WAVEFORM_TOPIC = 'inlet/waveform'   # the inputs checked here (rows of hemo_ros.ros.topics)
FLOW_TOPIC = 'inlet/flow'
MIN_PERIOD = 0.2             # 300 beats/min [s]
MAX_PERIOD = 3.0             # 20 beats/min [s]
MAX_SAMPLES = 100_000


def _check_layout(msg: Any) -> int:
    dims = msg.layout.dim
    if len(dims) != 2:
        raise ValueError(f'{WAVEFORM_TOPIC} layout needs 2 dims (channel, sample), '
                         f'got {len(dims)}')
    if dims[0].label not in ('', 'channel') or dims[1].label not in ('', 'sample'):
        raise ValueError(f"inlet/waveform dims must be labelled 'channel', 'sample', got "
                         f"{dims[0].label!r}, {dims[1].label!r}")
    if dims[0].size != 2:
        raise ValueError(f'{WAVEFORM_TOPIC} channel dim must have size 2 (t, q), '
                         f'got {dims[0].size}')
    n = int(dims[1].size)
    if not 2 <= n <= MAX_SAMPLES:
        raise ValueError(f'{WAVEFORM_TOPIC} needs 2..{MAX_SAMPLES} samples, got {n}')
    if len(msg.data) != msg.layout.data_offset + 2 * n:
        raise ValueError(f'{WAVEFORM_TOPIC} data has {len(msg.data)} values, layout says '
                         f'{msg.layout.data_offset} + 2 x {n}')
    return n


def parse_waveform(msg: Any,
                   max_flow: float = MAX_INLET_FLOW) -> tuple[np.ndarray, np.ndarray]:
    """Validate an ``inlet/waveform`` message and return ``(t, q)``.

    Returns
    -------
    t, q : ndarray, shape (N,)
        Times [s] (t[0] = 0, strictly increasing, t[-1] = period) and flow [m^3/s].

    Raises
    ------
    ValueError
        Naming the problem: layout, NaN/inf, non-increasing times, period out of
        [MIN_PERIOD, MAX_PERIOD], or |q| > max_flow.
    """
    n = _check_layout(msg)
    data = np.asarray(msg.data, dtype=float)[msg.layout.data_offset:]
    t, q = data[:n], data[n:2 * n]
    if not np.all(np.isfinite(data)):
        raise ValueError(f'{WAVEFORM_TOPIC} contains NaN or inf')
    if abs(t[0]) > 1e-12:
        raise ValueError(f'{WAVEFORM_TOPIC} times must start at 0 s, got {t[0]:g} s')
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f'{WAVEFORM_TOPIC} times must be strictly increasing')
    if not MIN_PERIOD <= t[-1] <= MAX_PERIOD:
        raise ValueError(f'{WAVEFORM_TOPIC} period {t[-1]:g} s is outside '
                         f'[{MIN_PERIOD}, {MAX_PERIOD}] s')
    if np.max(np.abs(q)) > max_flow:
        raise ValueError(f'{WAVEFORM_TOPIC} |q| = {np.max(np.abs(q)):.3g} m^3/s exceeds the '
                         f'plausible maximum {max_flow:g} m^3/s')
    return t.copy(), q.copy()


def check_flow_sample(value: float, max_flow: float = MAX_INLET_FLOW) -> float:
    """Validate one ``inlet/flow`` sample [m^3/s]; raises ValueError naming the problem."""
    if not math.isfinite(value):
        raise ValueError(f'{FLOW_TOPIC} sample is not finite ({value})')
    if abs(value) > max_flow:
        raise ValueError(f'{FLOW_TOPIC} |q| = {abs(value):.3g} m^3/s exceeds the plausible '
                         f'maximum {max_flow:g} m^3/s')
    return float(value)
