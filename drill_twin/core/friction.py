"""Torque on bit T_lob(Omega1), Eq. (4) of the seed paper, and its parameter record."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .jit import kernel
from .spec import EQ4, param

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


@dataclass(frozen=True)
class FrictionParams:
    """Torque on bit T_lob(Omega1), Eq. (4)."""

    t_d: float = param(500.0, 'N m', 'T_lobdyn: friction torque scale', EQ4, min=0.0)
    alpha1: float = param(9.5, 's/rad', 'alpha1: Stribeck hump gain', EQ4, min=0.0)
    alpha2: float = param(2.2, 's/rad', 'alpha2: Stribeck decay rate', EQ4, min=0.0)
    alpha3: float = param(35.0, 's/rad', 'alpha3: atan steepness at zero speed', EQ4, min=0.0)


def friction_vector(f: FrictionParams) -> tuple[float, float, float, float]:
    """(T_d, alpha1, alpha2, alpha3): the order :func:`t_lob` takes them."""
    return (f.t_d, f.alpha1, f.alpha2, f.alpha3)
