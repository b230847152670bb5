"""Laws defined only here, registered at run time, run a vessel through the compiled step.

Two tube laws: ``test_root``, the linear elastic law written anew (its results must equal the
shipped law's), and ``test_area``, p = p_ref + k (A / A_ref - 1), whose wave speed at the
reference area, c = sqrt(k / rho), is sqrt(2) times the linear elastic law's. One blood law,
``test_carreau``, the Carreau law written anew.
"""
from dataclasses import dataclass, replace

import numpy as np
from numpy.testing import assert_allclose
import pytest

from hemo_ros.case import Blood, Outlet, Wall
from hemo_ros.laws.blood import BLOOD_MODELS, BloodModel
from hemo_ros.laws.registry import TUBE_LAWS, WALL_MODELS, register_tube_law
from hemo_ros.laws.wall import TubeLaw
from hemo_ros.numerics.jit import FAST, njit
from hemo_ros.oned import kernels
from hemo_ros.oned.simulation import Simulation
from hemo_ros.oned.walls import step_kernels

from cases1d import tube

RHO, R0, P_REF = 1060.0, 3e-3, 10.9e3
E, H, NU = 7e5, 3e-4, 0.5                              # Boileau (2015) carotid wall
K = E * H / (R0 * (1 - NU ** 2))                       # thin-wall stiffness [Pa]


@njit(error_model='numpy', fastmath=FAST)
def root_again(A, A_ref, p0, k, c):
    """The linear elastic law p0 + k (sqrt(A / A_ref) - 1), written in this test."""
    s = np.sqrt(A / A_ref)
    return p0 + k * (s - 1.0), 0.5 * k / (s * A_ref), True


@njit(error_model='numpy', fastmath=FAST)
def area_law(A, A_ref, p0, k, c):
    """p = p0 + k (A / A_ref - 1): dp/dA = k / A_ref; (p [Pa], dp/dA [Pa/m^2], A > 0)."""
    return p0 + k * (A / A_ref - 1.0), k / A_ref, A > 0.0


class RootAgain(TubeLaw):
    """Python side of ``root_again``: that of the linear elastic law."""


class AreaLaw(TubeLaw):
    """Python side of ``area_law``, p = p_ref + stiffness (A / A_ref - 1)."""

    def elastic_pressure(self, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pressure [Pa] and dp/dA [Pa/m^2]."""
        return self.p_ref + self.stiffness * (A / self.A_ref - 1.0), self.stiffness / self.A_ref

    def area(self, p: np.ndarray) -> np.ndarray:
        """Equilibrium area [m^2] at pressure ``p`` [Pa]."""
        return self.A_ref * (1.0 + (np.asarray(p, dtype=float) - self.p_ref) / self.stiffness)


@dataclass(frozen=True)
class CarreauAgain(BloodModel):
    """The Carreau law mu_inf + (mu_0 - mu_inf) (1 + (lambda gd)^2)^((n - 1) / 2), Cho-Kensey."""

    mu_0: float = 0.056
    mu_inf: float = 3.45e-3
    relaxation_time: float = 3.313
    power_index: float = 0.3568
    density: float = RHO

    def viscosity_and_derivative(self, shear_rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Viscosity [Pa s] and its derivative [Pa s^2] at shear rate ``shear_rate`` [1/s]."""
        gd, lam, n = np.abs(shear_rate), self.relaxation_time, self.power_index
        s = 1.0 + (lam * gd) ** 2
        excess = (self.mu_0 - self.mu_inf) * s ** (0.5 * (n - 1.0))
        return self.mu_inf + excess, excess * (n - 1.0) * lam * lam * gd / s


@pytest.fixture(scope='module', autouse=True)
def laws():
    """Register the test laws; unregister their names afterwards."""
    register_tube_law('test_root', RootAgain, root_again)
    register_tube_law('test_area', AreaLaw, area_law)
    BLOOD_MODELS['test_carreau'] = CarreauAgain
    yield
    del WALL_MODELS['test_root'], WALL_MODELS['test_area'], BLOOD_MODELS['test_carreau']


def wall(kind):
    """The carotid wall with tube law ``kind``."""
    return Wall(kind=kind, E=E, thickness=H, poisson=NU, reference_pressure=P_REF)


def pulse_tube(kind, outlet=None):
    """A 1 m almost inviscid tube at rest at p_ref, a small Gaussian flow pulse at its inlet."""
    t = np.linspace(0.0, 1.0, 401)
    q = 1e-7 * np.exp(-((t - 0.05) / 0.008) ** 2)
    return tube(elements=60, length=1.0, radius=R0, inlet=(t, q), period=1.0, viscosity=1e-9,
                wall=wall(kind), outlet=outlet or Outlet('v', 'non_reflecting'), dt=5e-4,
                initial_pressure=P_REF)


def test_shipped_dispatch_leaves_run_time_laws_out():
    """The kernels' (and so the ahead-of-time) dispatch has the shipped laws only: a run-time
    law's code there is out of domain, and a network using one gets a JIT copy of the step."""
    form = RootAgain.form
    assert TUBE_LAWS[form].py_func is root_again.py_func and form != TubeLaw.form
    p, dpdA, inside = kernels.tube_law(1.1e-5, form, 1e-5, 0.0, 1e5, 0.0)
    assert np.isnan(p) and np.isnan(dpdA) and not inside
    assert step_kernels(np.array([TubeLaw.form])) is kernels
    assert step_kernels(np.array([TubeLaw.form, form])) is not kernels


def test_duplicate_wall_type_is_refused():
    with pytest.raises(ValueError, match='test_root'):
        register_tube_law('test_root', AreaLaw, area_law)


def run(sim, until, times, q1, q3):
    """Step ``sim`` to time ``until`` [s], recording the times and the flows at z1 and z3."""
    while sim.t < until:
        sim.step()
        pv = sim.probe_values()
        times.append(sim.t)
        q1.append(pv['z1'][1])
        q3.append(pv['z3'][1])


def fields(sim):
    """Nodal (A, q, p) of ``sim``."""
    x = sim.x[:3 * sim.mesh.nnodes]
    return x[0::3], x[1::3], x[2::3]


def test_law_written_again_gives_the_shipped_results():
    """The linear elastic law registered from this test, run by the JIT copy of the step,
    gives the shipped law's states (run by the kernels module) to round-off."""
    variant = step_kernels(np.array([RootAgain.form]))
    outlet = Outlet('v', R1=2.4875e8, C=1.7529e-10, R2=1.8697e9)
    shipped = Simulation(pulse_tube('linear_elastic', outlet))
    again = Simulation(pulse_tube('test_root', outlet))
    for sim in (shipped, again):
        run(sim, 0.1, [], [], [])
    assert variant.newton_step.signatures, 'the JIT copy of the step did not run'
    for name, a, b in zip('Aqp', fields(again), fields(shipped)):
        diff = np.abs(a - b).max() / np.abs(b).max()
        print(f'{name}: max difference {diff:.3g} of the largest value')
        assert diff < 1e-12


def _peak_time(t, y):
    """Time of the maximum of a sampled pulse, refined by a parabola through 3 samples."""
    k = int(np.argmax(y))
    a, b, c = y[k - 1], y[k], y[k + 1]
    return t[k] + 0.5 * (a - c) / (a - 2 * b + c) * (t[1] - t[0])


def test_area_law_pulse_speed_and_pressure():
    """With p = p_ref + k (A / A_ref - 1) a small pulse moves at c = sqrt(k / rho) (9.38 m/s,
    sqrt(2) times the linear elastic law's), and every nodal pressure is the law's p(A)."""
    sim, t, q1, q3 = Simulation(pulse_tube('test_area')), [], [], []
    run(sim, 0.1, t, q1, q3)                 # the pulse is halfway along the tube
    A, _, p = fields(sim)
    A_ref = np.pi * R0 ** 2
    assert np.ptp(A) > 1e-4 * A_ref
    assert_allclose(p, P_REF + K * (A / A_ref - 1.0), rtol=1e-12, atol=0.0)
    run(sim, 0.25, t, q1, q3)
    c_measured = 0.5 / (_peak_time(np.array(t), np.array(q3))
                        - _peak_time(np.array(t), np.array(q1)))
    c0 = np.sqrt(K / RHO)
    print(f'pulse speed {c_measured:.4f} m/s, closed form {c0:.4f} m/s')
    # the shipped laws' pulses are within 0.1 % (test_physics_1d.py); a 1 % change of the
    # stiffness moves c by 0.5 %
    assert_allclose(c_measured, c0, rtol=2e-3)


def test_blood_law_written_again_gives_the_shipped_results():
    """A blood law reaches the compiled step only through its viscosity table: the Carreau
    law registered from this test gives the shipped law's states, and not Newtonian ones."""
    states = {}
    for model in ('carreau', 'test_carreau', 'newtonian'):
        case = pulse_tube('linear_elastic')
        sim = Simulation(replace(case, blood=Blood(RHO, 3.45e-3, model=model)))
        run(sim, 0.05, [], [], [])
        states[model] = fields(sim)[1]
    assert np.array_equal(states['test_carreau'], states['carreau'])
    assert not np.allclose(states['newtonian'], states['carreau'], rtol=1e-6, atol=0.0)
