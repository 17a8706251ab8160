"""Metrics a drilling-control engineer reads off a run. Pure functions on sampled signals (SI units).

- stick-slip severity SSI = (max - min) / (2 mean) of the bit speed over a window
- fraction of time stuck: |Omega1| below a threshold
- rise time (10 % to 90 % of the step), 5 % settling time, overshoot, steady-state error
- peak and oscillation amplitude (half peak-to-peak) of a signal over a window
"""
from __future__ import annotations

import math

import numpy as np

from ..core.summary import STUCK_SPEED


def _window(t: np.ndarray, start: float | None, end: float | None) -> np.ndarray:
    lo = t[0] if start is None else start
    hi = t[-1] if end is None else end
    mask = (t >= lo) & (t <= hi)
    if not mask.any():
        raise ValueError(f'window [{lo:g}, {hi:g}] s holds no samples (run spans {t[0]:g} to {t[-1]:g} s)')
    return mask


def stick_slip_severity(y: np.ndarray) -> float:
    """SSI = (y_max - y_min) / (2 y_mean); nan when the mean is 0."""
    mean = float(np.mean(y))
    return (float(np.max(y)) - float(np.min(y))) / (2.0 * mean) if mean != 0.0 else math.nan


def stuck_fraction(y: np.ndarray, threshold: float = STUCK_SPEED) -> float:
    return float(np.mean(np.abs(y) < threshold))


def amplitude(y: np.ndarray) -> float:
    """Half peak-to-peak."""
    return 0.5 * (float(np.max(y)) - float(np.min(y)))


def step_start(t: np.ndarray, reference: np.ndarray) -> float:
    """Time of the first change of the reference away from its initial value (t[0] if none)."""
    moved = np.nonzero(reference != reference[0])[0]
    return float(t[moved[0]]) if moved.size else float(t[0])


def rise_time(t: np.ndarray, y: np.ndarray, final: float, t0: float | None = None) -> float:
    """Time from 10 % to 90 % of the way from y(t0) to ``final``; nan if never reached."""
    t0 = t[0] if t0 is None else t0
    after = t >= t0
    tt, yy = t[after], y[after]
    start = yy[0]
    span = final - start
    if span == 0.0:
        return math.nan
    progress = (yy - start) / span
    i10 = np.nonzero(progress >= 0.1)[0]
    i90 = np.nonzero(progress >= 0.9)[0]
    if not i10.size or not i90.size:
        return math.nan
    return float(_cross(tt, progress, i90[0], 0.9) - _cross(tt, progress, i10[0], 0.1))


def _cross(t: np.ndarray, p: np.ndarray, i: int, level: float) -> float:
    """Linear interpolation of the time where p crosses ``level`` between samples i-1 and i."""
    if i == 0 or p[i] == p[i - 1]:
        return float(t[i])
    return float(t[i - 1] + (level - p[i - 1]) * (t[i] - t[i - 1]) / (p[i] - p[i - 1]))


def settling_time(t: np.ndarray, y: np.ndarray, final: float, band: float = 0.05, t0: float | None = None) -> float:
    """Time after ``t0`` from which y stays within ``band`` x |final| of ``final``; nan if it never does
    before the end of the record."""
    t0 = t[0] if t0 is None else t0
    tol = band * abs(final)
    outside = np.nonzero((np.abs(y - final) > tol) & (t >= t0))[0]
    if not outside.size:
        return 0.0
    last = outside[-1]
    if last == len(t) - 1:
        return math.nan
    # interpolate the last exit from the band between samples last and last+1
    e0, e1 = abs(y[last] - final) - tol, abs(y[last + 1] - final) - tol
    frac = e0 / (e0 - e1) if e0 != e1 else 1.0
    return float(t[last] + frac * (t[last + 1] - t[last]) - t0)


def overshoot(y: np.ndarray, final: float, start: float) -> float:
    """Peak beyond ``final`` as a fraction of the step final - start (0 if none)."""
    span = final - start
    if span == 0.0:
        return math.nan
    peak = np.max((y - final) / span)
    return max(0.0, float(peak))


def speed_metrics(t: np.ndarray, y: np.ndarray, reference: np.ndarray, window: tuple[float, float]) -> dict:
    """Step metrics of one speed signal against the reference, final value = mean over ``window``."""
    w = _window(t, *window)
    final = float(np.mean(y[w]))
    t0 = step_start(t, reference)
    start = float(y[np.searchsorted(t, t0)])
    return {
        'final_mean': final,
        'steady_state_error': float(np.mean(reference[w] - y[w])),
        'rise_time_s': rise_time(t, y, final, t0),
        'settling_time_5pct_s': settling_time(t, y, final, 0.05, t0),
        'overshoot': overshoot(y[t >= t0], final, start),
        'min': float(np.min(y[w])), 'max': float(np.max(y[w])),
    }


def run_metrics(t: np.ndarray, omega1: np.ndarray, omega2: np.ndarray, reference: np.ndarray, t2: np.ndarray,
                twist: np.ndarray, window: tuple[float | None, float | None] | None = None,
                stuck_threshold: float = STUCK_SPEED) -> dict:
    """All metrics of a run; ``window`` (start, end) [s] defaults to the last third."""
    if window is None:
        window = (t[0] + (t[-1] - t[0]) * 2.0 / 3.0, t[-1])
    w = _window(t, *window)
    return {
        'window_s': [float(t[w][0]), float(t[w][-1])],
        'stick_slip_severity': stick_slip_severity(omega1[w]),
        'stuck_fraction': stuck_fraction(omega1[w], stuck_threshold),
        'stuck_threshold_rad_s': stuck_threshold,
        'bit_speed': speed_metrics(t, omega1, reference, window),
        'table_speed': speed_metrics(t, omega2, reference, window),
        'table_torque': {'peak_abs_Nm': float(np.max(np.abs(t2))), 'amplitude_Nm': amplitude(t2[w]),
                         'mean_Nm': float(np.mean(t2[w]))},
        'twist': {'peak_abs_rad': float(np.max(np.abs(twist))), 'amplitude_rad': amplitude(twist[w]),
                  'mean_rad': float(np.mean(twist[w]))},
    }
