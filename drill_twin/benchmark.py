"""``drill-twin benchmark``: real-time factors of the paper scenario, three ways.

Numbers, not tests: the README quotes what this prints, with the machine it ran on.
"""
from __future__ import annotations

import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from .core.config import load_scenario, resolve, twin_config, with_timing
from .core.params import TimingParams
from .core.twin import run_monolithic, warm_up

SCENARIO = 'paper_pi_compensation'


def _records():
    from .paths import default_params_file, scenario_path
    scenario = load_scenario(scenario_path(SCENARIO))
    return scenario, resolve(default_params_file(), scenario)


def machine() -> str:
    cpu = ''
    try:
        cpu = next(ln.split(':', 1)[1].strip() for ln in Path('/proc/cpuinfo').read_text().splitlines()
                   if ln.startswith('model name'))
    except (OSError, StopIteration):
        pass
    return f'{platform.system()} {platform.machine()}, {os.cpu_count()} cores ({cpu}), Python {platform.python_version()}'


def bench_monolithic(repeats: int) -> float:
    _, records = _records()
    cfg = twin_config(records)
    warm_up()
    run_monolithic(cfg)
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_monolithic(cfg)
        walls.append(time.perf_counter() - t0)
    return cfg.timing.duration_s / statistics.median(walls)


def bench_one_process() -> tuple[float, float]:
    """The four nodes composed in one process (``twin``), nobody else listening: (loop real-time factor,
    including start-up), from the plant's own timing of steps 1..N."""
    import re
    import subprocess
    import sys
    scenario, records = _records()
    from .core.config import ros_parameter_file
    with tempfile.TemporaryDirectory() as d:
        params = Path(d) / 'p.yaml'
        import yaml
        params.write_text(yaml.safe_dump(ros_parameter_file(with_timing(records, duration_s=scenario.duration_s))))
        env = dict(os.environ, ROS_DOMAIN_ID=str(_free_domain()), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        twin = Path(sys.executable).with_name('twin')
        t0 = time.perf_counter()
        r = subprocess.run([str(twin), '--ros-args', '--params-file', str(params), '-r', '__ns:=/drill'],
                           capture_output=True, text=True, env=env, timeout=600)
        total = time.perf_counter() - t0
    m = re.search(r'\[drill\.plant\]: finished (\d+) steps; steps 1\.\.\d+ took ([0-9.]+) s', r.stdout + r.stderr)
    if r.returncode != 0 or m is None:
        raise RuntimeError(f'twin failed: {(r.stdout + r.stderr)[-500:]}')
    steps, loop = int(m.group(1)), float(m.group(2))
    return (steps - 1) * records['plant'][TimingParams].dt / loop, scenario.duration_s / total


def bench_four_processes(bag_dir: Path | None) -> tuple[float, float]:
    """(loop real-time factor, real-time factor including start-up); recording when ``bag_dir``."""
    return _launched(one_process=False, bag_dir=bag_dir)


def _launched(one_process: bool, bag_dir: Path | None) -> tuple[float, float]:
    from .launcher import run_scenario
    scenario, records = _records()
    with tempfile.TemporaryDirectory() as d:
        result = run_scenario(scenario, records, Path(d) / 'bench', bag_dir=bag_dir, one_process=one_process)
    if result.exit_code != 0:
        raise RuntimeError('; '.join(result.messages))
    return result.real_time_factor, scenario.duration_s / result.wall_s


def bench_reading(bag: Path, repeats: int) -> tuple[float, float, int]:
    """Seconds to read every twin message of ``bag`` into numbers: drill_twin's reader, then rosbags'
    (its Reader and CDR deserializer); and the message count."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from .analysis.recording import read_recording
    store = get_typestore(Stores.ROS2_JAZZY)
    ours, theirs = [], []
    count = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        rec = read_recording(bag)
        ours.append(time.perf_counter() - t0)
        topics = {s.topic for s in rec.series.values()}
        t0 = time.perf_counter()
        count = 0
        with Reader(bag) as reader:
            conns = [c for c in reader.connections if c.topic in topics]
            for conn, _t, raw in reader.messages(conns):
                msg = store.deserialize_cdr(raw, conn.msgtype)
                _ = (msg.header.stamp.sec, msg.position, msg.velocity, msg.effort)
                count += 1
        theirs.append(time.perf_counter() - t0)
    return statistics.median(ours), statistics.median(theirs), count


def _free_domain() -> int:
    return int(os.environ.get('DRILL_TWIN_BENCH_DOMAIN', str(150 + os.getpid() % 50)))


def main(quick: bool = False) -> int:
    print(f'machine: {machine()}')
    print(f'scenario: {SCENARIO} (60 s simulated at 100 Hz, lockstep)')
    print(f'monolithic loop            {bench_monolithic(3 if quick else 10):10.0f}x real time')
    loop, total = bench_one_process()
    print(f'four nodes, one process    {loop:10.1f}x real time (loop), {total:.1f}x including start-up '
          '(composed `twin`, nobody else listening)')
    loop, total = _launched(one_process=True, bag_dir=None)
    print(f'  ... with a DDS observer  {loop:10.1f}x real time (loop), {total:.1f}x including start-up '
          '(drill-twin run --one-process --no-record: the launcher watches joint_states)')
    loop, total = bench_four_processes(None)
    print(f'four processes             {loop:10.1f}x real time (loop), {total:.1f}x including start-up')
    with tempfile.TemporaryDirectory() as d:
        bag = Path(d) / 'bench'
        loop, total = bench_four_processes(bag)
        print(f'four processes + recorder  {loop:10.1f}x real time (loop), {total:.1f}x including start-up')
        try:
            ours, theirs, n = bench_reading(bag, 3 if quick else 5)
        except ImportError as exc:   # rosbags comes with the test dependencies only
            print(f'reading the bag: skipped, {exc.name} is not installed (scripts/setup --dev installs it)')
        else:
            print(f'reading the bag ({n} msgs)  drill_twin {ours:.3f} s, rosbags {theirs:.3f} s '
                  f'({theirs / ours:.1f}x faster)')
    from .study.bench import main as study_bench
    study_bench()
    return 0
