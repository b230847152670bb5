"""Compile the solver's kernels once, so that no later run compiles anything.

``python -m hemo_ros.warmup`` (run by ``make venv`` after installing) first builds the
ahead-of-time module of the 1D step's entry points (:mod:`hemo_ros.oned.aot`) for the
argument types of a tiny 1D case's step, so that a 1D run loads machine code without
importing numba. It then steps one tiny case of each model family through the public model
API (:func:`tiny_cases`): a 1D network, a heart in a closed loop, an axisymmetric vessel on
its own (``hemo-sim run --model axisymmetric``) and one inside a 1D network. What those steps
run on the JIT (the axisymmetric kernels, the circulation's kernels called from Python, calls
whose arguments the module was not built for) numba compiles and writes into its on-disk
cache (every kernel is ``cache=True``), so later processes load it.

Wall and blood laws, scenario terms and case sizes change the arrays' values and lengths, not
the kernels' argument types, so one case per family serves every shipped case and
command-line mode: ``test/package/test_warmup.py`` runs each of them in a fresh process after the
warm-up and checks with :func:`compiled_kernels` that nothing was compiled.
"""
from __future__ import annotations

import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any, Optional

from hemo_ros.case import Case, case_from_dict
from hemo_ros.oned import aot
from hemo_ros.patient.model import build_model

PERIOD = 0.12   # [s] of the tiny cases' inflow: 12 steps of DT per beat
DT = 0.01       # [s]


def _vessel(name: str, source: str, target: str, radius: float, **extra: Any) -> dict:
    """A 5 cm vessel of two elements [SI], as a case file gives it."""
    return {'name': name, 'source': source, 'target': target, 'length': 0.05,
            'radius': radius, 'elements': 2, 'profile': {'type': 'flat'},
            'wall': {'E': 4.0e5, 'thickness': 1.0e-3}, **extra}


def _network(vessels: list[dict]) -> dict:
    """A case of ``vessels`` in series: the first fed, a Windkessel after the last, a probe."""
    first, last = vessels[0]['name'], vessels[-1]['name']
    table = [[0.0, 1e-6], [0.03, 5e-6], [0.06, 1e-6], [PERIOD, 1e-6]]
    return {'name': 'warm_up', 'blood': {'density': 1060.0, 'viscosity': 3.5e-3},
            'solver': {'dt': DT}, 'vessels': vessels,
            'inlets': [{'vessel': first, 'type': 'flow', 'table': table}],
            'outlets': [{'vessel': last, 'type': 'windkessel3', 'R1': 1e8, 'C': 1e-10,
                         'R2': 1e9}],
            'probes': [{'name': 'mid', 'vessel': first, 'at': 0.5}]}


def _heart(network: dict) -> dict:
    """``network`` fed by a left ventricle through an aortic valve, draining into veins."""
    activation = {'t_shift': 0.02, 'tau1': 0.02, 'tau2': 0.03, 'm1': 1.32, 'm2': 27.4}
    circulation = {
        'period': 0.8, 'drain': 'veins', 'probes': ['LV', 'veins'],
        'chambers': [{'name': 'LV', 'E_pass': 1.2e7, 'E_act': 3.3e8, 'V_rest': 2e-6,
                      'initial_volume': 9e-5, 'activation': activation}],
        'valves': [{'name': 'aortic', 'upstream': 'LV', 'downstream': network['vessels'][0]
                    ['name'], 'R_min': 6.7e5, 'R_max': 6.7e9}],
        'compartments': [{'name': 'veins', 'downstream': 'LV', 'R': 8.5e6, 'C': 4.5e-7,
                          'initial_pressure': 1000.0}]}
    return {**network, 'inlets': [], 'circulation': circulation}


def tiny_cases() -> dict[str, Case]:
    """One tiny case per model family (the key): what the warm-up steps."""
    axi = {'model': 'axisymmetric', 'radial_elements': 2}
    network = _network([_vessel('a', '1', '2', 5e-3), _vessel('b', '2', '3', 4e-3)])
    data = {'1d': network, 'heart': _heart(network),
            'axisymmetric': _network([_vessel('a', '1', '2', 3e-3, **axi)]),
            'coupled': _network([_vessel('f', '0', '1', 3e-3), _vessel('a', '1', '2', 3e-3,
                                                                        **axi)])}
    return {name: case_from_dict(d, source=f'<warm-up {name}>') for name, d in data.items()}


def warm_up() -> float:
    """Step the tiny 1D case once (loading or compiling what runs it); seconds taken.

    Two vessels in series (a junction, a Windkessel outlet, a probe), so that every entry
    point of the step is called.
    """
    t0 = time.perf_counter()
    _step(tiny_cases()['1d'])
    return time.perf_counter() - t0


def warm_up_models() -> dict[str, float]:
    """Step the tiny case of every model family; seconds taken by each."""
    from hemo_ros.axisym.case import run_case_axisymmetric
    taken = {}
    for name, case in tiny_cases().items():
        t0 = time.perf_counter()
        if name == 'axisymmetric':
            run_case_axisymmetric(case, n_r=2, cycles=1)
        else:
            _step(case)
        taken[name] = time.perf_counter() - t0
    return taken


def _step(case: Case, steps: int = 2) -> None:
    """Build the model of ``case`` and take ``steps`` steps, reading the probes after each."""
    model = build_model(case)
    for _ in range(steps):
        model.step()
        model.probe_values()


def compiled_kernels() -> dict[str, int]:
    """Kernels numba compiled in this process instead of loading them: name -> signatures.

    Read from each dispatcher's cache statistics (a cache miss is a compilation); empty if
    numba was never imported (the ahead-of-time module served every call).
    """
    if 'numba' not in sys.modules:
        return {}
    from numba.core.dispatcher import Dispatcher
    found = {}
    for name, module in list(sys.modules.items()):
        if name.split('.')[0] != 'hemo_ros':
            continue
        for value in list(vars(module).values()):
            if isinstance(value, Dispatcher) and value.stats.cache_misses:
                key = f'{value.py_func.__module__}.{value.py_func.__name__}'
                found[key] = len(value.stats.cache_misses)
    return found


def build_ahead_of_time(folder: Optional[Path] = None) -> Path:
    """Compile the step's entry points with the argument types of :func:`warm_up`'s step.

    Built in a scratch folder and moved into place, so a process that has the old module
    loaded keeps a valid mapping. Returns the module's path.
    """
    samples: dict[str, tuple] = {}
    call = aot.Checked.__call__

    def record(self: aot.Checked, *args: object) -> object:
        samples.setdefault(self.name, args)
        return call(self, *args)

    aot.Checked.__call__ = record
    try:
        warm_up()
    finally:
        aot.Checked.__call__ = call
    folder = folder or aot.default_folder()
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        built = aot.build(samples, Path(tmp))
        for path in (built, built.with_name(f'{aot.MODULE}.json')):
            os.replace(path, folder / path.name)
    return folder / built.name


def main() -> None:
    """Build the ahead-of-time module (or say why not), then fill numba's JIT cache."""
    t0 = time.perf_counter()
    try:
        path = build_ahead_of_time()
        print(f'hemo_ros: compiled step ready in {time.perf_counter() - t0:.1f} s ({path})')
    except Exception as exc:   # no C compiler, read-only install: the JIT cache serves
        print(f'hemo_ros: the ahead-of-time step was not built ({type(exc).__name__}: {exc}); '
              f'runs use numba\'s cached JIT instead')
    taken = warm_up_models()
    each = ', '.join(f'{name} {s:.1f} s' for name, s in taken.items())
    print(f'hemo_ros: kernels of every model compiled or loaded ({each})')


if __name__ == '__main__':
    main()
