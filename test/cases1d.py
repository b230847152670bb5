"""Small cases built directly from the case dataclasses, shared by the 1D solver tests."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hemo_ros.case import Blood, Case, Inlet, Outlet, Probe, Profile, SolverSettings, Vessel, Wall

REFERENCE = Path(__file__).resolve().parents[1].parent / 'shared' / 'reference'


def reference_file(relative: str) -> Path:
    """Path of a published reference file; skip the test if ../shared/reference is absent.

    Only the folder's absence skips: a file missing inside a present folder (a renamed or
    mistyped path) fails the test, so it cannot silently turn into a skip.
    """
    if not REFERENCE.is_dir():
        pytest.skip(f'reference data not available ({REFERENCE} is absent)')
    path = REFERENCE / relative
    assert path.is_file(), f'reference file {path} is missing from {REFERENCE}'
    return path


def carotid_inlet() -> tuple[np.ndarray, np.ndarray]:
    """Boileau (2015) benchmark 2 inflow, t [s], q [m^3/s] (one 1.1 s cycle)."""
    d = np.loadtxt(reference_file('boileau2015_cca/openBF_cca_inlet.dat'))
    return d[:, 0], d[:, 1]


def tube(elements: int = 8, length: float = 0.126, radius: float = 3e-3, E: float = 7e5,
         thickness: float = 3e-4, inlet: tuple | None = None, period: float = 1.1,
         outlet: Outlet | None = None, profile: Profile = Profile('polynomial', 2.0),
         viscosity: float = 4e-3, wall: Wall | None = None, **solver) -> Case:
    """A single uniform vessel 'v' with probes at 0, 1/4, 1/2, 3/4, 1 of its length."""
    t, q = inlet if inlet is not None else carotid_inlet()
    wall = wall or Wall(E=E, thickness=thickness, reference_pressure=10.9e3)
    outlet = outlet or Outlet('v', R1=2.4875e8, C=1.7529e-10, R2=1.8697e9)
    probes = tuple(Probe(f'z{k}', 'v', k / 4) for k in range(5))
    return Case(name='tube', blood=Blood(1060.0, viscosity),
                vessels=(Vessel('v', length, radius, radius, elements, '1', '2', wall, profile),),
                inlets=(Inlet('v', tuple(t), tuple(q), period),), outlets=(outlet,),
                probes=probes, solver=SolverSettings(**solver))


def bifurcation(elements: int = 4, outlet_kind: str = 'windkessel3', **solver) -> Case:
    """Boileau (2015) benchmark 4 aortic bifurcation (openBF parameters, zero-pressure radii)."""
    d = np.loadtxt(reference_file('boileau2015_ibif/openBF_ibif_inlet.dat'))
    w1 = Wall(E=5e5, thickness=0.9e-3)
    w2 = Wall(E=7e5, thickness=0.68e-3)
    prof = Profile('polynomial', 9.0)
    vessels = (Vessel('parent', 0.086, 7.581e-3, 7.581e-3, elements, '1', '2', w1, prof),
               Vessel('d1', 0.085, 5.492e-3, 5.492e-3, elements, '2', '3', w2, prof),
               Vessel('d2', 0.085, 5.492e-3, 5.492e-3, elements, '2', '4', w2, prof))
    outlets = tuple(Outlet(n, outlet_kind, R1=6.8123e7, C=3.6664e-10, R2=3.1013e9)
                    for n in ('d1', 'd2'))
    probes = (Probe('aorta_mid', 'parent', 0.5), Probe('junction', 'parent', 1.0),
              Probe('iliac_mid', 'd1', 0.5))
    return Case(name='ibif', blood=Blood(1060.0, 4e-3), vessels=vessels,
                inlets=(Inlet('parent', tuple(d[:, 0]), tuple(d[:, 1]), 1.1),),
                outlets=outlets, probes=probes, solver=SolverSettings(**solver))
