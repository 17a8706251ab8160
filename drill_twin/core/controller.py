"""The controller device: PI speed control with model-based friction compensation (seed, Sections 3-4).

    T2_cmd = C2 Omega_ref + u,   u = k_p e + k_i z + T_lob_hat,   z = integral of e dt

e = Omega_ref - Omega1 by default (the stabilising sign); ``error_sign = -1`` gives the paper's
printed e = Omega1 - Omega_ref. The command is clamped to [torque_min, torque_max]; the
integrator stops while the command is clamped and e would push it further (anti-windup).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .device import Command, Device, Records, Signal
from .jit import device_kernel, kernel
from .plant import SPEED_BOUND, TORQUE_BOUND
from .setpoint import SetpointParams, setpoint_at
from .spec import PAPER, ParameterError, param

CONTROLLER_MODES = ('pi', 'open_loop')
ERROR_SIGNS = ('reference_minus_measured', 'paper')


@kernel
def controller_update(integral, omega1, t_lob_hat, omega_ref, dt, closed_loop, error_sign, compensate,
                      kp, ki, c2_ff, torque_min, torque_max):
    """One controller sample; returns (integral [rad], torque command [N m]).

    ``closed_loop`` False is the paper's open loop (u = 0): the command is C2 Omega_ref and the
    integrator is held.
    """
    feedforward = c2_ff * omega_ref
    if not closed_loop:
        return integral, min(torque_max, max(torque_min, feedforward))
    e = error_sign * (omega_ref - omega1)
    raw = feedforward + kp * e + ki * integral + (t_lob_hat if compensate else 0.0)
    command = min(torque_max, max(torque_min, raw))
    winding_up = (raw > torque_max and e > 0.0) or (raw < torque_min and e < 0.0)
    if not winding_up:
        integral = integral + e * dt
    return integral, command


@dataclass(frozen=True)
class ControllerParams:
    """PI speed controller with model-based friction compensation, Eq. (3) and Section 4."""

    mode: str = param('pi', '-', "'pi': T2 = C2 Omega_ref + u; 'open_loop': T2 = C2 Omega_ref (paper Fig. 5)",
                   'seed, Sections 4-5', choices=CONTROLLER_MODES, runtime=True)
    kp: float = param(2.0, 'N m s/rad', 'k_p: proportional gain', 'seed, Section 5', min=0.0, runtime=True)
    ki: float = param(9.0, 'N m/rad', 'k_i: integral gain', 'seed, Section 5', min=0.0, runtime=True)
    c2_feedforward: float = param(425.0, 'N m s/rad', 'C2 used in the feedforward C2 Omega_ref of Eq. (3)',
                               PAPER, min=0.0, runtime=True)
    error_sign: str = param('reference_minus_measured', '-',
                         "'reference_minus_measured': e = Omega_ref - Omega1 (stabilising); "
                         "'paper': e = Omega1 - Omega_ref as printed (positive feedback)",
                         'MODEL-NOTES: known problems', choices=ERROR_SIGNS, runtime=True)
    friction_compensation: bool = param(True, '-', 'add the friction estimate T_lob_hat to u', 'seed, Section 3',
                                     runtime=True)
    torque_min: float = param(-14400.0, 'N m', 'lowest torque command (anti-windup clamp)',
                           'drive: -n K_m I_max', runtime=True)
    torque_max: float = param(14400.0, 'N m', 'highest torque command (anti-windup clamp)',
                           'drive: n K_m I_max', runtime=True)

    def check(self) -> None:
        if not self.torque_min < self.torque_max:
            raise ParameterError(f'torque_min={self.torque_min!r} must be below torque_max={self.torque_max!r}')


# --- the device: x = (integral of e, T2 command, Omega_ref used), u = (Omega1, T_lob_hat),
#     p = (dt, kp, ki, C2_ff, T_min, T_max, closed_loop, error_sign, compensate, linear,
#          override_on, override_value, n, setpoint_times[n], setpoint_values[n])
OVERRIDE = 10


def pack(records: Records, dt: float) -> np.ndarray:
    c, sp = records[ControllerParams], records[SetpointParams]
    head = (dt, c.kp, c.ki, c.c2_feedforward, c.torque_min, c.torque_max, float(c.mode == 'pi'),
            -1.0 if c.error_sign == 'paper' else 1.0, float(c.friction_compensation),
            float(sp.setpoint_interpolation == 'linear'), 0.0, 0.0, float(len(sp.setpoint_times)))
    return np.array(head + tuple(sp.setpoint_times) + tuple(sp.setpoint_values))


def initial(records: Records, dt: float) -> np.ndarray:
    return np.zeros(3)


def override_setpoint(p: np.ndarray, omega_ref: float) -> None:
    """An operator's Omega_ref [rad/s]: replaces the profile from now on."""
    p[OVERRIDE] = 1.0
    p[OVERRIDE + 1] = omega_ref


@device_kernel
def update(t, x, u, p):
    """One sample at t [s] (the time of the inputs) with Omega1 = u[0], T_lob_hat = u[1]."""
    n = int(p[12])
    if p[10] != 0.0:
        ref = p[11]
    else:
        ref = setpoint_at(t, p[13:13 + n], p[13 + n:13 + 2 * n], p[9] != 0.0)
    integral, command = controller_update(x[0], u[0], u[1], ref, p[0], p[6] != 0.0, p[7], p[8] != 0.0,
                                          p[1], p[2], p[3], p[4], p[5])
    x[0] = integral
    x[1] = command
    x[2] = ref


@device_kernel
def output(x, p, y):
    y[0] = x[1]
    y[1] = x[2]


CONTROLLER = Device(
    name='controller', description='PI + friction compensation -> torque command (Eq. 3)',
    records=(ControllerParams, SetpointParams),
    inputs=('omega1', 't_lob_hat'),
    outputs=(Signal('t2_command', 'N m', 'table torque T2 demanded', TORQUE_BOUND),
             Signal('omega_ref', 'rad/s', 'speed setpoint Omega_ref used', SPEED_BOUND)),
    state=('integral', 't2_command', 'omega_ref'),
    pack=pack, initial=initial, update=update, output=output,
    commands=(Command('speed_setpoint', SetpointParams, 'setpoint_values', override_setpoint,
                      'Omega_ref [rad/s]; overrides the profile from then on'),))
