"""The twin under hostile input and faults, live: a flood of garbage on every input topic during a
lockstep run changes nothing and is counted on /diagnostics; any node or the recorder stopped for 3 s
loses nothing; a dead controller in realtime is reported and the drive's torque ramps to zero."""
from __future__ import annotations

import os
import re
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import replace
from typing import Any, Iterator

import numpy as np
import pytest

from conftest import BIN, ROOT, pids_with
from drill_twin.core.config import load_scenario, resolve, with_timing
from drill_twin.core.wiring import TWIN
from drill_twin.bench.flood import Flooder
from drill_twin.processes.launcher import run_scenario

REFERENCE = np.load(ROOT / 'test' / 'fixtures' / 'reference_100hz.npz')
SIGNALS = [str(s) for s in REFERENCE['signals']]
REASONS = {'malformed', 'non_finite', 'stamp'}
JS_COLUMNS = [SIGNALS.index(s) for s in ('phi2', 'phi1', 'omega2', 'omega1', 't2_applied', 't_lob')]


def refused(diagnostics: dict[str, dict[str, str]], name: str) -> set[str]:
    """The refusal reasons counted (> 0) on /diagnostics by twin node ``name``."""
    values = diagnostics.get(f'/drill/{name}', {})
    return {k.split()[-1] for k, v in values.items()
            if k.split()[-1] in ('malformed', 'non_finite', 'stamp') and int(v) > 0}


def every_node_refused_all_kinds(diagnostics: dict[str, dict[str, str]]) -> bool:
    """The lockstep flood's gate: the run starts (the flooder observes) only once every twin node has
    reported refusing all three kinds of garbage, so the garbage provably reached every node and the
    whole run is stepped under the flood."""
    return all(refused(diagnostics, n) == REASONS for n in TWIN.names)


RATE = 250.0   # garbage messages a second on each topic (five kinds in turn)


def test_a_flood_of_garbage_on_every_input_changes_nothing_and_is_counted(tmp_path, ros_domain):
    scenario = replace(load_scenario(ROOT / 'scenarios' / 'paper_pi_compensation.yaml'), duration_s=20.0)
    flood = Flooder(RATE, gate=every_node_refused_all_kinds)
    flood.start()
    assert flood.ready.wait(30)
    try:
        records = with_timing(resolve(None, scenario), observers=1)   # the flooder
        result = run_scenario(scenario, records, tmp_path / 'run', bag_dir=tmp_path / 'bag')
    finally:
        flood.stop.set()
        flood.join(30)
    assert result.exit_code == 0, (result.messages, flood.diagnostics)
    assert flood.sent > flood.observing_at + 100    # the flood went on during the run
    ref = np.ascontiguousarray(REFERENCE['paper_pi_compensation'][:2001][:, JS_COLUMNS])
    assert result.samples[:, 1:].tobytes() == ref.tobytes()          # bit for bit as without the flood
    for name in TWIN.names:
        assert refused(flood.diagnostics, name) == REASONS, name
        # the source named (in a report with new refusals): the publishers on its input topics, the flooder among them
        assert '/drill/flooder' in flood.sources.get(f'/drill/{name}', set()), flood.sources
    for log in (tmp_path / 'run').glob('*.log'):
        assert 'Traceback' not in log.read_text(), log


# The paper's PI + compensation run from step 400 (4 s) on, undisturbed: the table torque moves only with
# the slow PI integral, 5034-5208 N m (monolithic, test/fixtures). Any garbage sample taken in by any node
# throws it by thousands of N m within a step: at the controller a bit speed of 1000 rad/s (the clamp of
# every garbage speed) is 2 * 990 N m of proportional action and a torque-on-bit estimate of 1e6 N m
# saturates the command; at the drive a speed of 1000 rad/s is 18 kV of back-EMF, which saturates the
# current; at the plant a delivered torque is applied as received. A realtime run under load holds an
# input now and then, which moves the bit speed by a fraction of a rad/s (the torque by a few N m) but
# never the torque by more than the band's margin of 180 N m.
TORQUE_BAND_NM = (4850.0, 5400.0)
FLOOD_FROM_STEP = 400


def test_a_flood_during_a_realtime_run_is_refused_and_no_garbage_reaches_the_rig(tmp_path, ros_domain):
    """Realtime, 20 s: garbage on every input topic for 5 s of wall time, starting once the run is 4 s
    in (the flooder watches joint_states' stamps). No node fails, every sample stays finite, every node
    counts all three kinds of refusal, and from 4 s on the table torque never leaves the band the
    undisturbed run keeps (see TORQUE_BAND_NM): a single garbage sample taken in would leave it.
    Load cannot fail it: inputs are declared dead only after 0.5 s without a sample (so a stall does
    not start the drive's safe ramp), and a held input holds the torque."""
    scenario = replace(load_scenario(ROOT / 'scenarios' / 'paper_pi_compensation.yaml'), duration_s=20.0)
    flood = Flooder(RATE, flood_from_s=FLOOD_FROM_STEP * 0.01, flood_for_s=5.0)
    flood.start()
    assert flood.ready.wait(30)
    try:
        records = with_timing(resolve(None, scenario), clock_mode='realtime', dead_after_steps=50)
        result = run_scenario(scenario, records, tmp_path / 'run')
    finally:
        flood.stop.set()
        flood.join(30)
    assert result.exit_code == 0, result.messages
    assert flood.flood_began_at_step is not None and flood.flood_began_at_step >= FLOOD_FROM_STEP
    assert flood.sent > 2000
    for name in TWIN.names:
        assert refused(flood.diagnostics, name) == REASONS, name
    assert np.isfinite(result.samples).all()
    steps = result.samples[:, 0].astype(int)
    after = steps >= FLOOD_FROM_STEP
    assert after.sum() > 1000, 'the monitor saw too little of the run'
    torque = result.samples[after, 1 + JS_COLUMNS.index(SIGNALS.index('t2_applied'))]
    outside = (torque < TORQUE_BAND_NM[0]) | (torque > TORQUE_BAND_NM[1])
    assert not outside.any(), (steps[after][outside][:10], torque[outside][:10])
    omega2 = result.samples[after, 1 + JS_COLUMNS.index(SIGNALS.index('omega2'))]
    assert omega2.min() > 4.0 and omega2.max() < 12.0, (omega2.min(), omega2.max())


@pytest.mark.parametrize('exe', ['recorder', *TWIN.names])
def test_a_process_stopped_for_3_s_loses_nothing(tmp_path, ros_domain, exe):
    """SIGSTOP of any node or the recorder for 3 s mid-run (lockstep): the run completes bit-identical and
    the bag is complete."""
    # 60 s: long enough that the pause, once the bag holds 1 MB (~1/6 of it), falls inside the run even
    # when the recorder lags far behind the nodes (beside a CPU hog it did, at 30 s)
    scenario = replace(load_scenario(ROOT / 'scenarios' / 'paper_pi_compensation.yaml'), duration_s=60.0)
    bag = tmp_path / 'bag'
    stopped: list[int] = []
    paused: list[float] = []

    def pause() -> None:   # mid-run: once the bag holds a few thousand messages
        end = time.monotonic() + 60
        mcap = bag / 'bag_0.mcap'
        while time.monotonic() < end and not (mcap.exists() and mcap.stat().st_size > 1_000_000):
            time.sleep(0.02)
        pids = pids_with(str(tmp_path / 'run'), exe)
        paused.append(time.monotonic())
        for pid in pids:
            os.kill(pid, signal.SIGSTOP)
            stopped.append(pid)
        time.sleep(3.0)
        for pid in pids:
            os.kill(pid, signal.SIGCONT)

    t = threading.Thread(target=pause, daemon=True)
    t.start()
    result = run_scenario(scenario, resolve(None, scenario), tmp_path / 'run', bag_dir=bag)
    t.join(30)
    assert stopped, f'{exe} was never paused'
    # the pause fell inside the run: the monitor saw steps after it began (a stopped twin node holds
    # everyone, so also after it ended)
    last_arrival = result.arrivals[-1][0]
    assert last_arrival > paused[0] + (3.0 if exe != 'recorder' else 0.0), (last_arrival, paused)
    assert result.exit_code == 0, result.messages
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/drill/joint_states']
        rows = {}
        for conn, _t, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            rows[round(msg.header.stamp.sec * 100 + msg.header.stamp.nanosec / 1e7)] = \
                (*msg.position, *msg.velocity, *msg.effort)
        counts = {c.topic: c.msgcount for c in reader.connections}
    steps = 6001
    for topic in TWIN.topics:
        assert counts[f'/drill/{topic.name}'] == steps, topic.name
    got = np.array([rows[k] for k in range(steps)])
    ref = REFERENCE['paper_pi_compensation'][:steps][:, JS_COLUMNS]
    assert got.tobytes() == np.ascontiguousarray(ref).tobytes()


def _stopped(procs: dict) -> dict[str, str]:
    """SIGINT to every node still running (SIGKILL after 10 s); their output, by name."""
    import subprocess
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    outs = {}
    for name, p in procs.items():
        try:
            outs[name], _ = p.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            outs[name], _ = p.communicate()
    return outs


@contextmanager
def _nodes_and_a_probe() -> Iterator[tuple[dict, Any, Any, dict[str, str]]]:
    """Every device node started by its executable, and a probe node on a context of this process: yields
    (processes, context, probe, outputs). When the block ends the context is shut down and every node
    stopped, and outputs (by name) filled; a failed assertion comes back with the end of each one's output."""
    import subprocess

    import rclpy
    procs = {n: subprocess.Popen([str(BIN / n)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for n in TWIN.names}
    context = rclpy.Context()
    rclpy.init(context=context)
    outs: dict[str, str] = {}
    try:
        yield procs, context, rclpy.create_node('probe', context=context), outs
    except AssertionError as exc:
        rclpy.try_shutdown(context=context)
        outs.update(_stopped(procs))
        raise AssertionError(f"{exc}\n" + '\n'.join(f'--- {n}:\n{t[-1500:]}' for n, t in outs.items())) from None
    finally:
        rclpy.try_shutdown(context=context)
        if not outs:
            outs.update(_stopped(procs))


LOG_STAMP = re.compile(r'^\[\w+\] \[(\d+\.\d+)\]')


def _logged_before(text: str, wall_s: float) -> str:
    """The lines of a node's log stamped (ROS time, the wall clock here) before ``wall_s``, and the unstamped
    lines among them."""
    out, keep = [], True
    for line in text.splitlines():
        m = LOG_STAMP.match(line)
        if m:
            keep = float(m.group(1)) < wall_s
        if keep:
            out.append(line)
    return '\n'.join(out)


STOP_WAIT_S = 20.0   # a controlled stop from 10 rad/s: 3 s hold, 5 s to rest, a few s of release (test_safe_stop)


@pytest.mark.parametrize('victim', TWIN.names)
def test_a_killed_node_is_reported_and_the_drive_comes_to_its_safe_state(ros_domain, victim):
    """Realtime: SIGKILL one node. Every node that subscribes to it reports the dead input on
    /diagnostics at once; a device without a safe state of its own falls silent, so the loss reaches
    the top drive (unless it was the victim). Without the plant (no table speed) the drive ramps its
    torque to zero at safe_torque_ramp; without a torque command it stops the table with its own speed
    loop and releases the string's torque: neither the table nor the bit turns backwards faster than
    1 rad/s, and the delivered torque ends under 100 N m."""

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from sensor_msgs.msg import JointState

    from drill_twin.core.params import DriveParams
    from drill_twin.nodes import qos
    victim_topics = {f'/drill/{t.name}' for t in TWIN.published_by(victim)}
    late_report: dict[str, float] = {}
    reporters = {n for t in TWIN.published_by(victim) for n in TWIN.subscribers(t)}
    with _nodes_and_a_probe() as (procs, context, node, outs):
        torque: list[tuple[float, float]] = []
        speeds: list[tuple[float, float, float]] = []   # (time, table, bit)

        def on_torque(m) -> None:
            torque.append((time.monotonic(), m.effort[0]))

        def on_joint_states(m) -> None:
            speeds.append((time.monotonic(), m.velocity[0], m.velocity[1]))

        def on_diagnostics(m) -> None:
            for st in m.status:
                if st.level == DiagnosticStatus.ERROR and any(t in st.message for t in victim_topics):
                    dead_at.setdefault(st.hardware_id.rsplit('/', 1)[-1], time.monotonic())

        node.create_subscription(JointState, '/drill/top_drive/state', on_torque, qos.OBSERVER)
        node.create_subscription(JointState, '/drill/joint_states', on_joint_states, qos.OBSERVER)
        dead_at: dict[str, float] = {}
        node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, qos.COMMAND)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        end = time.monotonic() + 60
        def going() -> bool:   # the torque up; for a controlled stop, the table near its 10 rad/s
            return bool(torque) and abs(torque[-1][1]) >= 3000.0 and (
                victim not in ('controller', 'friction_compensator') or (bool(speeds) and speeds[-1][1] > 9.0))

        while not going() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert going(), 'the twin never got going'
        dead_at.clear()   # a stall of 5 steps before the kill may report a peer dead for a moment
        procs[victim].kill()
        killed = time.monotonic()
        before = abs(torque[-1][1])
        ramp_s = before / DriveParams().safe_torque_ramp
        stopping = victim in ('controller', 'friction_compensator')   # the drive still has the speed
        wait_s = STOP_WAIT_S if stopping else ramp_s + 3.0

        def stopped() -> bool:   # a controlled stop: the table at rest and the torque released for 1 s
            now = time.monotonic()
            recent = [abs(v) for t, v in torque if t > now - 1.0]
            return (stopping and now > killed + 1.2 and bool(speeds) and abs(speeds[-1][1]) < 0.05
                    and len(recent) > 50 and max(recent) < 100.0)
        while time.monotonic() < killed + wait_s and not stopped():
            executor.spin_once(timeout_sec=0.05)
        ended = time.monotonic()
        assert set(dead_at) >= reporters, dead_at
        for name in reporters:   # dead after dead_after_steps (5) missed steps, published at once
            late_report[name] = dead_at[name] - killed
        if stopping:
            table = [w2 for t, w2, _w1 in speeds if t > killed]
            bit = [w1 for t, _w2, w1 in speeds if t > killed]
            assert min(table) > -1.0 and min(bit) > -1.0, f'backspin: table {min(table):.2f}, bit {min(bit):.2f} rad/s'
            last = [abs(v) for t, v in torque if t > ended - 1.0]
            assert last and max(last) < 100.0, f'torque {max(last) if last else None} N m at the end'
            one_s = [w2 for t, w2, _w1 in speeds if killed + 1.0 < t < killed + 1.2]
            assert one_s and min(one_s) > 5.0, 'a cut, not a controlled stop: the table lost speed at once'
        elif victim != 'top_drive':
            late = [abs(v) for t, v in torque if t > killed + ramp_s + 0.5]
            assert late and max(late) < 1.0, f'torque {max(late) if late else None} N m after the ramp'
            # a ramp, not a jump: from the kill on, T2 never falls by more than twice the ramp's step per
            # tick (one top_drive/state message per tick; a lagging node catches up tick by tick)
            after = [abs(v) for t, v in torque if t > killed]
            drops = [a - b for a, b in zip(after, after[1:])]
            ramp_step = DriveParams().safe_torque_ramp * 0.01
            assert max(drops) <= 2.0 * ramp_step, f'largest drop {max(drops):.1f} N m a tick'
            assert sum(1 for d in drops if d > 0.5 * ramp_step) >= 0.5 * before / ramp_step   # it ramps down
        node.destroy_node()
    for name in reporters:   # dead after dead_after_steps (5) of its own steps without a fresh sample
        assert any('is dead: no fresh sample for 5 steps' in ln and t in ln for ln in outs[name].splitlines()
                   for t in victim_topics), outs[name]
    # ... and on /diagnostics at once (50 ms after the kill, typically); the bound leaves room for this
    # shared VM, which was seen to stall every process for ~2 s right after a SIGKILL (1 run in 5)
    assert all(v < 5.0 for v in late_report.values()), late_report


@pytest.mark.parametrize('victims', ['plant', 'top_drive', 'controller', 'plant+top_drive'])
def test_a_node_stopped_for_2_5_s_in_realtime_is_dead_then_alive_again(ros_domain, victims):
    """Realtime: SIGSTOP one node for 2.5 s (250 steps: beyond the 1 s stamp window and the 1 s of
    history its readers keep), then SIGCONT. Its subscribers declare it dead, then alive again, the twin
    runs on (its samples keep coming), and it takes its own inputs again. ``plant+top_drive``: the plant
    first (its stamps then trail ROS time by 2.5 s), then the drive (its own step then 2.5 s behind the
    plant's): each takes the other's samples again (they once refused each other's stamps for good)."""

    import rclpy
    from sensor_msgs.msg import JointState

    from drill_twin.nodes import qos
    order = victims.split('+')
    reporters = {n for v in order for t in TWIN.published_by(v) for n in TWIN.subscribers(t)}
    with _nodes_and_a_probe() as (procs, context, node, outs):
        topics = {t.name for v in order for t in TWIN.published_by(v)}
        arrivals: dict[str, list[float]] = {name: [] for name in topics}
        for name in topics:
            node.create_subscription(JointState, f'/drill/{name}',
                                     lambda _m, name=name: arrivals[name].append(time.monotonic()), qos.OBSERVER)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        end = time.monotonic() + 60
        while min(len(a) for a in arrivals.values()) < 200 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        started = {name: len(a) for name, a in arrivals.items()}
        if min(started.values()) < 200:   # the twin never ran: say why (every node's output) rather than later
            node.destroy_node()
            raise AssertionError(f'{victims} published {started} in 60 s before any stop')
        for victim in order:
            procs[victim].send_signal(signal.SIGSTOP)
            time.sleep(2.5)
            procs[victim].send_signal(signal.SIGCONT)
            resumed = time.monotonic()
            while time.monotonic() < resumed + 3.0:
                executor.spin_once(timeout_sec=0.05)
            for name, a in arrivals.items():   # it publishes again, at its rate
                assert sum(1 for t in a if t > resumed + 1.0) >= 100, (victim, name, len(a))
        node.destroy_node()
        stopping = time.time()   # from here the nodes are stopped one by one: a reader may see a peer end first
    for name in reporters:
        text = _logged_before(outs[name], stopping)
        assert 'is dead' in text and 'is alive again' in text, (name, text[-2000:])
        assert text.rindex('is alive again') > text.rindex('is dead'), (name, text[-2000:])
    # each victim takes its inputs again: its own step was stale by more than the stamp window
    for victim in order:
        mine = _logged_before(outs[victim], stopping)
        for topic in {t.name for t in TWIN.subscribed_by(victim)}:   # every input that died came back
            dead = [i for i, ln in enumerate(mine.splitlines()) if f'/drill/{topic} is dead' in ln]
            alive = [i for i, ln in enumerate(mine.splitlines()) if f'/drill/{topic} is alive again' in ln]
            assert not dead or (alive and alive[-1] > dead[-1]), (victim, topic, mine[-2000:])


def test_a_killed_recorder_leaves_all_but_the_last_second_and_repair_keeps_the_parameters(tmp_path, ros_domain):
    """Realtime, 12 s: the recorder SIGKILLed a few seconds in. Its bag, repaired, holds every step from the
    start up to at least the one the twin was at a second before the kill (chunks are closed every 0.5 s of
    wall time), and the parameter snapshot. Realtime, because a lockstep twin runs ahead of its recorder by
    as much as load makes the recorder lag (1.5 s of wall time seen beside two other processes): what the
    recorder had not received is not the recorder's loss."""
    import yaml

    from drill_twin.bag.repair import repair_bag
    scenario = replace(load_scenario(ROOT / 'scenarios' / 'paper_pi_compensation.yaml'), duration_s=12.0)
    records = with_timing(resolve(None, scenario), clock_mode='realtime')
    bag = tmp_path / 'bag'
    killed = []
    monitor_steps: list[tuple[float, int]] = []

    def kill_the_recorder() -> None:
        end = time.monotonic() + 60
        while time.monotonic() < end:
            pids = pids_with(str(tmp_path / 'run'), 'recorder')
            mcap = bag / 'bag_0.mcap'
            if pids and mcap.exists() and mcap.stat().st_size > 400_000:   # a few seconds into the run
                os.kill(pids[0], signal.SIGKILL)
                killed.append(time.monotonic())
                return
            time.sleep(0.02)

    t = threading.Thread(target=kill_the_recorder, daemon=True)
    t.start()
    records = {n: {cls: (replace(r, ack_timeout_s=5.0) if hasattr(r, 'ack_timeout_s') else r)
                   for cls, r in recs.items()} for n, recs in records.items()}
    result = run_scenario(scenario, records, tmp_path / 'run', bag_dir=bag)
    t.join(60)
    assert killed, 'the recorder was never killed'
    assert result.exit_code != 0 and any('recorder exited with signal SIGKILL' in m for m in result.messages)
    monitor_steps = result.samples[:, 0]
    repaired = repair_bag(bag)
    steps = repaired.per_topic['/drill/joint_states']
    assert steps > 100
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    snapshot = yaml.safe_load(meta['custom_data']['drill_twin.parameters'])
    assert snapshot['/drill/controller']['ros__parameters']['kp'] == 2.0
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/drill/joint_states']
        stamps = sorted(m.header.stamp.sec * 100 + m.header.stamp.nanosec / 1e7
                        for m in (reader.deserialize(raw, c.msgtype) for c, _t, raw in reader.messages(connections=conns)))
    got = [round(s - stamps[0]) for s in stamps]             # realtime: stamps on the run's 10 ms grid of ROS time
    assert got == list(range(len(got)))                      # every step from the start, none missing
    assert len(monitor_steps) > len(got)                      # the twin ran on after the kill
    at_kill = max(k for t, k in result.arrivals if t <= killed[0])
    second_before = max((k for t, k in result.arrivals if t <= killed[0] - 1.0), default=0)
    print(f'killed at step {at_kill}; a second before: {second_before}; repaired bag: {len(got)} steps')
    assert len(got) >= second_before


def test_a_second_twin_on_the_same_domain_and_namespace_is_refused_at_once(tmp_path, ros_domain, rclpy_context):
    """A twin node already runs on this domain in /drill (a realtime plant here): a run there ends
    at its start with exit 2, naming the domain, the namespace and how to separate them, instead of
    mixing the other's samples into its own (or timing out a lockstep step 30 s later)."""
    import subprocess

    import rclpy
    other = subprocess.Popen([str(BIN / 'plant')], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        # "already runs": the other plant is up in the graph before this run starts (its imports
        # can take seconds on a loaded machine, and a run that starts first sees it only later)
        probe = rclpy.create_node('probe', context=rclpy_context)
        end = time.monotonic() + 60.0
        while ('plant', '/drill') not in probe.get_node_names_and_namespaces():
            assert other.poll() is None and time.monotonic() < end, 'the other plant never came up'
            time.sleep(0.1)
        probe.destroy_node()
        scenario = replace(load_scenario(ROOT / 'scenarios' / 'paper_pi_compensation.yaml'), duration_s=60.0)
        result = run_scenario(scenario, resolve(None, scenario), tmp_path / 'run')
    finally:
        other.terminate()
        other.wait(30)
    assert result.exit_code == 2, result.messages
    text = ' '.join(result.messages)
    assert f'ROS_DOMAIN_ID={ros_domain}' in text and 'namespace /drill' in text and '--namespace' in text, text
    assert len(result.samples) < 1000, len(result.samples)   # refused at its start, not at its end
