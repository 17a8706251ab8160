"""The twin's message layouts (sensor_msgs/JointState, SI units) and how inputs are read.

| topic                 | joints                                 | position      | velocity      | effort                 |
|-----------------------|----------------------------------------|---------------|---------------|------------------------|
| joint_states          | rotary_table, bit                      | phi2, phi1    | Omega2, Omega1| T2 applied, T_lob      |
| friction_estimate     | bit                                    |               |               | T_lob_hat              |
| torque_command        | rotary_table                           |               | Omega_ref     | T2 demanded            |
| top_drive/state       | rotary_table                           |               |               | T2 delivered           |
| top_drive/armature    | armature_current, armature_voltage     |               |               | I [A], V_m [V]         |
"""
from __future__ import annotations

from dataclasses import dataclass

from ..wire import JointStateLayout, WireError, decode_joint_state

TABLE, BIT = 'rotary_table', 'bit'
JOINT_STATES = JointStateLayout([TABLE, BIT], (2, 2, 2))
FRICTION_ESTIMATE = JointStateLayout([BIT], (0, 0, 1))
TORQUE_COMMAND = JointStateLayout([TABLE], (0, 1, 1))
DRIVE_STATE = JointStateLayout([TABLE], (0, 0, 1))
ARMATURE = JointStateLayout(['armature_current', 'armature_voltage'], (0, 0, 2))
FIELDS = ('position', 'velocity', 'effort')


@dataclass(frozen=True)
class Reading:
    """Which number an input takes from a JointState: ``field`` of joint ``joint``."""

    layout: JointStateLayout   # the layout the twin's own publisher uses (fast path)
    joint: str
    field: str

    def __post_init__(self) -> None:
        index, base = None, 0
        for f, count in zip(FIELDS, self.layout.counts):
            if f == self.field and count:
                index = base + self.layout.name.index(self.joint)
            base += count
        object.__setattr__(self, 'index', 2 + index)

    def read(self, data: bytes) -> tuple[int, int, float]:
        """(sec, nanosec, value) from serialized bytes; raises WireError if the joint is not there."""
        fast = self.layout.decode(data)
        if fast is not None:
            return fast[0], fast[1], fast[self.index]
        msg = decode_joint_state(data)
        try:
            values = getattr(msg, self.field)
            return msg.sec, msg.nanosec, values[msg.name.index(self.joint)]
        except (ValueError, IndexError):
            raise WireError(f'no {self.field} for joint {self.joint!r} (joints {list(msg.name)}, '
                            f'{len(getattr(msg, self.field))} {self.field} values)') from None


BIT_SPEED = Reading(JOINT_STATES, BIT, 'velocity')
TABLE_SPEED = Reading(JOINT_STATES, TABLE, 'velocity')
ESTIMATE = Reading(FRICTION_ESTIMATE, BIT, 'effort')
COMMAND = Reading(TORQUE_COMMAND, TABLE, 'effort')
DELIVERED = Reading(DRIVE_STATE, TABLE, 'effort')
