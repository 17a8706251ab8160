"""An executable given an argument of its own that it does not know (``plant --version``) refuses it
in one line with exit 2 and starts nothing; ROS arguments go after --ros-args."""
from __future__ import annotations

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
