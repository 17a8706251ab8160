"""twin: the four nodes composed in one process (``ros2 run drill_twin twin``).

The same nodes, names, topics and parameters as the four executables; between themselves they
pass messages in-process (:class:`~drill_twin.nodes.base.IntraProcessBus`), and everything is
still published on DDS for recorders, ``ros2 topic`` and other observers. The fast way to run
the twin over ROS when process isolation is not needed. Parameters: ``--ros-args --params-file``
as for the separate nodes (node-name keys ``/**/plant:`` etc. pick each node's part).
"""
from __future__ import annotations

from .base import run_nodes
from .controller import ControllerNode
from .friction_compensator import FrictionCompensatorNode
from .plant import PlantNode
from .top_drive import TopDriveNode

NODE_CLASSES = (PlantNode, TopDriveNode, FrictionCompensatorNode, ControllerNode)


def main(args: list[str] | None = None) -> int:
    return run_nodes(NODE_CLASSES, args, composed=True)


if __name__ == '__main__':
    raise SystemExit(main())
