"""Wave damping in a long uniform viscoelastic tube run through the 1D solver.

Linear theory: small harmonic waves p, q ~ exp(i(omega t - k z)) about the reference state
(A_ref, p_ref) of a tube with complex wall stiffness K*(omega) (p - p_ref = K* eps, so the
compliance is dA/dp = 2 A_ref / K*) and friction -K_R q / A obey

    k^2 = omega^2 (2 rho / K*) (1 - i K_R / (omega A_ref)),

so the amplitude decays as exp(Im(k) z) (Im k < 0); K* = c E*(omega) for the thin-wall laws
(E* the complex modulus, c = h / (R (1 - nu^2))) and the two-layer Lame stiffness evaluated at
the layers' complex moduli (correspondence principle). Elastic walls give K* real and only
friction damps. See e.g. Alastruey et al. (2011) J. Biomech. 44:2250-2258 for the same
linear analysis of visco-elastic 1D models.

The inflow holds harmonics 1-4 Hz; blood viscosity is lowered to 4e-5 Pa s so that the wall
carries most of the damping. k is measured independently of any reflection from the
three-point identity Z(z + d) + Z(z - d) = 2 cos(k d) Z(z), valid for any superposition of
forward and backward waves of one wavenumber, fitted by least squares over all nodes.
"""
import numpy as np
from numpy.testing import assert_allclose
import pytest
from wall_params import P_REF, PHI, PRONY_MODULI, PRONY_RATES, R_REF, TAU_EPS, TAU_SIG, E, wall

from hemo_ros.case import Blood, Case, Inlet, Outlet, Profile, SolverSettings, Vessel
from hemo_ros.laws.viscoelastic import complex_modulus, sls_prony_terms
from hemo_ros.oned.simulation import Simulation

RHO, MU, GAMMA = 1060.0, 4.0e-5, 9.0
LENGTH, ELEMENTS, PERIOD, DT = 3.0, 60, 1.0, 1.0e-3
HARMONICS = (1, 2, 3, 4)


def complex_stiffness(kind, law, omega):
    """K*(omega) [Pa] of the case's wall law."""
    c = law.stiffness[0] / E if kind != 'two_layer' else None
    if kind == 'sls':
        return c * complex_modulus(omega, E, *zip(sls_prony_terms(E, TAU_SIG, TAU_EPS)))
    if kind == 'prony':
        return c * complex_modulus(omega, E, PRONY_MODULI, PRONY_RATES)
    if kind == 'kelvin_voigt':
        return c * (E + 1j * omega * PHI)
    layers = wall('two_layer').layers
    E_star = []
    for L in layers:
        terms = ([sls_prony_terms(L.E, L.tau_sigma, L.tau_epsilon)] if L.tau_sigma else []) + \
            list(zip(L.prony_moduli, L.prony_rates))
        E_star.append([complex_modulus(omega, L.E, *zip(*terms))])
    return law.lame_coefficients(np.array(E_star))[0][0]


def run_tube(kind):
    ts = np.linspace(0.0, PERIOD, 200, endpoint=False)
    q = sum(1e-7 * np.sin(2 * np.pi * n * ts / PERIOD + n) for n in HARMONICS)   # ~0.1 ml/s
    case = Case(name='long_tube', blood=Blood(RHO, MU),
                vessels=(Vessel('tube', LENGTH, R_REF, R_REF, ELEMENTS, '1', '2', wall(kind),
                                Profile('polynomial', GAMMA)),),
                inlets=(Inlet('tube', tuple(ts), tuple(q), PERIOD),),
                outlets=(Outlet('tube', 'non_reflecting'),),
                solver=SolverSettings(dt=DT, initial_pressure=P_REF))
    sim = Simulation(case)
    n, cycles = int(round(PERIOD / DT)), 4
    for _ in range(n * (cycles - 1)):      # 3 s: start-up waves leave through the outlet
        sim.step()
    p = []
    for _ in range(n):
        sim.step()
        p.append(sim.segment_fields('tube')[0] - P_REF)
    t = sim.t - DT * np.arange(n)[::-1]
    return sim, np.array(p), t


@pytest.mark.parametrize('kind', ['sls', 'prony', 'kelvin_voigt', 'two_layer'])
def test_viscoelastic_tube_damping_matches_linear_theory(kind):
    sim, p, t = run_tube(kind)
    law = sim.walls.groups[0][1]
    z = sim.segment_positions('tube')
    d = z[1] - z[0]
    A0 = np.pi * R_REF ** 2
    K_R = 2.0 * np.pi * MU / RHO * (GAMMA + 2.0)
    for n in HARMONICS:
        omega = 2.0 * np.pi * n / PERIOD
        Z = 2.0 / len(t) * np.sum(p * np.exp(-1j * omega * t)[:, None], axis=0)
        cos_kd = np.sum(np.conj(Z[1:-1]) * (Z[2:] + Z[:-2])) / (2 * np.sum(np.abs(Z[1:-1]) ** 2))
        k_meas = np.arccos(cos_kd) / d
        K = complex_stiffness(kind, law, omega)
        k = omega * np.sqrt(2.0 * RHO / K * (1.0 - 1j * K_R / (omega * A0)))
        # the same tube with the wall's storage stiffness only (friction damping alone) lies
        # far outside the tolerance below: the check resolves the wall's damping
        k_friction = omega * np.sqrt(2.0 * RHO / K.real * (1.0 - 1j * K_R / (omega * A0)))
        assert abs(k.imag - k_friction.imag) > 0.5 * abs(k.imag)
        # observed: SLS/Prony |dIm k| <= 1.2 %, Kelvin-Voigt (first order in dt) <= 1.6 %;
        # phase speed within 0.3 %
        assert_allclose(k_meas.imag, k.imag, rtol=0.03)
        assert_allclose(k_meas.real, k.real, rtol=5e-3)
