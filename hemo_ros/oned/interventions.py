"""Run-time changes of a 1D network's physics: stenoses, haemorrhages, wall stiffness.

:class:`Interventions` keeps the current set of each and writes it into the arrays the
residual reads (``Simulation.elements.s_lin``/``s_quad``, ``Simulation.mass_sink``,
``WallSet.modulus_scale``), in place, so the compiled step sees every change at its next
step. The mesh and the sparsity pattern never change (see :mod:`hemo_ros.oned.lesions`).
"""
from __future__ import annotations

from typing import Any, Optional

import numpy as np

from hemo_ros.oned.lesions import Stenosis, sink_rows, stenosis_gradients


class Interventions:
    """Stenoses, haemorrhages and stiffness factors applied to a 1D ``Simulation``."""

    def __init__(self, sim: Any) -> None:
        for attr in ('elements', 'mass_sink', 'walls', 'mesh'):
            if not hasattr(sim, attr):
                raise ValueError('stenosis, hemorrhage and stiffness actions need a 1D network '
                                 'model (this case has axisymmetric vessels). Fix: play them '
                                 'on a case without model: axisymmetric vessels')
        self.sim = sim
        self.stenoses: dict[tuple[str, float, float], Stenosis] = {}
        self.hemorrhages: dict[str, float] = {}
        self.stiffness: dict[str, float] = {}

    def set_stenosis(self, st: Stenosis) -> None:
        """Add, change (same vessel, centre and length) or remove (reduction 0) a stenosis."""
        key = (st.vessel, st.at, st.length)
        if st.area_reduction > 0.0:
            self.stenoses[key] = st
        else:
            self.stenoses.pop(key, None)
        blood = self.sim.case.blood
        s_lin, s_quad = stenosis_gradients(self.sim.mesh, self.sim.walls.A_ref,
                                           list(self.stenoses.values()), blood.viscosity,
                                           blood.density)
        self.sim.elements.s_lin[:], self.sim.elements.s_quad[:] = s_lin, s_quad

    def set_hemorrhage(self, vessel: str, rate: float) -> None:
        """Draw ``rate`` [m^3/s] from ``vessel`` (0 stops it)."""
        self.hemorrhages[vessel] = float(rate)
        sink = self.sim.mass_sink
        sink[:] = 0.0
        for name, r in self.hemorrhages.items():
            nodes, terms = sink_rows(self.sim.mesh, name, r)
            sink[nodes] += terms

    def set_stiffness(self, factor: float, vessel: Optional[str] = None) -> None:
        """Wall moduli of ``vessel`` (None: every vessel) x ``factor``, relative to the case."""
        names = [vessel] if vessel is not None else list(self.sim.mesh.vessels)
        for name in names:
            self.stiffness[name] = float(factor)
        mesh = self.sim.mesh
        scale = np.ones(mesh.nnodes)
        for name, f in self.stiffness.items():
            v = mesh.vessels[name]
            scale[v.first: v.last + 1] = f
        self.sim.walls.set_modulus_scale(scale)

    @property
    def hemorrhage_rate(self) -> float:
        """Total flow drawn [m^3/s]."""
        return float(sum(self.hemorrhages.values()))
