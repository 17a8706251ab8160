"""The one-screen summary of a run: final speeds, bit-speed range late in the run, sticking."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STUCK_SPEED = 0.1  # [rad/s] below this the bit counts as stuck (about 1 rpm)
LATE_FRACTION = 1.0 / 3.0  # the last third of a run counts as "late"


@dataclass(frozen=True)
class RunSummary:
    t_end: float            # [s]
    omega1_end: float       # bit speed at the end [rad/s]
    omega2_end: float       # table speed at the end [rad/s]
    window_start: float     # [s] start of the late window
    omega1_min: float       # [rad/s] over the late window
    omega1_max: float       # [rad/s] over the late window
    stuck_fraction: float   # share of the late window with |Omega1| < STUCK_SPEED
    bit_stuck: bool         # the bit stuck at least once in the late window

    def lines(self) -> list[str]:
        return [
            f'simulated        {self.t_end:.2f} s',
            f'final speeds     bit Omega1 = {self.omega1_end:.4f} rad/s, table Omega2 = {self.omega2_end:.4f} rad/s',
            f'bit speed, t >= {self.window_start:.1f} s: min {self.omega1_min:.4f}, max {self.omega1_max:.4f} rad/s',
            f'bit stuck        {"YES" if self.bit_stuck else "no"} '
            f'({100 * self.stuck_fraction:.1f} % of the late window below {STUCK_SPEED} rad/s)',
        ]


def summarize(t: np.ndarray, omega1: np.ndarray, omega2: np.ndarray) -> RunSummary:
    """Summary of sampled bit and table speeds at times ``t`` [s]."""
    t, omega1, omega2 = (np.asarray(a, dtype=float) for a in (t, omega1, omega2))
    if t.size == 0:
        raise ValueError('no samples to summarize')
    start = t[0] + (1.0 - LATE_FRACTION) * (t[-1] - t[0])
    late = t >= start
    stuck = np.abs(omega1[late]) < STUCK_SPEED
    return RunSummary(float(t[-1]), float(omega1[-1]), float(omega2[-1]), float(start),
                      float(omega1[late].min()), float(omega1[late].max()), float(stuck.mean()), bool(stuck.any()))
