"""Torque on bit T_lob(Omega1), Eq. (4) of the seed paper."""
from __future__ import annotations

import math

from .jit import kernel

TWO_OVER_PI = 2.0 / math.pi


@kernel
def t_lob(omega1: float, t_d: float, alpha1: float, alpha2: float, alpha3: float) -> float:
    """T_lob [N m] at bit speed ``omega1`` [rad/s]: T_d (2/pi)(a1 W e^(-a2|W|) + atan(a3 W))."""
    return t_d * TWO_OVER_PI * (alpha1 * omega1 * math.exp(-alpha2 * abs(omega1)) + math.atan(alpha3 * omega1))


@kernel
def t_lob_slope(omega1: float, t_d: float, alpha1: float, alpha2: float, alpha3: float) -> float:
    """dT_lob/dOmega1 [N m s/rad]."""
    w = abs(omega1)
    return t_d * TWO_OVER_PI * (alpha1 * math.exp(-alpha2 * w) * (1.0 - alpha2 * w)
                                + alpha3 / (1.0 + (alpha3 * omega1) ** 2))
