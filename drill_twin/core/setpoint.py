"""Evaluation of the piecewise speed setpoint profile Omega_ref(t)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .jit import kernel
from .spec import ParameterError, param

INTERPOLATIONS = ('step', 'linear')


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


@dataclass(frozen=True)
class SetpointParams:
    """Speed setpoint Omega_ref(t): a piecewise profile (step, ramps, sequences).

    Before ``setpoint_times[0]`` Omega_ref is 0 (rig at rest); between breakpoints it holds
    (``step``) or interpolates (``linear``); after the last it holds the last value.
    """

    setpoint_times: tuple = param((0.0,), 's', 'breakpoint times of Omega_ref, non-decreasing',
                               'seed, Section 5: step at t = 0', min=0.0, runtime=True)
    setpoint_values: tuple = param((10.0,), 'rad/s', 'Omega_ref at each breakpoint',
                                'seed, Section 5: 10 rad/s', min=-100.0, max=100.0, runtime=True)
    setpoint_interpolation: str = param('step', '-', "'step': hold between breakpoints; 'linear': ramp",
                                     'chosen', choices=INTERPOLATIONS, runtime=True)

    def check(self) -> None:
        t, v = self.setpoint_times, self.setpoint_values
        if len(t) == 0 or len(t) != len(v):
            raise ParameterError(f'setpoint_times ({len(t)} values) and setpoint_values ({len(v)} values) '
                                 'must be non-empty and of equal length')
        if any(b < a for a, b in zip(t, t[1:])):
            raise ParameterError(f'setpoint_times={list(t)!r} must be non-decreasing')


class SetpointProfile:
    """A SetpointParams record turned into arrays for :func:`setpoint_at`."""

    def __init__(self, params: SetpointParams) -> None:
        self.params = params
        self.times = np.asarray(params.setpoint_times, dtype=np.float64)
        self.values = np.asarray(params.setpoint_values, dtype=np.float64)
        self.linear = params.setpoint_interpolation == 'linear'

    def __call__(self, t: float) -> float:
        return setpoint_at(t, self.times, self.values, self.linear)
