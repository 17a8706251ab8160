"""The top drive's safe state when its torque command is lost (realtime, a dead input): a controlled
stop, not a torque cut.

Cutting the torque of a turning, wound-up string releases its stored torque at once: the string
spins the table (and then the bit) backwards, the *backspin* that top drives' torque-release
functions exist to prevent. So the drive falls back to a speed loop of its own:

1. **Hold, then ramp to rest.** The speed target is the table speed Omega2 at the loss, held for
   ``stop_delay_s`` (an outage shorter than that leaves the rig turning as it was, and the controller
   takes over a rig in the state it left), then falls to 0 at ``stop_deceleration``. A PI speed loop
   (``speed_loop_gain``, ``speed_loop_integral_gain``) tracks it, its integral starting at the last
   torque command used (a bumpless transfer), every command within the drive's torque limit K I_max.
2. **Release.** Once the target is 0 and the table at rest (under AT_REST) the loop holds the table
   there while its torque limit falls to 0 at ``torque_release_rate``, never above the torque the loop
   asks for (so from the torque that holds the table against the string). As the limit falls below the
   string's torque k phi, the string turns the table back, unwinding at the rate the limit falls:
   the table backs off at about torque_release_rate / k (0.4 rad/s on the paper's k = 473 N m/rad at
   the default 200 N m/s), never faster than the stored torque can push against the loop.

When the table speed is lost too (Omega2's input dead), the drive has no speed to control and ramps
its torque command to zero at ``safe_torque_ramp`` (DriveParams), as before. A fresh command ends
the safe state; the next loss starts it anew.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .device import Records
from .spec import param

AT_REST = 0.05   # [rad/s] the table is at rest: the release begins
CHOSEN = 'chosen for a controlled stop of a top drive; no source in the seed'


@dataclass(frozen=True)
class SafeStopParams:
    """The top drive's own speed loop, used only while its torque command is dead (realtime)."""

    stop_delay_s: float = param(3.0, 's', 'controlled stop: first the speed loop holds the table speed it had at '
                                'the loss for this long (a short outage then leaves the rig where it was), '
                                'then ramps it to rest', CHOSEN, min=0.0, max=3600.0)
    stop_deceleration: float = param(2.0, 'rad/s^2', 'controlled stop: the speed target falls from the table '
                                     'speed to 0 at this rate (5 s from 10 rad/s)', CHOSEN, min=0.0,
                                     min_exclusive=True, max=100.0)
    speed_loop_gain: float = param(4000.0, 'N m s/rad', 'controlled stop: proportional gain of the speed loop '
                                   '(about 2 rad/s of bandwidth on the table inertia J2 = 2122 kg m^2)', CHOSEN,
                                   min=0.0, max=1e6)
    speed_loop_integral_gain: float = param(2000.0, 'N m/rad', 'controlled stop: integral gain of the speed loop',
                                            CHOSEN, min=0.0, max=1e6)
    torque_release_rate: float = param(200.0, 'N m/s', 'controlled stop: at rest, the torque limit falls to 0 '
                                       'at this rate, releasing the string\'s wound-up torque (the table backs '
                                       'off at about this rate / string stiffness)', CHOSEN, min=0.0,
                                       min_exclusive=True, max=1e6)


class ControlledStop:
    """The safe state of one top drive: ``inputs`` gives the (torque command, Omega2) to use for a
    step in which some input is dead; ``reset`` ends the safe state (every input alive again)."""

    def __init__(self, records: Records, dt: float, torque_limit: float, command_ramp: float) -> None:
        self.p = records.get(SafeStopParams, SafeStopParams())
        self.dt = dt
        self.torque_limit = torque_limit    # [N m] K I_max
        self.command_ramp = command_ramp    # [N m/s] the ramp to zero without a speed
        self.reset()

    def reset(self) -> None:
        self.active = False
        self.held_s = 0.0       # [s] in the safe state so far
        self.target = 0.0       # [rad/s] speed target
        self.integral = 0.0     # [N m] the speed loop's integral action
        self.limit = None       # [N m] the release phase's torque limit (None before it)

    def inputs(self, newest: Sequence[float], used: Sequence[float], dead: Sequence[bool]) -> list[float]:
        """(t2_command, omega2) for this step, from the newest samples, the values ``used`` the step
        before, and which inputs are dead."""
        command, omega2 = float(used[0]), float(newest[1])
        if dead[1]:   # no speed: ramp the torque to zero, hold the speed
            step = self.command_ramp * self.dt
            return [command - min(step, max(-step, command)), float(used[1])]
        if not dead[0]:
            return [float(newest[0]), omega2]
        if not self.active:
            self.active, self.target, self.integral = True, omega2, command
        return [self._speed_loop(omega2), omega2]

    def _speed_loop(self, omega2: float) -> float:
        p, dt = self.p, self.dt
        self.held_s += dt
        if self.held_s > p.stop_delay_s:   # the hold is over: ramp to rest
            fall = p.stop_deceleration * dt
            self.target -= min(fall, max(-fall, self.target))
        error = self.target - omega2
        limit = self.torque_limit
        if self.limit is None and self.target == 0.0 and abs(omega2) < AT_REST:
            self.limit = limit   # at rest: the release begins
        if self.limit is not None:   # never above the torque that holds the table (the string's), falling
            wanted = abs(self.integral + p.speed_loop_integral_gain * error * dt + p.speed_loop_gain * error)
            self.limit = max(0.0, min(self.limit, wanted) - p.torque_release_rate * dt)
            limit = self.limit
        self.integral = min(limit, max(-limit, self.integral + p.speed_loop_integral_gain * error * dt))
        return min(limit, max(-limit, self.integral + p.speed_loop_gain * error))
