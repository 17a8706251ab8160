"""DC motor at the rotary table with a current-regulating drive (top drive).

    L dI/dt + R I + K Omega2 = V_m,   T2 = K I,   K = n K_m

The drive turns a torque command into a current reference I_ref = T_cmd / K (limited to
+-I_max) and regulates the armature current: while the voltage it needs stays within +-V_max,
the current follows I_ref as a first-order lag with time constant tau_i (back-EMF and R I
compensated); when it would need more, V_m sits at the limit and the motor's own electrical
dynamics act. The regulator re-decides which case holds at its own rate (current_loop_rate_hz);
between decisions each case is solved exactly, with Omega2 held at its last sample.
"""
from __future__ import annotations

import math

from .jit import kernel


@kernel
def drive_advance(current, torque_command, omega2, dt, k_t, r, l, v_max, i_max, tau_i, loop_rate_hz):
    """Advance the armature current [A] over ``dt`` [s]; returns (current, voltage [V]).

    ``k_t`` is K = n K_m [N m/A] at the table; ``omega2`` [rad/s] is held over the step.
    """
    i_ref = min(i_max, max(-i_max, torque_command / k_t))
    n_sub = max(1, int(math.ceil(dt * loop_rate_hz - 1e-9)))
    h = dt / n_sub
    decay_loop = math.exp(-h / tau_i)
    decay_motor = math.exp(-h * r / l)
    emf = k_t * omega2
    i = current
    v = 0.0
    for _ in range(n_sub):
        v_demand = r * i + emf + (l / tau_i) * (i_ref - i)
        if v_demand > v_max or v_demand < -v_max:
            v = v_max if v_demand > 0.0 else -v_max
            i_inf = (v - emf) / r
            i = i_inf + (i - i_inf) * decay_motor
        else:
            v = v_demand
            i = i_ref + (i - i_ref) * decay_loop
        i = min(i_max, max(-i_max, i))
    return i, v
