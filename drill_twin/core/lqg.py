"""lqg: a surface-only minimum-variance law that knows neither the rock's T_d nor its friction slope.

It is the oracle of :mod:`drill_twin.study.noise_floor` made honest: LQR on the bit speed with nearly free
torque, on a Kalman filter of the measured table speed, but

- designed on rocks of Table 1's friction curve (T_d from 0.6 to 1.5 times Table 1's, ROCK_SCALES), each
  linearised at each Omega_ref of a grid; the gains in use are those of the Omega_ref in use and of the rock
  it estimates, linearly between grid points and rocks;
- the rock's misfit (its other T_d and slope, the drive's lag) is first left to one estimated state, a torque
  on the bit modelled as a random walk of ``lqg_bias_rate`` N m/s^0.5 where the friction curve is steepest,
  less where it is flatter, down to ``lqg_bias_rate_min`` (:func:`lqg_predict`), which the LQR cancels; once its filter
  has run ``lqg_filter_s`` on lqr's commands it takes the rock whose T_lob at Omega_ref is the bit torque it
  estimates (:func:`lqg_rock`, each sample until it commands; ``lqg_estimate_rock`` false: always the rock
  ``lqg_design_t_d_scale`` it starts on);
- on the twin's latency: its command reaches the plant two samples later (one per hop: controller -> drive
  -> plant, the Jacobi schedule) and the table speed it reads is one sample old; its own commands are the
  known input, not the noisy T2 measured (the drive's 5 ms current loop, 86 % of a step in one 10 ms sample,
  is not modelled);
- where it is linear: lqr (:mod:`drill_twin.core.control_laws`) brings the rig up to speed. lqg takes over
  once Omega_ref has reached its target and the observer's Omega1_hat has stayed within
  ``lqg_handover_band`` of it for ``lqg_handover_s``; its estimate then starts from the observer's, with the
  covariance START_SPREAD, and its filter is time-varying from there (the steady-state filter's slowest
  error mode has a time constant of about 100 s at 3 rad/s: most of a 150 s run). The filter runs on lqr's
  commands for at least ``lqg_filter_s`` and until lqg's command is within the limits and ``lqg_handover_step``
  of the command last sent; then lqg commands (with gains this high, a torque weight of 5e-11, commands from
  the estimate of the first seconds left the torque limits, and the takeover jumped by up to 10 kN m). While
  it commands, a command beyond the torque limits, or its bit speed estimate leaving the band, hands back to
  lqr (bumpless: lqr's integrator tracks lqg's command meanwhile): its gains (2-10e4 N m per rad/s) saturate
  far from the rig it was designed on. It takes over only for a positive Omega_ref (its grid starts at 0).

Model, per sample dt at the operating point (deviations from the nominal rock's equilibrium there):
z = (twist, Omega1, Omega2, T_bias, c_k-1, c_k-2), z+ = F z + G c, y = Omega2 + noise; c = -K z.
Units: SI (rad, rad/s, N m, s).
"""
from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np

from .controller_params import ROCK_SCALES
from .friction import FrictionParams, t_lob, t_lob_slope
from .jit import kernel
from .observer import string_model
from .plant import DrillstringParams

DELAY = 2             # samples from a command to the plant's input: fixed by the twin's schedule (controller ->
                      # drive -> plant), not a knob (lqg_start and the pipe in lqg_predict assume 2)
ESTIMATE = ('twist', 'omega1', 'omega2', 't_bias') + tuple(f'command_{i + 1}' for i in range(DELAY))
SIZE = len(ESTIMATE)  # twist, Omega1, Omega2, T_bias, then the commands sent but not yet applied, newest first
STATE = tuple(f'lqg_{n}' for n in ESTIMATE) + tuple(f'lqg_p_{i}' for i in range(SIZE * SIZE)) + ('lqg_rock_scale',)
STATE_SIZE = len(STATE)   # the estimate, its error covariance P (row-major) and the rock it designs on (T_d over
                          # Table 1's): the controller's state holds them
SCALE = SIZE + SIZE * SIZE   # where the rock scale sits in that state
SAME_SLOPE = 0.5      # [N m s/rad] a table's grid point whose slope is this close to the first table's shares its F, K
START_SPREAD = (0.3, 0.2, 0.2, 500.0)   # [rad, rad/s, rad/s, N m] the error of the observer's estimate lqg starts
# from, taken wide: lqr commands while the filter corrects it (at 3 rad/s 1.17x the bound on the 1.3x rock against
# 1.34x with (0.1, 0.05, 0.05, 50))
FORGET = 0.99999       # lqg's T_bias in its LQR cost, a sample: all but never forgotten, so cancelled
Q_FLOOR = 1e-14       # the variance every state gains a sample in its filter (as the oracle's)
ROW = 3 + SIZE * SIZE + SIZE   # a grid point: equilibrium twist and T2, friction slope, F, K


def delayed_model(j1: float, j2: float, c1: float, c2: float, k: float, slope: float, dt: float,
                  delay: int = DELAY) -> tuple[np.ndarray, np.ndarray]:
    """(F, G): the string linearised with friction slope ``slope`` [N m s/rad] at the bit, T_bias constant, its
    input ``delay`` samples late: z = (twist, Omega1, Omega2, T_bias, c_k-1 ... c_k-delay), z+ = F z + G c."""
    a, b = string_model(j1, j2, c1 + slope, c2, k, dt)
    return with_delay(a, b, delay)


def with_delay(a: np.ndarray, b: np.ndarray, delay: int = DELAY) -> tuple[np.ndarray, np.ndarray]:
    """(F, G) of x+ = a x + b c with the command ``delay`` samples late: z = (x, c_k-1 ... c_k-delay),
    z+ = F z + G c (the twin's schedule; also string_lqg's model)."""
    m = a.shape[0]
    n = m + delay
    f = np.zeros((n, n))
    f[:m, :m], f[:m, n - 1] = a, b[:, 0]   # the plant gets the oldest command in the pipe
    for i in range(m, n - 1):
        f[i + 1, i] = 1.0                    # the pipe moves on a sample
    g = np.zeros((n, 1))
    g[m, 0] = 1.0
    return f, g


def lqr_gain(f: np.ndarray, g: np.ndarray, rho: float, forget: float) -> np.ndarray:
    """K of the LQR on Omega1 alone with torque weight ``rho`` [1/(N m)^2], the uncontrollable T_bias forgotten
    at ``forget`` a sample in the cost (1: never; below 1 the law leaves part of T_bias uncancelled)."""
    from scipy.linalg import solve_discrete_are
    fc = f.copy()
    fc[3, 3] = forget
    qc = np.eye(f.shape[0]) * 1e-12
    qc[1, 1] = 1.0
    x = solve_discrete_are(fc, g, qc, np.array([[rho]]))
    return np.linalg.solve(rho + g.T @ x @ g, g.T @ x @ fc)[0]


@lru_cache(maxsize=1024)
def design_point(j1: float, j2: float, c1: float, c2: float, k: float, slope: float, dt: float,
                 sigma_omega2: float, bias_rate: float, rho: float, delay: int = DELAY,
                 forget: float = FORGET) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(F, G, L, K) at one operating point: :func:`delayed_model`, L its steady-state Kalman gain for Omega2
    measured with ``sigma_omega2`` [rad/s] a sample and T_bias a random walk of ``bias_rate`` [N m/s^0.5],
    K :func:`lqr_gain`."""
    from scipy.linalg import solve_discrete_are
    f, g = delayed_model(j1, j2, c1, c2, k, slope, dt, delay)
    c = np.zeros((1, f.shape[0]))
    c[0, 2] = 1.0
    q = np.eye(f.shape[0]) * Q_FLOOR
    q[3, 3] += bias_rate ** 2 * dt
    p = solve_discrete_are(f.T, c.T, q, np.array([[sigma_omega2 ** 2]]))
    gain = (p @ c.T / (c @ p @ c.T + sigma_omega2 ** 2))[:, 0]
    return f, g, gain, lqr_gain(f, g, rho, forget)


def operating_point(s: DrillstringParams, rock: FrictionParams, omega_ref: float) -> tuple[float, float, float]:
    """(friction slope [N m s/rad], twist [rad], T2 [N m]) of the rock's steady state at ``omega_ref``."""
    a = (rock.alpha1, rock.alpha2, rock.alpha3)
    twist = (t_lob(omega_ref, rock.t_d, *a) + s.c1 * omega_ref) / s.k
    return t_lob_slope(omega_ref, rock.t_d, *a), twist, s.c2 * omega_ref + s.k * twist


@lru_cache(maxsize=8)
def schedule(s: DrillstringParams, rock: FrictionParams, dt: float, rho: float, step: float,
             points: int, scales: tuple[float, ...] = (1.0,)) -> np.ndarray:
    """The gain tables, one per T_d multiple of ``rock`` in ``scales``, each one ROW per Omega_ref = 0, step, ...
    [rad/s]: that rock's equilibrium twist [rad] and T2 [N m] there, its friction slope [N m s/rad], then F
    (row-major) of :func:`delayed_model` and K of :func:`lqr_gain` (made once per design in a process: about
    0.3 s for 201 points, the other tables half as long again: only where their slope differs; the caller must not
    write to it)."""
    rows, first = [], []
    for n, scale in enumerate(scales):
        for i in range(points):
            slope, twist, torque = operating_point(s, replace(rock, t_d=rock.t_d * scale), i * step)
            if n and abs(slope - first[i][2]) < SAME_SLOPE:
                rows.append(np.concatenate(((twist, torque), first[i][2:])))
                continue
            f, g = delayed_model(s.j1, s.j2, s.c1, s.c2, s.k, slope, dt)
            rows.append(np.concatenate(((twist, torque, slope), f.ravel(), lqr_gain(f, g, rho, FORGET))))
            if not n:
                first.append(rows[-1])
    return np.concatenate(rows)


def rock_scales(estimate_rock: bool, design_scale: float) -> tuple[float, ...]:
    """The rocks lqg has gain tables for, as T_d over Table 1's: ROCK_SCALES if it estimates the rock, else the
    one it is designed on."""
    if not estimate_rock:
        return (design_scale,)
    lo, hi, step = ROCK_SCALES
    return tuple(round(lo + n * step, 9) for n in range(int(round((hi - lo) / step)) + 1))


def grid_points(step: float, grid_max: float, setpoints) -> int:
    """Points of a schedule over Omega_ref = 0, step, ... up to grid_max or the highest setpoint [rad/s]."""
    return max(2, int(math.ceil(max((grid_max, *setpoints)) / step - 1e-9)) + 1)


@kernel
def _at(table, lo, hi, w, j):
    """Entry ``j`` of a grid row, linearly between the rows at ``lo`` and ``hi``."""
    return table[lo + j] + w * (table[hi + j] - table[lo + j])


@kernel
def _row(grid, ref, scale):
    """(the tables, start of the grid row below ``ref`` in the table below ``scale``, of the one above,
    weight of the one above, the tables' length, weight of the table above); ``grid`` = (tables, step
    [rad/s], points, lowest scale, scale step, tables)."""
    table, step, points, scale_lo, scale_step, tables = grid
    pos = min(max(ref / step, 0.0), points - 1.0)
    i = min(int(pos), points - 2)
    at = min(max((scale - scale_lo) / scale_step, 0.0), tables - 1.0) if tables > 1 else 0.0
    n = min(int(at), max(tables - 2, 0))
    return table, (n * points + i) * ROW, (n * points + i + 1) * ROW, pos - i, points * ROW, at - n


@kernel
def _at2(row, j):
    """Entry ``j`` at a :func:`_row`: linearly between the grid rows, then between the tables."""
    table, lo, hi, w, length, v = row
    below = _at(table, lo, hi, w, j)
    return below if v == 0.0 else below + v * (_at(table, lo + length, hi + length, w, j) - below)


@kernel
def _equilibrium(j, twist_eq, t2_eq, ref):
    """Entry ``j`` of the estimate at the nominal equilibrium."""
    return twist_eq if j == 0 else (ref if j < 3 else (0.0 if j == 3 else t2_eq))


@kernel
def lqg_command(z, grid, ref, omega2_measured, sigma2):
    """Correct the estimate ``z`` (absolute: twist, Omega1, Omega2, T_bias, c_k-1, c_k-2, then its error
    covariance P, row-major; in place) with the measured Omega2 (variance ``sigma2`` [(rad/s)^2]); returns the
    law's command T2_eq - K (z - z_eq) [N m], before any limit."""
    row = _row(grid, ref, z[SCALE])
    cov = z[SIZE:SIZE + SIZE * SIZE]
    spread = cov[2 * SIZE + 2] + sigma2
    gain = np.empty(SIZE)
    measured = np.empty(SIZE)        # row 2 of P (Omega2's), before the correction changes it
    for j in range(SIZE):
        gain[j] = cov[j * SIZE + 2] / spread
        measured[j] = cov[2 * SIZE + j]
    for i in range(SIZE):
        for j in range(SIZE):
            cov[i * SIZE + j] -= gain[i] * measured[j]
    innovation = omega2_measured - z[2]
    for j in range(SIZE):
        z[j] += gain[j] * innovation
    twist_eq, t2_eq = _at2(row, 0), _at2(row, 1)
    u = t2_eq
    for j in range(SIZE):
        u -= _at2(row, 3 + SIZE * SIZE + j) * (z[j] - _equilibrium(j, twist_eq, t2_eq, ref))
    return u


def steepest_fall(rock: FrictionParams, step: float, points: int) -> float:
    """[N m s/rad] the steepest fall of ``rock``'s T_lob with speed on the grid Omega_ref = 0, step, ... (Table
    1's: 398 at 0.9 rad/s): where the slope is this steep T_bias wanders at the full ``lqg_bias_rate``."""
    a = (rock.alpha1, rock.alpha2, rock.alpha3)
    return max(1e-9, max(-t_lob_slope(i * step, rock.t_d, *a) for i in range(points)))


@kernel
def lqg_predict(z, grid, ref, command, q_bias, q_bias_min, steepest):
    """The estimate of the next sample and its P (in place), ``command`` [N m] being what was sent now.
    T_bias gains the variance ``q_bias`` a sample times (slope at Omega_ref / ``steepest``)^2, between
    ``q_bias_min`` and ``q_bias``: a wrong rock's misfit moves with the bit's speed as the friction slope does,
    and where the curve is flat (3 rad/s and above) a fast-wandering T_bias only passes noise into the all but
    undamped string mode; the floor keeps a misfit that changes in a run followed there, slowly."""
    row = _row(grid, ref, z[SCALE])
    twist_eq, t2_eq = _at2(row, 0), _at2(row, 1)
    q_walk = max(q_bias_min, q_bias * min(1.0, (_at2(row, 2) / steepest) ** 2))
    f = np.empty((SIZE, SIZE))
    d = np.empty(SIZE)
    for r in range(SIZE):
        d[r] = z[r] - _equilibrium(r, twist_eq, t2_eq, ref)
        for j in range(SIZE):
            f[r, j] = _at2(row, 3 + r * SIZE + j)
    for r in range(SIZE):
        acc = 0.0
        for j in range(SIZE):
            acc += f[r, j] * d[j]
        z[r] = acc + _equilibrium(r, twist_eq, t2_eq, ref)
    z[4] = command                  # G: the new command enters the pipe (F's row 4 is zero)
    cov = z[SIZE:SIZE + SIZE * SIZE]
    fp = np.zeros((SIZE, SIZE))      # F P, then P = F P F' + Q
    for i in range(SIZE):
        for m in range(SIZE):
            if f[i, m] != 0.0:
                for j in range(SIZE):
                    fp[i, j] += f[i, m] * cov[m * SIZE + j]
    for i in range(SIZE):
        for j in range(SIZE):
            acc = 0.0
            for m in range(SIZE):
                acc += fp[i, m] * f[j, m]
            cov[i * SIZE + j] = acc + (Q_FLOOR + (q_walk if i == 3 else 0.0) if i == j else 0.0)


@kernel
def lqg_start(z, grid, ref, k, c1, omega1, string_torque, twist_rate, command_1, command_2, scale):
    """The estimate ``z`` (in place) from the observer's bit speed [rad/s], string torque k phi [N m] and twist
    rate [rad/s], and the two commands last sent [N m], designed on the rock ``scale`` (T_d over Table 1's);
    P from START_SPREAD. T_bias is the bit's torque balance at rest (k phi - C1 Omega1: no friction estimate,
    whose source may know the rock) beyond that rock's linearisation."""
    z[SCALE] = scale
    row = _row(grid, ref, scale)
    bit_torque_nominal = k * _at2(row, 0) - c1 * ref
    z[0], z[1], z[2] = string_torque / k, omega1, omega1 + twist_rate
    z[3] = string_torque - c1 * omega1 - bit_torque_nominal - _at2(row, 2) * (omega1 - ref)
    z[4], z[5] = command_1, command_2
    for i in range(SIZE * SIZE):
        z[SIZE + i] = 0.0
    for i in range(4):
        z[SIZE + i * SIZE + i] = START_SPREAD[i] ** 2


@kernel
def lqg_rock(z, grid, ref, k, c1):
    """The rock re-estimated (in place): T_d over Table 1's that puts the estimated bit torque at Omega_ref,
    the table's T_lob there plus T_bias, on its curve (within ROCK_SCALES); T_bias keeps what is left, so the
    torque it stands for is unchanged. The gains are then those of that rock."""
    table, step, points, scale_lo, scale_step, tables = grid
    highest = scale_lo + (tables - 1) * scale_step
    now = min(max(z[SCALE], scale_lo), highest)            # the rock whose table is in use
    bit = k * _at2(_row(grid, ref, now), 0) - c1 * ref     # its T_lob at Omega_ref
    if tables < 2 or bit <= 0.0:
        return
    new = min(max(now * (1.0 + z[3] / bit), scale_lo), highest)
    z[3] -= k * _at2(_row(grid, ref, new), 0) - c1 * ref - bit
    z[SCALE] = new
