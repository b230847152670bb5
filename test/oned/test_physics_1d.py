"""Analytic checks of the 1D solver: wave speed, steady Poiseuille flow, conservation."""
import numpy as np
from numpy.testing import assert_allclose
import pytest

from hemo_ros.case import Outlet, Wall
from hemo_ros.oned.simulation import Simulation
from hemo_ros.patient.runner import run_periodic

from cases1d import tube


def _peak_time(t, y):
    """Time of the maximum of a sampled pulse, refined by a parabola through 3 samples."""
    k = int(np.argmax(y))
    a, b, c = y[k - 1], y[k], y[k + 1]
    return t[k] + 0.5 * (a - c) / (a - 2 * b + c) * (t[1] - t[0])


# Tube walls for the pulse test and their linear wave speed at the reference area, written out
# from the papers rather than taken from the solver's law: c^2 = A/rho dp/dA at A = A_ref.
RHO, R0, P_REF = 1060.0, 3e-3, 10.9e3
E, H, NU = 7e5, 3e-4, 0.5                               # Boileau (2015) carotid wall
K1, K2, K3 = 2e6, -2253.0, 8.65e4                       # Olufsen (2000) eq. (6), SI
PULSE_WALLS = {
    # thin-wall linear elastic law: c = sqrt(E h / (2 rho R (1 - nu^2)))        (6.64 m/s)
    'linear_elastic': (Wall(E=E, thickness=H, poisson=NU, reference_pressure=P_REF),
                       np.sqrt(E * H / (2 * RHO * R0 * (1 - NU ** 2)))),
    # Olufsen: c = sqrt(2/3 (k1 exp(k2 r0) + k3) / rho)                            (7.47 m/s)
    'olufsen': (Wall(kind='olufsen', k1=K1, k2=K2, k3=K3, poisson=NU, reference_pressure=P_REF),
                np.sqrt(2.0 / 3.0 * (K1 * np.exp(K2 * R0) + K3) / RHO)),
}


@pytest.mark.parametrize('kind', sorted(PULSE_WALLS))
def test_pulse_travels_at_the_linear_wave_speed(kind):
    """A small pulse in an almost inviscid tube with a non-reflecting outlet moves at the
    closed-form linear wave speed of its wall (plus the negligible mean velocity)."""
    wall, c0 = PULSE_WALLS[kind]
    t = np.linspace(0.0, 1.0, 401)
    q = 1e-7 * np.exp(-((t - 0.05) / 0.008) ** 2)          # u << c: linear regime
    case = tube(elements=60, length=1.0, radius=R0, inlet=(t, q), period=1.0, viscosity=1e-9,
                wall=wall, outlet=Outlet('v', 'non_reflecting'), dt=5e-4,
                initial_pressure=P_REF)
    sim = Simulation(case)
    times, q1, q3 = [], [], []
    while sim.t < 0.25:
        sim.step()
        pv = sim.probe_values()
        times.append(sim.t)
        q1.append(pv['z1'][1])
        q3.append(pv['z3'][1])
    c_measured = 0.5 / (_peak_time(np.array(times), np.array(q3))
                        - _peak_time(np.array(times), np.array(q1)))
    print(f'{kind}: pulse speed {c_measured:.4f} m/s, closed form {c0:.4f} m/s')
    # CN + P2 phase error at 80 points per pulse width: measured -0.07 % (linear elastic)
    # and -0.09 % (Olufsen) of the closed form. Bound 0.2 %, twice that: a 1 % change of
    # the wall stiffness moves c by 0.5 % and fails.
    assert_allclose(c_measured, c0, rtol=2e-3)
    # the non-reflecting outlet sends (almost) nothing back: the inlet sees no echo
    assert max(np.abs(q1[len(q1) // 2:])) < 0.02 * max(q1)


def test_steady_flow_poiseuille_drop_and_windkessel_pressure():
    """Constant inflow: p_out = Q (R1 + R2) and p_in - p_out = 8 mu L Q / (pi R^4).

    Backward Euler (theta = 1): the steady state does not depend on theta, and it damps the
    start-up transient that Crank-Nicolson would let ring at this large step.
    """
    Q, R1, R2, mu, L = 5e-6, 2.4875e8, 1.8697e9, 4e-3, 0.126
    t = np.linspace(0.0, 1.0, 5)
    case = tube(elements=8, inlet=(t, np.full(5, Q)), period=1.0, viscosity=mu,
                outlet=Outlet('v', R1=R1, C=1.7529e-10, R2=R2), dt=0.01, theta=1.0)
    sim = Simulation(case)
    while sim.t < 6.0:                      # 18 Windkessel time constants R2 C
        sim.step()
    pv = sim.probe_values()
    p_in, p_out = pv['z0'][0], pv['z4'][0]
    assert_allclose(p_out, Q * (R1 + R2), rtol=1e-6)
    R_mean = np.sqrt(np.mean(sim.fields()[:, 0]) / np.pi)
    drop = 8 * mu * L * Q / (np.pi * R_mean ** 4)
    # the area varies by ~1e-3 along the tube (80 Pa over a 93 kPa stiffness): 0.5 % margin
    assert_allclose(p_in - p_out, drop, rtol=5e-3)
    assert_allclose(pv['z2'][1], Q, rtol=1e-6)


def test_resistance_outlet_steady_pressure():
    Q, R = 5e-6, 1.2e9
    t = np.linspace(0.0, 1.0, 5)
    sim = Simulation(tube(elements=4, inlet=(t, np.full(5, Q)), period=1.0,
                          outlet=Outlet('v', 'resistance', R1=R, venous_pressure=500.0), dt=0.01,
                          theta=1.0))
    while sim.t < 3.0:
        sim.step()
    assert_allclose(sim.probe_values()['z4'][0], 500.0 + Q * R, rtol=1e-6)


def test_volume_in_equals_volume_out_over_a_periodic_cycle():
    sim = Simulation(tube(elements=13, dt=1e-3))
    res = run_periodic(sim, tol=1e-5, cycles=30)
    t, v = res.last.t, res.last.values
    v_in = np.trapezoid(v[:, 0, 1], t)
    v_out = np.trapezoid(v[:, 4, 1], t)
    # the end rows carry the characteristic compatibility instead of the bare mass balance,
    # so conservation is to discretisation error; 1e-3 of the stroke volume bounds it
    assert_allclose(v_out, v_in, rtol=1e-3)


def test_prescribed_outlet_flow_is_imposed_and_mass_balances():
    """The coupling outlet (kind 'flow'): q at the end follows the value set each step, and
    the vessel's volume changes by the integral of inflow minus outflow."""
    t = np.linspace(0.0, 1.0, 5)
    sim = Simulation(tube(elements=6, inlet=(t, np.full(5, 5e-6)), period=1.0,
                          outlet=Outlet('v', 'flow'), dt=1e-3, initial_pressure=10.9e3))
    volume0 = np.sum(sim.lumped * sim.fields()[:, 0])
    for k in range(200):
        sim.set_outlet_flow('v', 4e-6)
        sim.step()
    assert_allclose(sim.probe_values()['z4'][1], 4e-6, rtol=1e-9)
    gained = np.sum(sim.lumped * sim.fields()[:, 0]) - volume0
    # 1 ml/s net for 0.2 s. Measured -0.238 %: a start-up offset of about -5e-10 m^3 (the
    # flow starts from rest), nearly the same for 100, 200 or 400 steps. Bound 0.3 %: a
    # mass leak of 0.1 % of the 4 ml/s outflow (0.8e-9 m^3, 0.8 % of the gain) fails.
    assert_allclose(gained, 200 * 1e-3 * 1e-6, rtol=3e-3)
