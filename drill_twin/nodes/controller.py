"""controller node: PI + friction compensation -> torque_command; listens to speed_setpoint."""
from __future__ import annotations

import math
from typing import Any

from std_msgs.msg import Float64

from ..core.config import NODE_RECORDS
from ..core.params import ControllerParams, SetpointParams, spec_of
from ..core.twin import Controller
from .base import COMMAND_QOS, TwinNode, run_node
from .messages import BIT_SPEED, ESTIMATE, TORQUE_COMMAND

SETPOINT_SPEC = spec_of(SetpointParams, 'setpoint_values')


class ControllerNode(TwinNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__('controller', NODE_RECORDS['controller'], **kwargs)
        r = self.binding.records
        self.device = Controller(r[ControllerParams], r[SetpointParams], self.timing.dt)
        self.clock_input = self.add_input('joint_states', BIT_SPEED)
        self.add_input('friction_estimate', ESTIMATE)
        self.publish_command = self.add_output('torque_command', TORQUE_COMMAND, peers=1)
        self.create_subscription(Float64, 'speed_setpoint', self.on_setpoint, COMMAND_QOS)

    def on_setpoint(self, msg: Float64) -> None:
        lo, hi = SETPOINT_SPEC.min, SETPOINT_SPEC.max
        if not (math.isfinite(msg.data) and lo <= msg.data <= hi):
            self.get_logger().warning(f'speed_setpoint {msg.data!r} refused (expected {SETPOINT_SPEC.allowed()} '
                                      f'{SETPOINT_SPEC.unit})')
            return
        self.device.override = msg.data
        self.get_logger().info(f'speed setpoint set to {msg.data:g} rad/s')

    def on_parameters_changed(self, records: dict[type, Any]) -> None:
        self.device.params = records[ControllerParams]
        if records[SetpointParams] is not self.device.profile.params:
            self.device.set_setpoint(records[SetpointParams])

    def publish_step(self, step: int, inputs: list[Any] | None) -> None:
        if inputs is not None:
            self.device.step(inputs[0], inputs[1], (step - 1) * self.period_ns * 1e-9)
        self.publish_command(step, (self.device.reference, self.device.command))


def main(args: list[str] | None = None) -> int:
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
