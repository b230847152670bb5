"""Axisymmetric finite-element model of flow in a compliant vessel (no assumed profile).

The axial velocity u(r, z, t) lives on 9-node biquadratic elements over the mapped section
eta = r / R(z, t) in [0, 1]; pressure p(z, t) and wall radius R(z, t) on 3-node elements along
z sharing the z-nodes. The wall law (any :class:`hemo_ros.laws.wall.TubeLaw`) closes
the system. See :mod:`hemo_ros.axisym.solver` for the equations.
"""
from hemo_ros.axisym.mesh import AxisymmetricMesh
from hemo_ros.axisym.solver import (
    AxisymmetricDivergence,
    AxisymmetricVessel,
    FlowInlet,
    PressureBoundary,
    WindkesselOutlet,
)

__all__ = ['AxisymmetricDivergence', 'AxisymmetricMesh', 'AxisymmetricVessel', 'FlowInlet',
           'PressureBoundary', 'WindkesselOutlet']
