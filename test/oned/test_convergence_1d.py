"""Self-convergence of the 1D solver in time (Crank-Nicolson) and space (P2 elements).

A smooth inflow pulse q = Q (1 - cos(2 pi t / T))^2 starts from an equilibrium state (zero
flow, outlet at its venous pressure), so the solution is smooth and the asymptotic orders
show. Differences between successive refinements are compared at the vertices of the
coarsest mesh after 0.1 s.
"""
import numpy as np
import pytest

from hemo_ros.case import Outlet
from hemo_ros.oned.simulation import Simulation

from cases1d import tube

T, P0 = 0.4, 10.9e3


def _pressure(elements, dt, outlet_kind, scheme='theta'):
    t = np.linspace(0.0, T, 401)[:-1]
    q = 5e-6 * (1.0 - np.cos(2.0 * np.pi * t / T)) ** 2
    outlet = Outlet('v', outlet_kind, R1=2.4875e8, C=1.7529e-10, R2=1.8697e9,
                    venous_pressure=P0)
    sim = Simulation(tube(elements=elements, inlet=(t, q), period=T, dt=dt, outlet=outlet,
                          newton_tol=1e-12, initial_pressure=P0, time_scheme=scheme))
    for _ in range(int(round(0.1 / dt))):
        sim.step()
    return sim.fields()[:: 2 * elements // 4, 2]          # p at the 4-element mesh's nodes


def _diffs(values):
    return np.array([np.max(np.abs(a - b)) for a, b in zip(values[:-1], values[1:])])


@pytest.mark.parametrize('scheme', ['theta', 'bdf2', 'galerkin'])
@pytest.mark.parametrize('outlet', ['non_reflecting', 'windkessel3'])
def test_second_order_in_time(outlet, scheme):
    """Crank-Nicolson, BDF2 (started by one backward-Euler step) and the Galerkin method in
    time cG(1) are all second order at the time steps."""
    dts = np.array([2e-3, 1e-3, 5e-4, 2.5e-4])
    diffs = _diffs([_pressure(8, dt, outlet, scheme) for dt in dts])
    rate = np.log2(diffs[:-1] / diffs[1:]).mean()
    assert abs(rate - 2.0) < 0.15, diffs
    assert diffs[-1] < 0.05                                 # Pa, at dt = 0.5 ms vs 0.25 ms


@pytest.mark.parametrize('outlet', ['non_reflecting', 'windkessel3'])
def test_quadratic_elements_converge_at_second_order_in_space(outlet):
    """Galerkin P2 with characteristic end rows: second order at the nodes (measured 2.0).

    The Galerkin end rows are one-sided, which caps the nodal order below the interior
    optimum of 3; the observed rate is what this test protects.
    """
    elements = np.array([4, 8, 16, 32])
    diffs = _diffs([_pressure(n, 2e-4, outlet) for n in elements])
    rate = np.log2(diffs[:-1] / diffs[1:]).mean()
    assert abs(rate - 2.0) < 0.15, diffs
    assert diffs[-1] < 0.01 * 1e3                            # < 10 Pa at 16 vs 32 elements
