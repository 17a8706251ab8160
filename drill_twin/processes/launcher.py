"""The project's launcher: the twin's nodes as separate processes, one scenario, a summary.

``ros2 launch drill_twin twin.launch.py`` does the same start-up on a machine with ROS 2; this
module exists because launch_ros cannot be installed from PyPI. It writes the resolved
parameters of the run to a ROS parameter file, starts every device of the wiring (``plant``,
``top_drive``, ``friction_compensator``, ``controller``) with ``--ros-args --params-file``, watches
``joint_states`` with a monitor node in this process, and stops everything at the end, on a
signal, or when a node fails.
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, TextIO

import numpy as np
from ..core.yaml_io import dump_yaml

from ..bag.writer import bag_files
from ..core.config import ConfigError, Scenario, gated_records, ros_parameter_file, with_timing
from ..core.params import TimingParams
from ..core.summary import RunSummary, summarize
from ..core.wiring import TWIN
from ..nodes.monitor import COLUMNS, Monitor, steady_span
from ..host.outputs import StagedDir, write_text
from .supervisor import Supervisor
from ..core.wiring import NAMESPACE


@dataclass
class RunResult:
    """What a launched run produced."""

    exit_code: int
    samples: np.ndarray           # the monitor's rows, columns named by COLUMNS: the step, then joint_states' signals
    summary: RunSummary | None
    wall_s: float                 # launcher start to end, start-up and shutdown included
    sim_s: float
    loop_wall_s: float            # wall time between the first and the last sample the monitor saw
    loop_sim_s: float             # simulated time between them
    messages: list[str] = field(default_factory=list)
    arrivals: list[tuple[float, int]] = field(default_factory=list)   # (monotonic time, step) at the monitor
    stamp_delays_s: list[float] = field(default_factory=list)   # realtime: receive time - header stamp there

    def column(self, name: str) -> np.ndarray:
        """One column of ``samples`` by name (``step``, ``omega1``, ...)."""
        return self.samples[:, COLUMNS.index(name)]

    def raise_if_interrupted(self) -> None:
        """KeyboardInterrupt when the run was stopped by SIGINT/SIGTERM (a caller running several stops too)."""
        if self.exit_code == 130:
            raise KeyboardInterrupt

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall time of the loop (start-up excluded)."""
        return self.loop_sim_s / self.loop_wall_s if self.loop_wall_s > 0 else float('nan')


def node_command(node: str, params_file: Path, namespace: str) -> list[str]:
    """The command that starts one node, as ``ros2 run drill_twin <node>`` would."""
    exe = Path(sys.executable).with_name(node)
    module = ['drill_twin.nodes.twin'] if node == 'twin' else ['drill_twin.nodes.entry', node]
    cmd = [str(exe)] if exe.exists() else [sys.executable, '-m', *module]
    return cmd + ['--ros-args', '--params-file', str(params_file), '-r', f'__ns:=/{namespace}']


def starting(up: set[str], expected: tuple[str, ...]) -> str:
    """What a starting run waits for, in one line."""
    waiting = [n for n in expected if n not in up]
    if waiting:
        return f"{len(expected) - len(waiting)} of {len(expected)} nodes up; waiting for {', '.join(waiting)}"
    return 'every node is up; waiting for the first joint_states (the plant waits for its subscribers)'


def node_name_of(argv: list[str]) -> str | None:
    """The node a command line of :func:`node_command` starts (None for any other command)."""
    known = (*TWIN.names, 'recorder', 'replay')
    for arg in argv[:2]:   # the executable, or its script after the interpreter (as /proc shows it)
        if Path(arg).name in known:
            return Path(arg).name
    if len(argv) > 2 and argv[1] == '-m' and argv[2].startswith('drill_twin.nodes.'):
        module = argv[2].rsplit('.', 1)[1]
        return argv[3] if module in ('entry', 'twin_runner') and len(argv) > 3 and argv[3] in known else \
            (module if module in known else None)
    return None


def progress_text(done: int, last_step: int, dt: float, wall_s: float, since: tuple[float, int]) -> str:
    """One progress line: simulated time, share done, wall time, and, once steps have been measured
    (``since``: wall seconds and steps since the first sample, half a second at least: a shorter window
    counts too few steps), the speed against real time and the wall time left at that speed (the same in
    lockstep and realtime; realtime runs at about 1x)."""
    line = f'  t = {done * dt:7.2f} / {last_step * dt:g} s simulated ({100.0 * done / max(last_step, 1):5.1f} %), ' \
           f'{wall_s:6.1f} s wall'
    seconds, steps = since
    if seconds >= 0.5 and steps > 0 and last_step > 0:
        rate = steps / seconds   # steps per wall second
        left = max(last_step - done, 0) / rate
        line += f', {rate * dt:.1f}x real time, about {_duration(left)} left'
    return line


def _duration(seconds: float) -> str:
    if seconds < 100:
        return f'{seconds:.0f} s'
    if seconds < 6000:
        return f'{seconds / 60:.0f} min'
    return f'{seconds / 3600:.1f} h'


def run_scenario(scenario: Scenario, records: dict[str, dict[type, Any]], run_dir: Path, *,
                 namespace: str = NAMESPACE, progress: TextIO | None = None, bag_dir: Path | None = None,
                 overwrite: bool = False, stop_requested: Callable[[], bool] | None = None,
                 one_process: bool = False, inputs: tuple[Path, ...] = (), external: tuple[str, ...] = (),
                 domain_id: int | None = None) -> RunResult:
    """Run the twin's nodes on ``records`` until the scenario's duration has been simulated, on ROS domain
    ``domain_id`` (None: ROS_DOMAIN_ID of this process's environment, which is passed on unchanged); with
    ``bag_dir`` a recorder records the run there (an existing bag is refused unless ``overwrite``);
    ``one_process`` runs the nodes composed in one process (the ``twin`` executable); the nodes
    ``external`` are not started: a node of the user's takes each one's place (docs/interface.md, "A node
    of your own"). A bag that replaces another is recorded beside it and takes its place only when the
    run succeeded."""
    if one_process and external:
        raise ConfigError(f"--one-process runs every node of the twin: {', '.join(external)} cannot be external")
    staged = StagedDir(bag_dir, overwrite, inputs, 'bag', bag_files(bag_dir), stage_new=False) \
        if bag_dir is not None else None
    try:
        result = _run(scenario, records, run_dir, namespace, progress, staged, stop_requested, one_process,
                      domain_id, external)
    except BaseException:
        if staged is not None:
            staged.abandon()
        raise
    if staged is not None:
        staged.commit() if result.exit_code == 0 else staged.abandon()
    return result


def _run(scenario: Scenario, records: dict[str, dict[type, Any]], run_dir: Path, namespace: str,
         progress: TextIO | None, staged: StagedDir | None, stop_requested: Callable[[], bool] | None,
         one_process: bool, domain_id: int | None, external: tuple[str, ...] = ()) -> RunResult:
    bag_dir = staged.path if staged is not None else None
    env = None if domain_id is None else {**os.environ, 'ROS_DOMAIN_ID': str(domain_id)}
    overwrite = False   # a bag that replaces another is recorded into its own new (staged) directory
    # every output waits for the user's observers (``observers``) and the recorder; joint_states also
    # for the monitor here
    observers = records[TWIN.clock_source][TimingParams].observers + int(bag_dir is not None)
    records = with_timing(records, duration_s=scenario.duration_s, observers=observers)
    records = gated_records(records, 1 + observers)
    timing: TimingParams = records[TWIN.clock_source][TimingParams]
    run_dir.mkdir(parents=True, exist_ok=True)
    params_file = run_dir / 'parameters.yaml'
    params = ros_parameter_file(records, namespace)
    twin = ('twin',) if one_process else tuple(n for n in TWIN.names if n not in external)
    commands = [(n, node_command(n, params_file, namespace)) for n in twin]
    if bag_dir is not None:
        params[f'/{namespace}/recorder'] = {'ros__parameters': {
            **asdict(timing), 'bag_dir': str(bag_dir), 'overwrite': bool(overwrite),
            'scenario': dump_yaml(scenario.record(), sort_keys=False)}}
        commands.append(('recorder', node_command('recorder', params_file, namespace)))
    write_text(params_file, dump_yaml(params, sort_keys=False))
    last_step = timing.steps
    monitor = Monitor(namespace, timing.period_ns, last_step if last_step > 0 else 2**62,
                      lockstep=timing.clock_mode == 'lockstep', domain_id=domain_id)
    t0 = time.monotonic()
    last_report = [0.0]
    last_look = [0.0]
    first: list = [None]   # (wall time, step) when the first sample came: the speed's and the ETA's base
    expected = (*TWIN.names, *(('recorder',) if bag_dir is not None else ()))

    def watch(seconds: float) -> None:   # the supervisor's pause: spin the monitor, report progress
        monitor.spin(seconds)
        now = time.monotonic()
        if first[0] is None and monitor.newest >= 0:
            first[0] = (now, monitor.newest)
        if monitor.newest < 0 or now - last_look[0] > 1.0:   # start-up, then once a second
            last_look[0] = now
            foreign = monitor.foreign_twin(expected)
            if foreign is not None:
                supervisor.abort(foreign, 2)
        if progress is not None and now - last_report[0] > 1.0:
            last_report[0] = now
            if monitor.newest < 0:   # start-up: say what it waits for
                progress.write(f'  starting ({now - t0:4.1f} s wall): {starting(monitor.nodes_up(), expected)}\n')
            else:
                progress.write(progress_text(monitor.newest, last_step, timing.dt, now - t0,
                               (now - first[0][0], monitor.newest - first[0][1])) + '\n')
            progress.flush()

    supervisor = Supervisor(run_dir, commands, observers=('recorder',) if bag_dir is not None else (),
                            peer_grace_s=timing.step_timeout_s + 2.0,
                            interrupt_observers=timing.clock_mode != 'lockstep',
                            stop_requested=stop_requested, wait=watch, env=env)
    try:
        code = supervisor.run()
        if code == 0:
            # the nodes waited for acknowledgements; take the last messages while they keep coming
            # (this process may lag behind a loaded machine), until 2 s pass without one
            seen, quiet_until = len(monitor.arrivals), time.monotonic() + 2.0
            while (len(monitor.rows) <= last_step if timing.clock_mode == 'lockstep' else monitor.newest < last_step) \
                    and time.monotonic() < quiet_until:
                monitor.spin(0.05)
                if len(monitor.arrivals) > seen:
                    seen, quiet_until = len(monitor.arrivals), time.monotonic() + 2.0
    finally:
        wall = time.monotonic() - t0
        samples = monitor.samples()
        loop_wall, loop_steps = steady_span(monitor.arrivals)
        monitor.close()
    messages = supervisor.messages
    if code == 0 and len(samples) != last_step + 1:
        if timing.clock_mode == 'lockstep':
            messages.append(f'joint_states: received {len(samples)} of {last_step + 1} steps')
            code = 1
        else:
            messages.append(f'joint_states: saw {len(samples)} of {last_step + 1} samples (realtime: the monitor '
                            'misses what was published before it connected)')
    result = RunResult(code, samples, None, wall, 0.0, loop_wall, loop_steps * timing.dt, messages,
                       monitor.arrivals, monitor.delays_s)
    if len(samples):
        t = result.column('step') * timing.dt
        result.summary, result.sim_s = summarize(t, result.column('omega1'), result.column('omega2')), t[-1]
    return result
