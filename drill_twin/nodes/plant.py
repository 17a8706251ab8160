"""plant node: the drillstring (Eqs. 1-2). Publishes joint_states and, in lockstep, /clock."""
from __future__ import annotations

from typing import Any

from rosgraph_msgs.msg import Clock

from ..core.config import NODE_RECORDS
from ..core.params import DrillstringParams, FrictionParams, InitialState, StartGateParams
from ..core.twin import NonFiniteStateError, Plant
from .base import EXIT_ERROR, NodeExit, TwinNode, run_node
from ..wire import encode_clock
from .messages import DELIVERED, JOINT_STATES


class PlantNode(TwinNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__('plant', NODE_RECORDS['plant'], **kwargs)
        r = self.binding.records
        self.plant = Plant(r[DrillstringParams], r[FrictionParams], r[InitialState], self.timing.dt)
        self.add_input('top_drive/state', DELIVERED)
        self.publish_joint_states = self.add_output('joint_states', JOINT_STATES, peers=3)
        self.joint_states_pub = self.publishers_[-1]
        self.gate_subscribers = r[StartGateParams].joint_states_subscribers
        self.clock_pub = self.create_publisher(Clock, '/clock', self.qos) if self.lockstep else None
        if self.clock_pub is not None:
            self.gated.append((self.clock_pub, 0))
        self.clock_listened = (self.outside_listeners(self.clock_pub) if self.bus is not None and self.clock_pub
                               else (lambda: True))

    def start_gate_open(self) -> bool:
        return super().start_gate_open() and \
            self.subscription_count(self.joint_states_pub) >= self.gate_subscribers

    def start_gate_waiting_for(self) -> str:
        if self.subscription_count(self.joint_states_pub) < self.gate_subscribers:
            return (f'{self.gate_subscribers} subscribers on {self.joint_states_pub.topic_name} '
                    f'(joint_states_subscribers; {self.subscription_count(self.joint_states_pub)} matched)')
        return super().start_gate_waiting_for()

    def publish_step(self, step: int, inputs: list[Any] | None) -> None:
        try:
            s = self.plant.sample() if inputs is None else self.plant.step(inputs[0])
        except NonFiniteStateError as exc:
            raise NodeExit(EXIT_ERROR, f'step {step}: {exc}; stopping the run') from None
        self.publish_joint_states(step, (s.phi2, s.phi1, s.omega2, s.omega1, s.t2, s.t_lob))
        if self.clock_pub is not None and self.clock_listened():
            self.clock_pub.publish(encode_clock(*divmod(step * self.period_ns, 1_000_000_000)))


def main(args: list[str] | None = None) -> int:
    return run_node(PlantNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
