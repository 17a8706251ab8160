"""top_drive node: DC motor + current regulator. torque_command -> top_drive/state (T2 delivered)."""
from __future__ import annotations

from typing import Any

from ..core.config import NODE_RECORDS
from ..core.params import DriveParams
from ..core.twin import TopDrive
from .base import TwinNode, run_node
from .messages import ARMATURE, COMMAND, DRIVE_STATE, TABLE_SPEED


class TopDriveNode(TwinNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__('top_drive', NODE_RECORDS['top_drive'], **kwargs)
        self.device = TopDrive(self.binding.records[DriveParams], self.timing.dt)
        self.add_input('torque_command', COMMAND)
        self.clock_input = self.add_input('joint_states', TABLE_SPEED)
        self.publish_state = self.add_output('~/state', DRIVE_STATE, peers=1)
        self.publish_armature = self.add_output('~/armature', ARMATURE, peers=0)

    def publish_step(self, step: int, inputs: list[Any] | None) -> None:
        if inputs is not None:
            self.device.step(inputs[0], inputs[1])
        self.publish_state(step, (self.device.torque,))
        self.publish_armature(step, (self.device.current, self.device.voltage))


def main(args: list[str] | None = None) -> int:
    return run_node(TopDriveNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
