"""A recorded run as numpy arrays, read from a bag (the twin's topics, by name suffix)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..bag.reader import Bag, BagError, open_bag
from ..nodes.messages import ARMATURE, DRIVE_STATE, FRICTION_ESTIMATE, JOINT_STATES, TORQUE_COMMAND
from ..wire import JointStateLayout, WireError, decode_joint_state

# suffix -> (layout, column names after t)
SERIES: dict[str, tuple[JointStateLayout, tuple[str, ...]]] = {
    '/joint_states': (JOINT_STATES, ('phi2', 'phi1', 'omega2', 'omega1', 't2_applied', 't_lob')),
    '/friction_estimate': (FRICTION_ESTIMATE, ('t_lob_hat',)),
    '/torque_command': (TORQUE_COMMAND, ('omega_ref', 't2_command')),
    '/top_drive/state': (DRIVE_STATE, ('t2_delivered',)),
    '/top_drive/armature': (ARMATURE, ('current', 'voltage')),
}


@dataclass
class Series:
    topic: str
    t: np.ndarray                          # sample (header) time [s]
    columns: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class Recording:
    """A run: one Series per twin topic found; ``joint_states`` is always there."""

    path: Path
    series: dict[str, Series]

    @property
    def name(self) -> str:
        return self.path.stem if self.path.is_file() else self.path.name

    def __getitem__(self, key: str) -> Series:
        return self.series[key]

    @property
    def joint_states(self) -> Series:
        return self.series['/joint_states']

    def reference_at_joint_states(self) -> np.ndarray:
        """Omega_ref on the joint_states time base (from torque_command; nan where unknown)."""
        js = self.joint_states
        cmd = self.series.get('/torque_command')
        if cmd is None or not len(cmd.t):
            return np.full_like(js.t, np.nan)
        # the command stamped k used the reference at t_(k-1): shift it back one sample
        t_used = cmd.t - (cmd.t[1] - cmd.t[0] if len(cmd.t) > 1 else 0.0)
        return np.interp(js.t, t_used, cmd.columns['omega_ref'])


def _decode(layout: JointStateLayout, data: bytes, names: tuple[str, ...]) -> tuple:
    fast = layout.decode(data)
    if fast is not None:
        return fast
    msg = decode_joint_state(data)
    values = [*msg.position, *msg.velocity, *msg.effort]
    if len(values) != len(names):
        raise WireError(f'{len(values)} values where {len(names)} were expected ({", ".join(names)})')
    return (msg.sec, msg.nanosec, *values)


def read_recording(path: str | Path) -> Recording:
    """Read a twin bag; raises BagError (naming the file) when it is not one."""
    bag: Bag = open_bag(path)
    wanted: dict[str, tuple[JointStateLayout, tuple[str, ...]]] = {}
    for suffix, spec in SERIES.items():
        topic = bag.find(suffix)
        if topic is not None:
            if topic.type != 'sensor_msgs/msg/JointState':
                raise BagError(f'{bag.path}: {topic.name} is {topic.type}, expected sensor_msgs/msg/JointState')
            wanted[topic.name] = spec
    js = bag.find('/joint_states')
    if js is None:
        raise BagError(f"{bag.path}: no twin topics (no */joint_states among {sorted(bag.topics) or 'no topics'})")
    rows: dict[str, list[tuple]] = {name: [] for name in wanted}
    for topic, _log_time, data in bag.raw_messages(set(wanted)):
        layout, names = wanted[topic]
        try:
            rows[topic].append(_decode(layout, data, names))
        except WireError as exc:
            raise BagError(f'{bag.path}: a message on {topic} does not decode: {exc}') from None
    series = {}
    for topic, (_, names) in wanted.items():
        arr = np.array(rows[topic], dtype=float).reshape(-1, 2 + len(names))
        order = np.argsort(arr[:, 0] * 1e9 + arr[:, 1], kind='stable')
        arr = arr[order]
        suffix = next(s for s in SERIES if topic.endswith(s))
        series[suffix] = Series(topic, arr[:, 0] + arr[:, 1] * 1e-9, {n: arr[:, 2 + i] for i, n in enumerate(names)})
    if not len(series['/joint_states'].t):
        raise BagError(f'{bag.path}: {js.name} holds no messages')
    return Recording(Path(path), series)
