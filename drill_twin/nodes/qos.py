"""rclpy QoS profiles from the interface's :class:`~drill_twin.interface.qos.Qos`, and back."""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..interface import qos as q

_HISTORY = {'keep_last': HistoryPolicy.KEEP_LAST, 'keep_all': HistoryPolicy.KEEP_ALL}
_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'volatile': DurabilityPolicy.VOLATILE, 'transient_local': DurabilityPolicy.TRANSIENT_LOCAL}


def profile(qos: q.Qos, depth: int | None = None) -> QoSProfile:
    """The rclpy profile of ``qos`` (``depth`` overrides its depth)."""
    return QoSProfile(history=_HISTORY[qos.history], depth=max(1, depth if depth is not None else qos.depth),
                      reliability=_RELIABILITY[qos.reliability], durability=_DURABILITY[qos.durability])


def of(p: QoSProfile) -> q.Qos:
    """The interface form of an rclpy profile (as a publisher offers it)."""
    pick = lambda table, value, default: next((k for k, v in table.items() if v == value), default)  # noqa: E731
    return q.Qos(pick(_HISTORY, p.history, 'keep_last'), int(p.depth), pick(_RELIABILITY, p.reliability, 'reliable'),
                 pick(_DURABILITY, p.durability, 'volatile'))


def twin(lockstep: bool) -> QoSProfile:
    return LOCKSTEP if lockstep else REALTIME


LOCKSTEP = profile(q.LOCKSTEP)
REALTIME = profile(q.REALTIME)
OBSERVER = profile(q.OBSERVER)
COMMAND = profile(q.COMMAND)
ROS_CLOCK = profile(q.ROS_CLOCK)
LATCHED = profile(q.LATCHED)
