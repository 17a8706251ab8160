"""An executable given an argument of its own that it does not know (``plant --version``) refuses it
in one line with exit 2 and starts nothing; ROS arguments go after --ros-args. A misspelt parameter
name (in a params file, a scenario's parameter file, or redrive --set) is refused, naming the nearest."""
from __future__ import annotations

import re
import subprocess

import pytest

from conftest import BIN
from drill_twin.core.wiring import TWIN


@pytest.mark.parametrize('exe,arg', [('plant', '--version'), ('controller', 'kp:=3'), ('twin', '--bogus'),
                                     ('recorder', '--bogus'), ('top_drive', '-p')])
def test_an_unknown_argument_is_refused_before_anything_starts(ros_domain, tmp_path, exe, arg):
    out = subprocess.run([str(BIN / exe), arg], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and repr(arg) in lines[0] and '--ros-args' in lines[0], out.stderr
    assert 'Traceback' not in out.stderr and out.stdout == ''
    assert list(tmp_path.iterdir()) == []   # no bag, no log


def test_help_still_wins(ros_domain):
    out = subprocess.run([str(BIN / TWIN.names[0]), '--help', '--bogus'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout


KPP = '/**/controller:\n  ros__parameters:\n    kpp: 40.0\n'


def test_a_misspelt_parameter_in_a_params_file_stops_the_node_naming_the_nearest(ros_domain, tmp_path):
    params = tmp_path / 'p.yaml'
    params.write_text(KPP)
    out = subprocess.run([str(BIN / 'controller'), '--ros-args', '--params-file', str(params)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "unknown parameter 'kpp' (did you mean 'kp'?)" in out.stderr and 'Traceback' not in out.stderr


def test_a_misspelt_parameter_or_node_in_a_scenario_params_file_is_refused(tmp_path):
    from drill_twin.core.config import ConfigError, node_parameters
    params = tmp_path / 'p.yaml'
    for text, words in ((KPP, "'kpp' (did you mean 'kp'?)"),
                        ('/**:\n  ros__parameters:\n    rate_hzz: 50.0\n', "'rate_hzz' (did you mean 'rate_hz'?)"),
                        ('/**/controler:\n  ros__parameters:\n    kp: 4.0\n', "did you mean 'controller'?")):
        params.write_text(text)
        with pytest.raises(ConfigError, match=re.escape(words)):
            node_parameters(params, 'controller')
    # another node's parameter under /** is for that node: fine
    params.write_text('/**:\n  ros__parameters:\n    omega1_0: 1.0\n')
    assert node_parameters(params, 'controller') == {}
    assert node_parameters(params, 'plant') == {'omega1_0': 1.0}


@pytest.mark.parametrize('item,words', [('controller.kpp=40', "did you mean 'kp'?"),
                                        ('controller.rate_hz=50.0', 'timing parameter')])
def test_redrive_set_with_an_unknown_name_is_refused_before_anything_runs(tmp_path, item, words):
    out = subprocess.run([str(BIN / 'drill-twin'), 'redrive', str(tmp_path / 'nobag'), '--set', item],
                         capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert out.returncode == 2 and words in out.stderr, (out.returncode, out.stderr)
    assert list(tmp_path.iterdir()) == []
