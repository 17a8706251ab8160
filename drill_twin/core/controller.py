"""The controller device: the paper's PI with model-based friction compensation (seed, Sections 3-4)
and the feedback laws of :mod:`drill_twin.core.control_laws`, chosen by ``mode``.

pi (the paper's; uses the TRUE bit speed Omega1, as the paper assumes it is measured):

    T2_cmd = C2 Omega_ref + u,   u = k_p e + k_i z + T_lob_hat,   z = integral of e dt

e = Omega_ref - Omega1 by default (the stabilising sign); ``error_sign = -1`` gives the paper's
printed e = Omega1 - Omega_ref. open_loop is the paper's Fig. 5 (T2 = C2 Omega_ref). soft_torque,
z_torque and lqr use surface signals only (see their kernels).

Common to every mode: Omega_ref follows the setpoint profile at most ``setpoint_ramp`` fast; the
command is clamped to [torque_min, torque_max]; the integrator stops while the command is clamped or
the drive delivers less than asked (by more than ``saturation_tolerance``) and the error would push
further (anti-windup); it is reset when the setpoint steps to zero.
"""
from __future__ import annotations

import numpy as np

from .control_laws import (lqr_gains, lqr_law, soft_torque_law, string_impedance, top_torque_estimate,
                           z_torque_law)
from .controller_params import CONTROLLER_MODES, ERROR_SIGNS, ControllerParams
from .device import Command, Device, Records, Signal
from .jit import device_kernel, kernel
from .plant import SPEED_BOUND, TORQUE_BOUND, DrillstringParams
from .setpoint import SetpointParams, setpoint_at

__all__ = ['CONTROLLER', 'CONTROLLER_MODES', 'ERROR_SIGNS', 'ControllerParams', 'controller_update']

PI, OPEN_LOOP, SOFT_TORQUE, Z_TORQUE, LQR = range(5)


@kernel
def controller_update(integral, omega1, t_lob_hat, omega_ref, dt, closed_loop, error_sign, compensate,
                      kp, ki, c2_ff, torque_min, torque_max):
    """One sample of the paper's PI; returns (integral [rad], torque command [N m]).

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


@kernel
def integrate(integral, e, raw, shortfall, dt, torque_min, torque_max, tolerance):
    """Anti-windup: integral + e dt unless the command (``raw``) or the drive (``shortfall`` = commanded
    - delivered) is saturated in the direction ``e`` pushes."""
    if (raw > torque_max and e > 0.0) or (raw < torque_min and e < 0.0):
        return integral
    if tolerance > 0.0 and ((shortfall > tolerance and e > 0.0) or (shortfall < -tolerance and e < 0.0)):
        return integral
    return integral + e * dt


# --- the device: x = (integral, T2 command, Omega_ref used, profile value, command k-1, k-2, k-3,
#     Omega2_hat and T_string_hat of z_torque, T_string mean, T_lob_hat low-passed for lqr), u = see inputs,
#     p = HEAD values (below), n, setpoint_times[n], setpoint_values[n]
OVERRIDE = 10
HEAD = 31


def pack(records: Records, dt: float) -> np.ndarray:
    c, sp, s = records[ControllerParams], records[SetpointParams], records[DrillstringParams]
    gains = lqr_gains(s.j1, s.j2, s.c1, s.c2, s.k, c.lqr_design_slope, dt, c.lqr_q_twist, c.lqr_q_omega1,
                      c.lqr_q_omega2, c.lqr_q_integral, c.lqr_torque_scale) if c.mode == 'lqr' else (0.0,) * 4
    head = (dt, c.kp, c.ki, c.c2_feedforward, c.torque_min, c.torque_max, float(CONTROLLER_MODES.index(c.mode)),
            -1.0 if c.error_sign == 'paper' else 1.0, float(c.friction_compensation),
            float(sp.setpoint_interpolation == 'linear'), 0.0, 0.0, c.setpoint_ramp, c.saturation_tolerance,
            c.soft_damping_scale * string_impedance(s.j1, s.k) - s.c2, c.soft_ki_scale * s.j2 * s.k / s.j1,
            c.z_impedance_scale * string_impedance(s.j1, s.k), c.z_speed_gain, c.z_bandwidth, c.z_mean_time_constant,
            s.j2, s.c2, s.c1, s.k, *gains, c.lqr_friction_time_constant, float(c.lqr_twist_holds_friction), float(c.lqr_omega2_estimate))
    assert len(head) == HEAD
    return np.array(head + (float(len(sp.setpoint_times)),) + tuple(sp.setpoint_times) + tuple(sp.setpoint_values))


def initial(records: Records, dt: float) -> np.ndarray:
    return np.zeros(11)


def override_setpoint(p: np.ndarray, omega_ref: float) -> None:
    """An operator's Omega_ref [rad/s]: replaces the profile from now on."""
    p[OVERRIDE] = 1.0
    p[OVERRIDE + 1] = omega_ref


@kernel
def reference(t, x, p):
    """Omega_ref used this sample: the profile (or the operator's value), rate-limited by p[12]."""
    n = int(p[HEAD])
    target = p[OVERRIDE + 1] if p[OVERRIDE] != 0.0 else \
        setpoint_at(t, p[HEAD + 1:HEAD + 1 + n], p[HEAD + 1 + n:HEAD + 1 + 2 * n], p[9] != 0.0)
    if target == 0.0 and x[3] != 0.0:
        x[0] = 0.0                       # the setpoint stepped to zero: reset the integrator
    x[3] = target
    step = p[12] * p[0]
    if step <= 0.0:
        return target
    return x[2] + min(step, max(-step, target - x[2]))


@device_kernel
def update(t, x, u, p):
    """One sample at t [s] (the time of the inputs); u = (Omega1, T_lob_hat, Omega1_hat, k phi_hat,
    Omega2 measured, T2 measured, twist rate estimate)."""
    ref = reference(t, x, p)
    mode = int(p[6])
    dt, t_min, t_max = p[0], p[4], p[5]
    shortfall = x[6] - u[5]
    if mode == PI or mode == OPEN_LOOP:
        integral, command = controller_update(x[0], u[0], u[1], ref, dt, mode == PI, p[7], p[8] != 0.0,
                                              p[1], p[2], p[3], t_min, t_max)
        if integrate(x[0], p[7] * (ref - u[0]), 0.0, shortfall, dt, t_min, t_max, p[13]) == x[0]:
            integral = x[0]              # the drive is saturated: hold (off with saturation_tolerance 0)
    else:
        if mode == SOFT_TORQUE:
            e = ref - u[4]
            raw = soft_torque_law(x[0], ref, u[4], p[3], p[14], p[15])
        elif mode == Z_TORQUE:
            x[7], x[8] = top_torque_estimate(x[7], x[8], u[4], u[5], dt, p[20], p[21], p[18])
            x[9] += (x[8] - x[9]) * min(1.0, dt / p[19])
            e = 0.0
            raw = z_torque_law(ref, u[4], x[8], x[9], p[16], p[17], p[3], p[20])
        else:
            e = ref - u[2]
            omega2 = u[2] + u[6] if p[HEAD - 1] != 0.0 else u[4]   # the observer's Omega2_hat, or the raw one
            x[10] += (u[1] - x[10]) * min(1.0, dt / p[HEAD - 3])   # T_lob_hat, low-passed
            raw = lqr_law(x[0], ref, u[2], u[3], omega2, x[10] if p[8] != 0.0 else 0.0,
                          x[10] if p[8] != 0.0 and p[HEAD - 2] != 0.0 else 0.0, p[22], p[3], p[23], p[24], p[25],
                          p[26], p[27])
        command = min(t_max, max(t_min, raw))
        integral = integrate(x[0], e, raw, shortfall, dt, t_min, t_max, p[13])
    x[0] = integral
    x[6] = x[5]
    x[5] = x[4]
    x[4] = command
    x[1] = command
    x[2] = ref


@device_kernel
def output(x, p, y):
    y[0] = x[1]
    y[1] = x[2]


CONTROLLER = Device(
    name='controller', description='speed controller (paper PI + compensation, or a surface-only law) -> torque command',
    records=(ControllerParams, SetpointParams, DrillstringParams),
    inputs=('omega1', 't_lob_hat', 'omega1_hat', 'string_torque_hat', 'omega2_measured', 't2_measured',
            'twist_rate_hat'),
    outputs=(Signal('t2_command', 'N m', 'table torque T2 demanded', TORQUE_BOUND),
             Signal('omega_ref', 'rad/s', 'speed setpoint Omega_ref used (after the ramp)', SPEED_BOUND)),
    state=('integral', 't2_command', 'omega_ref', 'setpoint_target', 'command_1', 'command_2', 'command_3',
           'omega2_hat', 'string_torque_top', 'string_torque_mean', 't_lob_hat_slow'),
    pack=pack, initial=initial, update=update, output=output,
    commands=(Command('speed_setpoint', SetpointParams, 'setpoint_values', override_setpoint,
                      'Omega_ref [rad/s]; overrides the profile from then on'),))
