"""The analytic Newton tangent equals finite differences of the residual."""
import dataclasses

import numpy as np
import pytest

from hemo_ros.case import Outlet, Profile, Wall
from hemo_ros.oned.assembly import SystemReference
from hemo_ros.oned.simulation import Simulation

from cases1d import bifurcation, tube


def _developed(case, steps=150):
    sim = Simulation(case)
    for _ in range(steps):     # a state with flow, pressure gradients and wall motion
        sim.step()
    return sim


def _check_tangent(sim):
    ref = SystemReference(sim)
    ctx = ref.context(sim.t + sim.dt)
    x = sim.x * (1.0 + 1e-3 * np.sin(np.arange(sim.ndofs)))     # off the solution
    r0, dpdA = ref.residual(x, ctx)
    J = ref.matrix(x, dpdA, ctx).toarray()                      # scaled tangent
    fd = np.empty_like(J)
    for k in range(sim.ndofs):
        h = 1e-6 * sim.col_scale[k]
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        fd[:, k] = ((ref.residual(xp, ctx)[0] - ref.residual(xm, ctx)[0]) / (2 * h)
                    * sim.row_scale * sim.col_scale[k])
    # central differences with h = 1e-6 of O(1) scaled variables: error ~ h^2 * |J''| plus
    # round-off ~ 1e-16 / h * |r|; 1e-6 of the largest entry bounds both comfortably.
    np.testing.assert_allclose(J, fd, atol=1e-6 * np.abs(J).max(), rtol=1e-5)


@pytest.mark.parametrize('profile', [Profile('flat'), Profile('parabolic'),
                                     Profile('polynomial', 9.0), Profile('polynomial', 2.0, 1.0)])
@pytest.mark.parametrize('outlet', ['windkessel3', 'resistance', 'non_reflecting', 'flow'])
def test_single_vessel_tangent(profile, outlet):
    out = Outlet('v', outlet, R1=2.4875e8, C=1.7529e-10, R2=1.8697e9)
    sim = Simulation(tube(elements=3, profile=profile, outlet=out))
    if outlet == 'flow':
        sim.set_outlet_flow('v', 5e-6)
    for _ in range(150):
        sim.step()
    _check_tangent(sim)


def test_olufsen_wall_and_velocity_inlet_tangent():
    wall = Wall(kind='olufsen', k1=2e6, k2=-2253.0, k3=8.65e4, reference_pressure=10.9e3)
    case = tube(elements=3, wall=wall)
    inlet = dataclasses.replace(case.inlets[0], kind='velocity',
                                values=tuple(np.array(case.inlets[0].values) / 2.8e-5))
    _check_tangent(_developed(dataclasses.replace(case, inlets=(inlet,))))


@pytest.mark.parametrize('junction', ['static', 'total'])
@pytest.mark.parametrize('scheme', ['theta', 'bdf2', 'galerkin'])
def test_bifurcation_tangent(junction, scheme):
    _check_tangent(_developed(bifurcation(elements=2, junction_pressure=junction,
                                          time_scheme=scheme)))


@pytest.mark.parametrize('model', ['carreau', 'power_law', 'casson'])
@pytest.mark.parametrize('profile', [Profile('flat'), Profile('polynomial', 9.0)])
def test_shear_thinning_friction_tangent(model, profile):
    case = tube(elements=3, profile=profile)
    case = dataclasses.replace(case, blood=dataclasses.replace(case.blood, model=model))
    _check_tangent(_developed(case))


def test_newtonian_model_gives_identical_friction_through_the_rheology_path():
    """K_R of the shear-thinning path at Newtonian viscosity equals the closed form."""
    from hemo_ros.laws.blood import NewtonianBlood
    from hemo_ros.laws.profiles import shear_thinning_friction
    sim = _developed(tube(elements=3, profile=Profile('polynomial', 9.0)))
    nu = 4e-3 / 1060.0
    f = shear_thinning_friction([Profile('polynomial', 9.0)], sim.mesh.element_vessel,
                                NewtonianBlood(mu=4e-3, density=1060.0), nu, 1.1)
    op = SystemReference(sim).op
    A, _, q, _, _ = op._at_points(sim.x)
    closed = np.broadcast_to(op._newtonian_friction(q, A)[0], A.shape)
    np.testing.assert_allclose(f(q, A)[0], closed, rtol=1e-12)
