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

from .device import Device, Records, Signal, slots
from .friction import FrictionParams, friction_vector, t_lob
from .jit import device_kernel
from .observer import ObserverParams, design, gains_vector, kalman_step
from .plant import SPEED_BOUND, TORQUE_BOUND, DrillstringParams
from .spec import param

from .modes import COMPENSATOR_MODES  # noqa: E402,F401  (defined there, for the CLI)


@dataclass(frozen=True)
class CompensatorParams:
    """Where the friction estimate comes from."""

    mode: str = param('model', '-', "'model': T_lob of the friction model at the true Omega1 (paper); "
                      "'observer': Kalman filter on Omega2 and T2 measured; 'off': 0", 'seed, Section 3; observer: design',
                      choices=COMPENSATOR_MODES, runtime=True)


# --- the device's vectors, by name; p ends in the observer's A[16], B[4], L[4] from slot GAINS on, and the
#     filter's estimate (phi_hat, Omega1_hat, Omega2_hat, T_lob) is x[X.phi_hat:], in the order kalman_step keeps
STATE = ('t_lob_hat', 'phi_hat', 'omega1_hat', 'omega2_hat', 't_lob_filter')
INPUTS = ('omega1', 'omega2_measured', 't2_measured')
PARAMS = ('mode', 't_d', 'alpha1', 'alpha2', 'alpha3', 'k')
X, U, P = slots(STATE), slots(INPUTS), slots(PARAMS)
GAINS = len(PARAMS)
MODEL, OBSERVER = COMPENSATOR_MODES.index('model'), COMPENSATOR_MODES.index('observer')


def pack(records: Records, dt: float) -> np.ndarray:
    s, o = records[DrillstringParams], records[ObserverParams]
    a, b, gain = design(s.j1, s.j2, s.c1, s.c2, s.k, dt, o.observer_t_lob_rate, o.observer_sigma_omega2,
                        o.observer_sigma_t2)
    mode = float(COMPENSATOR_MODES.index(records[CompensatorParams].mode))
    return np.array((mode, *friction_vector(records[FrictionParams]), s.k, *gains_vector(a, b, gain)))


def initial(records: Records, dt: float) -> np.ndarray:
    return np.zeros(len(STATE))


@device_kernel
def update(t, x, u, p):
    kalman_step(x, X.phi_hat, p, GAINS, u[U.t2_measured], u[U.omega2_measured])
    if p[P.mode] == MODEL:
        x[X.t_lob_hat] = t_lob(u[U.omega1], p[P.t_d], p[P.alpha1], p[P.alpha2], p[P.alpha3])
    elif p[P.mode] == OBSERVER:
        x[X.t_lob_hat] = x[X.t_lob_filter]
    else:
        x[X.t_lob_hat] = 0.0


@device_kernel
def output(x, p, y):
    y[0] = x[X.t_lob_hat]
    y[1] = x[X.omega1_hat]
    y[2] = x[X.omega2_hat] - x[X.omega1_hat]
    y[3] = p[P.k] * x[X.phi_hat]


FRICTION_COMPENSATOR = Device(
    name='friction_compensator', description='friction estimate T_lob_hat (model or surface observer) and bit estimates',
    records=(CompensatorParams, FrictionParams, ObserverParams, DrillstringParams),
    inputs=INPUTS,
    outputs=(Signal('t_lob_hat', 'N m', 'estimated torque on bit', TORQUE_BOUND),
             Signal('omega1_hat', 'rad/s', 'bit speed estimated from the surface (observer)', SPEED_BOUND),
             Signal('twist_rate_hat', 'rad/s', 'twist rate Omega2 - Omega1 estimated (observer)', SPEED_BOUND),
             Signal('string_torque_hat', 'N m', 'torque in the string k phi estimated (observer)', TORQUE_BOUND)),
    state=STATE,
    pack=pack, initial=initial, update=update, output=output)
