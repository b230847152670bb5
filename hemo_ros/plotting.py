"""Shared matplotlib plumbing for the PNG outputs (headless, Agg backend), and profile plots."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Sequence

import matplotlib
import numpy as np

matplotlib.use('Agg')
# No offset axes ('1e-10+8.78411567'): on a steady signal they make round-off look like a trend.
matplotlib.rcParams['axes.formatter.useoffset'] = False
import matplotlib.pyplot as plt  # noqa: E402

from hemo_ros.axisym.case import AxisymCycle, refine_profile  # noqa: E402

MMHG = 133.322387415   # Pa per mmHg


def save_figure(fig: Any, out: Path | str, dpi: int = 110) -> Path:
    """Lay out ``fig``, write it to ``out`` (creating the folder) and close it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def plot_profiles(cycle: AxisymCycle, out: Path | str, phases: int = 8,
                  probes: Optional[Sequence[str]] = None) -> Path:
    """PNG of the velocity profiles u(r) at ``phases`` instants of the beat, per probe.

    Top row: u [cm/s] against r [mm] (mirrored about the axis) at each probe; bottom row:
    the probe's flow [ml/s] over the beat with the plotted instants marked.
    """
    names = list(cycle.probe_names if probes is None else probes)
    if phases < 1:
        raise ValueError('phases must be >= 1')
    idx = np.round(np.arange(phases) * cycle.t.size / phases).astype(int)
    colors = plt.cm.viridis(np.linspace(0.0, 1.0, phases))
    fig, axes = plt.subplots(2, len(names), figsize=(4.2 * len(names), 6.5), squeeze=False,
                             gridspec_kw={'height_ratios': [2.2, 1]})
    for j, name in enumerate(names):
        k, s = cycle.probe_names.index(name), cycle.at_probe(name)
        ax, axq = axes[0, j], axes[1, j]
        for c, i in zip(colors, idx):
            eta, u = refine_profile(cycle.eta, cycle.u[i, k])
            r, u = eta * s['R'][i] * 1e3, u * 100.0
            ax.plot(np.concatenate([u[::-1], u]), np.concatenate([-r[::-1], r]), color=c,
                    label=f't = {cycle.t[i]:.2f} s')
        ax.axvline(0.0, color='0.6', lw=0.6)
        ax.set_xlabel('axial velocity u [cm/s]')
        ax.set_ylabel('r [mm]')
        ax.set_title(f'{name} (z = {100 * cycle.probe_z[k]:.1f} cm)')
        axq.plot(cycle.t, s['q'] * 1e6, color='k', lw=1.0)
        axq.scatter(cycle.t[idx], s['q'][idx] * 1e6, c=colors, zorder=3)
        axq.set_xlabel('time in beat [s]')
        axq.set_ylabel('flow [ml/s]')
    axes[0, -1].legend(fontsize='x-small', loc='best')
    return save_figure(fig, out, dpi=120)
