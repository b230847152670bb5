"""Boileau et al. (2015) benchmark 2, the common carotid artery, on the axisymmetric model.

Parameters (Boileau et al. 2015, Int. J. Numer. Meth. Biomed. Engng 31:e02732, section 4.2;
Xiao, Alastruey & Figueroa 2014): L = 0.126 m, r = 3 mm and h = 0.3 mm at the diastolic
pressure (taken as 10.9 kPa, the minimum of the 3D reference), E = 700 kPa, nu = 0.5,
rho = 1060 kg/m^3, mu = 4 mPa s, Windkessel R1 = 2.4875e8, R2 = 1.8697e9 Pa s/m^3,
C = 1.7529e-10 m^3/Pa, p_ven = 0, period 1.1 s. The inlet flow waveform is read by the
caller (third-party data, not shipped).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from hemo_ros.axisym.mesh import AxisymmetricMesh
from hemo_ros.axisym.solver import AxisymmetricVessel, FlowInlet, WindkesselOutlet
from hemo_ros.blocks.waveforms import PeriodicWaveform
from hemo_ros.case import Wall
from hemo_ros.laws.blood import NewtonianBlood
from hemo_ros.laws.wall import TubeLaw

LENGTH, RADIUS, THICKNESS, PERIOD = 0.126, 3.0e-3, 3.0e-4, 1.1
WALL = Wall(E=700e3, thickness=THICKNESS, poisson=0.5, reference_pressure=10.9e3)
WINDKESSEL = WindkesselOutlet(R1=2.4875e8, C=1.7529e-10, R2=1.8697e9)
BLOOD = NewtonianBlood(mu=4.0e-3, density=1060.0)


def carotid_vessel(inlet_t: np.ndarray, inlet_q: np.ndarray, n_r: int = 8, n_z: int = 8,
                   dt: float = 2e-3, grading: float = 2.0, profile: str = 'womersley'
                   ) -> AxisymmetricVessel:
    """Axisymmetric common carotid with the benchmark's inlet flow and Windkessel.

    Parameters
    ----------
    inlet_t, inlet_q : ndarray, shape (n,)
        One period of the inlet flow: t [s] and Q [m^3/s], interpolated by the periodic
        cubic spline of the 1D model (:class:`PeriodicWaveform`).
    n_r, n_z : int
        Elements across the radius and along the vessel.
    dt : float
        Time step [s].
    grading : float
        Radial clustering toward the wall.
    profile : str
        Inlet profile, 'womersley' or 'parabolic'.
    """
    wave = PeriodicWaveform(inlet_t - inlet_t[0], inlet_q, PERIOD)

    def flow(t: float) -> float:
        return wave.at_phase(t / PERIOD)

    mesh = AxisymmetricMesh(LENGTH, n_r, n_z, grading)
    wall = TubeLaw.from_specs([WALL] * mesh.n_zn, np.full(mesh.n_zn, RADIUS))
    p0 = float(np.mean(inlet_q)) * (WINDKESSEL.R1 + WINDKESSEL.R2)
    return AxisymmetricVessel(mesh, BLOOD, wall, FlowInlet(flow, profile, PERIOD), WINDKESSEL,
                              dt=dt, initial_pressure=p0, wall_thickness=THICKNESS)


def run_cycles(vessel: AxisymmetricVessel, cycles: int, z: float,
               on_step: Callable[[AxisymmetricVessel], None] | None = None) -> dict:
    """Run ``cycles`` periods; return the last one at position ``z`` [m] as arrays.

    Keys: 't' (time within the cycle [s]), 'p' [Pa], 'q' [m^3/s], 'wss' [Pa],
    'hoop' [Pa], 'radius' [m].
    """
    nsteps = int(round(PERIOD / vessel.dt))
    rec = []
    for c in range(cycles):
        last = c == cycles - 1
        for _ in range(nsteps):
            vessel.step()
            if on_step is not None:
                on_step(vessel)
            if last:
                rec.append((vessel.t, vessel.at(z, vessel.pressure), vessel.at(z, vessel.flow),
                            vessel.at(z, vessel.wall_shear_stress()),
                            vessel.at(z, vessel.hoop_stress()), vessel.at(z, vessel.radius)))
    a = np.array(rec)
    return {'t': a[:, 0] - a[0, 0] + vessel.dt, 'p': a[:, 1], 'q': a[:, 2], 'wss': a[:, 3],
            'hoop': a[:, 4], 'radius': a[:, 5]}


def fundamental_phase_lead(a: np.ndarray, b: np.ndarray) -> float:
    """Phase of the first harmonic of ``a`` minus that of ``b`` [rad], in (-pi, pi].

    Positive: ``a`` leads ``b``. Both are uniformly sampled over exactly one period.
    """
    d = np.angle(np.fft.rfft(a)[1]) - np.angle(np.fft.rfft(b)[1])
    return float(np.angle(np.exp(1j * d)))
