"""Compiled axisymmetric step (hemo_ros.axisym.kernels) against the numpy reference.

The numpy assembly ``AxisymmetricVessel._residual_jacobian`` is the oracle: at a perturbed
developed state of the shipped carotid the compiled residual and tangent agree with it to
round-off for Newtonian blood, and to the viscosity table's accuracy for shear-thinning blood.
"""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csc_matrix

from hemo_ros.axisym import kernels
from hemo_ros.axisym.case import axisym_from_case
from hemo_ros.axisym.stepper import blood_table
from hemo_ros.case import load_case
from hemo_ros.laws.blood import BLOOD_MODELS

CASE = Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'common_carotid.yaml'


def developed(model, steps=150):
    """The carotid vessel (shipped mesh) after ``steps`` steps of ``model`` blood."""
    case = load_case(CASE)
    case = replace(case, blood=replace(case.blood, model=model))
    v = axisym_from_case(case)
    for _ in range(steps):
        v.step()
    return v


def block_error(v, a, b):
    """Largest |a - b| per unknown block (u, p, R, p_c), relative to the block's max |b|."""
    bounds = [0, v.iP, v.iR, v.iC, v.n]
    return max(np.max(np.abs(a[i:j] - b[i:j])) / max(np.max(np.abs(b[i:j])), 1e-300)
               for i, j in zip(bounds[:-1], bounds[1:]) if j > i)


def compare(v, x):
    """Errors of the compiled residual, S and tangent of ``v``'s next step at ``x``.

    Residual and S per block (:func:`block_error`); tangent per row, relative to the row's
    largest entry.
    """
    F_ref, J_ref = v._residual_jacobian(x, jac=True)
    S_ref = v._S_last.copy()
    F, S, data = v._kernel.evaluate(x)
    J = csc_matrix((data, v.pattern.indices, v.pattern.indptr), shape=(v.n, v.n))
    D = abs(J - J_ref).tocsr()
    row_max = abs(J_ref).max(axis=1).toarray().ravel()
    err_j = float(np.max(D.max(axis=1).toarray().ravel() / np.maximum(row_max, 1e-300)))
    return block_error(v, F, F_ref), block_error(v, S, S_ref), err_j


@pytest.mark.parametrize('model,tol_f,tol_j', [
    ('newtonian', 1e-12, 1e-12),     # measured 7e-14, 7e-15
    ('carreau', 1e-9, 1e-6),         # table: 2e-11, 4e-8
])
def test_compiled_residual_and_tangent_match_numpy(model, tol_f, tol_j):
    v = developed(model)
    rng = np.random.default_rng(1)
    x = v._predict() * (1.0 + 1e-3 * rng.standard_normal(v.n))
    x[v.dirichlet[:v.mesh.n_zn]] = 0.0
    err_f, err_s, err_j = compare(v, x)
    print(f'{model}: residual {err_f:.2e}, spatial {err_s:.2e}, tangent {err_j:.2e}')
    assert err_f < tol_f and err_s < tol_f
    assert err_j < tol_j


def test_compiled_step_matches_the_numpy_iteration():
    """One step through the compiled Newton loop lands where full numpy Newton does."""
    from scipy.sparse.linalg import splu
    v = developed('newtonian', steps=60)
    x = v._predict()
    for _ in range(8):
        F, J = v._residual_jacobian(x, jac=True)
        x = x + splu(J).solve(-F)
    v.step()
    scale = np.max(np.abs(v.x[:v.iP]))
    assert np.max(np.abs(v.x[:v.iP] - x[:v.iP])) < 1e-7 * scale
    np.testing.assert_allclose(v.pressure, x[v.iP:v.iR], rtol=1e-8)


@pytest.mark.parametrize('name', sorted(set(BLOOD_MODELS) - {'newtonian'}))
def test_viscosity_table_accuracy(name):
    """The compiled viscosity table matches every shear-thinning law to 1e-7 relative."""
    v = developed(name, steps=0)
    tab, _ = blood_table(v)
    gd = np.concatenate([[0.0, 1e-12], np.geomspace(1e-9, 1e8, 3001)])
    exact = v.shear_viscosity(gd, derivative=False)[0]
    approx = np.array([kernels.viscosity_table(g, tab)[0] for g in gd])
    assert np.max(np.abs(approx - exact) / exact) < 1e-7


@pytest.mark.parametrize('kind', ['kelvin_voigt', 'sls', 'prony', 'two_layer', 'gent',
                                  'olufsen'])
def test_every_wall_law_through_its_step_terms(kind):
    """The compiled tube law p0 + k f(s) of ``step_terms`` is the law's own ``pressure``."""
    from hemo_ros.laws.wall_presets import wall
    case = load_case(CASE)
    spec = (wall(kind) if kind != 'olufsen' else
            replace(case.vessels[0].wall, kind='olufsen', k1=2.0e6, k2=-2253.0, k3=8.65e4))
    case = replace(case, vessels=[replace(case.vessels[0], wall=spec)])
    v = axisym_from_case(case, n_r=4, n_z=4)
    for _ in range(40):
        v.step()
    rng = np.random.default_rng(2)
    x = v._predict() * (1.0 + 1e-4 * rng.standard_normal(v.n))
    x[v.dirichlet[:v.mesh.n_zn]] = 0.0
    assert max(compare(v, x)) < 1e-11


def test_pressure_boundaries_at_both_ends():
    """Traction inlet and outlet (the coupled model's segments), compliant wall."""
    from hemo_ros.axisym import AxisymmetricMesh, AxisymmetricVessel, PressureBoundary
    from hemo_ros.laws.blood import NewtonianBlood
    from hemo_ros.laws.wall import TubeLaw
    mesh = AxisymmetricMesh(0.05, 4, 4, grading=2.0)
    n = mesh.n_zn
    law = TubeLaw(np.full(n, np.pi * 3e-3 ** 2), np.full(n, 9.33e4), np.full(n, 1.3e4))
    v = AxisymmetricVessel(mesh, NewtonianBlood(mu=4e-3, density=1060.0), law,
                           PressureBoundary(lambda t: 1.31e4 + 50.0 * np.sin(6.0 * t)),
                           PressureBoundary(lambda t: 1.3e4), dt=2e-3,
                           initial_pressure=1.3e4)
    for _ in range(30):
        v.step()
    rng = np.random.default_rng(3)
    x = v._predict() * (1.0 + 1e-4 * rng.standard_normal(v.n))
    x[v.dirichlet] = 0.0
    assert max(compare(v, x)) < 1e-11
