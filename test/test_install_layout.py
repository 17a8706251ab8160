"""`colcon build` of a workspace holding the package installs the layout ros2 run/launch expect."""
from __future__ import annotations

import ast
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import BIN, ROOT

EXECUTABLES = ('plant', 'top_drive', 'friction_compensator', 'controller')
IGNORE = shutil.ignore_patterns('.venv', '.git', 'build', 'install', 'log', '__pycache__', '*.egg-info',
                                '.pytest_cache', 'results')


@pytest.fixture(scope='module')
def installed(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp('ws')
    shutil.copytree(ROOT, ws / 'src' / 'drill_twin', ignore=IGNORE)
    colcon = BIN / 'colcon'
    if not colcon.exists():
        pytest.fail('colcon is not installed in this environment (requirements-dev.txt)')
    r = subprocess.run([str(colcon), 'build', '--event-handlers', 'console_cohesion-'], cwd=ws,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return ws / 'install' / 'drill_twin'


def test_executables_are_under_lib_package(installed):
    for exe in EXECUTABLES:
        path = installed / 'lib' / 'drill_twin' / exe
        assert path.is_file() and os.access(path, os.X_OK), path


def test_share_holds_index_marker_package_xml_config_launch(installed):
    share = installed / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'drill_twin').is_file()
    assert (share / 'drill_twin' / 'package.xml').read_text() == (ROOT / 'package.xml').read_text()
    assert (share / 'drill_twin' / 'config' / 'twin.yaml').is_file()
    assert (share / 'drill_twin' / 'launch' / 'twin.launch.py').is_file()
    assert (share / 'drill_twin' / 'scenarios' / 'paper_pi_compensation.yaml').is_file()


def test_installed_executable_runs_and_finds_its_share(installed, ros_domain):
    site = next((installed / 'lib').glob('python3*/site-packages'))
    env = dict(os.environ, AMENT_PREFIX_PATH=str(installed), PYTHONPATH=str(site))
    r = subprocess.run([str(installed / 'lib' / 'drill_twin' / 'plant'), '--ros-args', '-p', 'j1:=-1.0'],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 2 and 'j1=-1.0' in r.stderr
    code = ('from ament_index_python.packages import get_package_share_directory as g; '
            "import drill_twin, sys; print(g('drill_twin')); print(drill_twin.__file__)")
    r = subprocess.run([str(BIN / 'python'), '-c', code], capture_output=True, text=True, env=env, timeout=60,
                       cwd=installed)
    share, module = r.stdout.split()
    assert Path(share) == installed / 'share' / 'drill_twin'
    assert Path(module).is_relative_to(site)


def test_launch_file_starts_the_same_executables():
    tree = ast.parse((ROOT / 'launch' / 'twin.launch.py').read_text())
    nodes = next(n for n in ast.walk(tree) if isinstance(n, ast.Assign) and getattr(n.targets[0], 'id', '') == 'NODES')
    assert tuple(ast.literal_eval(nodes.value)) == EXECUTABLES
    setup = (ROOT / 'setup.py').read_text()
    for exe in EXECUTABLES:
        assert f"'{exe} = drill_twin.nodes.{exe}:main'" in setup
