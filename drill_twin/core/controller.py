"""The controller device: the paper's PI with model-based friction compensation (seed, Sections 3-4)
and the feedback laws of :mod:`drill_twin.core.control_laws`, chosen by ``mode``.

pi (the paper's; uses the TRUE bit speed Omega1, as the paper assumes it is measured):

    T2_cmd = C2 Omega_ref + u,   u = k_p e + k_i z + T_lob_hat,   z = integral of e dt

e = Omega_ref - Omega1 by default (the stabilising sign); ``error_sign = -1`` gives the paper's
printed e = Omega1 - Omega_ref. open_loop is the paper's Fig. 5 (T2 = C2 Omega_ref). soft_torque,
z_torque, lqr (see their kernels) and lqg (:mod:`drill_twin.core.lqg`) use surface signals only.

Common to every mode: Omega_ref follows the setpoint profile at most ``setpoint_ramp`` fast; the
command is clamped to [torque_min, torque_max]; the integrator stops while the command is clamped or
the drive delivers less than asked (by more than ``saturation_tolerance``) and the error would push
further (anti-windup); it is reset when the setpoint steps to zero.
"""
from __future__ import annotations


import numpy as np

from .lqg import STATE as LQG_NAMES
from .lqg import STATE_SIZE as LQG_STATE
from .lqg import (ROCK_SCALES, grid_points, lqg_command, lqg_predict, lqg_rock, lqg_start, rock_scales, schedule,
                  steepest_fall)
from .control_laws import (integrate, lqr_gains, lqr_law, soft_torque_gains, soft_torque_law, string_impedance,
                           top_torque_estimate, z_torque_law)
from .controller_params import CONTROLLER_MODES, ERROR_SIGNS, ControllerParams
from .device import Command, Device, Records, Signal, slots
from .jit import device_kernel, kernel
from .friction import FrictionParams
from .plant import SPEED_BOUND, TORQUE_BOUND, DrillstringParams
from .setpoint import SetpointParams, setpoint_at

__all__ = ['CONTROLLER', 'CONTROLLER_MODES', 'ERROR_SIGNS', 'ControllerParams', 'controller_update']

PI, OPEN_LOOP, SOFT_TORQUE, Z_TORQUE, LQR, LQG = range(6)
FILTERING, COMMANDING = 0.5, 1.0   # lqg_engaged: its filter runs on lqr's commands, or lqg commands (0: lqr only)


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


# --- the device's vectors, by name: x (state), u (inputs, in the wiring's order), p (parameters: the HEAD
#     values below, then n, setpoint_times[n], setpoint_values[n], then lqg's gain table)
STATE = ('integral', 't2_command', 'omega_ref', 'setpoint_target', 'command_1', 'command_2', 'command_3',
         'omega2_hat', 'string_torque_top', 'string_torque_mean', 't_lob_hat_slow') + LQG_NAMES + (
             'lqg_target', 'lqg_engaged', 'lqg_calm_s')
INPUTS = ('omega1', 't_lob_hat', 'omega1_hat', 'string_torque_hat', 'omega2_measured', 't2_measured',
          'twist_rate_hat')
HEAD_NAMES = ('dt', 'kp', 'ki', 'c2_feedforward', 'torque_min', 'torque_max', 'mode', 'error_sign',
              'friction_compensation', 'linear_setpoint', 'override', 'override_value', 'setpoint_ramp',
              'saturation_tolerance', 'soft_kp', 'soft_ki', 'z_impedance', 'z_speed_gain', 'z_bandwidth',
              'z_mean_time_constant', 'j2', 'c2', 'c1', 'k', 'lqr_k_twist', 'lqr_k_omega1', 'lqr_k_omega2',
              'lqr_k_integral', 'lqr_friction_time_constant', 'lqr_twist_holds_friction', 'lqr_omega2_estimate',
              'lqg_grid_step', 'lqg_grid_points', 'lqg_handover_band', 'lqg_handover_s', 'lqg_filter_s', 'lqg_handover_step',
              'lqg_sigma2', 'lqg_q_bias', 'lqg_q_bias_min',
              'lqg_steepest_fall', 'lqg_scale_lo', 'lqg_scale_step', 'lqg_tables', 'lqg_design_scale')
X, U = slots(STATE), slots(INPUTS)
P = slots(HEAD_NAMES + ('setpoint_count',))
HEAD = len(HEAD_NAMES)


def pack(records: Records, dt: float) -> np.ndarray:
    c, sp, s = records[ControllerParams], records[SetpointParams], records[DrillstringParams]
    gains = lqr_gains(s.j1, s.j2, s.c1, s.c2, s.k, c.lqr_design_slope, dt, c.lqr_q_twist, c.lqr_q_omega1,
                      c.lqr_q_omega2, c.lqr_q_integral, c.lqr_torque_scale) if c.mode in ('lqr', 'lqg') else (0.0,) * 4
    soft = soft_torque_gains(s.j1, s.j2, s.c2, s.k, c.soft_damping_scale, c.soft_ki_scale)
    rocks = rock_scales(c.lqg_estimate_rock, c.lqg_design_t_d_scale)
    head = dict(
        dt=dt, kp=c.kp, ki=c.ki, c2_feedforward=c.c2_feedforward, torque_min=c.torque_min,
        torque_max=c.torque_max, mode=float(CONTROLLER_MODES.index(c.mode)),
        error_sign=-1.0 if c.error_sign == 'paper' else 1.0, friction_compensation=float(c.friction_compensation),
        linear_setpoint=float(sp.setpoint_interpolation == 'linear'), override=0.0, override_value=0.0,
        setpoint_ramp=c.setpoint_ramp, saturation_tolerance=c.saturation_tolerance,
        soft_kp=soft[0], soft_ki=soft[1], z_impedance=c.z_impedance_scale * string_impedance(s.j1, s.k),
        z_speed_gain=c.z_speed_gain, z_bandwidth=c.z_bandwidth, z_mean_time_constant=c.z_mean_time_constant,
        j2=s.j2, c2=s.c2, c1=s.c1, k=s.k, lqr_k_twist=gains[0], lqr_k_omega1=gains[1], lqr_k_omega2=gains[2],
        lqr_k_integral=gains[3], lqr_friction_time_constant=c.lqr_friction_time_constant,
        lqr_twist_holds_friction=float(c.lqr_twist_holds_friction), lqr_omega2_estimate=float(c.lqr_omega2_estimate),
        lqg_grid_step=c.lqg_grid_step, lqg_grid_points=float(lqg_points(c, sp)),
        lqg_handover_band=c.lqg_handover_band, lqg_handover_s=c.lqg_handover_s, lqg_filter_s=c.lqg_filter_s,
        lqg_handover_step=c.lqg_handover_step,
        lqg_sigma2=c.lqg_sigma_omega2 ** 2, lqg_q_bias=c.lqg_bias_rate ** 2 * dt,
        lqg_q_bias_min=c.lqg_bias_rate_min ** 2 * dt,
        lqg_steepest_fall=steepest_fall(FrictionParams(), c.lqg_grid_step, lqg_points(c, sp)),
        lqg_scale_lo=rocks[0], lqg_scale_step=ROCK_SCALES[2], lqg_tables=float(len(rocks)),
        lqg_design_scale=c.lqg_design_t_d_scale)
    assert tuple(head) == HEAD_NAMES
    table = lqg_table(s, c, sp, dt, rocks) if c.mode == 'lqg' else np.zeros(0)
    return np.concatenate((tuple(head.values()), (float(len(sp.setpoint_times)),), sp.setpoint_times,
                           sp.setpoint_values, table))


def lqg_points(c: ControllerParams, sp: SetpointParams) -> int:
    """Grid points of lqg's schedule: Omega_ref = 0 to lqg_grid_max, or to the profile's highest setpoint."""
    return grid_points(c.lqg_grid_step, c.lqg_grid_max, sp.setpoint_values)


def lqg_table(s: DrillstringParams, c: ControllerParams, sp: SetpointParams, dt: float,
              rocks: tuple[float, ...]) -> np.ndarray:
    """lqg's gain tables, designed on Table 1's rock with T_d scaled by ``rocks`` (:func:`rock_scales`), never
    the rig's."""
    return schedule(s, FrictionParams(), dt, c.lqg_torque_weight, c.lqg_grid_step, lqg_points(c, sp), rocks)


def initial(records: Records, dt: float) -> np.ndarray:
    return np.zeros(len(STATE))


def override_setpoint(p: np.ndarray, omega_ref: float) -> None:
    """An operator's Omega_ref [rad/s]: replaces the profile from now on."""
    p[P.override] = 1.0
    p[P.override_value] = omega_ref


@kernel
def reference(t, x, p):
    """Omega_ref used this sample: the profile (or the operator's value), rate-limited by setpoint_ramp."""
    n = int(p[P.setpoint_count])
    times = p[P.setpoint_count + 1:P.setpoint_count + 1 + n]
    values = p[P.setpoint_count + 1 + n:P.setpoint_count + 1 + 2 * n]
    target = p[P.override_value] if p[P.override] != 0.0 else \
        setpoint_at(t, times, values, p[P.linear_setpoint] != 0.0)
    if target == 0.0 and x[X.setpoint_target] != 0.0:
        x[X.integral] = 0.0                       # the setpoint stepped to zero: reset the integrator
    x[X.setpoint_target] = target
    step = p[P.setpoint_ramp] * p[P.dt]
    if step <= 0.0:
        return target
    return x[X.omega_ref] + min(step, max(-step, target - x[X.omega_ref]))


@kernel
def lqr_command(x, u, p, ref, compensate):
    """lqr's raw command [N m] (its slow friction estimate advanced in ``x``)."""
    # the observer's Omega2_hat (Omega1_hat + twist rate), or the measured one
    omega2 = u[U.omega1_hat] + u[U.twist_rate_hat] if p[P.lqr_omega2_estimate] != 0.0 else u[U.omega2_measured]
    x[X.t_lob_hat_slow] += (u[U.t_lob_hat] - x[X.t_lob_hat_slow]) * min(1.0, p[P.dt] / p[P.lqr_friction_time_constant])
    friction = x[X.t_lob_hat_slow] if compensate else 0.0
    return lqr_law(x[X.integral], ref, u[U.omega1_hat], u[U.string_torque_hat], omega2, friction,
                   friction if p[P.lqr_twist_holds_friction] != 0.0 else 0.0, p[P.c1], p[P.c2_feedforward],
                   p[P.k], p[P.lqr_k_twist], p[P.lqr_k_omega1], p[P.lqr_k_omega2], p[P.lqr_k_integral])


@kernel
def lqg_grid(p):
    """lqg's gain tables (the parameter vector after the setpoint profile), grid step [rad/s] and points, the
    lowest rock scale, the scales' step and the number of tables."""
    return (p[P.setpoint_count + 1 + 2 * int(p[P.setpoint_count]):], p[P.lqg_grid_step], int(p[P.lqg_grid_points]),
            p[P.lqg_scale_lo], p[P.lqg_scale_step], int(p[P.lqg_tables]))


@kernel
def lqg_estimate(x):
    """lqg's estimate and its covariance in the state vector."""
    return x[X.lqg_twist:X.lqg_twist + LQG_STATE]


@kernel
def lqg_mode(x, u, p, ref, lqr_error, lqr_raw, t_min, t_max):
    """lqg's (integrator error, raw command): lqr's until lqg takes over (:func:`handover`), lqg's after it,
    lqr's integrator then tracking lqg's command; back to lqr, from the command last sent, as soon as lqg's
    command leaves [t_min, t_max] or its bit speed estimate leaves the handover band: a rig far from the
    linear one it was designed on (a new handover may follow)."""
    handover(x, u, p, ref)
    if x[X.lqg_engaged] == 0.0:
        return lqr_error, lqr_raw
    candidate = lqg_command(lqg_estimate(x), lqg_grid(p), ref, u[U.omega2_measured], p[P.lqg_sigma2])
    in_band = abs(x[X.lqg_omega1] - ref) <= p[P.lqg_handover_band] * ref
    holds = in_band and t_min <= candidate <= t_max
    if x[X.lqg_engaged] == FILTERING:  # on lqr's commands, until its own holds and is near the last sent
        if x[X.lqg_calm_s] >= p[P.lqg_filter_s]:   # settled: it learns the rock from now on
            lqg_rock(lqg_estimate(x), lqg_grid(p), ref, p[P.k], p[P.c1])
        if not holds or x[X.lqg_calm_s] < p[P.lqg_filter_s] or abs(candidate - x[X.command_1]) > p[P.lqg_handover_step]:
            return lqr_error, lqr_raw    # (its early estimates stray: no hand-back while it filters)
        x[X.lqg_engaged] = COMMANDING
    if holds:
        track(x, p, candidate, lqr_raw)
        return 0.0, candidate
    x[X.lqg_engaged], x[X.lqg_calm_s] = 0.0, 0.0
    track(x, p, x[X.command_1], lqr_raw)
    return lqr_error, x[X.command_1] if p[P.lqr_k_integral] != 0.0 else lqr_raw


@kernel
def track(x, p, command, lqr_raw):
    """lqr's integrator set so that its command would be ``command`` (bumpless transfer back to lqr)."""
    if p[P.lqr_k_integral] != 0.0:
        x[X.integral] += (command - lqr_raw) / p[P.lqr_k_integral]


@kernel
def handover(x, u, p, ref):
    """Once a positive Omega_ref has reached its target and the observer's bit speed has stayed within
    lqg_handover_band of it for lqg_handover_s, lqg's estimate starts from the observer's and its filter runs
    on lqr's commands (FILTERING; lqg_calm_s then counts the time filtered); :func:`lqg_mode` lets it command
    after lqg_filter_s, once its command is within the limits and lqg_handover_step of the last sent. lqr
    again from a new setpoint target on."""
    target = x[X.setpoint_target]
    if target != x[X.lqg_target]:
        x[X.lqg_target], x[X.lqg_engaged], x[X.lqg_calm_s] = target, 0.0, 0.0
    if x[X.lqg_engaged] != 0.0:
        if x[X.lqg_engaged] == FILTERING:
            x[X.lqg_calm_s] += p[P.dt]
        return
    calm = ref > 0.0 and abs(ref - target) <= 1e-9 * max(1.0, abs(target)) and \
        abs(u[U.omega1_hat] - ref) <= p[P.lqg_handover_band] * ref
    x[X.lqg_calm_s] = x[X.lqg_calm_s] + p[P.dt] if calm else 0.0
    if x[X.lqg_calm_s] >= p[P.lqg_handover_s]:
        x[X.lqg_engaged], x[X.lqg_calm_s] = FILTERING, 0.0
        lqg_start(lqg_estimate(x), lqg_grid(p), ref, p[P.k], p[P.c1], u[U.omega1_hat], u[U.string_torque_hat],
                  u[U.twist_rate_hat], x[X.command_1], x[X.command_2], p[P.lqg_design_scale])


@device_kernel
def update(t, x, u, p):
    """One sample at t [s] (the time of the inputs, named by INPUTS)."""
    ref = reference(t, x, p)
    mode = int(p[P.mode])
    dt, t_min, t_max = p[P.dt], p[P.torque_min], p[P.torque_max]
    compensate = p[P.friction_compensation] != 0.0
    shortfall = x[X.command_3] - u[U.t2_measured]
    if mode == PI or mode == OPEN_LOOP:
        integral, command = controller_update(x[X.integral], u[U.omega1], u[U.t_lob_hat], ref, dt, mode == PI,
                                              p[P.error_sign], compensate, p[P.kp], p[P.ki], p[P.c2_feedforward],
                                              t_min, t_max)
        e = p[P.error_sign] * (ref - u[U.omega1])
        if integrate(x[X.integral], e, 0.0, shortfall, dt, t_min, t_max, p[P.saturation_tolerance]) == x[X.integral]:
            integral = x[X.integral]     # the drive is saturated: hold (off with saturation_tolerance 0)
    else:
        if mode == SOFT_TORQUE:
            e = ref - u[U.omega2_measured]
            raw = soft_torque_law(x[X.integral], ref, u[U.omega2_measured], p[P.c2_feedforward], p[P.soft_kp],
                                  p[P.soft_ki])
        elif mode == Z_TORQUE:
            x[X.omega2_hat], x[X.string_torque_top] = top_torque_estimate(
                x[X.omega2_hat], x[X.string_torque_top], u[U.omega2_measured], u[U.t2_measured], dt, p[P.j2],
                p[P.c2], p[P.z_bandwidth])
            x[X.string_torque_mean] += (x[X.string_torque_top] - x[X.string_torque_mean]) * \
                min(1.0, dt / p[P.z_mean_time_constant])
            e = 0.0
            raw = z_torque_law(ref, u[U.omega2_measured], x[X.string_torque_top], x[X.string_torque_mean],
                               p[P.z_impedance], p[P.z_speed_gain], p[P.c2_feedforward], p[P.j2])
        else:
            e = ref - u[U.omega1_hat]
            raw = lqr_command(x, u, p, ref, compensate)
            if mode == LQG:
                e, raw = lqg_mode(x, u, p, ref, e, raw, t_min, t_max)
        command = min(t_max, max(t_min, raw))
        integral = integrate(x[X.integral], e, raw, shortfall, dt, t_min, t_max, p[P.saturation_tolerance])
    if mode != LQG:
        x[X.lqg_engaged], x[X.lqg_calm_s] = 0.0, 0.0   # a later switch to lqg starts with a handover
    elif x[X.lqg_engaged] != 0.0:
        lqg_predict(lqg_estimate(x), lqg_grid(p), ref, command, p[P.lqg_q_bias], p[P.lqg_q_bias_min],
                    p[P.lqg_steepest_fall])
    x[X.integral] = integral
    x[X.command_3] = x[X.command_2]
    x[X.command_2] = x[X.command_1]
    x[X.command_1] = command
    x[X.t2_command] = command
    x[X.omega_ref] = ref


@device_kernel
def output(x, p, y):
    y[0] = x[X.t2_command]
    y[1] = x[X.omega_ref]


CONTROLLER = Device(
    name='controller', description='speed controller (paper PI + compensation, or a surface-only law) -> torque command',
    records=(ControllerParams, SetpointParams, DrillstringParams),
    inputs=INPUTS,
    outputs=(Signal('t2_command', 'N m', 'table torque T2 demanded', TORQUE_BOUND),
             Signal('omega_ref', 'rad/s', 'speed setpoint Omega_ref used (after the ramp)', SPEED_BOUND)),
    state=STATE,
    pack=pack, initial=initial, update=update, output=output,
    commands=(Command('speed_setpoint', SetpointParams, 'setpoint_values', override_setpoint,
                      'Omega_ref [rad/s]; overrides the profile from then on'),))
