"""string_lqg's design: an LQG on a lumped model of the string's own description, scheduled by Omega_ref.

The design chain (:func:`design_chain`) is the string's grid coarsened: the sections at the bottom that
together hold at most RIGID_SHARE of the string's torsional compliance (for a rig's string: the heavy-weight
pipe, collars and tools under the drill pipe; on strings/realistic_deviated.yaml 2.4 %, as springs 51 and 197
times the drill pipe's stiffness) are one rigid inertia at the bit, their lowest own mode far above the
control band; the rest is cut into ``cells`` equal lengths, each a spring (its fine cells' compliances in series) between nodes
holding the inertia, along-string damping and sliding contact torque of the fine nodes nearest them. Node 0
carries the top drive, the last node the rigid bottom and the bit.

At each Omega_ref of a grid (:func:`design_table`), linearised about the steady state in which every node
turns at Omega_ref (deviations from it):

- J_j dOmega_j/dt = k_(j-1) phi_(j-1) - k_j phi_j - d_j Omega_j, dphi_j/dt = Omega_j - Omega_(j+1); the wellbore's
  sliding torque has no slope (it sets the steady twists only), the bit adds the *nominal* rock's friction
  slope (Table 1's T_d: the law knows neither the rig's T_d nor its slope) times ``slope_scale`` where it is
  negative (a design for a steeper rock than the nominal one: robust over the 0.7-1.3 x T_d range, see
  docs/string.md);
- a torque bias on the bit node, a random walk (what the design rock and the wellbore get wrong), estimated
  and cancelled as lqg's (:mod:`drill_twin.core.lqg`);
- the twin's timing as lqg's: a command reaches the plant two samples after it is sent; Omega2 is measured.

The law is LQR on the chain's kinetic energy sum J_j Omega_j^2 (per the bottom node's J) with torque weight
``torque_weight``, on the steady-state Kalman filter of the measured Omega2 (noise ``sigma_omega2``). Units: SI.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .friction import FrictionParams, t_lob, t_lob_slope
from .lqg import DELAY, FORGET, Q_FLOOR, with_delay
from .observer import _discretise
from .string_file import StringDescription
from .string_grid import discretise

TORQUE = 1000.0   # [N m] the torque unit of the Riccati equations (their conditioning), not a knob
RIGID_SHARE = 0.1  # the bottom sections lumped rigid hold at most this share of the string's compliance


@dataclass(frozen=True)
class Chain:
    """A lumped string: N + 1 nodes (0: the top drive) and N springs (SI)."""

    inertia: np.ndarray    # [kg m^2] per node
    stiffness: np.ndarray  # [N m/rad] per spring, node j to j + 1
    damping: np.ndarray    # [N m s/rad] per node (top drive's C2 and the bit's C1 included)
    sliding: np.ndarray    # [N m] sliding contact torque per node

    @property
    def springs(self) -> int:
        return len(self.stiffness)


def design_chain(s: StringDescription, cells: int) -> Chain:
    """The design chain of ``s`` with ``cells`` springs above the rigid bottom (module docstring)."""
    g = discretise(s)
    compliance = [sec.length_m / (sec.g_pa * sec.polar_moment_m4) for sec in s.sections]
    rigid = 0                       # sections from the bottom, while they hold at most RIGID_SHARE of it
    while rigid < len(s.sections) - 1 and sum(compliance[len(compliance) - rigid - 1:]) <= RIGID_SHARE * sum(compliance):
        rigid += 1
    flexible_m = sum(sec.length_m for sec in s.sections[:len(s.sections) - rigid])
    node = np.minimum(np.rint(g.node_md_m / (flexible_m / cells)), cells).astype(int)
    sum_to = np.zeros(cells + 1)
    inertia, damping, sliding = (sum_to.copy() for _ in range(3))
    np.add.at(inertia, node, g.inertia_kg_m2)
    np.add.at(damping, node, g.damping_n_m_s_rad)
    np.add.at(sliding, node, g.sliding_n_m)
    middle = 0.5 * (g.node_md_m[:-1] + g.node_md_m[1:])
    flexible = middle < flexible_m                # the fine cells above the rigid bottom
    spring = np.minimum((middle[flexible] / (flexible_m / cells)).astype(int), cells - 1)
    compliance_of = np.zeros(cells)
    np.add.at(compliance_of, spring, 1.0 / g.stiffness_n_m_rad[flexible])
    return Chain(inertia, 1.0 / compliance_of, damping, sliding)


def linear_model(chain: Chain, slope: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, G) per sample ``dt`` in torque units of TORQUE: z = (twists N, speeds N + 1, bias, c_k-1, c_k-2),
    z+ = F z + G c; ``slope`` [N m s/rad] adds to the bottom node's damping."""
    j, k, d = chain.inertia, chain.stiffness, chain.damping.copy()
    d[-1] += slope
    n = chain.springs
    size = 2 * n + 2            # twists, speeds, bias
    a = np.zeros((size, size))
    b = np.zeros((size, 1))
    for i in range(n):
        a[i, n + i], a[i, n + i + 1] = 1.0, -1.0
    for i in range(n + 1):
        if i > 0:
            a[n + i, i - 1] = k[i - 1] / j[i]
        if i < n:
            a[n + i, i] = -k[i] / j[i]
        a[n + i, n + i] = -d[i] / j[i]
    a[2 * n, size - 1] = -TORQUE / j[-1]          # the bias loads the bottom node
    b[n, 0] = TORQUE / j[0]
    return with_delay(*_discretise(a, b, dt))


def gains(chain: Chain, slope: float, dt: float, torque_weight: float, sigma_omega2: float,
          bias_rate: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, K, L) in SI: the model, the LQR gain (c = -K z) and the steady-state Kalman gain (z += L (y - Omega2))."""
    from scipy.linalg import solve_discrete_are
    f, g = linear_model(chain, slope, dt)
    n = chain.springs
    bias = 2 * n + 1
    q = np.eye(f.shape[0]) * 1e-10
    q[n:2 * n + 1, n:2 * n + 1] += np.diag(chain.inertia / chain.inertia[-1])
    fc = f.copy()
    fc[bias, bias] = FORGET
    r = np.array([[(TORQUE / torque_weight) ** 2]])
    x = solve_discrete_are(fc, g, q, r)
    k = np.linalg.solve(r + g.T @ x @ g, g.T @ x @ fc)[0]
    c = np.zeros((1, f.shape[0]))
    c[0, n] = 1.0
    w = np.eye(f.shape[0]) * Q_FLOOR
    w[bias, bias] += (bias_rate / TORQUE) ** 2 * dt
    p = solve_discrete_are(f.T, c.T, w, np.array([[sigma_omega2 ** 2]]))
    l = (p @ c.T / (c @ p @ c.T + sigma_omega2 ** 2))[:, 0]
    unit = np.ones(f.shape[0])                    # SI: torque-like entries (bias, commands) scaled by TORQUE
    unit[bias:] = TORQUE
    return f * unit[:, None] / unit[None, :], TORQUE * k / unit, l * unit


def equilibrium(chain: Chain, rock: FrictionParams, omega: float) -> tuple[np.ndarray, float]:
    """(twist of each spring [rad], T2 [N m]) of the steady state at ``omega`` [rad/s] on ``rock``."""
    load = chain.sliding * np.sign(omega) + chain.damping * omega
    load[-1] += t_lob(omega, rock.t_d, rock.alpha1, rock.alpha2, rock.alpha3)
    below = np.cumsum(load[::-1])[::-1]           # the torque each node and those under it need
    return below[1:] / chain.stiffness, float(below[0])


def estimate_size(cells: int) -> int:
    """Entries of the estimate z: twists, speeds, bias, the commands in the pipe."""
    return 2 * cells + 2 + DELAY


def row_size(cells: int) -> int:
    """Entries of one row of :func:`design_table`: T2_eq, z_eq, F, K, L."""
    size = estimate_size(cells)
    return 1 + size + size * size + 2 * size


@lru_cache(maxsize=16)
def design_table(s: StringDescription, cells: int, slope_scale: float, dt: float, torque_weight: float,
                 sigma_omega2: float, bias_rate: float, step: float, points: int) -> np.ndarray:
    """One row per Omega_ref = 0, step, ... [rad/s]: T2_eq, z_eq (twists, speeds, bias 0, the commands T2_eq),
    F (row-major), K, L (the caller must not write to it)."""
    chain = design_chain(s, cells)
    rock = FrictionParams()
    rows = []
    for i in range(points):
        omega = i * step
        slope = t_lob_slope(omega, rock.t_d, rock.alpha1, rock.alpha2, rock.alpha3)
        f, k, l = gains(chain, slope * slope_scale if slope < 0.0 else slope, dt, torque_weight, sigma_omega2,
                        bias_rate)
        twist, t2 = equilibrium(chain, rock, omega)
        z = np.concatenate((twist, np.full(cells + 1, omega), (0.0,), np.full(DELAY, t2)))
        rows.append(np.concatenate(((t2,), z, f.ravel(), k, l)))
    return np.concatenate(rows)
