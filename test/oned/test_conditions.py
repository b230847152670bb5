"""The boundary rows (hemo_ros/oned/conditions.py) on their own: parameters, shared arrays and
the compiled residual of each row kind against its equation written out."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import load_case
from hemo_ros.numerics.timestepping import theta_method
from hemo_ros.oned import kernels
from hemo_ros.oned.kernels import A_, P_, Q_
from hemo_ros.oned.simulation import Simulation
from hemo_ros.oned.stepper import scheme_arrays

DEFAULT = Path(__file__).resolve().parents[2] / 'config' / 'cases' / 'default.yaml'


@pytest.fixture(scope='module')
def sim():
    return Simulation(load_case(DEFAULT))


def test_parameters_come_from_the_case_and_the_record_shares_them(sim):
    bnd, case = sim.bnd, sim.case
    wk = [o for o in case.outlets if o.kind == 'windkessel3']
    assert list(bnd.arrays.wk_R1) == [o.R1 for o in wk]
    assert list(bnd.arrays.wk_C) == [o.C for o in wk]
    assert bnd.arrays.wk_R1 is bnd.wk.R1            # the compiled record reads these arrays
    nodes = {sim.mesh.vessels[o.vessel].last for o in wk}
    assert set(bnd.arrays.wk_nodes) == nodes
    pc, C = bnd.windkessel_site(wk[0].vessel)
    assert C == wk[0].C and pc >= 3 * sim.mesh.nnodes   # p_c is an extra unknown
    assert bnd.windkessel_site('parent') is None


def test_resistance_scale_is_relative_to_the_case_not_cumulative(sim):
    bnd = sim.bnd
    R1, R2 = bnd.wk.R1.copy(), bnd.wk.R2.copy()
    for _ in range(2):
        bnd.scale_resistances(np.full(R1.size, 2.0), np.ones(bnd.res.R1.size))
        assert np.array_equal(bnd.arrays.wk_R1, 2.0 * R1)
        assert np.array_equal(bnd.arrays.wk_R2, 2.0 * R2)
    bnd.scale_resistances(np.ones(R1.size), np.ones(bnd.res.R1.size))
    assert np.array_equal(bnd.arrays.wk_R1, R1)


def _residual(sim, x, x_old, inflow):
    r = np.full(sim.ndofs, np.nan)
    scheme = scheme_arrays(theta_method(0.5)).coef
    kernels.boundary_residual(x, x_old, x_old, inflow, np.zeros(sim.bnd.nonrefl.nodes.size),
                              1e-3, scheme, sim.bnd.arrays, sim.case.blood.density, r)
    return r


def test_each_row_is_its_equation(sim):
    """A state that satisfies the inlet, junction and Windkessel equations gives zero rows;
    a change of one unknown moves its row by the equation's coefficient."""
    bnd, mesh, rho = sim.bnd, sim.mesh, sim.case.blood.density
    rng = np.random.default_rng(5)
    x = np.empty(sim.ndofs)
    nn = mesh.nnodes
    x[A_:3 * nn:3] = 3e-4 * (1 + 0.1 * rng.random(nn))
    x[P_:3 * nn:3] = 1.2e4 + 500 * rng.random(nn)
    x[Q_:3 * nn:3] = 1e-5 * rng.random(nn)
    inlet = 3 * bnd.inlet_nodes[0]
    x[inlet + Q_] = 7e-5
    # junction: the parent's end carries the daughters' flows, the pressures continue
    first, rest = bnd.j_first, bnd.j_rest
    x[3 * first[0] + Q_] = 0.0
    signs = dict(zip(bnd.j_nodes, bnd.j_signs))
    x[3 * first[0] + Q_] = -sum(signs[n] * x[3 * n + Q_] for n in bnd.j_nodes
                                if n != first[0]) / signs[first[0]]
    for n in rest:
        total = 0.5 * rho * (x[3 * n + Q_] / x[3 * n + A_]) ** 2 if bnd.junction_total else 0
        head = (0.5 * rho * (x[3 * first[0] + Q_] / x[3 * first[0] + A_]) ** 2
                if bnd.junction_total else 0)
        x[3 * n + P_] = x[3 * first[0] + P_] + head - total
    # Windkessels in steady state: q = (p - p_ven) / (R1 + R2), p_c = p - R1 q
    for k, node in enumerate(bnd.wk.nodes):
        p, pven = x[3 * node + P_], bnd.wk.p_ven[k]
        q = (p - pven) / (bnd.wk.R1[k] + bnd.wk.R2[k])
        x[3 * node + Q_], x[bnd.wk.pc_dofs[k]] = q, p - bnd.wk.R1[k] * q
    r = _residual(sim, x, x.copy(), np.array([7e-5]))
    rows = [inlet + Q_, 3 * first[0] + Q_, *(3 * rest + Q_), *(3 * bnd.wk.nodes + Q_),
            *bnd.wk.pc_dofs]
    assert np.max(np.abs(r[rows])) < 1e-9 * max(1.0, np.max(np.abs(x[P_:3 * nn:3])))
    # one more unit of outlet flow: the R1 row moves by -R1, the C row by -theta
    k, node = 0, bnd.wk.nodes[0]
    y = x.copy()
    y[3 * node + Q_] += 1e-6
    dr = _residual(sim, y, x, np.array([7e-5])) - r
    assert dr[3 * node + Q_] == pytest.approx(-bnd.wk.R1[k] * 1e-6, rel=1e-9)
    assert dr[bnd.wk.pc_dofs[k]] == pytest.approx(-0.5 * 1e-6, rel=1e-9)
    assert dr[3 * first[0] + Q_] == pytest.approx(0.0, abs=1e-18)   # not a junction end
