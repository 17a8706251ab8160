"""The friction_compensator device: the estimate T_lob_hat the controller adds to its command, and
the bit estimates of the surface-only observer.

``mode`` chooses where T_lob_hat comes from:

- ``model`` (default, the paper's Section 3): T_lob_hat = T_lob(Omega1) of the compensator's own
  friction model, evaluated at the *true* bit speed (equal to the rock's by default: the paper's
  perfect-model case);
- ``observer``: the Kalman filter of :mod:`drill_twin.core.observer` on the measured table speed and
  torque only (no friction curve, no Omega1);
- ``off``: T_lob_hat = 0.

The observer runs in every mode, so Omega1_hat, the twist rate and the string torque k phi_hat are
always surface-only estimates; only T_lob_hat depends on the mode.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .device import Device, Records, Signal
from .friction import FrictionParams, friction_vector, t_lob
from .jit import device_kernel
from .observer import ObserverParams, design, gains_vector, kalman_step
from .plant import SPEED_BOUND, TORQUE_BOUND, DrillstringParams
from .spec import param

COMPENSATOR_MODES = ('off', 'model', 'observer')


@dataclass(frozen=True)
class CompensatorParams:
    """Where the friction estimate comes from."""

    mode: str = param('model', '-', "'model': T_lob of the friction model at the true Omega1 (paper); "
                      "'observer': Kalman filter on Omega2 and T2 measured; 'off': 0", 'seed, Section 3; observer: design',
                      choices=COMPENSATOR_MODES, runtime=True)


# x = (T_lob_hat, phi_hat, Omega1_hat, Omega2_hat, T_lob of the filter), u = (Omega1, Omega2 meas., T2 meas.),
# p = (mode, T_d, alpha1, alpha2, alpha3, k of the model, A[16], B[4], L[4])
GAINS = 6


def pack(records: Records, dt: float) -> np.ndarray:
    s, o = records[DrillstringParams], records[ObserverParams]
    a, b, gain = design(s.j1, s.j2, s.c1, s.c2, s.k, dt, o.observer_t_lob_rate, o.observer_sigma_omega2,
                        o.observer_sigma_t2)
    mode = float(COMPENSATOR_MODES.index(records[CompensatorParams].mode))
    return np.array((mode, *friction_vector(records[FrictionParams]), s.k, *gains_vector(a, b, gain)))


def initial(records: Records, dt: float) -> np.ndarray:
    return np.zeros(5)


@device_kernel
def update(t, x, u, p):
    kalman_step(x, 1, p, GAINS, u[2], u[1])
    if p[0] == 1.0:
        x[0] = t_lob(u[0], p[1], p[2], p[3], p[4])
    elif p[0] == 2.0:
        x[0] = x[4]
    else:
        x[0] = 0.0


@device_kernel
def output(x, p, y):
    y[0] = x[0]
    y[1] = x[2]
    y[2] = x[3] - x[2]
    y[3] = p[5] * x[1]


FRICTION_COMPENSATOR = Device(
    name='friction_compensator', description='friction estimate T_lob_hat (model or surface observer) and bit estimates',
    records=(CompensatorParams, FrictionParams, ObserverParams, DrillstringParams),
    inputs=('omega1', 'omega2_measured', 't2_measured'),
    outputs=(Signal('t_lob_hat', 'N m', 'estimated torque on bit', TORQUE_BOUND),
             Signal('omega1_hat', 'rad/s', 'bit speed estimated from the surface (observer)', SPEED_BOUND),
             Signal('twist_rate_hat', 'rad/s', 'twist rate Omega2 - Omega1 estimated (observer)', SPEED_BOUND),
             Signal('string_torque_hat', 'N m', 'torque in the string k phi estimated (observer)', TORQUE_BOUND)),
    state=('t_lob_hat', 'phi_hat', 'omega1_hat', 'omega2_hat', 't_lob_filter'),
    pack=pack, initial=initial, update=update, output=output)
