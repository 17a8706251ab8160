"""The two-inertia model that the observer and controllers assume for a string: its parameters from the
string description, by one rule.

- k: the static torsional stiffness of the whole string, 1 / sum over sections of L_s / (G J_s);
- J1: the bit lump plus the Rayleigh tip inertia of the string: int rho J(x) (u(x) / u(L))^2 dx with u the
  static twist shape under a torque at the bit, u(x) = int_0^x ds / (G J(s)) (a third of the pipe's own
  inertia for a uniform string; the collars near the bit count almost fully);
- J2: the top drive's inertia (the string's share near the surface is neglected: u is small there);
- C1, C2: the bit's and the top drive's viscous damping (the along-string damping and wellbore friction
  are not in the two-inertia model).

For ``strings/paper_equivalent.yaml`` this gives Table 1 (k 473, J1 374, J2 2122, C1 0.5, C2 425).
"""
from __future__ import annotations

import numpy as np

from .plant import DrillstringParams
from .string_file import StringDescription

POINTS_PER_SECTION = 2001   # Simpson's rule on each section (u is linear in a section: exact up to rounding)


def two_inertia_equivalent(s: StringDescription) -> DrillstringParams:
    """DrillstringParams (j1, j2, c1, c2, k) of ``s`` by the rule of the module docstring."""
    compliance = 0.0   # u at the top of the current section [rad per N m]
    tip = 0.0          # int rho J u^2 dx so far
    for sec in s.sections:
        gj = sec.g_pa * sec.polar_moment_m4
        x = np.linspace(0.0, sec.length_m, POINTS_PER_SECTION)
        u = compliance + x / gj
        w = np.ones(POINTS_PER_SECTION)
        w[1:-1:2], w[2:-1:2] = 4.0, 2.0
        tip += sec.rho_kg_m3 * sec.polar_moment_m4 * float(np.dot(w, u * u)) * (x[1] - x[0]) / 3.0
        compliance += sec.length_m / gj
    return DrillstringParams(j1=float(s.bit.inertia_kg_m2 + tip / compliance ** 2), j2=s.top_drive.inertia_kg_m2,
                             c1=s.bit.damping_n_m_s_per_rad, c2=s.top_drive.damping_n_m_s_per_rad, k=1.0 / compliance)
