"""Evaluation of the piecewise speed setpoint profile Omega_ref(t)."""
from __future__ import annotations

import numpy as np

from .jit import kernel
from .params import SetpointParams


@kernel
def setpoint_at(t, times, values, linear):
    """Omega_ref [rad/s] at time ``t`` [s] for breakpoints ``times``/``values`` (float64 arrays)."""
    n = times.shape[0]
    if t < times[0]:
        return 0.0
    i = n - 1
    while i > 0 and times[i] > t:
        i -= 1
    if not linear or i == n - 1:
        return values[i]
    t0, t1 = times[i], times[i + 1]
    if t1 <= t0:
        return values[i + 1]
    return values[i] + (values[i + 1] - values[i]) * (t - t0) / (t1 - t0)


class SetpointProfile:
    """A SetpointParams record turned into arrays for :func:`setpoint_at`."""

    def __init__(self, params: SetpointParams) -> None:
        self.params = params
        self.times = np.asarray(params.setpoint_times, dtype=np.float64)
        self.values = np.asarray(params.setpoint_values, dtype=np.float64)
        self.linear = params.setpoint_interpolation == 'linear'

    def __call__(self, t: float) -> float:
        return setpoint_at(t, self.times, self.values, self.linear)
