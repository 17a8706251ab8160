"""PI speed controller with model-based friction compensation (seed, Sections 3-4).

    T2_cmd = C2 Omega_ref + u,   u = k_p e + k_i z + T_lob_hat,   z = integral of e dt

e = Omega_ref - Omega1 by default (the stabilising sign); ``error_sign = -1`` gives the paper's
printed e = Omega1 - Omega_ref. The command is clamped to [torque_min, torque_max]; the
integrator stops while the command is clamped and e would push it further (anti-windup).
"""
from __future__ import annotations

from .jit import kernel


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
