"""The compiled step (kernels.py) against the numpy oracle (assembly.SystemReference).

Both evaluate the residual and the scaled tangent of the same step at the same trial state;
they must agree to round-off on every shipped case and on every wall law, blood law, time
scheme, outlet and junction condition. The compiled LU must solve like SuperLU.
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csc_matrix
from scipy.sparse.linalg import spsolve
from wall_params import wall

from hemo_ros.case import Outlet, Profile, Wall, load_case
from hemo_ros.laws.blood import blood_from_case
from hemo_ros.oned import kernels
from hemo_ros.oned.assembly import SystemReference
from hemo_ros.oned.simulation import Simulation
from hemo_ros.oned.stepper import PressureElimination, fixed_order_lu, viscosity_table

from cases1d import bifurcation, tube

CASES = sorted((Path(__file__).resolve().parents[2] / 'config' / 'cases').glob('*.yaml'))
# Round-off: both sum the same products in a different order, O(1e-16) per term relative to
# the row's largest term; 1e-11 of the largest entry leaves room for sums of ~1e3 terms.
TOL = 1e-11


def _compare(sim: Simulation, steps: int = 40) -> None:
    for _ in range(steps):
        sim.step()
    ref = SystemReference(sim)
    ctx = ref.context(sim.t + sim.dt)
    x = sim.x * (1.0 + 1e-3 * np.sin(np.arange(sim.ndofs)))     # off the solution
    r_ref, dpdA_ref = ref.residual(x, ctx)
    J_ref = ref.matrix(x, dpdA_ref, ctx)
    p0, k = sim.walls.step_terms(sim.dt)
    r, dpdA, data = sim.stepper.evaluate(x, sim.x, sim.x_prev, ctx['inflow'], ctx['scheme'],
                                         p0, k)
    rs, rs_ref = r * sim.row_scale, r_ref * sim.row_scale
    np.testing.assert_allclose(rs, rs_ref, rtol=0, atol=TOL * np.abs(rs_ref).max() + 1e-300)
    np.testing.assert_allclose(dpdA, dpdA_ref, rtol=1e-13)
    np.testing.assert_allclose(data, J_ref.data, rtol=0, atol=TOL * np.abs(J_ref.data).max())


@pytest.mark.parametrize('path', CASES, ids=[p.stem for p in CASES])
def test_every_shipped_case(path):
    _compare(Simulation(load_case(path)), steps=20)


@pytest.mark.parametrize('kind', ['linear_elastic', 'olufsen', 'kelvin_voigt', 'sls', 'prony',
                                  'two_layer', 'gent'])
def test_every_wall_law(kind):
    spec = wall(kind) if kind != 'olufsen' else dataclasses.replace(
        wall('linear_elastic'), kind='olufsen', k1=2e6, k2=-2253.0, k3=8.65e4)
    _compare(Simulation(tube(elements=4, wall=spec, radius=3e-3)))


@pytest.mark.parametrize('alpha', [1.0, 1.2])
def test_alpha_apart_from_friction_and_thickness_along(alpha):
    """Poiseuille friction with its own momentum-flux coefficient, on a tapered tube whose
    wall thins from 0.3 to 0.2 mm (both read per element / per node by the compiled step)."""
    w = Wall(E=7e5, thickness=3e-4, thickness_distal=2e-4, reference_pressure=10.9e3)
    case = tube(elements=4, profile=Profile('polynomial', 2.0, alpha), wall=w)
    v = dataclasses.replace(case.vessels[0], radius_distal=2.4e-3)
    _compare(Simulation(dataclasses.replace(case, vessels=(v,))))


@pytest.mark.parametrize('model', ['power_law', 'carreau', 'carreau_yasuda', 'cross',
                                   'casson'])
@pytest.mark.parametrize('profile', [Profile('flat'), Profile('polynomial', 9.0)])
def test_every_blood_law(model, profile):
    case = tube(elements=4, profile=profile)
    _compare(Simulation(dataclasses.replace(
        case, blood=dataclasses.replace(case.blood, model=model))))


@pytest.mark.parametrize('outlet', ['windkessel3', 'resistance', 'non_reflecting', 'flow'])
@pytest.mark.parametrize('scheme', ['theta', 'bdf2', 'galerkin'])
def test_outlets_and_time_schemes(outlet, scheme):
    out = Outlet('v', outlet, R1=2.4875e8, C=1.7529e-10, R2=1.8697e9)
    sim = Simulation(tube(elements=3, profile=Profile('flat'), outlet=out, time_scheme=scheme))
    if outlet == 'flow':
        sim.set_outlet_flow('v', 5e-6)
    _compare(sim)


@pytest.mark.parametrize('junction', ['static', 'total'])
def test_junctions(junction):
    _compare(Simulation(bifurcation(elements=3, junction_pressure=junction)))


@pytest.mark.parametrize('model', ['power_law', 'carreau', 'casson'])
def test_viscosity_table_matches_the_law(model):
    """Hermite table: mu to 1e-7 relative between its nodes, where the kernels read it."""
    law = blood_from_case(dataclasses.replace(tube().blood, model=model))
    tab = viscosity_table(law)
    gd = np.geomspace(1e-3, 5e4, 2001) * 1.0007      # off the nodes
    got = np.array([kernels.viscosity_table(g, tab)[0] for g in gd])
    np.testing.assert_allclose(got, law.viscosity(gd), rtol=1e-7)


def test_compiled_lu_solves_like_superlu():
    sim = Simulation(load_case(CASES[0]))
    for _ in range(30):
        sim.step()
    st = sim.stepper
    lu, n = st.lu, st.reduce.keep.size
    A = csc_matrix((lu.data, st.reduce.indices, st.reduce.indptr), shape=(n, n))
    assert kernels.lu_numeric(lu.data, lu)
    b = np.cos(np.arange(n))
    np.testing.assert_allclose(kernels.lu_solve(lu, b), spsolve(A, b), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('path', [CASES[0], next(p for p in CASES if p.stem == 'adan56')],
                         ids=lambda p: p.stem)
def test_newton_update_with_pressures_eliminated_solves_the_full_tangent(path):
    """The reduced LU's update (kept dofs, then dp_j = -(b_j / a_j) dA_j) solves J dx = rhs of
    the full scaled tangent when the tube-law rows of rhs are zero, as in every iteration."""
    sim = Simulation(load_case(path))
    for _ in range(30):
        sim.step()
    st = sim.stepper
    assert kernels.lu_numeric(st.lu.data, st.lu)
    J = csc_matrix((st.full, sim.csc_indices, sim.csc_indptr), shape=(sim.ndofs,) * 2)
    rhs = np.cos(np.arange(sim.ndofs))
    rhs[2:3 * sim.mesh.nnodes:3] = 0.0                   # tube-law rows (p dofs)
    dx = np.empty(sim.ndofs)
    norm = kernels.reduced_solve(st.lu, st.reduce, st.ws.ratio, rhs, dx)
    ref = spsolve(J, rhs)
    np.testing.assert_allclose(dx, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    assert norm == np.abs(dx).max()
    assert st.reduce.keep.size == sim.ndofs - sim.mesh.nnodes   # one unknown per node fewer


@pytest.mark.parametrize('scheme', ['theta', 'bdf2', 'galerkin'])
def test_old_terms_kept_from_the_last_residual_equal_fresh_ones(scheme):
    """The integrands kept from the previous step's converged residual are the fresh ones."""
    sim = Simulation(bifurcation(elements=3, time_scheme=scheme))
    for _ in range(30):
        sim.step()
    st = sim.stepper
    coef = st.scheme(sim.next_scheme()).coef
    args = (sim.x, sim.x_prev, sim.dt, coef, st.model.fe, st.model.rho)
    valid = st.nstate[kernels.SPATIAL_VALID] != 0.0
    kept = kernels.old_terms(*args, st.spatial, valid, *st.workspace()[:2])
    fresh = kernels.old_terms(*args, np.zeros_like(st.spatial), False, *st.workspace()[:2])
    assert valid == (scheme != 'galerkin')   # galerkin: no tau = 1 point
    np.testing.assert_allclose(kept, fresh, rtol=1e-13, atol=1e-13 * np.abs(fresh).max())


@pytest.mark.parametrize('scheme', ['theta', 'bdf2', 'galerkin'])
def test_stenosis_haemorrhage_and_stiffness_terms(scheme):
    """The lumped stenosis loss, a haemorrhage sink and scaled moduli, in both assemblies."""
    from hemo_ros.oned.interventions import Interventions
    from hemo_ros.oned.lesions import Stenosis
    sim = Simulation(bifurcation(elements=4, time_scheme=scheme))
    iv = Interventions(sim)
    iv.set_stenosis(Stenosis('d1', 0.4, 0.03, 0.8))
    iv.set_hemorrhage('parent', 5e-6)
    iv.set_stiffness(1.7, 'd2')
    assert np.count_nonzero(sim.elements.s_lin) >= 2 and np.count_nonzero(sim.mass_sink) == 3
    _compare(sim)


@pytest.mark.parametrize('path', CASES, ids=[p.stem for p in CASES])
def test_first_lu_order_from_the_compiled_tangent_is_the_oracles(path):
    """The run orders its LU on the compiled tangent; the numpy one gives the same order."""
    sim = Simulation(load_case(path))
    st, ref = sim.stepper, SystemReference(sim)
    ctx = ref.context(sim.t + sim.dt)
    full = ref.matrix(sim.x, ref.residual(sim.x, ctx)[1], ctx).data
    red = st.reduce
    assert isinstance(red, PressureElimination)
    oracle = fixed_order_lu(st.reduced(full), red.indices, red.indptr, red.keep.size)
    p0, k = sim.walls.step_terms(sim.dt)
    _, _, data = st.evaluate(sim.x, sim.x, sim.x_prev, ctx['inflow'], ctx['scheme'], p0, k)
    compiled = st.factor_order(st.reduced(data))
    for name in ('perm_r', 'perm_c', 'order', 'L_rows', 'U_rows'):
        np.testing.assert_array_equal(getattr(compiled, name), getattr(oracle, name), name)


@pytest.mark.parametrize('n', [0, 1, 5, 8, 5848])
def test_max_abs_is_the_largest_magnitude_and_sees_any_nan(n):
    v = np.random.default_rng(n).normal(size=n)
    assert kernels.max_abs(v) == (np.abs(v).max() if n else 0.0)
    for i in range(n):
        w = v.copy()
        w[i] = np.nan
        assert np.isnan(kernels.max_abs(w)), i
