"""friction_compensator node: T_lob_hat = T_lob(Omega1) of its own friction model."""
from __future__ import annotations

from typing import Any

from ..core.config import NODE_RECORDS
from ..core.params import FrictionParams
from ..core.twin import FrictionCompensator
from .base import TwinNode, run_node
from .messages import BIT_SPEED, FRICTION_ESTIMATE


class FrictionCompensatorNode(TwinNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__('friction_compensator', NODE_RECORDS['friction_compensator'], **kwargs)
        self.device = FrictionCompensator(self.binding.records[FrictionParams])
        self.clock_input = self.add_input('joint_states', BIT_SPEED)
        self.publish_estimate = self.add_output('friction_estimate', FRICTION_ESTIMATE, peers=1)

    def on_parameters_changed(self, records: dict[type, Any]) -> None:
        self.device.model = records[FrictionParams]

    def publish_step(self, step: int, inputs: list[Any] | None) -> None:
        estimate = self.device.estimate if inputs is None else self.device.step(inputs[0])
        self.publish_estimate(step, (estimate,))


def main(args: list[str] | None = None) -> int:
    return run_node(FrictionCompensatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
