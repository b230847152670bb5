"""Quadrature, shape functions and element integrals of the 1D solver."""
import numpy as np
from numpy.testing import assert_allclose
import pytest

from hemo_ros.numerics.quadrature import gauss_line
from hemo_ros.oned.assembly import SystemReference
from hemo_ros.oned.elements import ElementLineP2
from hemo_ros.oned.simulation import Simulation

from cases1d import tube


@pytest.mark.parametrize('n', [1, 2, 3, 4, 5])
def test_gauss_exact_to_degree_2n_minus_1(n):
    x, w = gauss_line(n)
    for degree in range(2 * n):
        exact = (1.0 - (-1.0) ** (degree + 1)) / (degree + 1)
        assert_allclose(np.sum(w * x ** degree), exact, atol=1e-14)
    assert abs(np.sum(w * x ** (2 * n)) - 2.0 / (2 * n + 1)) > 1e-6   # not exact beyond


def test_p2_partition_of_unity_and_interpolation():
    xi = np.linspace(-1, 1, 17)
    N, dN = ElementLineP2.basis(xi), ElementLineP2.grad(xi)
    assert_allclose(N.sum(axis=0), 1.0, atol=1e-14)
    assert_allclose(dN.sum(axis=0), 0.0, atol=1e-14)
    assert_allclose(ElementLineP2.basis(ElementLineP2.nodes), np.eye(3), atol=1e-14)
    f = 2.0 - 3.0 * xi + 0.5 * xi ** 2            # quadratics are reproduced exactly
    nodal = 2.0 - 3.0 * ElementLineP2.nodes + 0.5 * ElementLineP2.nodes ** 2
    assert_allclose(nodal @ N, f, atol=1e-13)
    assert_allclose(nodal @ dN, -3.0 + xi, atol=1e-13)


def test_mass_matrix_sums_to_vessel_length():
    sim = Simulation(tube(elements=7, length=0.2))
    ones = np.ones(sim.mesh.nnodes)
    assert_allclose(SystemReference(sim).op.mass_times(ones).sum(), 0.2, rtol=1e-13)
    assert_allclose(sim.lumped.sum(), 0.2, rtol=1e-13)
    assert_allclose(sim.elements.mass_local.sum(), 0.2, rtol=1e-13)
