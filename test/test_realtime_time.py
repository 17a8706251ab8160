"""Realtime time as ROS users expect: stamps on the ROS-time grid, the run's step 0 latched on run_start,
and a node restarted mid-run that keeps the run's time (its setpoint schedule and its end)."""
from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import yaml

from conftest import BIN, ROOT
from drill_twin.core.config import load_scenario, resolve, ros_parameter_file, with_timing

SCENARIO = ROOT / 'scenarios' / 'paper_pi_compensation.yaml'


def _params(tmp_path: Path, duration_s: float) -> Path:
    """Realtime at 100 Hz for ``duration_s``; the setpoint steps 5 -> 10 rad/s at t = 4 s."""
    records = with_timing(resolve(None, load_scenario(SCENARIO)), clock_mode='realtime', duration_s=duration_s)
    params = ros_parameter_file(records)
    params['/drill/controller']['ros__parameters'].update(
        setpoint_times=[0.0, 4.0], setpoint_values=[5.0, 10.0], setpoint_interpolation='step')
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump(params))
    return path


def _start(name: str, params: Path) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / name), '--ros-args', '--params-file', str(params)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_a_controller_restarted_mid_run_keeps_the_runs_schedule_and_ends_with_it(tmp_path, ros_domain):
    import rclpy
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import JointState

    from drill_twin.nodes import qos
    params = _params(tmp_path, 20.0)   # room for a slow restart beside busy cores
    procs = {n: _start(n, params) for n in ('plant', 'top_drive', 'friction_compensator', 'controller')}
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('probe', context=context)
        commands: list[tuple[int, float]] = []   # (stamp ns, omega_ref)
        plant: list[int] = []
        node.create_subscription(JointState, '/drill/torque_command', lambda m: commands.append(
            (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m.velocity[0])), qos.REALTIME)
        node.create_subscription(JointState, '/drill/joint_states', lambda m: plant.append(
            m.header.stamp.sec * 10**9 + m.header.stamp.nanosec), qos.REALTIME)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)

        def spin_until(condition, limit_s: float) -> None:
            end = time.monotonic() + limit_s
            while not condition() and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
        spin_until(lambda: len(plant) >= 500, 60.0)   # 5 s into the run: past the setpoint step
        assert len(plant) >= 500, {n: p.poll() for n, p in procs.items()}
        # a late subscriber of run_start (5 s into the run, while the plant runs) is handed the run's step 0
        starts: list[int] = []
        node.create_subscription(Time, '/drill/run_start',
                                 lambda m: starts.append(m.sec * 10**9 + m.nanosec), qos.LATCHED)
        spin_until(lambda: starts, 10.0)
        assert len(starts) == 1 and starts[0] % 10_000_000 == 0 and abs(starts[0] * 1e-9 - time.time()) < 60.0, (
            starts, {n: p.poll() for n, p in procs.items()})
        assert min(plant) >= starts[0]
        procs['controller'].kill()
        procs['controller'].wait()
        restarted_at = len(commands)
        procs['controller'] = _start('controller', params)
        spin_until(lambda: len(commands) > restarted_at + 200, 30.0)   # 2 s of the new controller's commands
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    outs = {}
    for name, p in procs.items():   # every node ends by itself at the run's end (20 s after run_start)
        try:
            outs[name], _ = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            p.send_signal(signal.SIGINT)
            outs[name], _ = p.communicate(timeout=10)
            raise AssertionError(f'{name} did not end with the run:\n{outs[name][-1500:]}') from None
        assert p.returncode == 0, (name, outs[name][-1500:])
    assert 'finished 2000 steps' in outs['controller'], outs['controller'][-1500:]
    # the restarted controller's commands follow the run's schedule: 10 rad/s (from t = 4 s), never again 5
    # (0: its initial output, repeated until it has heard every input)
    after = [w for _stamp, w in commands[restarted_at:]]
    assert 5.0 not in after and after.count(10.0) >= 150 and set(after) <= {0.0, 10.0}, sorted(set(after))
