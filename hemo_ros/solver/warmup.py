"""Compile the solver's kernels once, so that later runs start without a pause.

``python -m hemo_ros.solver.warmup`` (run by ``make venv`` after installing) steps a tiny case:
numba compiles every kernel of the 1D step on the first run and writes its cache, and later
processes only load it.
"""
from __future__ import annotations

import time

from hemo_ros.case import Blood, Case, Inlet, Outlet, Probe, Profile, Vessel, Wall
from hemo_ros.solver.simulation import Simulation


def warm_up() -> float:
    """Compile (first run) or load from numba's cache every kernel of the step; seconds taken.

    Steps two vessels in series (a junction, a Windkessel outlet, a probe) so that later
    simulations start without a pause. ``make venv`` runs it once after installing.
    """
    t0 = time.perf_counter()
    wall = Wall(E=4e5, thickness=1e-3)
    vessels = (Vessel('a', 0.1, 5e-3, 5e-3, 2, '1', '2', wall, Profile('flat')),
               Vessel('b', 0.1, 4e-3, 4e-3, 2, '2', '3', wall, Profile('flat')))
    case = Case('warm_up', Blood(1060.0, 3.5e-3), vessels,
                (Inlet('a', (0.0, 0.3, 0.6, 0.9), (1e-5, 5e-5, 1e-5, 0.0), 1.0),),
                (Outlet('b', R1=1e8, C=1e-9, R2=1e9),), (Probe('mid', 'a', 0.5),))
    sim = Simulation(case)
    sim.step()
    sim.probe_values()
    return time.perf_counter() - t0


if __name__ == '__main__':
    print(f'hemo_ros: compiled step ready in {warm_up():.1f} s')
