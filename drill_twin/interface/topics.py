"""Topics of the twin and how their messages decode, derived from the wiring table.

Stepped topics carry sensor_msgs/JointState samples stamped with their step's time; each wiring
:class:`~drill_twin.core.wiring.Topic` says which signal travels in which field of which joint.
:func:`decode` is the one way a JointState becomes numbers: the twin's own layout takes a fast
path (fixed offsets), any other publisher's message (other joint order, extra joints) the generic one.
"""
from __future__ import annotations

from functools import lru_cache

from ..core.wiring import PLANT_MODELS, TWIN, Topic, Wiring
from .wire import JointStateLayout, WireError, decode_joint_state

JOINT_STATE = 'sensor_msgs/msg/JointState'
CLOCK = 'clock'   # inside the twin's namespace (/drill/clock): recorded; two lockstep twins never mix
ROS_CLOCK = '/clock'   # the same samples, while anyone subscribes, for use_sim_time nodes (not recorded)
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
FLOAT64 = 'std_msgs/msg/Float64'
UINT64 = 'std_msgs/msg/UInt64'
INPUT_MISSES = 'input_misses'   # per node: inputs held for lack of a fresh sample (realtime)
RUN_START = 'run_start'   # realtime: the ROS time of the run's step 0, from the clock source, latched
TIME_TYPE = 'builtin_interfaces/msg/Time'
WALL_CLOCK_FROM_S = 946_684_800   # 2000-01-01: a later stamp is ROS (wall) time (realtime), an earlier one simulation time


def profile_layout(positions) -> JointStateLayout:
    """The layout of a device's profile message: one joint ``md_<metres>`` per point; position = where the
    point is [m], velocity = its speed [rad/s], effort = its torque [N m]."""
    return JointStateLayout([f'md_{m:.1f}' for m in positions], (len(positions),) * 3)


@lru_cache(maxsize=None)
def layout(topic: Topic) -> JointStateLayout:
    """The layout the twin's own publisher writes on ``topic``."""
    return JointStateLayout(list(topic.joints), topic.counts)


class Decoder:
    """Decodes ``topic``'s messages into (sec, nanosec, *values of ``signals``) (default: all of the
    topic's, in message order); raises WireError when the bytes are no JointState or lack a signal."""

    def __init__(self, topic: Topic, signals: tuple[str, ...] | None = None) -> None:
        self.topic = topic
        self.signals = topic.signals if signals is None else tuple(signals)
        self.layout = layout(topic)
        self.index = [2 + topic.signals.index(s) for s in self.signals]
        self.everything = self.signals == topic.signals
        self.slots = [topic.slot(s) for s in self.signals]   # (field, joint) of each signal

    def __call__(self, data: bytes) -> tuple:
        fast = self.layout.decode(data)
        if fast is not None:
            return fast if self.everything else (fast[0], fast[1], *[fast[i] for i in self.index])
        msg = decode_joint_state(data, matched=True)
        values = []
        for field, joint in self.slots:
            carried = getattr(msg, field)
            try:
                values.append(carried[msg.name.index(joint)])
            except (ValueError, IndexError):
                raise WireError('no %s for joint %r (joints %r, %d %s values)',
                                field, joint, msg.name, len(carried), field) from None
        return (msg.sec, msg.nanosec, *values)


def decode(topic: Topic, data: bytes, signals: tuple[str, ...] | None = None) -> tuple:
    """One message of ``topic`` through a :class:`Decoder`."""
    return Decoder(topic, signals)(data)


def clock_topic(names) -> str | None:
    """The twin's clock among a bag's topic names: ``<namespace>/clock``, else ``/clock`` (bags from
    before 2026-12-15 hold only that; ``ros2 bag record -a`` holds both)."""
    own = sorted(n for n in names if n.endswith('/' + CLOCK) and n != ROS_CLOCK)
    return own[0] if own else (ROS_CLOCK if ROS_CLOCK in names else None)


def recorded_topics(wiring: Wiring = TWIN) -> dict[str, tuple[str, bool]]:
    """Every topic a recording holds (relative to the namespace) -> (type, stepped)."""
    out = {t.name: (JOINT_STATE, True) for t in wiring.topics}
    out[CLOCK] = (CLOCK_TYPE, True)
    for device in wiring.devices.values():
        for command in device.commands:
            out[command.topic] = (FLOAT64, False)
    for name in wiring.names:
        out[f'{name}/{INPUT_MISSES}'] = (UINT64, False)
    for w in (wiring, *PLANT_MODELS.values()):   # a device's profile, of whichever plant model runs
        for device in w.devices.values():
            if device.profile is not None:
                out[device.profile_topic] = (JOINT_STATE, False)
    return out


def series(wiring: Wiring = TWIN) -> dict[str, Topic]:
    """Topic-name suffix ('/joint_states', ...) -> the topic, for reading runs back."""
    return {'/' + t.name: t for t in wiring.topics}
