"""Repository hygiene: ruff lint (stands in for ament_flake8/ament_pep257) and package metadata.

ros2/examples runs its linters as ordinary tests; here ruff, pinned in requirements.txt and
configured in ruff.toml, checks pycodestyle (E, W), pyflakes (F), import order (I) and numpydoc
docstrings (D). package.xml must be well-formed format-3 XML and agree with setup.py.
"""

import ast
import importlib
from pathlib import Path
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[2]
LINT_PATHS = ['hemo_ros', 'test', 'bench', 'setup.py']


def _pinned_version(name):
    """Return the ``==`` pin of ``name`` in requirements.txt."""
    pattern = re.compile(rf'^{re.escape(name)}(\[[^\]]*\])?==(\S+)', re.IGNORECASE)
    for line in (ROOT / 'requirements.txt').read_text().splitlines():
        match = pattern.match(line.strip())
        if match:
            return match.group(2)
    raise AssertionError(f'{name} is not pinned with == in requirements.txt')


def _setup_keyword(name):
    """Return keyword ``name`` of setup.py's setup() call, read without running setup.py.

    The value must be a literal or a module-level name bound to a literal
    (``name=package_name``).
    """
    tree = ast.parse((ROOT / 'setup.py').read_text())
    constants = {
        target.id: node.value
        for node in tree.body if isinstance(node, ast.Assign)
        for target in node.targets if isinstance(target, ast.Name)
    }
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup':
            for kw in node.keywords:
                if kw.arg == name:
                    value = kw.value
                    if isinstance(value, ast.Name):
                        value = constants[value.id]
                    return ast.literal_eval(value)
    raise AssertionError(f'setup.py has no {name}= in its setup() call')


def _package_xml():
    """Parse package.xml; a malformed file fails here with the line and column."""
    return ET.parse(ROOT / 'package.xml').getroot()


def _ruff(*args):
    return subprocess.run(
        [sys.executable, '-m', 'ruff', *args],
        cwd=ROOT, capture_output=True, text=True, check=False,
    )


def test_ruff_is_the_pinned_version():
    # Lint results change between ruff releases, so the checker itself is pinned.
    proc = _ruff('--version')
    assert proc.returncode == 0, f'ruff is not installed; run `make venv`.\n{proc.stderr}'
    assert proc.stdout.split()[-1] == _pinned_version('ruff')


def test_ruff_check():
    paths = [p for p in LINT_PATHS if (ROOT / p).exists()]
    config = str(ROOT / 'ruff.toml')
    proc = _ruff('check', '--no-cache', '--output-format', 'concise', '--config', config, *paths)
    if proc.returncode != 0:
        report = f'{proc.stdout}{proc.stderr}'
        pytest.fail(f'ruff found problems (rules in ruff.toml):\n{report}', pytrace=False)


def test_package_xml_is_format_3_ament_python():
    root = _package_xml()
    assert root.tag == 'package'
    assert root.get('format') == '3'
    assert root.findtext('name') == 'hemo_ros' == _setup_keyword('name')
    assert root.findtext('license') == 'Apache-2.0' == _setup_keyword('license')
    assert root.findtext('export/build_type') == 'ament_python'


def test_versions_agree():
    version = _package_xml().findtext('version')
    assert re.fullmatch(r'\d+\.\d+\.\d+', version), f'package.xml version {version!r}'
    assert _setup_keyword('version') == version
    init = (ROOT / 'hemo_ros' / '__init__.py').read_text()
    assert f"__version__ = '{version}'" in init


def _ros_exec_depends():
    """ROS package names among package.xml's exec_depends (rosdep keys python3-* excluded)."""
    depends = _package_xml().findall('exec_depend')
    return sorted(e.text for e in depends if not e.text.startswith('python3-'))


@pytest.mark.parametrize('package', _ros_exec_depends())
def test_ros_exec_depends_are_installed(package):
    # requirements.txt must provide every ROS runtime dependency that package.xml declares:
    # rclpy itself, the message packages as their generated `.msg` modules.
    module = package if package == 'rclpy' else f'{package}.msg'
    importlib.import_module(module)
