"""The twin as separate processes: lockstep equals the monolithic loop, realtime keeps its rate,
stops are clean, a dead peer ends the run, bad input starts nothing."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import BIN, ROOT
from drill_twin.core.config import load_scenario, resolve, twin_config, with_timing
from drill_twin.core.twin import run_monolithic
from drill_twin.processes.launcher import run_scenario

CONFIG = ROOT / 'config' / 'twin.yaml'
DRILL_TWIN = [str(BIN / 'drill-twin')]


def scenario_file(tmp_path: Path, body: str, name: str = 'scenario') -> Path:
    p = tmp_path / f'{name}.yaml'
    p.write_text(f'scenario:\n  name: {name}\n' + body)
    return p


def launch(tmp_path: Path, body: str, name: str = 'run'):
    s = load_scenario(scenario_file(tmp_path, body, name))
    records = resolve(CONFIG, s)
    return s, records, run_scenario(s, records, tmp_path / name)


@pytest.mark.parametrize('rate_hz, seconds', [(100.0, 12.0), (1000.0, 2.0)])
def test_lockstep_four_processes_reproduce_the_monolithic_loop(tmp_path, ros_domain, rate_hz, seconds):
    body = (f'  duration_s: {seconds}\n  clock_mode: lockstep\n  rate_hz: {rate_hz}\n'
            '  setpoint: {times: [0.0, 2.0], values: [0.0, 2.0], interpolation: linear}\n')
    s, records, first = launch(tmp_path, body, 'first')
    assert first.exit_code == 0, first.messages
    steps = int(round(seconds * rate_hz))
    assert len(first.samples) == steps + 1
    np.testing.assert_array_equal(first.samples[:, 0], np.arange(steps + 1))
    ref = run_monolithic(twin_config(with_timing(records, duration_s=seconds)))
    # joint_states: position [phi2, phi1], velocity [Omega2, Omega1], effort [T2, T_lob]
    mono = np.column_stack([ref.phi2, ref.phi1, ref.omega2, ref.omega1, ref.t2_applied, ref.t_lob])
    # bit for bit: the nodes run the kernels as plain Python (drill_twin.nodes.entry), the loop compiled
    np.testing.assert_array_equal(first.samples[:, 4], ref.omega1)
    np.testing.assert_array_equal(first.samples[:, 1:], mono)
    if rate_hz == 100.0:
        assert ref.omega1[ref.t > 4.0].min() < 0.1     # the run went through the stiff region
        _, _, second = launch(tmp_path, body, 'second')
        assert second.exit_code == 0, second.messages
        assert second.samples.tobytes() == first.samples.tobytes()   # bit-identical repeat


def test_realtime_run_keeps_its_rate(tmp_path, ros_domain):
    s = load_scenario(scenario_file(tmp_path, '  duration_s: 5.0\n  clock_mode: realtime\n  rate_hz: 100.0\n', 'rt'))
    bag = tmp_path / 'bag'
    result = run_scenario(s, resolve(CONFIG, s), tmp_path / 'rt', bag_dir=bag)
    assert result.exit_code == 0, result.messages
    assert result.loop_wall_s >= 3.0
    rate = result.loop_sim_s / result.loop_wall_s * 100.0
    assert abs(rate - 100.0) <= 2.0, f'realtime rate {rate:.2f} Hz'
    # the recorder of a realtime run is ended by SIGINT: its bag is finished and complete
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    steps: dict[str, set[int]] = {}
    with Reader(bag) as reader:
        for conn, _t, raw in reader.messages([c for c in reader.connections if c.msgtype.endswith('JointState')]):
            stamp = store.deserialize_cdr(raw, conn.msgtype).header.stamp
            steps.setdefault(conn.topic, set()).add((stamp.sec * 10**9 + stamp.nanosec) // 10_000_000)
        assert sum(1 for _ in reader.messages()) == reader.message_count
    # stamps are ROS time on the 10 ms grid: this run's, not 1970's
    origin = min(steps['/drill/joint_states'])
    assert abs(origin / 100.0 - time.time()) < 120.0
    # every step of the run (plant: origin..origin+500; the others: origin+1.., computed from the plant's) is in
    # the bag or named missing (realtime keeps 1 s of history for a lagging subscriber; a node may start late)
    import yaml
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    missing = yaml.safe_load(meta['custom_data']['drill_twin.missing_steps']) or {}
    for topic in ('joint_states', 'measurements', 'torque_command', 'friction_estimate', 'top_drive/state'):
        name = f'/drill/{topic}'
        first = origin if topic in ('joint_states', 'measurements') else origin + 1
        in_run = {k for k in steps[name] if first <= k <= origin + 500}
        # step 0 is named 0.2 s ahead, once every node is up: every follower makes step 1 (2-8 missed under load)
        assert min(in_run) == first, (name, min(in_run) - origin)
        assert len(in_run) + missing.get(name, 0) == origin + 501 - first and len(in_run) >= 400, \
            (name, len(in_run), missing)


def _start(cmd: list[str], **kw) -> subprocess.Popen:
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)


def _wait_for_line(proc: subprocess.Popen, needle: str, timeout: float = 60.0) -> list[str]:
    lines: list[str] = []
    end = time.monotonic() + timeout
    os.set_blocking(proc.stdout.fileno(), False)
    while time.monotonic() < end:
        line = proc.stdout.readline()
        if line:
            lines.append(line)
            if needle in line:
                return lines
        elif proc.poll() is not None:
            break
        else:
            time.sleep(0.02)
    raise AssertionError(f'{needle!r} not seen; output so far:\n{"".join(lines)}')


def _wait_until_running(proc: subprocess.Popen, past_s: float = 0.0) -> None:
    """Until the launcher reports simulated time past ``past_s`` (the loop is running)."""
    while True:
        lines = _wait_for_line(proc, '%),')
        if any(float(ln.split('t =')[1].split('/')[0]) > past_s for ln in lines if 't =' in ln):
            return


def _launch_running(path: Path, logs: Path, past_s: float = 0.0) -> subprocess.Popen:
    """`drill-twin run` of a scenario file, returned once its loop is past ``past_s`` simulated."""
    proc = _start(DRILL_TWIN + ['run', str(path), '--log-dir', str(logs), '--no-record'])
    try:
        _wait_until_running(proc, past_s)
    except BaseException:
        proc.kill()
        raise
    return proc


def _rest(proc: subprocess.Popen, timeout: float) -> str:
    os.set_blocking(proc.stdout.fileno(), True)
    out, _ = proc.communicate(timeout=timeout)
    return out


def _node_pids(marker: str) -> list[int]:
    pids = []
    for d in Path('/proc').iterdir():
        if d.name.isdigit():
            try:
                if marker in (d / 'cmdline').read_bytes().decode(errors='replace'):
                    pids.append(int(d.name))
            except OSError:
                pass
    return pids


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_launcher_stops_cleanly_on_a_signal(tmp_path, ros_domain, sig):
    path = scenario_file(tmp_path, '  duration_s: 3600.0\n  clock_mode: lockstep\n', 'long')
    logs = tmp_path / 'logs'
    proc = _launch_running(path, logs)
    t0 = time.monotonic()
    proc.send_signal(sig)
    out = _rest(proc, timeout=10.0)   # no wall-clock bound: load alone took it to 2.39 s
    assert proc.returncode == 130, (time.monotonic() - t0, out[-2000:])
    assert 'Traceback' not in out
    for log in (logs / 'long').glob('*.log'):
        assert 'Traceback' not in log.read_text(), log
    assert _node_pids(str(logs / 'long')) == []


def test_four_nodes_started_by_hand_make_a_live_twin_and_stop_on_sigint(ros_domain):
    """`ros2 run drill_twin <node>` x4 with no arguments: realtime at 100 Hz until stopped."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from drill_twin.nodes import qos
    procs = {n: _start([str(BIN / n)]) for n in ('plant', 'top_drive', 'friction_compensator', 'controller')}
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('probe', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        got: list = []
        node.create_subscription(JointState, '/drill/joint_states', got.append, qos.REALTIME)
        end = time.monotonic() + 60.0
        while (len(got) < 300 or got[-1].velocity[1] <= 0.0) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
        assert len(got) >= 300, f'{len(got)} joint_states from four nodes started by hand'
        stamps_ns = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in got[-100:]]
        assert all(s % 10_000_000 == 0 for s in stamps_ns)   # ROS time on the 10 ms grid of 100 Hz
        assert abs(stamps_ns[-1] * 1e-9 - time.time()) < 1.0, stamps_ns[-1]   # now, not 1970
        steps = np.diff(stamps_ns) // 10_000_000   # a loaded probe may miss one (keep-last 100)
        assert np.all(steps >= 1) and np.mean(steps == 1) >= 0.9, steps
        assert got[-1].velocity[1] > 0.0                               # the controller spins the bit up
        executor.shutdown()
        node.destroy_node()
        for name, proc in procs.items():
            t0 = time.monotonic()
            proc.send_signal(signal.SIGINT)
            out = _rest(proc, timeout=10.0)   # prompt, unless load delays it (a bound here would be flaky)
            assert proc.returncode == 0, (name, time.monotonic() - t0, out)
            assert 'Traceback' not in out, (name, out)
    finally:
        rclpy.try_shutdown(context=context)
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def test_killed_peer_times_out_and_fails_the_run(tmp_path, ros_domain):
    path = scenario_file(tmp_path, '  duration_s: 3600.0\n  clock_mode: lockstep\n  step_timeout_s: 1.0\n', 'kill')
    logs = tmp_path / 'logs'
    # past step 3 at the monitor, every node is past step 1, whose wait is startup_timeout_s (10 s), not 1 s:
    # killed at step 1 (CI), the top drive still waited under the start-up limit when the run was stopped
    proc = _launch_running(path, logs, past_s=0.03)
    victims = [p for p in _node_pids(str(logs / 'kill'))
               if any(a.endswith('/controller') for a in Path(f'/proc/{p}/cmdline').read_text().split('\0')[:2])]
    assert len(victims) == 1
    os.kill(victims[0], signal.SIGKILL)
    out = _rest(proc, timeout=30.0)
    assert proc.returncode not in (0, None)
    assert 'controller exited with signal SIGKILL' in out
    assert 'timed out' in out and '/drill/torque_command' in out
    assert 'Traceback' not in out
    assert _node_pids(str(logs / 'kill')) == []


def test_bad_scenario_is_refused_before_any_node_starts(tmp_path, ros_domain):
    path = scenario_file(tmp_path, '  duration_s: 10.0\n  controller: {kp: -2.0}\n', 'bad')
    logs = tmp_path / 'logs'
    r = subprocess.run(DRILL_TWIN + ['run', str(path), '--log-dir', str(logs)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2
    assert str(path) in r.stderr and 'kp=-2.0' in r.stderr
    assert 'Traceback' not in r.stderr
    assert not logs.exists()


@pytest.mark.parametrize('args, words', [
    (['-p', 'j1:=-1.0'], ['j1', '(0.0, +inf]']),
    (['-p', 'rate_hz:=0.0'], ['rate_hz', '1.0', '10000.0']),
    (['-p', 'clock_mode:=fast'], ['clock_mode', "'lockstep'"]),
])
def test_node_refuses_a_bad_start_up_parameter(ros_domain, args, words):
    r = subprocess.run([str(BIN / 'plant'), '--ros-args', *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    for w in words:
        assert w in r.stderr
    assert 'Traceback' not in r.stderr


def test_node_refuses_nan_from_a_parameter_file(tmp_path, ros_domain):
    p = tmp_path / 'nan.yaml'
    p.write_text('/**/plant:\n  ros__parameters:\n    k: .nan\n')
    r = subprocess.run([str(BIN / 'plant'), '--ros-args', '--params-file', str(p)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and 'k=nan' in r.stderr


def test_composed_twin_reproduces_the_monolithic_loop_and_is_recorded(tmp_path, ros_domain):
    s = load_scenario(scenario_file(tmp_path, '  duration_s: 10.0\n  clock_mode: lockstep\n'
                                    '  setpoint: {times: [0.0], values: [3.0]}\n', 'composed'))
    records = resolve(CONFIG, s)
    bag = tmp_path / 'bag'
    result = run_scenario(s, records, tmp_path / 'composed', bag_dir=bag, one_process=True)
    assert result.exit_code == 0, result.messages
    ref = run_monolithic(twin_config(with_timing(records, duration_s=10.0)))
    mono = np.column_stack([ref.phi2, ref.phi1, ref.omega2, ref.omega1, ref.t2_applied, ref.t_lob])
    assert np.abs(result.samples[:, 1:] - mono).max() <= 1e-9
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert all(counts[t] == 1001 for t in ('/drill/joint_states', '/drill/friction_estimate', '/drill/torque_command',
                                           '/drill/top_drive/state', '/drill/top_drive/armature', '/drill/clock'))


def test_two_lockstep_twins_in_two_namespaces_on_one_domain_never_mix(tmp_path, ros_domain):
    """Each twin's clock lives in its namespace, so each recording holds only its own run: every
    topic once per step."""
    scen = {}
    for name, setpoint in (('one', 10.0), ('two', 5.0)):
        scen[name] = tmp_path / f'{name}.yaml'
        scen[name].write_text(f'scenario:\n  name: {name}\n  duration_s: 5.0\n  clock_mode: lockstep\n'
                              f'  setpoint: {{times: [0.0], values: [{setpoint}]}}\n')
    runs = {name: subprocess.Popen([str(BIN / 'drill-twin'), 'run', str(scen[name]), '--namespace', name,
                                    '--bag-dir', str(tmp_path / 'bags'), '--log-dir', str(tmp_path / 'logs')],
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            for name in scen}
    for name, proc in runs.items():
        out, _ = proc.communicate(timeout=240)
        assert proc.returncode == 0, out
    from rosbags.highlevel import AnyReader
    for name in runs:
        with AnyReader([tmp_path / 'bags' / name]) as reader:
            counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts[f'/{name}/clock'] == 501 and counts[f'/{name}/joint_states'] == 501, counts
        assert all(t.startswith(f'/{name}/') for t in counts), counts


def test_a_use_sim_time_node_follows_the_lockstep_clock(tmp_path, ros_domain):
    """A node with use_sim_time:=true (rclpy's own TimeSource on /clock) ends at the run's last step."""
    import threading

    import rclpy
    from rclpy.parameter import Parameter

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('sim_time_user', context=context,
                             parameter_overrides=[Parameter('use_sim_time', Parameter.Type.BOOL, True)])
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    seen: list[int] = []
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
            seen.append(node.get_clock().now().nanoseconds)

    t = threading.Thread(target=spin, daemon=True)
    t.start()
    try:
        # 60 s (~3 s of wall): the /clock mirror starts once the plant has discovered this node's reader, which
        # a 5 s run (~0.2 s of wall) once outran in CI
        s = load_scenario(scenario_file(tmp_path, '  duration_s: 60.0\n  clock_mode: lockstep\n', 'simtime'))
        result = run_scenario(s, resolve(CONFIG, s), tmp_path / 'run')
        assert result.exit_code == 0, result.messages
        end = time.monotonic() + 10
        while (not seen or seen[-1] != 60_000_000_000) and time.monotonic() < end:
            time.sleep(0.05)
    finally:
        stop.set()
        t.join(10)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    assert seen and seen[-1] == 60_000_000_000, seen[-5:]
    assert all(b >= a for a, b in zip(seen, seen[1:]))   # simulation time never runs backwards


def test_a_run_on_a_domain_of_its_own_leaves_the_environment_alone(tmp_path, ros_domain):
    """run_scenario(domain_id=N) runs every process and the monitor on N, passed to them, not set in
    os.environ: a probe on the environment's domain sees none of the twin's nodes."""
    import rclpy
    from conftest import next_domain
    other = next_domain()
    s = load_scenario(scenario_file(tmp_path, '  duration_s: 3.0\n  clock_mode: lockstep\n', 'own'))
    before = dict(os.environ)
    context = rclpy.Context()
    rclpy.init(context=context)   # on the environment's domain
    probe = rclpy.create_node('probe', context=context)
    seen: set[str] = set()

    def look() -> bool:
        seen.update(n for n, _ in probe.get_node_names_and_namespaces())
        return False

    try:
        result = run_scenario(s, resolve(CONFIG, s), tmp_path / 'own', domain_id=other, stop_requested=look)
    finally:
        probe.destroy_node()
        rclpy.try_shutdown(context=context)
    assert result.exit_code == 0, result.messages
    assert len(result.samples) == 301
    assert dict(os.environ) == before
    assert seen <= {'probe'}, seen   # none of the twin's nodes on the environment's domain
