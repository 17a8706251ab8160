"""The information bound of one run: how well a law could know the bit speed in a run's late window from the
table speed measured since the run began, on the run's own noise. A yardstick, like the steady-state one.

The information bound (:mod:`.noise_floor`) is the best estimate's error in the steady state, after measuring
for ever. From about 3 rad/s on Table 1's curve the string's 0.19 Hz mode is all but undamped (a time
constant of one to seven minutes, growing or decaying: the rock's slope nearly cancels the damping), and its
estimate converges with the length of the run, not in seconds. Where that mode is stable (3.5 rad/s and up)
the steady-state bound is all but zero (a stable mode with no process noise is known exactly in the end; its
1e-6 rad/s there is the filter's 1e-16 floor), while in a 150 s run the best estimate still errs by about
1e-3 rad/s.

:func:`finite_bound` is the std over the late window (the study's last LATE_S) of the error of the best
estimate of Omega1 (the time-varying Kalman filter) of a run of ``steps`` samples. It is generous to a law:

- it estimates from the first sample on, already at the operating point (a run spends its first seconds
  spinning up to it), on the string linearised with the rock's own friction slope;
- it does not know the state (twist, Omega1, Omega2; prior spread PRIOR, wider than the observer's own
  error when lqg starts, 0.04-0.07 rad and 0.03-0.06 rad/s at 3 rad/s; a tenth of it lowers the result by 2-3 %
  at 3 rad/s and 4-12 % at 4 rad/s, where the mode is stable and what the prior tells lasts) nor the rock's
  torque at the bit (a constant, prior 500 N m: the rock's T_d unknown);
- on the same noise: the noise of seed s is the twin's own (:mod:`drill_twin.core.noise`, drawn as the plant
  draws it), so a law's std on seed s is set against the best estimate's error on that very sequence.

It is a comparison on equal noise, not a proof for each run: within one window a law's estimate and its error
can offset (the window's mean is taken out of its std), and where the linearisation fails (0.5 rad/s sits on
the Stribeck hump: the slope runs from +56 to -233 N m s/rad between 0.45 and 0.6 rad/s) a law can be below
it, as below the steady-state bound (lqg at 0.5 rad/s: 0.82-1.0x of either, seeds 1-5).
Units: SI (rad, rad/s, N m, s); ``dt`` [s], ``steps`` and ``late`` in samples.
"""
from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np

from ..core.friction import FrictionParams
from ..core.jit import large_kernel
from ..core.noise import normal_pair, seed_state
from ..core.plant import DrillstringParams
from .noise_floor import Q_BOUND, linearised_string

PRIOR = (0.3, 0.2, 0.2, 500.0)   # [rad, rad/s, rad/s, N m] the spread the estimate starts from: twist, Omega1,
                                 # Omega2, and T_lob's offset from its tangent at Omega_ref


@large_kernel
def omega2_draws(seed, steps):
    """The standard normals the plant scales by sigma_omega2 at steps 1..``steps`` of a run with ``seed``
    (the first of each pair :func:`drill_twin.core.noise.normal_pair` draws)."""
    out = np.empty(steps)
    state = seed_state(seed)
    for k in range(steps):
        state, z1, _ = normal_pair(state)
        out[k] = z1
    return out


@large_kernel
def filter_gains(a, prior, sigma, steps):
    """The Kalman gains, one row a sample, of the filter of x+ = a x measuring state 2 with noise ``sigma``
    [rad/s] a sample, started with covariance diag(``prior``)^2 (they do not depend on the noise drawn)."""
    n = a.shape[0]
    p = np.zeros((n, n))
    for i in range(n):
        p[i, i] = prior[i] * prior[i]
    tmp = np.zeros((n, n))
    gains = np.zeros((steps, n))
    r = sigma * sigma
    for k in range(steps):
        for i in range(n):                       # P = a P a' + Q, the error before the measurement
            for j in range(n):
                acc = 0.0
                for m in range(n):
                    acc += a[i, m] * p[m, j]
                tmp[i, j] = acc
        for i in range(n):
            for j in range(n):
                acc = 0.0
                for m in range(n):
                    acc += tmp[i, m] * a[j, m]
                p[i, j] = acc + (Q_BOUND if i == j else 0.0)
        spread = p[2, 2] + r
        for i in range(n):
            gains[k, i] = p[i, 2] / spread
        for i in range(n):
            for j in range(n):
                tmp[i, j] = p[i, j] - gains[k, i] * p[2, j]
        for i in range(n):
            for j in range(n):
                p[i, j] = tmp[i, j]
    return gains


@large_kernel
def late_error_std(a, gains, sigma, draws, late):
    """Std over the last ``late`` samples of the Omega1 error (state 1) of the filter with these ``gains``
    (:func:`filter_gains`), its measurement noise ``sigma`` * ``draws`` [rad/s], started with error 0 (where
    the prior is wide its start adds little: the filter's first samples forget it)."""
    n = a.shape[0]
    e = np.zeros(n)
    ae = np.zeros(n)
    steps = draws.shape[0]
    total = 0.0
    total2 = 0.0
    for k in range(steps):
        for i in range(n):
            acc = 0.0
            for m in range(n):
                acc += a[i, m] * e[m]
            ae[i] = acc
        innovation = ae[2] + sigma * draws[k]
        for i in range(n):
            e[i] = ae[i] - gains[k, i] * innovation
        if k >= steps - late:
            total += e[1]
            total2 += e[1] * e[1]
    mean = total / late
    return math.sqrt(max(total2 / late - mean * mean, 0.0))


@lru_cache(maxsize=8)
def _filter(s: DrillstringParams, rock: FrictionParams, omega_ref: float, dt: float, sigma_omega2: float,
            steps: int) -> tuple[np.ndarray, np.ndarray]:
    a = linearised_string(s, rock, omega_ref, dt)
    return a, filter_gains(a, np.array(PRIOR), sigma_omega2, steps)


@lru_cache(maxsize=4096)
def finite_bound(s: DrillstringParams, rock: FrictionParams, omega_ref: float, dt: float, sigma_omega2: float,
                 steps: int, late: int, seed: int) -> float:
    """The std of Omega1 [rad/s] over the last ``late`` of ``steps`` samples that no law measuring the table
    speed with the noise of ``seed`` (``sigma_omega2`` a sample) gets below, at ``omega_ref`` on ``rock``
    (module docstring: what it assumes)."""
    a, gains = _filter(s, rock, omega_ref, dt, sigma_omega2, steps)
    return float(late_error_std(a, gains, sigma_omega2, omega2_draws(seed, steps), late))


def finite_bound_at(omega_ref: float, t_d_scale: float, dt: float, sigma_omega2: float, duration_s: float,
                    late_s: float, seed: int, nominal: FrictionParams = FrictionParams()) -> float:
    """:func:`finite_bound` of a study cell: the rock T_d ``t_d_scale`` times Table 1's, a run of ``duration_s``
    [s] at sample time ``dt`` [s], its last ``late_s`` [s]."""
    steps = int(round(duration_s / dt))
    times = np.arange(steps + 1) * dt
    late = int(np.count_nonzero(times[1:] >= times[-1] - late_s))   # the samples the study's late metrics take
    return finite_bound(DrillstringParams(), replace(nominal, t_d=nominal.t_d * t_d_scale), omega_ref, dt,
                        sigma_omega2, steps, late, seed)
