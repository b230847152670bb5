"""The ahead-of-time compiled step (hemo_ros.oned.aot): the JIT's numbers, bit for bit, on
every shipped case and every law and condition; the JIT wherever the arguments do not fit; a
stale module never loaded; and a run that starts without importing numba.
"""
import dataclasses
import json
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np
import pytest
from wall_params import wall

from hemo_ros.case import Outlet, Profile, load_case
from hemo_ros.oned import aot, kernels
from hemo_ros.oned.simulation import Simulation

from cases1d import bifurcation, tube

ROOT = Path(__file__).resolve().parents[2]
CASES = sorted((ROOT / 'config' / 'cases').glob('*.yaml'))


def test_make_venv_built_the_module_for_this_source():
    assert aot.entry('newton_step') is not None, (
        'no up-to-date ahead-of-time module: run `.venv/bin/python -m hemo_ros.warmup` '
        '(make venv does)')


def _same_steps(case, steps: int = 60) -> None:
    """``steps`` steps with the compiled module and with the JIT end in the same state.

    Bit for bit, except with a heart: its valves' exp and log1p come from the C library in
    the compiled module and from numba's own in the JIT, which differ in the last bit, so the
    states agree to the Newton tolerance there (of each unknown's scale).
    """
    states, used = [], []
    for compiled in (True, False):
        sim = Simulation(case)
        newton = sim.stepper._newton_step
        if not compiled:
            newton._aot = None
        for _ in range(steps):
            sim.step()
        states.append(sim.x.copy())
        used.append(newton._ids is not None)
    assert used == [True, False], 'the compiled module refused arguments of this case'
    if case.circulation is None:
        np.testing.assert_array_equal(states[0], states[1])
    else:
        np.testing.assert_allclose(states[0] / sim.col_scale, states[1] / sim.col_scale,
                                   rtol=0.0, atol=case.solver.newton_tol)


@pytest.mark.parametrize('path', CASES, ids=[p.stem for p in CASES])
def test_every_shipped_case_steps_as_with_the_jit(path):
    _same_steps(load_case(path))


@pytest.mark.parametrize('kind', ['olufsen', 'sls', 'prony', 'two_layer', 'gent'])
def test_every_wall_law_steps_as_with_the_jit(kind):
    spec = wall(kind) if kind != 'olufsen' else dataclasses.replace(
        wall('linear_elastic'), kind='olufsen', k1=2e6, k2=-2253.0, k3=8.65e4)
    _same_steps(tube(elements=4, wall=spec, radius=3e-3))


@pytest.mark.parametrize('outlet', ['resistance', 'non_reflecting', 'flow'])
@pytest.mark.parametrize('scheme', ['bdf2', 'galerkin'])
def test_outlets_time_schemes_and_blood_laws_step_as_with_the_jit(outlet, scheme):
    out = Outlet('v', outlet, R1=2.4875e8, C=1.7529e-10, R2=1.8697e9)
    case = tube(elements=3, profile=Profile('polynomial', 9.0), outlet=out, time_scheme=scheme)
    case = dataclasses.replace(case, blood=dataclasses.replace(case.blood, model='carreau'))
    _same_steps(case)


def test_total_pressure_junctions_step_as_with_the_jit():
    _same_steps(bifurcation(elements=3, junction_pressure='total'))


def test_arguments_of_another_layout_go_to_the_jit():
    sim = Simulation(load_case(ROOT / 'config' / 'cases' / 'default.yaml'))
    probe = aot.Checked('probe_fields', kernels.probe_fields)
    args = (sim.x, sim._probe_nodes, sim._probe_basis)
    assert probe.select(args) is aot.entry('probe_fields')[0]
    strided = np.repeat(sim.x, 2)[::2]           # same values, not contiguous
    single = sim.x.astype(np.float32)
    for x in (strided, single):
        assert probe.select((x,) + args[1:]) is not aot.entry('probe_fields')[0]
        np.testing.assert_allclose(probe(x, *args[1:]), probe(*args), rtol=1e-6)
    basis = sim._probe_basis.copy()               # a new object of a persistent argument
    assert probe.select(args[:2] + (basis,)) is aot.entry('probe_fields')[0]
    assert probe.select(args[:2] + (basis.astype(np.float32),)) is not aot.entry(
        'probe_fields')[0]


def test_entry_points_are_described_by_parameter_name():
    """The per-call checked arguments are named; a record's layout includes its field names,
    so a record of other fields (or a plain tuple) is not taken for it."""
    assert aot.positions('newton_step', kernels.newton_step) == (0, 1, 2, 3, 4, 6, 7, 10, 11)
    sim = Simulation(load_case(ROOT / 'config' / 'cases' / 'default.yaml'))
    fe = sim.elements
    kind, name, fields = aot.spec(fe)
    assert (kind, name) == ('record', 'Elements') and [f for f, _ in fields] == list(fe._fields)
    assert aot.spec(tuple(fe)) != aot.spec(fe)
    assert aot.spec(fe._replace(tab=np.zeros((3, 0), np.float32))) != aot.spec(fe)
    newton = sim.stepper._newton_step
    sim.step()
    assert newton._ids is not None, 'the compiled module did not take the records'


def test_a_stale_module_is_not_loaded(tmp_path, monkeypatch):
    suffix = aot.importlib.machinery.EXTENSION_SUFFIXES[0]
    found = next(f for f in aot.locations() if (f / f'{aot.MODULE}.json').is_file())
    for name in (f'{aot.MODULE}{suffix}', f'{aot.MODULE}.json'):
        shutil.copy(found / name, tmp_path / name)
    monkeypatch.setattr(aot, 'locations', lambda: [tmp_path])
    assert set(aot._load()) == set(aot.ENTRY_POINTS)
    meta = tmp_path / f'{aot.MODULE}.json'
    info = json.loads(meta.read_text())
    meta.write_text(json.dumps(dict(info, fingerprint='built from other kernels')))
    assert aot._load() == {}
    meta.write_text('{"fingerprint": ')                 # a build cut short
    assert aot._load() == {}
    monkeypatch.setenv('HEMO_ROS_NO_AOT', '1')
    meta.write_text(json.dumps(info))
    assert aot._load() == {}


def test_a_run_starts_without_importing_numba(tmp_path):
    code = ('import sys; from hemo_ros.cli import main; '
            f'status = main(["run", {str(ROOT / "config/cases/default.yaml")!r}, "--cycles", "1", '
            f'"--out", {str(tmp_path / "out.csv")!r}]); '
            'assert status == 0; print(sorted(m for m in sys.modules if m.startswith("numba")))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120, check=True)
    assert out.stdout.strip().splitlines()[-1] == '[]'
