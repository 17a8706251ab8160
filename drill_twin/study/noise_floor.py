"""The stick-slip floor that measurement noise sets at an operating point: how calm any controller that
measures the table speed can hold the bit.

- The information bound (:func:`information_bound`). Take the best estimate of the bit speed from the
  noisy table speed, on the string linearised with the rock's own friction slope and nothing else
  unknown. Omega1 is that estimate plus an error independent of everything measured, so no controller,
  linear or not, holds the variance of Omega1 below the error's. :func:`bound_severity` gives the study's
  severity of that error alone over many 50 s windows. The bound depends on the noise density
  sigma^2 dt, not on sigma alone: the same sigma a sample at a faster rate is less noise.
- The oracle (:func:`design`, :func:`simulate`). It is the minimum-variance controller (LQG with nearly
  free torque) on that linearisation, knowledge no rig has. It has the exact input (its own command, one
  step late) and no torque limit. It runs on the twin's plant device: the twin's integrator, friction
  curve and noise generator (white, ``sigma_omega2`` a sample at the twin's rate, as in the studies).

Where the oracle reaches the bound and both stay above the study's 0.1, the goal is out of reach at that
noise for any surface-only controller.

Units: SI (rad, rad/s, N m, s); ``rho`` weighs torque [1/(N m)^2] against the bit speed [s^2/rad^2].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..analysis.metrics import stick_slip_severity
from ..core.friction import FrictionParams
from ..core.lqg import design_point, operating_point
from ..core.noise import NoiseParams
from ..core.observer import string_model
from ..core.plant import PLANT, DrillstringParams, InitialState
from .cells import LATE_S, SEVERITY_MAX

RHOS = (1e-10, 1e-9, 1e-8)   # the oracle's designs: torque weights from nearly free to cheap
Q_BOUND = 1e-16              # the variance every state of the bound's filter gains a sample (numerically 0)
BIAS_RATE = 0.01             # [N m/s^0.5] random walk the oracle allows its T_lob (it knows T_lob exactly)


@dataclass(frozen=True)
class Oracle:
    """The oracle at one operating point: x = (twist, Omega1, Omega2, T_lob) - equilibrium, then the
    command sent one step before; x+ = F x + G u, u = -K x_hat, x_hat corrected by L on Omega2."""

    f: np.ndarray
    g: np.ndarray
    gain: np.ndarray
    k: np.ndarray
    omega_ref: float
    twist: float     # [rad] equilibrium twist
    torque: float    # [N m] equilibrium T2


def design(s: DrillstringParams, rock: FrictionParams, omega_ref: float, dt: float, sigma_omega2: float,
           rho: float = 1e-9, delay: int = 1) -> Oracle:
    """The oracle at ``omega_ref`` on ``rock``: a steady-state Kalman filter on Omega2 measured with
    ``sigma_omega2`` a sample, and LQR on Omega1 alone with torque weight ``rho``, sample time ``dt``; its
    command reaches the plant ``delay`` samples after the measurement it was made from (1: at once; the
    twin's nodes: 2, :data:`drill_twin.core.lqg.DELAY`). The design is lqg's, on the true rock."""
    slope, twist, torque = operating_point(s, rock, omega_ref)
    f, g, gain, k = design_point(s.j1, s.j2, s.c1, s.c2, s.k, slope, dt, sigma_omega2, BIAS_RATE, rho, delay,
                                 forget=0.999)
    return Oracle(f, g, gain, k, omega_ref, twist, torque)


def predicted_std(o: Oracle, sigma_omega2: float) -> float:
    """Std of Omega1 [rad/s] of the linear closed loop driven by the measurement noise (inf if unstable)."""
    from scipy.linalg import solve_discrete_lyapunov
    n = o.f.shape[0]
    true = o.f.copy()
    true[3, 3] = 0.0                        # the true T_lob is that of the operating point
    c = np.zeros(n)
    c[2] = 1.0
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n], m[:n, n:] = true, -np.outer(o.g[:, 0], o.k)
    pred = o.f - np.outer(o.g[:, 0], o.k)
    # x_hat+ = pred x_hat + L (y+ - c pred x_hat), y+ = c (true x - G K x_hat) + noise
    m[n:, :n] = np.outer(o.gain, c @ true)
    m[n:, n:] = pred - np.outer(o.gain, c @ pred) - np.outer(o.gain, (c @ o.g[:, 0]) * o.k)
    if np.max(np.abs(np.linalg.eigvals(m))) >= 1.0:
        return math.inf
    w = np.zeros(2 * n)
    w[n:] = o.gain * sigma_omega2
    return float(np.sqrt(solve_discrete_lyapunov(m, np.outer(w, w))[1, 1]))


def simulate(o: Oracle, s: DrillstringParams, rock: FrictionParams, dt: float, sigma_omega2: float, seed: int,
             duration_s: float) -> np.ndarray:
    """Omega1 [rad/s] at every step of the oracle on the twin's plant device, from the operating point."""
    plant = PLANT.instance({DrillstringParams: s, FrictionParams: rock,
                            InitialState: InitialState(o.omega_ref, o.twist, o.omega_ref),
                            NoiseParams: NoiseParams(sigma_omega2=sigma_omega2, noise_seed=seed)}, dt)
    i_w1, i_y = PLANT.output_names.index('omega1'), PLANT.output_names.index('omega2_measured')
    f, g, gain, k = o.f, o.g[:, 0], o.gain, o.k
    x_hat = np.zeros(f.shape[0])
    sent = [0.0] * (f.shape[0] - 4)          # the commands not applied yet, oldest last: what the plant gets now
    n = int(round(duration_s / dt))
    omega1 = np.empty(n)
    for i in range(n):
        u = -float(k @ x_hat)
        y = plant.step(i * dt, (o.torque + sent.pop(),))
        if not math.isfinite(y[i_w1]) or abs(y[i_w1]) > 1e3:
            return omega1[:i]
        pred = f @ x_hat + g * u
        x_hat = pred + gain * (y[i_y] - o.omega_ref - pred[2])
        sent.insert(0, u)
        omega1[i] = y[i_w1]
    return omega1


def linearised_string(s: DrillstringParams, rock: FrictionParams, omega_ref: float, dt: float) -> np.ndarray:
    """A of (twist, Omega1, Omega2, T_lob) a sample ``dt`` [s], the rock's friction slope at ``omega_ref`` in the
    bit's damping, T_lob's offset from that tangent constant (the bounds' model)."""
    return string_model(s.j1, s.j2, s.c1 + operating_point(s, rock, omega_ref)[0], s.c2, s.k, dt)[0]


def _bound_filter(s: DrillstringParams, rock: FrictionParams, omega_ref: float, dt: float,
                  sigma_omega2: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, Kalman gain, a-posteriori error covariance) of the filter without process noise on
    (twist, Omega1, Omega2), measuring Omega2, on the string linearised with the rock's slope."""
    from scipy.linalg import solve_discrete_are
    a, r = linearised_string(s, rock, omega_ref, dt)[:3, :3], sigma_omega2 ** 2
    c = np.array([[0.0, 0.0, 1.0]])
    p = solve_discrete_are(a.T, c.T, np.eye(3) * Q_BOUND, np.array([[r]]))   # before the measurement
    gain = p[:, 2] / (p[2, 2] + r)
    return a, gain, p - np.outer(gain, p[2, :])                            # after it


def information_bound(s: DrillstringParams, rock: FrictionParams, omega_ref: float, dt: float,
                      sigma_omega2: float) -> np.ndarray:
    """The steady-state error covariance [(rad, rad/s, rad/s)^2] of the best estimate of (twist, Omega1,
    Omega2) from the table speed measured with ``sigma_omega2`` a sample, on the string linearised with the
    rock's slope and no other uncertainty. Omega1 = its estimate + this error, the error independent of
    everything measured: no controller, linear or not, gets the variance of Omega1 below element [1, 1]."""
    return _bound_filter(s, rock, omega_ref, dt, sigma_omega2)[2]


def bound_severity(s: DrillstringParams, rock: FrictionParams, omega_ref: float, dt: float, sigma_omega2: float,
                   windows: int = 1000, seed: int = 0) -> np.ndarray:
    """The stick-slip severity of the bound's error alone over ``windows`` independent LATE_S windows: the
    filter's a-posteriori error e_k+1 = (I - L c)(A e_k) - L v_k+1, started in its steady state."""
    a, gain, p = _bound_filter(s, rock, omega_ref, dt, sigma_omega2)
    m = a - np.outer(gain, a[2, :])
    rng = np.random.default_rng(seed)
    e = rng.multivariate_normal(np.zeros(3), p, windows)
    lo = hi = e[:, 1].copy()
    for _ in range(int(round(LATE_S / dt)) - 1):
        e = e @ m.T - np.outer(rng.standard_normal(windows) * sigma_omega2, gain)
        lo, hi = np.minimum(lo, e[:, 1]), np.maximum(hi, e[:, 1])
    return (hi - lo) / (2.0 * omega_ref)


@dataclass(frozen=True)
class Floor:
    """The oracle's result at one cell: its best design's severity over the noise seeds, and the linear
    prediction of its Omega1 std."""

    omega_ref_rad_s: float
    t_d_scale: float
    friction_slope_n_m_s_rad: float
    severity_min: float       # best design: least severity over the seeds
    severity_max: float       # best design: worst severity over the seeds (what it can promise)
    omega1_std_rad_s: float   # best design: mean over seeds of the simulated std, last LATE_S
    predicted_std_rad_s: float
    bound_std_rad_s: float    # the information bound: no controller gets the std of Omega1 below it
    bound_severity_median: float      # severity of the bound's error alone, over 1000 windows
    bound_share_below_goal: float     # ... the share of those windows below SEVERITY_MAX (the study's goal)
    rho: float


def floor(omega_ref: float, t_d_scale: float, sigma_omega2: float = 0.05, rate_hz: float = 100.0,
          seeds: tuple[int, ...] = (1, 2, 3), duration_s: float = 150.0,
          s: DrillstringParams = DrillstringParams(), nominal: FrictionParams = FrictionParams(),
          delay: int = 1) -> Floor:
    """The least stick-slip severity (the study's metric, last LATE_S of ``duration_s``) of the oracle at
    one cell: the best of its designs ``RHOS`` by worst seed; ``delay`` as :func:`design`'s."""
    rock = replace(nominal, t_d=nominal.t_d * t_d_scale)
    dt = 1.0 / rate_hz
    late = int(round(LATE_S / dt))
    bound = float(np.sqrt(information_bound(s, rock, omega_ref, dt, sigma_omega2)[1, 1]))
    windows = bound_severity(s, rock, omega_ref, dt, sigma_omega2)
    spread = (float(np.median(windows)), float(np.mean(windows < SEVERITY_MAX)))
    best: Floor | None = None
    for rho in RHOS:
        o = design(s, rock, omega_ref, dt, sigma_omega2, rho, delay)
        runs = [simulate(o, s, rock, dt, sigma_omega2, seed, duration_s) for seed in seeds]
        full = all(r.size == int(round(duration_s / dt)) for r in runs)
        sev = [abs(stick_slip_severity(r[-late:])) if full else math.inf for r in runs]
        std = float(np.mean([np.std(r[-late:]) for r in runs])) if full else math.inf
        cand = Floor(omega_ref, t_d_scale, operating_point(s, rock, omega_ref)[0], min(sev), max(sev), std,
                     predicted_std(o, sigma_omega2), bound, *spread, rho)
        if best is None or cand.severity_max < best.severity_max:
            best = cand
    assert best is not None
    return best
