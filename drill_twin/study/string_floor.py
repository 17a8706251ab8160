"""The floor a string's unstable modes set on any surface-only law: how well the bit speed can be known
from the noisy table speed.

Linearise the string plant's grid about steady rotation at Omega_ref on a rock (its Eq. (4) slope at the
bit, the wellbore's sliding torque without slope, the top drive free: no law). Every mode that grows
(|eigenvalue| > 1 a sample) must be estimated from the measured Omega2 (noise ``sigma_omega2`` a sample)
by a law that knows neither the rock nor the bit's state. Its best estimate's error, after the filter has
run for ever, is the information form of the Kalman filter without process noise: Y = A^-T Y A^-1 + C'C / R
on the unstable modes (A their block-diagonal real form, C the table speed's share of each, R =
sigma_omega2^2), P = Y^-1. The bit speed's error then has the variance c P c' (c: the bit speed's share),
and as in :mod:`drill_twin.study.noise_floor`, no law holds the variance of Omega1 below it: the error is
independent of everything measured, the command included.

A mode the table barely sees (its share at the top small against the bit's) has a large floor: on
strings/realistic_deviated.yaml a mode of the drill pipe at 97.7 rad/s whose speed at the top is 1/690 of
the bit's (the top drive's 2122 kg m^2 makes the top a node at that frequency) grows below about
2.7 rad/s (docs/string.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.friction import FrictionParams, t_lob_slope
from ..core.string_file import StringDescription
from ..core.string_grid import discretise
from ..core.string_lqg import Chain, linear_model


@dataclass(frozen=True)
class Mode:
    """A growing mode: rate [1/s], frequency [rad/s], and the table speed's amplitude per the bit's."""

    growth_per_s: float
    frequency_rad_s: float
    top_over_bit: float


@dataclass(frozen=True)
class Floor:
    """The growing modes at one operating point and the bit speed error floor [rad/s] they set."""

    modes: tuple[Mode, ...]
    bit_speed_floor_rad_s: float


def growing(s: StringDescription, omega_ref: float, t_d_scale: float, dt: float,
            cell_length_m: float | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """(eigenvalues a sample, eigenvectors, springs) of the free string linearised at ``omega_ref`` [rad/s]
    on Table 1's rock with T_d x ``t_d_scale``; the state: twists, node speeds (0: top, last: bit)."""
    g = discretise(s, cell_length_m)
    rock = FrictionParams()
    slope = t_lob_slope(omega_ref, rock.t_d * t_d_scale, rock.alpha1, rock.alpha2, rock.alpha3)
    chain = Chain(g.inertia_kg_m2, g.stiffness_n_m_rad, g.damping_n_m_s_rad, g.sliding_n_m)
    f, _ = linear_model(chain, slope, dt)
    n = chain.springs
    plant = 2 * n + 1                               # twists and speeds: no bias, no command pipe
    values, vectors = np.linalg.eig(f[:plant, :plant])
    return values, vectors, n


def floor(s: StringDescription, omega_ref: float, t_d_scale: float, sigma_omega2: float, dt: float,
          cell_length_m: float | None = None) -> Floor:
    """The :class:`Floor` at one operating point (module docstring)."""
    values, vectors, n = growing(s, omega_ref, t_d_scale, dt, cell_length_m)
    blocks, top, bit, modes = [], [], [], []
    for i in np.where((np.abs(values) > 1.0) & (values.imag >= 0.0))[0]:
        v = vectors[:, i] / vectors[2 * n, i]       # the bit speed's share 1
        mu = values[i]
        rate = np.log(mu)
        modes.append(Mode(float(rate.real / dt), float(abs(rate.imag) / dt), float(abs(v[n]))))
        if mu.imag == 0.0:
            blocks.append(np.array([[mu.real]]))
            top.append([v[n].real])
            bit.append([1.0])
        else:
            blocks.append(np.array([[mu.real, -mu.imag], [mu.imag, mu.real]]))
            top.append([v[n].real, -v[n].imag])
            bit.append([1.0, 0.0])
    if not blocks:
        return Floor((), 0.0)
    size = sum(b.shape[0] for b in blocks)
    a = np.zeros((size, size))
    at = 0
    for b in blocks:
        a[at:at + b.shape[0], at:at + b.shape[0]] = b
        at += b.shape[0]
    error = estimation_floor(a, np.concatenate(top), np.concatenate(bit), sigma_omega2)
    return Floor(tuple(sorted(modes, key=lambda m: -m.growth_per_s)), error)


def estimation_floor(a: np.ndarray, measured: np.ndarray, wanted: np.ndarray, sigma: float) -> float:
    """The std of the error of the best estimate of ``wanted`` . x for x+ = a x (every eigenvalue of ``a``
    outside the unit circle, no process noise) from y = ``measured`` . x + noise of std ``sigma``, once the
    filter has run for ever: the corrected estimate's information Y = a^-T Y a^-1 + m m' / sigma^2."""
    from scipy.linalg import solve_discrete_lyapunov
    m = np.asarray(measured, dtype=float)[:, None]
    w = np.asarray(wanted, dtype=float)[:, None]
    information = solve_discrete_lyapunov(np.linalg.inv(a).T, m @ m.T / sigma ** 2)
    return float(np.sqrt(max(float((w.T @ np.linalg.solve(information, w))[0, 0]), 0.0)))
