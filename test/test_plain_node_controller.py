"""A controller written as a plain ROS 2 node (examples/plain_controller.py, which imports nothing of
drill_twin) takes the place of the twin's controller (``--external controller``): against the twin's
other three node processes it runs in lockstep, recorded, equal bit for bit to the same law run as a
plugin in the monolithic loop (the plugin of test_plugins.py) on a 6 s step and on a whole 150 s cell of
the study map; in realtime it holds the rate and the bit within 2 % of lockstep.
"""
from __future__ import annotations

import ast

import numpy as np
import pytest

from conftest import BIN, ROOT, started
from test_plugins import CONFIG, SECONDS, cell_scenario, installed, scenario, site  # noqa: F401 (fixtures)
import drill_twin
from drill_twin.core.config import load_scenario, resolve, twin_config, with_timing
from drill_twin.core.twin import run_monolithic
from drill_twin.processes.launcher import run_scenario

pytestmark = pytest.mark.usefixtures('installed')   # the plugin the results are compared with
EXAMPLE = ROOT / 'examples' / 'plain_controller.py'
# the runs: the plugin's scenario (test_plugins), its parameter file, and the same law as the example's parameters
CASES = {'step': (lambda tmp: scenario(tmp, 'demo_pi'), CONFIG, SECONDS,
                  ['-p', 'setpoint_times:=[0.0, 2.0]', '-p', 'setpoint_values:=[2.0, 6.0]']),
         'cell': (lambda tmp: cell_scenario(tmp, 150.0), None, 150.0, ['-p', 'setpoint_values:=[4.0]'])}
GAINS = ['-p', 'kp:=250.0', '-p', 'ki:=80.0']


def test_the_example_imports_nothing_of_drill_twin():
    tree = ast.parse(EXAMPLE.read_text())
    names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    names += [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert 'rclpy' in names and not [n for n in names if n and n.split('.')[0] == 'drill_twin']


def reference(tmp_path, case: str):
    """The same law as the plugin, in the monolithic loop."""
    make, params, seconds, _ = CASES[case]
    return run_monolithic(twin_config(with_timing(resolve(params, load_scenario(make(tmp_path))), duration_s=seconds)))


def external_run(tmp_path, case: str, clock_mode: str, bag=None, extra=()):
    """The twin without its controller, and the example in its place; (result, the example's output)."""
    make, params, seconds, law = CASES[case]
    path = make(tmp_path)
    path.write_text(path.read_text().replace('  devices: {controller: demo_pi}\n', '')
                    .replace('clock_mode: lockstep', f'clock_mode: {clock_mode}'))
    s = load_scenario(path)
    with started([str(BIN / 'python'), str(EXAMPLE), '--ros-args', '-r', '__ns:=/drill', '-p', f'clock_mode:={clock_mode}',
                  '-p', f'duration_s:={seconds}', *GAINS, *law, *extra], cwd=tmp_path) as node:
        result = run_scenario(s, resolve(params, s), tmp_path / 'run', bag_dir=bag, external=('controller',))
        out, _ = node.communicate(timeout=60)
    assert node.returncode == 0, out
    assert result.exit_code == 0, result.messages
    return result, out


@pytest.mark.parametrize('case', ['step', 'cell'])
def test_the_plain_node_in_lockstep_equals_the_same_law_as_a_plugin(tmp_path, ros_domain, case):
    ref = reference(tmp_path, case)
    bag = tmp_path / 'bag'
    result, _ = external_run(tmp_path, case, 'lockstep', bag, ('-p', 'observers:=1'))   # the recorder too
    # joint_states: position [phi2, phi1], velocity [Omega2, Omega1], effort [T2, T_lob]
    mono = np.column_stack([ref.phi2, ref.phi1, ref.omega2, ref.omega1, ref.t2_applied, ref.t_lob])
    assert len(result.samples) == len(ref.t)
    np.testing.assert_array_equal(result.samples[:, 1:], mono)
    recorded = drill_twin.load(bag, arrays=True)
    command = next(v for k, v in recorded.items() if k.startswith('t2_command'))
    np.testing.assert_array_equal(command, ref.t2_command)   # the example's own output, as recorded


def test_the_plain_node_in_realtime_holds_the_rate_and_the_bit_near_lockstep(tmp_path, ros_domain):
    ref = reference(tmp_path, 'step')
    result, _ = external_run(tmp_path, 'step', 'realtime')
    rate = result.loop_sim_s / result.loop_wall_s * 100.0
    assert abs(rate - 100.0) <= 2.0, f'realtime rate {rate:.2f} Hz'
    # the bit over the last second (steps 500..600 of the run) within 2 % of the same law in lockstep
    late = result.samples[:, 0] >= 500
    assert late.sum() >= 90
    assert abs(result.samples[late, 4].mean() / ref.omega1[500:].mean() - 1.0) < 0.02
