"""The string_lqg controller: a surface-only law designed on the string's own description.

It takes the controller's place (a device of the entry point group ``drill_twin.devices``, registered by this
package itself: ``devices: {controller: string_lqg}`` in a scenario, ``controller: [string_lqg]`` in a study).
It reads the measured table speed only, knows the string file the plant runs (its StringPlantParams are the
twin's; on the two-inertia plant, strings/paper_equivalent.yaml, Table 1's string) and Table 1's rock, never
the rig's T_d. The LQG is :mod:`drill_twin.core.string_lqg`'s.

- Bring-up: from rest the string is held by static friction, far from any linearisation. soft_torque's
  speed loop (on the string's two-inertia equivalent) takes the table to max(Omega_ref, ``start_speed``) at
  ``setpoint_ramp``. Below about 3 rad/s a start from rest at Omega_ref ends in the first mode's limit
  cycle, which persists under the same law once the rig is in it; from above, walking down, the rig stays off
  it.
- Handover: while the table speed stays within ``handover_band`` of the goal, the LQG's filter runs on the
  bring-up's commands (its estimate started at the steady state there, the bias what the command says
  beyond it); after ``handover_s`` the LQG commands.
- The LQG: each sample the grid row at its reference (linearly between grid points) gives z_eq, F, K and L;
  the estimate is corrected with the measured Omega2, the command is T2_eq - K (z - z_eq) clamped to the
  torque limits, and the estimate predicted with the command sent. Its reference follows Omega_ref up at
  ``setpoint_ramp``, down at ``descent_rate``.
- Hand-back: a raw command beyond the limits for more than HAND_BACK_S (net of the time within) is a rig
  far from the linear one: the bring-up takes over again from the command last sent, now straight to
  Omega_ref (soft_torque's own behaviour there), until the setpoint changes. A setpoint of 0 (or below) is
  the soft loop's, its integral reset.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .control_laws import soft_torque_gains, soft_torque_law
from .control_laws import integrate
from .controller import CONTROLLER
from .device import Device, Records, slots
from .jit import device_kernel, kernel
from .setpoint import SetpointParams, setpoint_at
from .spec import param
from .lqg import _at, grid_points
from .string_lqg import DELAY, design_table, estimate_size, row_size
from .string_equivalent import two_inertia_equivalent
from .string_plant import StringPlantParams, string_of

SOURCE = 'chosen (docs/string.md: the string_lqg sweep)'
CELLS = 20        # springs of the design chain above its rigid bottom (20 and 10 gave the same linear verdicts)


@dataclass(frozen=True)
class StringLqgParams:
    """string_lqg's design and its limits (the limits' names are the controller's: a study's FAIR values)."""

    design_slope_scale: float = param(2.0, '-', "the design rock's friction slope where negative, as a multiple "
                                      "of Table 1's at Omega_ref", SOURCE, min=0.0, max=10.0)
    torque_weight: float = param(3000.0, 'N m', 'torque that costs as much as the bottom node turning 1 rad/s off '
                                 'Omega_ref (speeds weighted by inertia, per that node\'s)', SOURCE, min=1.0, max=1e6)
    sigma_omega2: float = param(0.05, 'rad/s', 'the measured table speed noise the filter assumes, a sample',
                                'the studies\' noise', min=1e-6, max=10.0)
    bias_rate: float = param(10.0, 'N m/s^0.5', 'random-walk rate of the torque bias on the bit', SOURCE,
                             min=0.0, max=1e6)
    grid_step: float = param(0.5, 'rad/s', 'Omega_ref step of the design grid', SOURCE, min=0.01, max=5.0)
    grid_max: float = param(15.0, 'rad/s', 'the grid reaches this Omega_ref, or the highest setpoint', SOURCE,
                            min=0.1, max=100.0)
    start_speed: float = param(4.0, 'rad/s', 'the bring-up reaches at least this table speed before the LQG '
                               'takes over', SOURCE, min=0.0, max=100.0)
    descent_rate: float = param(0.1, 'rad/s^2', 'rate at which the LQG walks its reference down to a lower '
                                'Omega_ref', SOURCE, min=1e-4, max=1e3)
    handover_band: float = param(0.05, '-', 'the table speed within this fraction of the bring-up speed ...',
                                 SOURCE, min=0.0, max=1.0)
    handover_s: float = param(5.0, 's', '... for this long: the LQG takes over', SOURCE, min=0.0, max=1e4)
    torque_min: float = param(-10000.0, 'N m', 'lowest torque command', 'studies (FAIR)', min=-1e6, max=0.0)
    torque_max: float = param(10000.0, 'N m', 'highest torque command', 'studies (FAIR)', min=0.0, max=1e6)
    setpoint_ramp: float = param(1.0, 'rad/s^2', 'largest rate of Omega_ref (0: steps)', 'studies (FAIR)',
                                 min=0.0, max=1e3)


HEAD_NAMES = ('dt', 'torque_min', 'torque_max', 'setpoint_ramp', 'linear_setpoint', 'grid_step', 'grid_points',
              'cells', 'size', 'width', 'start_speed', 'descent_rate', 'handover_band', 'handover_s', 'c2', 'soft_kp', 'soft_ki',
              'setpoint_count')
P = slots(HEAD_NAMES)
STATE_HEAD = ('integral', 't2_command', 'omega_ref', 'engaged', 'calm_s', 'saturated_s', 'target', 'detour')
assert STATE_HEAD[:3] == CONTROLLER.state[:3]   # the controller's slots: its output kernel serves
HAND_BACK_S = 1.0  # [s] the LQG's raw command beyond the limits this long (net of the time within): hand back
BRING_UP, ENGAGED = 0.0, 1.0
X = slots(STATE_HEAD)
Z = len(STATE_HEAD)     # the estimate starts here


def estimate_names(cells: int) -> tuple[str, ...]:
    return (tuple(f'twist_{i}' for i in range(cells)) + tuple(f'omega_{i}' for i in range(cells + 1))
            + ('bias',) + tuple(f'command_{i + 1}' for i in range(DELAY)))


def pack(records: Records, dt: float) -> np.ndarray:
    c, sp = records[StringLqgParams], records[SetpointParams]
    description = string_of(records[StringPlantParams])[0]
    eq = two_inertia_equivalent(description)
    soft = soft_torque_gains(eq.j1, eq.j2, eq.c2, eq.k)
    n = grid_points(c.grid_step, c.grid_max, sp.setpoint_values)
    table = design_table(description, CELLS, c.design_slope_scale, dt, c.torque_weight, c.sigma_omega2,
                         c.bias_rate, c.grid_step, n)
    head = dict(dt=dt, torque_min=c.torque_min, torque_max=c.torque_max, setpoint_ramp=c.setpoint_ramp,
                linear_setpoint=float(sp.setpoint_interpolation == 'linear'), grid_step=c.grid_step,
                grid_points=float(n), cells=float(CELLS), size=float(estimate_size(CELLS)),
                width=float(row_size(CELLS)), start_speed=c.start_speed, descent_rate=c.descent_rate,
                handover_band=c.handover_band, handover_s=c.handover_s, c2=eq.c2, soft_kp=soft[0], soft_ki=soft[1],
                setpoint_count=float(len(sp.setpoint_times)))
    assert tuple(head) == HEAD_NAMES
    return np.concatenate((tuple(head.values()), sp.setpoint_times, sp.setpoint_values, table))


def initial(records: Records, dt: float) -> np.ndarray:
    """At rest, bringing up (the estimate is set when the filter starts)."""
    return np.zeros(Z + estimate_size(CELLS))


@kernel
def _row(p, ref):
    """(start of the grid row below ``ref``, of the one above, the weight of the one above)."""
    n = int(p[P.setpoint_count])
    base = P.setpoint_count + 1 + 2 * n
    size, width = int(p[P.size]), int(p[P.width])
    top = int(p[P.grid_points])
    pos = min(max(ref / p[P.grid_step], 0.0), top - 1.0)
    i = min(int(pos), top - 2)
    return base + i * width, base + (i + 1) * width, pos - i, size


@kernel
def _toward(value, target, up, down):
    """``value`` moved toward ``target`` by at most ``up`` (rising) or ``down`` (falling)."""
    return value + min(up, max(-down, target - value))


@kernel
def _bring_up(x, u, p, target):
    """The soft speed loop (soft_torque's, on the string's equivalent) toward max(target, start_speed) (after a
    hand-back: toward the target) at setpoint_ramp; returns (raw command, whether the table speed is within handover_band of a reached goal)."""
    dt = p[P.dt]
    goal = max(target, p[P.start_speed]) if target > 0.0 and x[X.detour] != 0.0 else target
    step = p[P.setpoint_ramp] * dt
    ref = goal if step <= 0.0 else _toward(x[X.omega_ref], goal, step, step)
    e = ref - u[0]
    raw = soft_torque_law(x[X.integral], ref, u[0], p[P.c2], p[P.soft_kp], p[P.soft_ki])
    x[X.integral] = integrate(x[X.integral], e, raw, 0.0, dt, p[P.torque_min], p[P.torque_max], 0.0)
    x[X.omega_ref] = ref
    return raw, ref > 0.0 and ref == goal and abs(e) <= p[P.handover_band] * ref


@kernel
def _start(x, p, ref):
    """The estimate at the steady state at ``ref``, its bias what the command last sent says beyond it."""
    lo, hi, w, size = _row(p, ref)
    z = x[Z:Z + size]
    for j in range(size):
        z[j] = _at(p, lo, hi, w, 1 + j)
    z[size - DELAY - 1] = x[X.t2_command] - _at(p, lo, hi, w, 0)
    for j in range(DELAY):
        z[size - DELAY + j] = x[X.t2_command]


@kernel
def _correct(x, u, p, ref):
    """The estimate corrected with the measured Omega2 (in place); returns the LQG's raw command."""
    lo, hi, w, size = _row(p, ref)
    cells = int(p[P.cells])
    z = x[Z:Z + size]
    ko, lo_ = 1 + size + size * size, 1 + size + size * size + size
    innovation = u[0] - z[cells]
    for j in range(size):
        z[j] += _at(p, lo, hi, w, lo_ + j) * innovation
    command = _at(p, lo, hi, w, 0)
    for j in range(size):
        eq = _at(p, lo, hi, w, 1 + j)
        command -= _at(p, lo, hi, w, ko + j) * (z[j] - eq)
    return command


@kernel
def _predict(x, p, ref, command):
    """The estimate of the next sample (in place), ``command`` being what was sent."""
    lo, hi, w, size = _row(p, ref)
    z = x[Z:Z + size]
    d = np.empty(size)
    for j in range(size):
        d[j] = z[j] - _at(p, lo, hi, w, 1 + j)
    fo = 1 + size
    for r in range(size):
        acc = _at(p, lo, hi, w, 1 + r)
        for j in range(size):
            acc += _at(p, lo, hi, w, fo + r * size + j) * d[j]
        z[r] = acc
    z[size - DELAY] = command        # G: the command sent enters the pipe


@device_kernel
def update(t, x, u, p):
    """One sample: u = (measured Omega2,). Bring-up, then (module docstring) the LQG."""
    n = int(p[P.setpoint_count])
    times = p[P.setpoint_count + 1:P.setpoint_count + 1 + n]
    values = p[P.setpoint_count + 1 + n:P.setpoint_count + 1 + 2 * n]
    target = setpoint_at(t, times, values, p[P.linear_setpoint] != 0.0)
    dt, t_min, t_max = p[P.dt], p[P.torque_min], p[P.torque_max]
    if target != x[X.target]:                   # a new setpoint: the bring-up goes by start_speed again
        if target <= 0.0 and x[X.target] > 0.0:
            x[X.engaged], x[X.calm_s], x[X.integral] = BRING_UP, 0.0, 0.0   # to rest: the soft loop, reset
        x[X.target], x[X.detour] = target, 1.0
    if x[X.engaged] == ENGAGED:
        up = p[P.setpoint_ramp] * dt if p[P.setpoint_ramp] > 0.0 else math.inf
        x[X.omega_ref] = _toward(x[X.omega_ref], target, up, p[P.descent_rate] * dt)
        raw = _correct(x, u, p, x[X.omega_ref])
        saturated = not t_min <= raw <= t_max
        x[X.saturated_s] = x[X.saturated_s] + dt if saturated else max(0.0, x[X.saturated_s] - dt)
        if x[X.saturated_s] > HAND_BACK_S:    # far from the linear string: the bring-up again, its integral
            x[X.engaged], x[X.calm_s], x[X.saturated_s] = BRING_UP, 0.0, 0.0     # set to the last command,
            x[X.detour] = 0.0                  # straight to the target now (no new descent until it changes)
            x[X.integral] = (x[X.t2_command] - p[P.c2] * x[X.omega_ref]
                             - p[P.soft_kp] * (x[X.omega_ref] - u[0])) / p[P.soft_ki]
    if x[X.engaged] == BRING_UP:
        raw, calm = _bring_up(x, u, p, target)
        if not calm:
            x[X.calm_s] = 0.0
        else:
            if x[X.calm_s] == 0.0:
                _start(x, p, x[X.omega_ref])
            x[X.calm_s] += dt
            _correct(x, u, p, x[X.omega_ref])          # the filter runs on the bring-up's commands
            if x[X.calm_s] >= p[P.handover_s]:
                x[X.engaged], x[X.saturated_s] = ENGAGED, 0.0
    command = min(t_max, max(t_min, raw))
    if x[X.calm_s] > 0.0 or x[X.engaged] == ENGAGED:
        _predict(x, p, x[X.omega_ref], command)
    x[X.t2_command] = command


STRING_LQG = Device(
    name='string_lqg', description='surface-only LQG on a lumped model of the string file (core/string_lqg.py)',
    records=(StringLqgParams, SetpointParams, StringPlantParams),
    inputs=('omega2_measured',),
    outputs=CONTROLLER.outputs,                # the controller's place: what its topics carry
    state=STATE_HEAD + estimate_names(CELLS),
    pack=pack, initial=initial, update=update, output=CONTROLLER.output)
