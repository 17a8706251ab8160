"""Surface-only drillstring observer: a steady-state Kalman filter on the two-inertia model with the
torque on bit as an augmented random-walk disturbance.

Why this filter: the string model is linear once T_lob is taken out of it, and T_lob(Omega1) is what
the rig does not know (the rock's T_d changes from one formation to the next). Modelling T_lob as a
random walk keeps the filter free of any friction curve, makes it linear (so its gain is designed
once, offline, by the discrete Riccati equation, and it costs a 4x4 multiply per step), and makes it
converge to the true T_lob whenever the bit turns steadily. Extended or unscented filters would need
the friction curve the rig does not have.

Estimated state (phi twist [rad], Omega1 [rad/s], Omega2 [rad/s], T_lob [N m]) at the sample of the
measurements; input T2 measured (held over the step), measurement Omega2 measured.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .jit import kernel
from .spec import param

N_STATE = 4


@dataclass(frozen=True)
class ObserverParams:
    """Kalman filter tuning of the friction observer (its string model is the node's DrillstringParams)."""

    observer_t_lob_rate: float = param(30.0, 'N m/s^0.5', 'random-walk intensity of T_lob in the filter '
                                       '(larger: tracks friction changes faster, passes more noise)',
                                       'chosen (studies)', min=0.0, min_exclusive=True, max=1e7)
    observer_sigma_omega2: float = param(0.05, 'rad/s', 'measurement noise of Omega2 the filter assumes',
                                         'design', min=0.0, min_exclusive=True, max=100.0)
    observer_sigma_t2: float = param(50.0, 'N m', 'noise of the measured T2 the filter assumes', 'design',
                                     min=0.0, min_exclusive=True, max=1e5)


def _discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    from scipy.linalg import expm
    n = a.shape[0]
    m = np.zeros((n + b.shape[1], n + b.shape[1]))
    m[:n, :n], m[:n, n:] = a, b
    e = expm(m * dt)
    return e[:n, :n], e[:n, n:]


def string_model(j1: float, j2: float, c1: float, c2: float, k: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold model x_k = A x_{k-1} + B T2 of (phi, Omega1, Omega2, T_lob), T_lob constant."""
    a = np.array([[0.0, -1.0, 1.0, 0.0],
                  [k / j1, -c1 / j1, 0.0, -1.0 / j1],
                  [-k / j2, 0.0, -c2 / j2, 0.0],
                  [0.0, 0.0, 0.0, 0.0]])
    b = np.array([[0.0], [0.0], [1.0 / j2], [0.0]])
    return _discretise(a, b, dt)


@lru_cache(maxsize=256)
def design(j1: float, j2: float, c1: float, c2: float, k: float, dt: float, t_lob_rate: float,
           sigma_omega2: float, sigma_t2: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, L): the model and the steady-state Kalman gain for measurement Omega2."""
    from scipy.linalg import solve_discrete_are
    a, b = string_model(j1, j2, c1, c2, k, dt)
    c = np.array([[0.0, 0.0, 1.0, 0.0]])
    g = b * sigma_t2                              # the measured T2's noise enters through B
    q = g @ g.T + np.diag([1e-12, 1e-10, 1e-12, t_lob_rate ** 2 * dt])
    r = np.array([[sigma_omega2 ** 2]])
    p = solve_discrete_are(a.T, c.T, q, r)
    gain = p @ c.T @ np.linalg.inv(c @ p @ c.T + r)
    return a, b[:, 0].copy(), gain[:, 0].copy()


def gains_vector(a: np.ndarray, b: np.ndarray, gain: np.ndarray) -> tuple[float, ...]:
    """A (row-major), B and L as one flat tuple: the layout :func:`kalman_step` reads."""
    return (*a.ravel().tolist(), *b.tolist(), *gain.tolist())


@kernel
def kalman_step(x, i, p, o, t2, omega2):
    """Predict the estimate x[i:i+4] (in place) over one step with T2 held, then correct it with Omega2;
    A, B and L are p[o:o+16], p[o+16:o+20], p[o+20:o+24]."""
    pred = np.empty(N_STATE)
    for r in range(N_STATE):
        v = p[o + 16 + r] * t2
        for c in range(N_STATE):
            v += p[o + N_STATE * r + c] * x[i + c]
        pred[r] = v
    innovation = omega2 - pred[2]
    for r in range(N_STATE):
        x[i + r] = pred[r] + p[o + 20 + r] * innovation
