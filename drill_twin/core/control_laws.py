"""The feedback laws of the controller device beyond the paper's PI, and the offline design of
their gains. Each law is a kernel returning the raw torque demand [N m] (before the common limit)
and says which signals it uses; none reads the true bit speed.

- soft_torque: table-speed PI tuned so that the top drive looks like a damper to the string
  (the industry's SoftSpeed / STRS idea). Uses Omega2 measured only.
- z_torque: the table speed follows the reference minus the string torque's excursion divided by
  the string's impedance (the Z-Torque idea): torsional waves reaching the top are absorbed instead
  of reflected. Uses Omega2 and T2 measured only (its own top-end torque estimate).
- lqr: state feedback, designed by LQR on the linearised string with an integrator on the bit speed
  error, plus friction compensation; on the observer's Omega1_hat, k phi_hat and T_lob_hat and the
  measured Omega2.

And the anti-windup every integrating law shares (:func:`integrate`).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .jit import kernel
from .observer import _discretise


@kernel
def soft_torque_law(integral, omega_ref, omega2, c2_ff, kp, ki):
    """T = C2 Omega_ref + kp (Omega_ref - Omega2) + ki * integral of (Omega_ref - Omega2)."""
    return c2_ff * omega_ref + kp * (omega_ref - omega2) + ki * integral


@kernel
def top_torque_estimate(omega2_hat, torque_hat, omega2, t2, dt, j2, c2, bandwidth):
    """One step of a two-state observer of the top end: J2 dOmega2/dt = T2 - C2 Omega2 - T_string, with
    T_string a random walk; both poles at -``bandwidth`` [rad/s]. Returns (Omega2_hat, T_string_hat)."""
    l1 = 2.0 * bandwidth - c2 / j2
    l2 = bandwidth * bandwidth * j2
    error = omega2 - omega2_hat
    omega2_next = omega2_hat + dt * ((t2 - c2 * omega2_hat - torque_hat) / j2 + l1 * error)
    torque_next = torque_hat - dt * l2 * error
    return omega2_next, torque_next


@kernel
def z_torque_law(omega_ref, omega2, torque_hat, torque_mean, impedance, speed_gain, c2_ff, j2):
    """Table speed target Omega_ref - (T_string - mean)/Z, followed by a stiff speed loop with the mean string
    torque as feedforward (the instantaneous estimate fed forward closes a loop through the measured T2 that
    the torque estimator itself reads: it was seen to chatter between the torque limits)."""
    target = omega_ref - (torque_hat - torque_mean) / impedance
    return torque_mean + c2_ff * target + j2 * speed_gain * (target - omega2)


@kernel
def lqr_law(integral, omega_ref, omega1_hat, string_torque_hat, omega2, t_lob_feedforward, t_lob_twist, c1, c2_ff,
            k, k_twist, k_omega1, k_omega2, k_integral):
    """Feedforward of the steady torque (C1 + C2) Omega_ref + ``t_lob_feedforward``, minus K (x - x_ref) with
    x = (twist, Omega1, Omega2, integral of Omega1 - Omega_ref), the reference twist being the one that holds
    ``t_lob_twist``; ``integral`` is that of Omega_ref - Omega1_hat (so it enters with + k_integral)."""
    twist_error = (string_torque_hat - t_lob_twist - c1 * omega_ref) / k
    feedback = k_twist * twist_error + k_omega1 * (omega1_hat - omega_ref) + k_omega2 * (omega2 - omega_ref)
    return (c1 + c2_ff) * omega_ref + t_lob_feedforward - feedback + k_integral * integral


@lru_cache(maxsize=256)
def lqr_gains(j1: float, j2: float, c1: float, c2: float, k: float, slope: float, dt: float,
              q_twist: float, q_omega1: float, q_omega2: float, q_integral: float,
              torque_scale: float) -> tuple[float, float, float, float]:
    """Discrete LQR gains for x = (twist, Omega1, Omega2, integral of Omega1 error), input T2, on the
    string linearised with friction slope ``slope`` [N m s/rad] at the bit; the weights are per unit
    squared, the input's ``1/torque_scale^2``."""
    from scipy.linalg import solve_discrete_are
    a = np.array([[0.0, -1.0, 1.0, 0.0],
                  [k / j1, -(c1 + slope) / j1, 0.0, 0.0],
                  [-k / j2, 0.0, -c2 / j2, 0.0],
                  [0.0, 1.0, 0.0, 0.0]])
    b = np.array([[0.0], [0.0], [1.0 / j2], [0.0]])
    ad, bd = _discretise(a, b, dt)
    q = np.diag([q_twist, q_omega1, q_omega2, q_integral])
    r = np.array([[1.0 / torque_scale ** 2]])
    p = solve_discrete_are(ad, bd, q, r)
    gain = np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad)[0]
    return tuple(float(g) for g in gain)


def string_impedance(j1: float, k: float) -> float:
    """sqrt(k J1) [N m s/rad]: the damping at the top that best damps the lumped string's mode."""
    return math.sqrt(k * j1)


def soft_torque_gains(j1: float, j2: float, c2: float, k: float, damping_scale: float = 1.0,
                      ki_scale: float = 1.0) -> tuple[float, float]:
    """soft_torque's (k_p [N m s/rad], k_i [N m/rad]) on a two-inertia string: C2 + k_p = damping_scale
    sqrt(k J1), k_i = ki_scale J2 k / J1 (the table's inertia cancelled at the string's mode sqrt(k/J1))."""
    return damping_scale * string_impedance(j1, k) - c2, ki_scale * j2 * k / j1


@kernel
def integrate(integral, e, raw, shortfall, dt, torque_min, torque_max, tolerance):
    """Anti-windup: integral + e dt unless the command (``raw``) or the drive (``shortfall`` = commanded
    - delivered) is saturated in the direction ``e`` pushes."""
    if (raw > torque_max and e > 0.0) or (raw < torque_min and e < 0.0):
        return integral
    if tolerance > 0.0 and ((shortfall > tolerance and e > 0.0) or (shortfall < -tolerance and e < 0.0)):
        return integral
    return integral + e * dt
