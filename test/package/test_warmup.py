"""After the warm-up (the last step of `make venv`), a first run compiles nothing.

In a fresh process every shipped case and command-line mode runs briefly (``hemo-sim run``
of each case, ``--model axisymmetric``, a network with an axisymmetric vessel, scenarios with
every action, the heart, every wall and blood law in both models); numba's dispatchers then
say whether any kernel was compiled rather than loaded from the cache
(``hemo_ros.warmup.compiled_kernels``). Run as a script, this file is that process.
"""
import dataclasses
import functools
import json
import os
from pathlib import Path
import subprocess
import sys

import pytest

from hemo_ros.case import BLOOD_MODEL_NAMES, WALL_TYPES, load_case
from hemo_ros.cli import main
from hemo_ros.laws.wall_presets import wall
from hemo_ros.patient.model import build_model
from hemo_ros.warmup import compiled_kernels

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / 'config' / 'cases'

SCENARIOS = {   # every kind of action but inlet_waveform, on a case with an inlet ...
    'default': """
actions:
  - {at: 0.0, heart_rate: 1.2, ramp: 0.5}
  - {at: 0.0, resistance: 0.8}
  - {at: 0.0, stiffness: {vessel: d1, factor: 1.5}}
  - {at: 0.0, stroke_volume: 1.1}
  - {at: 0.1, hemorrhage: {vessel: parent, rate: 1.5e-6}}
  - {at: 0.1, stenosis: {vessel: d1, at: 0.5, length: 0.02, area_reduction: 0.6}}
variability: {seed: 7, sdnn: 0.04, respiration_rate: 0.25}
baroreflex: {probe: aorta_mid, engage_at: 0.5}
""",    # ... and with a heart
    'adult': """
actions:
  - {at: 0.0, contractility: {side: left, factor: 0.8}}
  - {at: 0.0, valve: {name: aortic, stenosis: 0.5, regurgitation: 0.002}}
  - {at: 0.1, hemorrhage: {compartment: systemic_veins, rate: 1.0e-6}}
  - {at: 0.1, infusion: {vessel: aortic_arch_I, rate: 1.0e-6}}
  - {at: 0.1, stenosis: {vessel: thoracic_aorta_III, at: 0.5, length: 0.005,
                         area_reduction: 0.5}}
""",
}
# Olufsen's tube law takes its own parameters: his (2000) Table 1 values in SI.
WALL_EXTRA = {'olufsen': dict(k1=2.0e6, k2=-2253.0, k3=8.65e4)}


def _runs(folder: Path) -> dict:
    """Label -> function: a short instance of every shipped case and command-line mode."""
    out = str(folder / 'out.csv')
    carotid, coupled = str(CASES / 'common_carotid.yaml'), _axisymmetric_parent(folder)
    runs = {f'run {p.name}': ['run', str(p), '--cycles', '1', '--out', out]
            for p in sorted(CASES.glob('*.yaml'))}
    runs['run --model axisymmetric'] = ['run', carotid, '--model', 'axisymmetric', '--cycles',
                                        '1', '--out', out]
    runs['run --wall-stress --vitals'] = ['run', carotid, '--cycles', '1', '--wall-stress',
                                          '--vitals', str(folder / 'v.csv'), '--out', out]
    runs['run --wfdb --probe'] = ['run', str(CASES / 'adult.yaml'), '--cycles', '1', '--wfdb',
                                  str(folder / 'wfdb'), '--probe', 'LV', '--out', out]
    runs['run, a vessel of model: axisymmetric'] = ['run', coupled, '--cycles', '1', '--dt',
                                                    '5e-3', '--out', out]
    for name, text in SCENARIOS.items():
        scenario = folder / f'{name}_scenario.yaml'
        scenario.write_text(text)
        runs[f'run {name} --scenario'] = ['run', str(CASES / f'{name}.yaml'), '--scenario',
                                          str(scenario), '--duration', '2.0', '--out', out]
    cli = {label: functools.partial(_cli, argv) for label, argv in runs.items()}
    return {**cli, **_law_runs(load_case(coupled))}


def _cli(argv: list[str]) -> None:
    assert main(argv) == 0, f'hemo-sim {" ".join(argv)} failed'


def _axisymmetric_parent(folder: Path) -> str:
    """The aortic bifurcation with an axisymmetric parent vessel, as a case file."""
    text = (CASES / 'aortic_bifurcation.yaml').read_text()
    text = text.replace('  - name: parent\n', '  - name: parent\n    model: axisymmetric\n'
                        '    radial_elements: 4\n', 1)
    (folder / 'data').symlink_to(CASES / 'data')
    path = folder / 'ibif_axisymmetric.yaml'
    path.write_text(text)
    return str(path)


def _law_runs(base) -> dict:
    """Every wall and blood law, in a 1D network and in its axisymmetric vessel."""
    laws = [('wall', kind) for kind in WALL_TYPES] + [('blood', m) for m in BLOOD_MODEL_NAMES]
    return {f'{what} {kind}, {model}': functools.partial(_steps,
                                                         _with_law(base, what, kind, model))
            for what, kind in laws for model in ('1d', 'axisymmetric')}


def _with_law(case, what: str, kind: str, model: str):
    """``case`` with wall or blood law ``kind``; its first vessel of ``model``."""
    if what == 'blood':
        case = dataclasses.replace(case, blood=dataclasses.replace(case.blood, model=kind))
    else:
        law = wall(kind, reference_pressure=case.vessels[0].wall.reference_pressure,
                   **WALL_EXTRA.get(kind, {}))
        case = dataclasses.replace(case, vessels=tuple(dataclasses.replace(v, wall=law)
                                                       for v in case.vessels))
    first = dataclasses.replace(case.vessels[0], model=model)
    return dataclasses.replace(case, vessels=(first,) + case.vessels[1:])


def _steps(case, steps: int = 3) -> None:
    model = build_model(case)
    for _ in range(steps):
        model.step()
        model.probe_values()


def compiled_by_each(folder: Path) -> dict[str, dict[str, int]]:
    """Label -> kernels compiled while that run ran (in this process)."""
    found, before = {}, {}
    for label, run in _runs(folder).items():
        run()
        now = compiled_kernels()
        new = {k: n - before.get(k, 0) for k, n in now.items() if n > before.get(k, 0)}
        if new:
            found[label] = new
        before = now
    return found


def _python(code: str, **env: str) -> str:
    """Run ``code`` in a fresh interpreter (with ``env`` added); its stdout."""
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=900, env={**os.environ, **env})
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_compiled_kernels_sees_a_compilation(tmp_path):
    code = ('from hemo_ros.blocks.kernels import diode\n'
            'from hemo_ros.warmup import compiled_kernels\n'
            'diode(1.0, 1.0, 0.0, 1.0)\n'
            'print(compiled_kernels())')
    out = _python(code, NUMBA_CACHE_DIR=str(tmp_path))     # an empty cache: diode compiles
    assert out.strip() == "{'hemo_ros.blocks.kernels.diode': 1}"


@pytest.mark.slow
def test_after_the_warm_up_no_first_run_compiles(tmp_path):
    _python('from hemo_ros.warmup import warm_up_models; warm_up_models()')
    report = tmp_path / 'compiled.json'
    done = subprocess.run([sys.executable, __file__, str(tmp_path), str(report)],
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    compiled = json.loads(report.read_text())
    assert compiled == {}, f'compiled on a first run after the warm-up: {compiled}'


if __name__ == '__main__':
    folder, report = map(Path, sys.argv[1:3])
    Path(report).write_text(json.dumps(compiled_by_each(folder)))
