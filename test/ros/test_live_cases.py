"""Live variants of shipped cases (config/cases/*_live.yaml, hemo_ros.importers.shipped.LIVE)."""
from pathlib import Path
import shutil

from hemo_ros.case import load_case
from hemo_ros.importers.shipped import LIVE, write_live

CASES = Path(__file__).resolve().parents[2] / 'config' / 'cases'


def test_live_cases_are_the_generators_output(tmp_path):
    """Each *_live.yaml is what write_live makes of its source case today (not edited by hand)."""
    shutil.copytree(CASES / 'data', tmp_path / 'data')
    for name in LIVE:
        shutil.copy(CASES / f'{name}.yaml', tmp_path)
    write_live(tmp_path)
    for name in LIVE:
        assert (tmp_path / f'{name}_live.yaml').read_text() == \
            (CASES / f'{name}_live.yaml').read_text(), 'rerun python -m hemo_ros.importers.shipped'


def test_live_case_differs_only_in_solver_settings():
    for name, (settings, _) in LIVE.items():
        own, live = load_case(CASES / f'{name}.yaml'), load_case(CASES / f'{name}_live.yaml')
        assert live.vessels == own.vessels and live.outlets == own.outlets
        assert live.probes == own.probes and live.blood == own.blood
        assert [i.values for i in live.inlets] == [i.values for i in own.inlets]
        for key, value in settings.items():
            assert getattr(live.solver, key) == value
        assert live.description.endswith(own.description)
