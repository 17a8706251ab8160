"""Measurement noise of the rig's surface sensors: white Gaussian, seeded, the same in the nodes and
the compiled loop.

The generator is xorshift32 held in the device state as an exact integer in a float64, so that a run
is repeatable from its seed (numba's and numpy's own generators keep hidden state outside the
device). Two uniforms per step give two independent normals (Box-Muller): one for Omega2, one for T2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .jit import kernel
from .spec import param

MASK32 = 0xFFFFFFFF


@kernel
def xorshift32(state: float) -> float:
    """Next state of xorshift32 (Marsaglia 2003, shifts 13, 17, 5); ``state`` in [1, 2^32)."""
    x = int(state)
    x ^= (x << 13) & MASK32
    x ^= x >> 17
    x ^= (x << 5) & MASK32
    return float(x & MASK32)


@kernel
def seed_state(seed: float) -> float:
    """A non-zero generator state from a seed (any integer), scrambled so that near seeds differ."""
    x = (int(seed) * 2654435761 + 0x9E3779B9) & MASK32
    if x == 0:
        x = 0x6D2B79F5
    for _ in range(4):
        x = int(xorshift32(float(x)))
    return float(x)


@kernel
def normal_pair(state: float) -> tuple[float, float, float]:
    """(next state, z1, z2): two independent standard normals from two uniforms in (0, 1)."""
    s1 = xorshift32(state)
    s2 = xorshift32(s1)
    u1 = s1 / 4294967296.0
    u2 = s2 / 4294967296.0
    r = math.sqrt(-2.0 * math.log(u1))
    return s2, r * math.cos(2.0 * math.pi * u2), r * math.sin(2.0 * math.pi * u2)


@dataclass(frozen=True)
class NoiseParams:
    """White Gaussian noise on what a rig measures at the surface (table speed Omega2, table torque T2).
    Off by default (the paper's scenarios); the studies run with 0.05 rad/s and 50 N m."""

    sigma_omega2: float = param(0.0, 'rad/s', 'standard deviation of the noise on the measured table speed',
                                'assumption: studies use 0.05', min=0.0, max=100.0)
    sigma_t2: float = param(0.0, 'N m', 'standard deviation of the noise on the measured table torque',
                            'assumption: studies use 50', min=0.0, max=1e5)
    noise_seed: int = param(1, '-', 'seed of the noise generator (same seed, same noise)', 'chosen',
                            min=0, max=2**31 - 1)
