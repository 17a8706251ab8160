"""The one node class of the twin: any device of the wiring table as a ROS 2 node.

Its parameters are the device's records (plus TimingParams), declared with their specs; its
subscriptions are the topics that carry its inputs, its publishers the topics that carry its
outputs, with the number of twin peers each has derived from the wiring. The wiring's clock source
(the plant) also publishes ``clock`` (``/drill/clock``) in lockstep and holds step 0 until ``joint_states_subscribers``
have matched. Device commands (``speed_setpoint``) arrive as std_msgs/Float64 and are checked
against their parameter's spec. In realtime a device with a dead input applies its safe state
(``Device.safe_state``: the top drive's controlled stop) or, without one, publishes nothing until the
input is alive again (fail-silent), so its subscribers' watchdogs see the loss too; the clock source
(the plant, everyone's time base) runs on instead, on the held input.

    ros2 run drill_twin plant            # each device's executable (drill_twin.nodes.twin_runner)
"""
from __future__ import annotations

import math
from typing import Any

from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ..core.config import node_records
from ..core.device import NonFiniteStateError
from ..core.params import StartGateParams
from ..core.spec import spec_of
from ..core.wiring import TWIN, Wiring
from ..interface.topics import CLOCK, ROS_CLOCK, profile_layout
from ..interface.wire import encode_clock
from . import qos
from .runtime import EXIT_ERROR, NodeExit
from .stepping import TwinNode


class DeviceNode(TwinNode):
    def __init__(self, name: str, wiring: Wiring = TWIN, **kwargs: Any) -> None:
        device = wiring.devices[name]
        self.is_clock_source = name == wiring.clock_source
        self.phase = wiring.realtime_phase(name)   # realtime: where in the period it ticks
        self.grace = wiring.realtime_grace         # realtime: how long it waits for a late input
        super().__init__(name, node_records(wiring)[name], wiring=wiring, **kwargs)
        self.device = device
        self.state = device.instance(self.binding.records, self.timing.dt)
        sources = wiring.sources(name)
        self.ports = []
        for topic in wiring.subscribed_by(name):
            signals = tuple(dict.fromkeys(s for s in sources if s in topic.signals))
            port = self.add_input(topic, signals, tuple(wiring.signal(s).bound for s in signals))
            self.ports.append(port)
            if topic.publisher == wiring.clock_source and self.clock_input is None:
                self.clock_input = port   # realtime: output stamps follow the clock source's samples
        # input i of the device = value j of port m
        self.picks = [next((m, p.signals.index(s)) for m, p in enumerate(self.ports) if s in p.signals)
                      for s in sources]
        self.outputs = []
        for topic in wiring.published_by(name):
            publish = self.add_output(topic, peers=len(wiring.subscribers(topic)))
            self.outputs.append((publish, [device.output_names.index(s) for s in topic.signals]))
        for command in device.commands:
            self._subscribe_command(command)
        self.profile_every = device.profile_every(self.timing.rate_hz)
        self.profile_pub = self.profile_layout = None
        if device.profile is not None:   # the lower-rate profile: awaited at the end like the stepped outputs
            self.profile_pub = self.create_publisher(JointState, device.profile_topic, self.qos)
            self.publishers_.append(self.profile_pub)
        self.gate_topic = self.publishers_[0] if self.is_clock_source else None
        self.gate_subscribers = self.binding.records[StartGateParams].joint_states_subscribers \
            if self.is_clock_source else 0
        self.clock_pub = self.create_publisher(Clock, CLOCK, self.qos) \
            if self.is_clock_source and self.lockstep else None
        # realtime, an input dead: a device without a safe state (safe_state) publishes nothing, except the
        # clock source, whose samples are everyone's time base (silent, it would strand a restarted peer's
        # stamps outside its window for good); it runs on the held input
        self.fail_silent = not self.lockstep and device.safe_state is None and not self.is_clock_source
        self.safe = None if device.safe_state is None or self.lockstep else \
            device.safe_state(self.state.records, self.timing.dt)
        self.clock_listened = lambda: True
        self.ros_clock_pub = self.ros_clock_listened = None
        if self.clock_pub is not None:
            self.gated.append((self.clock_pub, 0))
            self.publishers_.append(self.clock_pub)   # recorded: its samples must be acknowledged before exit
            if self.bus is not None:
                self.clock_listened = self.outside_listeners(self.clock_pub)
            # the ROS convention, for use_sim_time nodes: /clock, keep-last 1 (they may be best effort)
            self.ros_clock_pub = self.create_publisher(Clock, ROS_CLOCK, qos.ROS_CLOCK)
            self.ros_clock_listened = self.outside_listeners(self.ros_clock_pub)

    def _subscribe_command(self, command: Any) -> None:
        spec = spec_of(command.record, command.field)

        def on_command(msg: Float64) -> None:
            lo = -math.inf if spec.min is None else spec.min
            hi = math.inf if spec.max is None else spec.max
            if not (math.isfinite(msg.data) and lo <= msg.data <= hi):
                self.get_logger().warning(f'{command.topic} {msg.data!r} refused (expected {spec.allowed()} '
                                          f'{spec.unit})')
                return
            self.state.command(command, msg.data)
            self.get_logger().info(f'{command.topic} set to {msg.data:g} {spec.unit}')

        self.create_subscription(Float64, command.topic, on_command, qos.COMMAND)

    def _publish_profile(self, step: int) -> None:
        """The device's profile now (layout: :func:`~drill_twin.interface.topics.profile_layout`), stamped
        with the step's time."""
        positions, speeds, torques = self.device.profile(self.state.x, self.state.p)
        if self.profile_layout is None or len(self.profile_layout.name) != len(positions):
            self.profile_layout = profile_layout(positions)
        sec, nanosec = divmod(step * self.period_ns, 1_000_000_000)
        self.profile_pub.publish(self.profile_layout.encode(sec, nanosec, [*positions, *speeds, *torques]))

    def on_parameters_changed(self, records: dict[type, Any]) -> None:
        self.state.set_records(records)
        if self.safe is not None:   # new parameters: a safe state under way starts anew with them
            self.safe = self.device.safe_state(self.state.records, self.timing.dt)

    def start_gate_open(self) -> bool:
        return super().start_gate_open() and (
            self.gate_topic is None or self.subscription_count(self.gate_topic) >= self.gate_subscribers)

    def start_gate_waiting_for(self) -> str:
        if self.gate_topic is not None and self.subscription_count(self.gate_topic) < self.gate_subscribers:
            return (f'{self.gate_subscribers} subscribers on {self.gate_topic.topic_name} '
                    f'(joint_states_subscribers; {self.subscription_count(self.gate_topic)} matched)')
        return super().start_gate_waiting_for()

    def device_inputs(self, inputs: list[Any]) -> list[float]:
        """The device's input vector from one tuple per port; while a port is dead, from the device's
        safe state (given what was used the step before)."""
        u = [inputs[m][j] for m, j in self.picks]
        if self.safe is not None:
            dead = [self.ports[m].dead for m, _j in self.picks]
            if any(dead):
                return self.safe.inputs(u, self.state.u.tolist(), dead)
            if self.safe.active:
                self.safe.reset()
        return u

    def publish_step(self, step: int, inputs: list[Any] | None) -> None:
        if inputs is not None and self.fail_silent and any(p.dead for p in self.ports):
            return   # no safe state of its own: its subscribers' watchdogs take over
        if inputs is None:
            y = self.state.y
        else:
            try:
                t = (step - 1 - self.origin_step) * self.period_ns * 1e-9   # run time of the inputs' step
                y = self.state.step(t, self.device_inputs(inputs))
            except NonFiniteStateError as exc:
                raise NodeExit(EXIT_ERROR, f'step {step}: {exc}; stopping the run') from None
        values = y.tolist()
        for publish, index in self.outputs:
            publish(step, [values[i] for i in index])
        if self.profile_pub is not None and step % self.profile_every == 0:
            self._publish_profile(step)
        if self.clock_pub is not None:
            clock = encode_clock(*divmod(step * self.period_ns, 1_000_000_000))
            if self.clock_listened():
                self.clock_pub.publish(clock)
            if self.ros_clock_listened():
                self.ros_clock_pub.publish(clock)
