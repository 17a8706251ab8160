"""Adding a device takes its own module, one wiring entry and its tests, nothing else.

The device here is defined only in this test: a first-order filter on the measured bit speed, put
between the plant and the controller (the controller reads the filtered speed). The same
definition runs in the compiled monolithic loop and as ROS nodes over DDS, and the two agree bit
for bit.
"""
from __future__ import annotations

import subprocess
import time
from dataclasses import dataclass, replace

import numpy as np

from conftest import BIN, ROOT
from drill_twin.core.device import Device, Signal
from drill_twin.core.jit import device_kernel
from drill_twin.core.spec import param
from drill_twin.core.twin import TwinConfig, run_monolithic
from drill_twin.core.wiring import TWIN, Entry, Topic, Wiring
from drill_twin.core.params import TimingParams


@dataclass(frozen=True)
class BitSpeedFilterParams:
    """First-order low-pass on the measured bit speed."""

    tau_s: float = param(0.2, 's', 'filter time constant', 'test', min=0.0, min_exclusive=True)


def pack(records, dt):
    return np.array((dt / (records[BitSpeedFilterParams].tau_s + dt),))


def initial(records, dt):
    return np.zeros(1)


@device_kernel
def update(t, x, u, p):
    x[0] = x[0] + p[0] * (u[0] - x[0])


@device_kernel
def output(x, p, y):
    y[0] = x[0]


FILTER = Device(name='bit_speed_filter', description='first-order filter of Omega1', records=(BitSpeedFilterParams,),
                inputs=('omega1',), outputs=(Signal('omega1_filtered', 'rad/s', 'filtered bit speed'),),
                state=('omega1_filtered',), pack=pack, initial=initial, update=update, output=output)

# the one wiring entry (and the topic its output travels on); the controller now reads the filtered speed
WIRING = replace(
    TWIN,
    entries=tuple(replace(e, inputs={'omega1': 'omega1_filtered'}) if e.name == 'controller' else e
                  for e in TWIN.entries) + (Entry('bit_speed_filter', 'test_adding_a_device:FILTER'),),
    topics=TWIN.topics + (Topic('bit_speed_filtered', 'bit_speed_filter', ('bit',), velocity=('omega1_filtered',)),))

SECONDS = 3.0


def records(wiring: Wiring) -> dict:
    cfg = TwinConfig(timing=TimingParams(clock_mode='lockstep', duration_s=SECONDS))
    out = cfg.device_records(TWIN)
    out['bit_speed_filter'] = {TimingParams: cfg.timing, BitSpeedFilterParams: BitSpeedFilterParams()}
    return {n: out[n] for n in wiring.names}


def test_the_wiring_connects_and_derives_the_new_topic_and_peers():
    WIRING.check()
    topic = WIRING.carrier('omega1_filtered')
    assert WIRING.subscribers(topic) == ('controller',)
    assert WIRING.subscribers(WIRING.carrier('omega1')) == ('top_drive', 'friction_compensator', 'bit_speed_filter')
    assert 'omega1_filtered' in WIRING.signals


def test_realtime_phases_put_every_device_after_its_inputs_publishers():
    # the twin: plant -> friction_compensator -> controller -> top_drive -> plant, a quarter period apart
    assert {n: TWIN.realtime_phase(n) for n in TWIN.names} == {
        'plant': 0.0, 'friction_compensator': 0.25, 'controller': 0.5, 'top_drive': 0.75}
    # the new device reads the plant only, and the controller now reads it too: fifths of the period
    assert {n: WIRING.realtime_phase(n) for n in WIRING.names} == {
        'plant': 0.0, 'friction_compensator': 0.2, 'bit_speed_filter': 0.2, 'controller': 0.4, 'top_drive': 0.6}
    # a device that waits its grace for a late input still publishes before any subscriber of its outputs ticks
    for wiring in (TWIN, WIRING):
        for topic in wiring.topics:
            if topic.publisher in wiring.names:
                for reader in wiring.subscribers(topic):
                    gap = (wiring.realtime_phase(reader) - wiring.realtime_phase(topic.publisher)) % 1.0 or 1.0
                    assert 0.0 < wiring.realtime_grace < gap, (topic.name, reader)


def test_monolithic_loop_runs_the_new_device():
    run = run_monolithic(records(WIRING), wiring=WIRING)
    plain = run_monolithic(records(TWIN))
    # the filter, computed here independently from the bit speed of the same run (Jacobi: one step late)
    a = 0.01 / (0.2 + 0.01)
    expected = np.zeros_like(run.omega1)
    for k in range(1, len(expected)):
        expected[k] = expected[k - 1] + a * (run.omega1[k - 1] - expected[k - 1])
    np.testing.assert_allclose(run.omega1_filtered, expected, rtol=0, atol=1e-12)
    assert run.omega1_filtered[-1] > 0.1
    assert np.abs(run.t2_command - plain.t2_command).max() > 1.0    # the controller sees the filtered speed


def test_the_new_device_runs_as_a_node_and_equals_the_monolithic_loop(rclpy_context):
    import rclpy
    from sensor_msgs.msg import JointState

    from drill_twin.nodes import qos
    ref = run_monolithic(records(WIRING), wiring=WIRING)
    from rosgraph_msgs.msg import Clock
    node = rclpy.create_node('observer', namespace='drill', context=rclpy_context)
    # an observer on every output (the nodes hold step 0 for it: observers:=1)
    for topic in WIRING.topics:
        node.create_subscription(JointState, topic.name, lambda _m: None, qos.OBSERVER)
    node.create_subscription(Clock, '/drill/clock', lambda _m: None, qos.OBSERVER)
    got: dict[str, dict[int, float]] = {'joint_states': {}, 'bit_speed_filtered': {}, 'torque_command': {}}
    for topic, index in (('joint_states', 1), ('bit_speed_filtered', 0), ('torque_command', 0)):
        def keep(msg, topic=topic, index=index):
            k = round((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9) * 100)
            got[topic][k] = (msg.velocity[index] if topic != 'torque_command' else msg.effort[0])
        node.create_subscription(JointState, topic, keep, qos.OBSERVER)
    code = ('import sys; sys.path.insert(0, sys.argv[1]); from test_adding_a_device import WIRING; '
            'from drill_twin.nodes.twin_runner import run_twin; '
            'sys.exit(run_twin(WIRING.names, sys.argv[:1] + sys.argv[2:], wiring=WIRING))')
    proc = subprocess.Popen([str(BIN / 'python'), '-c', code, str(ROOT / 'test'), '--ros-args',
                             '-p', 'clock_mode:=lockstep', '-p', f'duration_s:={SECONDS}', '-p', 'observers:=1'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    steps = int(SECONDS * 100) + 1
    end = time.monotonic() + 60.0
    executor = rclpy.executors.SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    try:
        while any(len(v) < steps for v in got.values()) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
    assert proc.returncode == 0, out
    assert [len(v) for v in got.values()] == [steps] * 3, out
    np.testing.assert_array_equal([got['joint_states'][k] for k in range(steps)], ref.omega1)
    np.testing.assert_array_equal([got['bit_speed_filtered'][k] for k in range(steps)], ref.omega1_filtered)
    np.testing.assert_array_equal([got['torque_command'][k] for k in range(steps)], ref.t2_command)
