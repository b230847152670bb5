"""The rooms of hemo_ros: the solver's floors import only downwards, and the docs and test/ show
the tree as it is.

The solver is six rooms, lowest first (``ROOMS``); a module may import its own room and the
rooms below it, never one above, and no room of the solver imports the layers that use it
(bedside, io, ros, cli, studies, cohort, importers, plotting) or rclpy.
"""
from __future__ import annotations

from pathlib import Path
import re

import pytest
from test_architecture import EDGES, MODULES

REPO = Path(__file__).resolve().parents[2]
ROOMS = ('numerics', 'laws', 'blocks', 'oned', 'axisym', 'patient')
ABOVE_THE_SOLVER = ('bedside', 'io', 'ros', 'cli', 'cli_bedside', 'cli_checks', 'cli_scenario',
                    'studies', 'cohort', 'importers', 'plotting', 'docs', 'warmup')
#: test/ folders that are not rooms of hemo_ros: whole-package rules, validation against
#: published data, the command line (hemo_ros/cli*.py), the data files
TEST_FOLDERS_NOT_ROOMS = {'package', 'validation', 'cli', 'data'}


def _room(module: str) -> str:
    parts = module.split('.')
    return parts[1] if len(parts) > 1 else ''


def test_every_module_lives_in_a_room_or_at_the_top():
    rooms = {p.name for p in (REPO / 'hemo_ros').iterdir() if (p / '__init__.py').exists()}
    assert set(ROOMS) <= rooms
    assert not (REPO / 'hemo_ros' / 'solver').exists()


@pytest.mark.parametrize('room', ROOMS)
def test_a_room_imports_only_its_own_and_lower_rooms(room):
    rank = ROOMS.index(room)
    bad = [f'{name}:{line} imports {target}'
           for name, edges in EDGES.items() if _room(name) == room
           for target, _, line in edges
           if target.startswith('hemo_ros.') and (
               _room(target) in ROOMS[rank + 1:] or _room(target) in ABOVE_THE_SOLVER)
           or target.partition('.')[0] == 'rclpy']
    assert bad == []


def test_examples_and_documentation_tools_are_not_in_the_runtime_package():
    assert not any(name.endswith(('map_controller', 'foxglove_view')) for name in MODULES)
    assert (REPO / 'examples' / 'map_controller.py').exists()


ARCHITECTURE = (REPO / 'docs' / 'architecture.md').read_text()


def test_the_architecture_doc_names_every_module_and_only_real_paths():
    listed = set(re.findall(r'`(hemo_ros/[\w/]+(?:\.py)?)', ARCHITECTURE))
    missing = [str(p.relative_to(REPO)) for p in sorted((REPO / 'hemo_ros').rglob('*.py'))
               if p.name != '__init__.py' and not _mentioned(p, listed)]
    assert missing == []
    stale = sorted(p for p in listed if not (REPO / p).exists())
    assert stale == []


def _mentioned(path: Path, listed: set[str]) -> bool:
    """``path`` is named whole, or a table row of its folder names its file in backticks
    (the row of ``hemo_ros/ros/`` names ``node.py``)."""
    rel = path.relative_to(REPO).as_posix()
    if rel in listed:
        return True
    folder = path.parent.relative_to(REPO).as_posix() + '/'
    rows = [line for line in ARCHITECTURE.splitlines() if line.startswith(f'| `{folder}')]
    return any(f'`{path.name}`' in row for row in rows)


def test_test_folders_mirror_the_package():
    rooms = {p.name for p in (REPO / 'hemo_ros').iterdir() if p.is_dir()}
    folders = {p.name for p in (REPO / 'test').iterdir()
               if p.is_dir() and not p.name.startswith(('.', '__'))}
    assert folders - rooms - TEST_FOLDERS_NOT_ROOMS == set()
    assert sorted(p.name for p in (REPO / 'test').glob('test_*.py')) == []
