"""The project's launcher: the four nodes as separate processes, one scenario, a summary.

``ros2 launch drill_twin twin.launch.py`` does the same start-up on a machine with ROS 2; this
module exists because launch_ros cannot be installed from PyPI. It writes the resolved
parameters of the run to a ROS parameter file, starts ``plant``, ``top_drive``,
``friction_compensator`` and ``controller`` with ``--ros-args --params-file``, watches
``joint_states`` with a monitor node in this process, and stops everything at the end, on a
signal, or when a node fails.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, TextIO

import numpy as np
import yaml

from . import dds
from .bag.writer import prepare_bag_dir_check
from .core.config import NODES, Scenario, ros_parameter_file, with_timing
from .core.wiring import TWIN
from .core.params import StartGateParams, TimingParams
from .core.summary import RunSummary, summarize

STOP_GRACE_S = 1.2   # SIGINT, then SIGKILL: a stop takes under 2 s


@dataclass
class RunResult:
    """What a launched run produced."""

    exit_code: int
    samples: np.ndarray           # joint_states rows: step, phi2, phi1, omega2, omega1, T2, T_lob
    summary: RunSummary | None
    wall_s: float                 # launcher start to end, start-up and shutdown included
    sim_s: float
    loop_wall_s: float            # wall time between the first and the last sample the monitor saw
    loop_sim_s: float             # simulated time between them
    messages: list[str] = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall time of the loop (start-up excluded)."""
        return self.loop_sim_s / self.loop_wall_s if self.loop_wall_s > 0 else float('nan')


def _die_with_parent() -> None:
    """In the child: get SIGTERM when the launcher dies, even by SIGKILL (Linux PR_SET_PDEATHSIG)."""
    try:
        import ctypes
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def _spawn(cmd: list[str], log: Path) -> subprocess.Popen:
    with open(log, 'wb') as out:
        return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, preexec_fn=_die_with_parent)


def node_command(node: str, params_file: Path, namespace: str) -> list[str]:
    """The command that starts one node, as ``ros2 run drill_twin <node>`` would."""
    exe = Path(sys.executable).with_name(node)
    module = 'twin_runner' if node in TWIN.names else node
    cmd = [str(exe)] if exe.exists() else [sys.executable, '-m', f'drill_twin.nodes.{module}'] + \
        ([node] if node in TWIN.names else [])
    return cmd + ['--ros-args', '--params-file', str(params_file), '-r', f'__ns:=/{namespace}']


class _Monitor:
    """An rclpy node in this process that collects joint_states."""

    def __init__(self, namespace: str, period_ns: int) -> None:
        import rclpy
        from sensor_msgs.msg import JointState

        from .interface.topics import decode
        from .nodes import qos
        from .nodes.runtime import make_executor
        from .nodes.stepping import step_of
        from .wire import WireError
        topic = TWIN.carrier('omega1')
        self.rclpy = rclpy
        self.context = rclpy.Context()
        dds.configure()
        rclpy.init(context=self.context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = rclpy.create_node('launcher_monitor', namespace=namespace, context=self.context)
        self.rows: dict[int, tuple[float, ...]] = {}
        self.arrivals: list[tuple[float, int]] = []   # (monotonic receive time, step)
        self.newest = -1

        def on_joint_states(data: bytes) -> None:
            try:
                fields = decode(topic, data)
            except WireError:
                return
            k = step_of(fields[0], fields[1], period_ns)
            self.rows[k] = (k, *fields[2:])
            self.arrivals.append((time.monotonic(), k))
            self.newest = max(self.newest, k)

        self.node.create_subscription(JointState, topic.name, on_joint_states, qos.OBSERVER, raw=True)
        self.executor = make_executor(self.context)
        self.executor.add_node(self.node)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            self.executor.spin_once(timeout_sec=min(left, 0.05))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)

    def samples(self) -> np.ndarray:
        if not self.rows:
            return np.zeros((0, 7))
        return np.array([self.rows[k] for k in sorted(self.rows)], dtype=float)


def run_scenario(scenario: Scenario, records: dict[str, dict[type, Any]], run_dir: Path, *,
                 namespace: str = 'drill', progress: TextIO | None = None, bag_dir: Path | None = None,
                 overwrite: bool = False, stop_requested: Callable[[], bool] | None = None,
                 one_process: bool = False) -> RunResult:
    """Run the four nodes on ``records`` until the scenario's duration has been simulated; with
    ``bag_dir`` a recorder records the run there (an existing bag is refused unless ``overwrite``);
    ``one_process`` runs the four nodes composed in one process (the ``twin`` executable)."""
    if bag_dir is not None:
        prepare_bag_dir_check(bag_dir, overwrite)
    # every output waits for the recorder; joint_states also for the monitor here
    records = with_timing(records, duration_s=scenario.duration_s, observers=int(bag_dir is not None))
    observers = 1 + (bag_dir is not None)
    source = dict(records[TWIN.clock_source])
    gate = TWIN.published_by(TWIN.clock_source)[0]
    source[StartGateParams] = StartGateParams(joint_states_subscribers=len(TWIN.subscribers(gate)) + observers)
    records = {**records, TWIN.clock_source: source}
    timing: TimingParams = records[TWIN.clock_source][TimingParams]
    run_dir.mkdir(parents=True, exist_ok=True)
    params_file = run_dir / 'parameters.yaml'
    params = ros_parameter_file(records, namespace)
    extra_processes = []
    if bag_dir is not None:
        params[f'/{namespace}/recorder'] = {'ros__parameters': {
            **asdict(timing), 'bag_dir': str(bag_dir), 'overwrite': bool(overwrite)}}
        extra_processes.append(('recorder', node_command('recorder', params_file, namespace)))
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))
    last_step = timing.steps

    stop = {'signal': None}
    previous = {s: signal.signal(s, lambda signum, _f: stop.__setitem__('signal', signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    monitor = _Monitor(namespace, timing.period_ns)
    procs: dict[str, subprocess.Popen] = {}
    logs: dict[str, Path] = {}
    messages: list[str] = []
    code = 0
    t0 = time.monotonic()
    try:
        twin = ('twin',) if one_process else NODES
        commands = [(n, node_command(n, params_file, namespace)) for n in twin] + list(extra_processes or [])
        for name, cmd in commands:
            logs[name] = run_dir / f'{name}.log'
            procs[name] = _spawn(cmd, logs[name])
        last_report = 0.0
        reported_dead: set[str] = set()
        twin_done_at = None
        deadline_after_death = None
        while True:
            monitor.spin(0.05)
            if stop['signal'] is not None or (stop_requested and stop_requested()):
                messages.append(f'stopped by signal {stop["signal"]}' if stop['signal'] else 'stopped')
                code = 130
                break
            now = time.monotonic()
            if progress is not None and now - last_report > 1.0:
                last_report = now
                done = max(monitor.newest, 0)
                progress.write(f'  t = {done * timing.dt:7.2f} / {scenario.duration_s:g} s simulated '
                               f'({100.0 * done / max(last_step, 1):5.1f} %), {now - t0:6.1f} s wall\n')
                progress.flush()
            for name, p in procs.items():
                rc = p.poll()
                if rc not in (None, 0) and name not in reported_dead:
                    reported_dead.add(name)
                    messages.append(f'{name} exited with {_describe(rc)}: {_last_error(logs[name])}')
                    code = code or (rc if rc > 0 else 1)
                    # give the peers the chance to notice and time out on their own
                    deadline_after_death = now + timing.step_timeout_s + 2.0
            if all(p.poll() is not None for p in procs.values()):
                break
            if all(procs[n].poll() is not None for n in twin):   # the twin is done: let observers finish
                if twin_done_at is None:
                    twin_done_at = now
                    if timing.clock_mode != 'lockstep':
                        _signal_all({k: p for k, p in procs.items() if k not in twin}, signal.SIGINT)
                elif now - twin_done_at > 10.0:
                    messages.append('an observer did not finish within 10 s of the twin '
                                    '(the recording is incomplete)')
                    code = code or 1
                    break
            if deadline_after_death is not None and now > deadline_after_death:
                messages.append('stopping the nodes still running after a node failed')
                break
        if code == 0:
            waited = time.monotonic() + 2.0   # the nodes flushed before exiting; take the last messages
            while monitor.newest < last_step and time.monotonic() < waited:
                monitor.spin(0.05)
    finally:
        _stop_all(procs)
        wall = time.monotonic() - t0
        samples = monitor.samples()
        loop_wall, loop_steps = _steady_span(monitor.arrivals)
        monitor.close()
        for s, handler in previous.items():
            signal.signal(s, handler)
    for name, p in procs.items():
        if p.returncode not in (0, None) and name not in {m.split(' ')[0] for m in messages}:
            messages.append(f'{name} exited with {_describe(p.returncode)}: {_last_error(logs[name])}')
            code = code or 1
    if code == 0 and len(samples) != last_step + 1:
        if timing.clock_mode == 'lockstep':
            messages.append(f'joint_states: received {len(samples)} of {last_step + 1} steps')
            code = 1
        else:
            messages.append(f'joint_states: saw {len(samples)} of {last_step + 1} samples (realtime: the monitor '
                            'misses what was published before it connected)')
    summary = summarize(samples[:, 0] * timing.dt, samples[:, 4], samples[:, 3]) if len(samples) else None
    sim = (samples[-1, 0] * timing.dt) if len(samples) else 0.0
    return RunResult(code, samples, summary, wall, sim, loop_wall, loop_steps * timing.dt, messages)


def _steady_span(arrivals: list[tuple[float, int]], skip_s: float = 0.5) -> tuple[float, int]:
    """(wall seconds, steps) between the first sample that arrived ``skip_s`` after the first one
    (past any burst of history a late subscriber is sent) and the newest sample."""
    if len(arrivals) < 2:
        return 0.0, 0
    t_first = arrivals[0][0]
    start = next(((t, k) for t, k in arrivals if t - t_first >= skip_s), arrivals[0])
    end = max(arrivals, key=lambda a: a[1])
    if end[0] - start[0] < skip_s:   # a short run: use all of it
        start = arrivals[0]
    return end[0] - start[0], end[1] - start[1]


def _describe(rc: int) -> str:
    if rc < 0:
        try:
            return f'signal {signal.Signals(-rc).name}'
        except ValueError:
            return f'signal {-rc}'
    return f'exit code {rc}'


def _last_error(log: Path) -> str:
    try:
        lines = [ln.strip() for ln in log.read_text(errors='replace').splitlines() if ln.strip()]
    except OSError:
        return '(no log)'
    errors = [ln for ln in lines if 'ERROR' in ln or ln.startswith('error')]
    return (errors or lines or ['(no output)'])[-1]


def _signal_all(procs: dict[str, subprocess.Popen], sig: int) -> None:
    for p in procs.values():
        if p.poll() is None:
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                pass


def _stop_all(procs: dict[str, subprocess.Popen]) -> None:
    _signal_all(procs, signal.SIGINT)
    end = time.monotonic() + STOP_GRACE_S
    for p in procs.values():
        try:
            p.wait(timeout=max(0.0, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def redrive(bag: Path, out_bag: Path, run_dir: Path, sets: dict[str, dict[str, Any]] | None = None,
            namespace: str = 'drill', overwrite: bool = False, timeout_s: float = 300.0) -> tuple[int, list[str]]:
    """Feed a recorded run's joint_states into a live friction_compensator and controller (lockstep)
    and record what they answer into ``out_bag``. The two nodes start from the parameters recorded in
    the bag, changed by ``sets`` ({node: {parameter: value}}). Returns (exit code, messages)."""
    from .bag.reader import BagError, open_bag
    from .core.config import records_for
    prepare_bag_dir_check(out_bag, overwrite)
    recorded = open_bag(bag)
    js = recorded.find('/joint_states')
    if js is None:
        raise BagError(f'{bag}: no */joint_states to re-drive with')
    snapshot = _parameter_snapshot(bag)
    records = {}
    nodes = redriven_devices()
    for node in nodes:
        values = dict(snapshot.get(f'{js.name.rsplit("/", 1)[0]}/{node}', {}))
        values.update((sets or {}).get(node, {}))
        values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in values.items()}
        records[node] = records_for(node, values, origin=f'{bag}: ')
    timing = records[nodes[0]][TimingParams]
    steps = js.count - 1
    records = with_timing(records, clock_mode='lockstep', duration_s=steps * timing.dt, observers=1)
    timing = records[nodes[0]][TimingParams]
    source_topic = TWIN.published_by(TWIN.clock_source)[0]
    run_dir.mkdir(parents=True, exist_ok=True)
    params_file = run_dir / 'parameters.yaml'
    params = ros_parameter_file(records, namespace)
    clock = '/clock' in recorded.topics
    params[f'/{namespace}/recorder'] = {'ros__parameters': {
        **asdict(timing), 'bag_dir': str(out_bag), 'overwrite': bool(overwrite),
        'complete_topics': ','.join([source_topic.name, *(t.name for n in nodes for t in TWIN.published_by(n))]
                                    + (['/clock'] if clock else [])),
        'parameter_nodes': ','.join(nodes)}}
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))
    readers = sum(n in nodes for n in TWIN.subscribers(source_topic)) + 1   # + the recorder
    waits = [f'/{namespace}/{source_topic.name}:{readers}'] + (['/clock:1'] if clock else [])
    commands = [(n, node_command(n, params_file, namespace)) for n in (*nodes, 'recorder')]
    commands.append(('replay', node_command('replay', params_file, namespace)[:1]
                     + [str(bag), '--redrive', '--wait-for', *waits]))
    return _supervise(commands, run_dir, timeout_s)


def redriven_devices() -> tuple[str, ...]:
    """The devices a re-drive runs: those fed by the clock source (the plant) that do not feed it back
    directly (the drive does): the compensator and the controller."""
    source = TWIN.clock_source
    feeds_source = {t.publisher for t in TWIN.subscribed_by(source)}
    fed = {n for t in TWIN.published_by(source) for n in TWIN.subscribers(t)}
    return tuple(n for n in TWIN.names if n in fed and n not in feeds_source and n != source)


def _parameter_snapshot(bag: Path) -> dict[str, dict[str, Any]]:
    meta = (bag if bag.is_dir() else bag.parent) / 'metadata.yaml'
    try:
        info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
        text = (info.get('custom_data') or {}).get('drill_twin.parameters', '')
        return {n: v.get('ros__parameters', {}) for n, v in (yaml.safe_load(text) or {}).items()}
    except (OSError, yaml.YAMLError, KeyError, TypeError, AttributeError):
        return {}


def _supervise(commands: list[tuple[str, list[str]]], run_dir: Path, timeout_s: float) -> tuple[int, list[str]]:
    """Run processes until all exit (or one fails, a signal comes, or ``timeout_s`` passes)."""
    stop = {'signal': None}
    previous = {s: signal.signal(s, lambda signum, _f: stop.__setitem__('signal', signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    procs: dict[str, subprocess.Popen] = {}
    logs = {name: run_dir / f'{name}.log' for name, _ in commands}
    messages: list[str] = []
    code = 0
    try:
        for name, cmd in commands:
            procs[name] = _spawn(cmd, logs[name])
        end = time.monotonic() + timeout_s
        others_done_at = None
        while any(p.poll() is None for p in procs.values()):
            if all(p.poll() is not None for n, p in procs.items() if n != 'recorder'):
                others_done_at = others_done_at or time.monotonic()
                if time.monotonic() - others_done_at > 10.0:
                    messages.append('the recorder did not finish within 10 s of the others '
                                    '(the recording is incomplete)')
                    code = 1
                    break
            if stop['signal'] is not None:
                messages.append(f'stopped by signal {stop["signal"]}')
                code = 130
                break
            failed = [(n, p.returncode) for n, p in procs.items() if p.poll() not in (None, 0)]
            if failed:
                for n, rc in failed:
                    messages.append(f'{n} exited with {_describe(rc)}: {_last_error(logs[n])}')
                code = 1
                break
            if time.monotonic() > end:
                messages.append(f'not finished after {timeout_s:g} s')
                code = 1
                break
            time.sleep(0.05)
    finally:
        _stop_all(procs)
        for s, handler in previous.items():
            signal.signal(s, handler)
    for n, p in procs.items():
        if p.returncode not in (0, None) and not any(m.startswith(n + ' ') for m in messages):
            messages.append(f'{n} exited with {_describe(p.returncode)}: {_last_error(logs[n])}')
            code = code or 1
    return code, messages
