"""The colcon route: build the package in a fresh workspace and run the installed hemo_node.

colcon-core, colcon-ros and ros-jazzy-ament-package install from PyPI (pinned in
requirements.txt). The workspace holds a copy of the package; the installed node is started
from ``install/hemo_ros/lib/hemo_ros/hemo_node`` with the environment ``install/setup.sh``
sets (PYTHONPATH and AMENT_PREFIX_PATH of the install space), so its Python code and its
shipped cases come from install/, not from this source tree. About 1-2 minutes, most of it
the installed copy compiling its numba kernels.
"""
import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip('colcon_core')
pytest.importorskip('colcon_ros')

from hemo_ros.io.mcap_recover import read_mcap  # noqa: E402

from ros_helpers import REPO  # noqa: E402

_SKIP = shutil.ignore_patterns('.venv', '.git', 'build', 'install', 'log', 'results',
                               '__pycache__', '*.egg-info', '*.mcap')


def _install_env(install: Path) -> dict:
    """What ``source install/setup.sh`` sets for hemo_ros, on top of this environment."""
    site = install / 'hemo_ros' / 'lib' / f'python{sys.version_info.major}.' \
        f'{sys.version_info.minor}' / 'site-packages'
    env = dict(os.environ, PYTHONPATH=str(site), AMENT_PREFIX_PATH=str(install / 'hemo_ros'),
               PYTHONUNBUFFERED='1')
    env['PATH'] = os.pathsep.join([str(Path(sys.executable).parent), env.get('PATH', '')])
    return env


@pytest.mark.slow
def test_colcon_build_installs_a_hemo_node_that_runs(ros_domain_id, tmp_path):
    ws = tmp_path / 'ws'
    shutil.copytree(REPO, ws / 'src' / 'hemo_ros', ignore=_SKIP)
    colcon = Path(sys.executable).parent / 'colcon'
    build = subprocess.run([str(colcon), 'build', '--event-handlers', 'console_direct-'],
                           cwd=ws, capture_output=True, text=True, timeout=300,
                           env=dict(os.environ, PATH=os.pathsep.join(
                               [str(colcon.parent), os.environ.get('PATH', '')])))
    assert build.returncode == 0, build.stdout + build.stderr
    install = ws / 'install'
    exe = install / 'hemo_ros' / 'lib' / 'hemo_ros' / 'hemo_node'
    assert exe.is_file() and os.access(exe, os.X_OK)
    share = install / 'hemo_ros' / 'share' / 'hemo_ros'
    assert (share / 'config' / 'cases' / 'data' / 'ibif_inlet.dat').is_file()
    env = _install_env(install)
    where = subprocess.run([sys.executable, '-c', 'import hemo_ros; print(hemo_ros.__file__)'],
                           env=env, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert where.stdout.strip().startswith(str(install)), where.stdout + where.stderr
    log = tmp_path / 'installed.mcap'
    out = tmp_path / 'node.log'
    with open(out, 'w') as f:
        node = subprocess.Popen(
            [str(exe), '--ros-args', '-p', 'case:=aortic_bifurcation.yaml', '-p',
             'realtime:=false', '-p', 'max_sim_time:=0.5', '-p', f'mcap_path:={log}'],
            env=env, cwd=tmp_path, stdout=f, stderr=subprocess.STDOUT)
        try:
            # the installed copy compiles its own numba kernels first (its cache is keyed by
            # the source path: 30-60 s here); the log's chunks reach the file every second
            end = time.monotonic() + 240
            while time.monotonic() < end and node.poll() is None and not (
                    log.is_file() and len(read_mcap(log).messages) > 100):
                time.sleep(1.0)
            node.send_signal(signal.SIGINT)
            assert node.wait(30) == 0, out.read_text()
        finally:
            if node.poll() is None:
                node.kill()
                node.wait()
    text = out.read_text()
    assert 'case aortic_bifurcation.yaml' in text and '[ERROR]' not in text, text
    found = read_mcap(log)
    assert found.complete and len(found.messages) > 100
    network = next(m for m in found.messages if found.channels[m.channel_id].topic == '/network')
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String
    case = json.loads(deserialize_message(network.data, String).data)['case']
    assert case == str(share / 'config' / 'cases' / 'aortic_bifurcation.yaml')
