"""Bags, checked with an independent reader (rosbags): written, recorded live, repaired, refused."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from conftest import BIN, ROOT, pids_with, started
from drill_twin.bag.reader import BagError, open_bag
from drill_twin.bag.repair import repair_bag
from drill_twin.bag.writer import BagExistsError, BagWriter
from drill_twin.interface.qos import qos_profile
from drill_twin.core.config import load_scenario, resolve
from drill_twin.processes.launcher import run_scenario
from drill_twin.core.wiring import TWIN
from drill_twin.interface.topics import layout
from drill_twin.interface.wire import encode_clock

JOINT_STATES = layout(TWIN.carrier('omega1'))

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
QOS = [qos_profile('keep_last', 2000, 'reliable', 'transient_local')]
STEPPED = ('/drill/joint_states', '/drill/measurements', '/drill/friction_estimate', '/drill/torque_command', '/drill/top_drive/state',
           '/drill/top_drive/armature', '/drill/clock')


def read_with_rosbags(path: Path) -> tuple[dict[str, int], dict[str, list]]:
    counts: dict[str, int] = {}
    msgs: dict[str, list] = {}
    with Reader(path) as reader:
        for conn, _t, raw in reader.messages():
            msg = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            msgs.setdefault(conn.topic, []).append(msg)
        assert reader.message_count == sum(counts.values())
    return counts, msgs


def metadata_counts(bag_dir: Path) -> dict[str, int]:
    info = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['message_count'] == sum(t['message_count'] for t in info['topics_with_message_count'])
    return {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']}


def synthetic_bag(bag_dir: Path, n: int = 3000) -> Path:
    w = BagWriter(bag_dir)
    js = w.add_topic('/drill/joint_states', 'sensor_msgs/msg/JointState', QOS)
    clock = w.add_topic('/clock', 'rosgraph_msgs/msg/Clock', QOS)
    for k in range(n):
        sec, nsec = divmod(k * 10_000_000, 1_000_000_000)
        w.write(js, JOINT_STATES.encode(sec, nsec, [float(k), 0.0, 1.0, 2.0, 3.0, 4.0]), k * 10_000_000, 1)
        w.write(clock, encode_clock(sec, nsec), k * 10_000_000, 1)
    w.close({'note': 'synthetic'})
    return bag_dir


def test_written_bag_reads_back_in_rosbags(tmp_path):
    bag = synthetic_bag(tmp_path / 'syn')
    for path in (bag, bag / 'syn_0.mcap'):
        counts, msgs = read_with_rosbags(path)
        assert counts == {'/drill/joint_states': 3000, '/clock': 3000}
        assert [m.position[0] for m in msgs['/drill/joint_states']] == [float(k) for k in range(3000)]
        assert msgs['/clock'][-1].clock.sec == 29
    assert metadata_counts(bag) == {'/drill/joint_states': 3000, '/clock': 3000}
    with pytest.raises(BagExistsError):
        BagWriter(bag)


def record(tmp_path: Path, body: str, name: str):
    path = tmp_path / f'{name}.yaml'
    path.write_text(f'scenario:\n  name: {name}\n' + body)
    s = load_scenario(path)
    bag = tmp_path / 'bags' / name
    result = run_scenario(s, resolve(ROOT / 'config' / 'twin.yaml', s), tmp_path / 'logs' / name, bag_dir=bag)
    assert result.exit_code == 0, result.messages
    return bag, result


@pytest.mark.parametrize('rate_hz, seconds', [(100.0, 8.0), (1000.0, 1.5)])
def test_recorded_run_holds_every_message_of_every_step(tmp_path, ros_domain, rate_hz, seconds):
    bag, result = record(tmp_path, f'  duration_s: {seconds}\n  clock_mode: lockstep\n  rate_hz: {rate_hz}\n', 'rec')
    steps = int(round(seconds * rate_hz)) + 1
    expected = {t: steps for t in STEPPED}
    assert metadata_counts(bag) == expected
    for path in (bag, bag / 'rec_0.mcap'):
        counts, msgs = read_with_rosbags(path)
        assert counts == expected
    stamps = [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for m in msgs['/drill/joint_states']]
    assert stamps == [k * int(round(1e9 / rate_hz)) for k in range(steps)]
    omega1 = np.array([m.velocity[1] for m in msgs['/drill/joint_states']])
    np.testing.assert_array_equal(omega1, result.samples[:, 4])       # what the monitor saw, bit for bit
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    params = yaml.safe_load(info['custom_data']['drill_twin.parameters'])
    assert set(params) == {'/drill/plant', '/drill/top_drive', '/drill/friction_compensator', '/drill/controller'}
    assert params['/drill/plant']['ros__parameters']['j1'] == 374.0
    assert params['/drill/controller']['ros__parameters']['kp'] == 2.0


def test_existing_bag_is_refused_by_the_recorder_and_stepped_around_by_run(tmp_path, ros_domain):
    bag = synthetic_bag(tmp_path / 'taken')
    r = subprocess.run([str(BIN / 'recorder'), '--ros-args', '-p', f'bag_dir:={bag}'], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and 'exists there already (replace it with -p overwrite:=true' in r.stderr
    scen = tmp_path / 's.yaml'
    scen.write_text('scenario:\n  name: taken\n  duration_s: 1.0\n  clock_mode: lockstep\n')
    r = subprocess.run([str(BIN / 'drill-twin'), 'run', str(scen), '--bag-dir', str(tmp_path),
                        '--log-dir', str(tmp_path / 'logs')], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and 'this run is taken-2' in r.stdout, r.stderr   # a new numbered run beside it
    assert metadata_counts(tmp_path / 'taken-2')['/drill/joint_states'] == 101   # steps 0..100 of 1 s at 100 Hz
    assert metadata_counts(bag) == {'/drill/joint_states': 3000, '/clock': 3000}   # nothing was lost


def test_killed_recorder_leaves_a_bag_that_repair_rebuilds(tmp_path, ros_domain):
    scen = tmp_path / 'long.yaml'
    scen.write_text('scenario:\n  name: long\n  duration_s: 3600.0\n  clock_mode: lockstep\n')
    logs = tmp_path / 'logs'
    proc = subprocess.Popen([str(BIN / 'drill-twin'), 'run', str(scen), '--bag-dir', str(tmp_path / 'bags'),
                             '--log-dir', str(logs), '--quiet'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    mcap = tmp_path / 'bags' / 'long' / 'long_0.mcap'
    try:
        end = time.monotonic() + 120
        while (not mcap.exists() or mcap.stat().st_size < 3 * 768 * 1024) and time.monotonic() < end:
            time.sleep(0.1)
        assert mcap.exists() and mcap.stat().st_size >= 3 * 768 * 1024, 'the recorder wrote no chunks'
        pids = pids_with(str(logs), 'recorder')
        assert pids, f'no process recorder with {logs}'
        os.kill(pids[0], signal.SIGKILL)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)
    bag = tmp_path / 'bags' / 'long'
    assert not (bag / 'metadata.yaml').exists()
    with pytest.raises(BagError, match='repair'):
        open_bag(bag)
    result = repair_bag(bag)
    assert result.messages > 0
    counts, msgs = read_with_rosbags(bag)
    assert counts == metadata_counts(bag) == result.per_topic
    assert read_with_rosbags(bag / 'long_0.mcap')[0] == counts
    assert (bag / 'long_0.mcap.orig').exists()
    for topic in STEPPED[:-1]:      # every stepped topic is a gapless run of steps from step 0
        k = [(m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec) // 10_000_000 for m in msgs[topic]]
        assert k == list(range(len(k))) and len(k) > 100, topic


def test_quick_reader_yields_what_rosbags_reads(tmp_path):
    bag = synthetic_bag(tmp_path / 'quick', n=5000)
    ours: dict[str, list[bytes]] = {}
    for topic, _t, data in open_bag(bag).raw_messages({'/drill/joint_states', '/clock'}):
        ours.setdefault(topic, []).append(data)
    theirs: dict[str, list[bytes]] = {}
    with Reader(bag) as reader:
        for conn, _t, raw in reader.messages():
            theirs.setdefault(conn.topic, []).append(bytes(raw))
    assert ours == theirs and len(ours['/clock']) == 5000


def test_a_sample_delivered_twice_is_recorded_once_and_counted(tmp_path, rclpy_context):
    """Seen once in CI (a lockstep run with the recorder stopped 3 s): DDS handed the recorder step 0 of
    torque_command a second time, 9.6 s later, byte for byte. The recorder writes a step's sample once and
    counts a second identical copy in metadata.yaml; a different sample with the same stamp is recorded (once)."""
    import rclpy
    from sensor_msgs.msg import JointState
    from drill_twin.nodes import qos
    bag = tmp_path / 'bag'
    node = rclpy.create_node('twin_stand_in', namespace='/drill', context=rclpy_context)
    with started([str(BIN / 'recorder'), '--ros-args', '-p', f'bag_dir:={bag}', '-p', 'clock_mode:=lockstep',
                  '-p', 'duration_s:=0.02', '-p', 'complete_topics:=joint_states', '-p', 'parameter_nodes:=""',
                  '-r', '__ns:=/drill']) as rec:
        pub = node.create_publisher(JointState, 'joint_states', qos.LOCKSTEP)
        end = time.monotonic() + 60
        while pub.get_subscription_count() < 1:
            assert rec.poll() is None and time.monotonic() < end, rec.communicate()[0]
            time.sleep(0.05)
        topic = next(t for t in TWIN.topics if t.name == 'joint_states')
        js, n = layout(topic), len(topic.signals)
        sample = {k: js.encode(0, k * 10_000_000, [float(k)] * n) for k in range(3)}
        other = js.encode(0, 10_000_000, [-1.0] * n)   # not the twin's sample of step 1: recorded (once)
        for data in (sample[0], sample[0], sample[1], other, other, sample[2]):
            pub.publish(data)
        out, _ = rec.communicate(timeout=60)
    node.destroy_node()
    assert rec.returncode == 0, out
    assert metadata_counts(bag)['/drill/joint_states'] == 4   # steps 0, 1 (twice: different samples), 2
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert yaml.safe_load(info['custom_data']['drill_twin.duplicates']) == {'/drill/joint_states': 2}
    assert '/drill/joint_states: 2 samples arrived twice' in out
