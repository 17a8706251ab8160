"""The friction_compensator device: T_lob_hat = T_lob(Omega1) of its own friction model (seed,
Section 3; equal to the rock's by default, the paper's perfect-model case)."""
from __future__ import annotations

import numpy as np

from .device import Device, Records, Signal
from .friction import FrictionParams, friction_vector, t_lob
from .jit import device_kernel
from .plant import TORQUE_BOUND

# x = (T_lob_hat,), u = (Omega1,), p = (T_d, alpha1, alpha2, alpha3) of the model


def pack(records: Records, dt: float) -> np.ndarray:
    return np.array(friction_vector(records[FrictionParams]))


def initial(records: Records, dt: float) -> np.ndarray:
    return np.zeros(1)


@device_kernel
def update(t, x, u, p):
    x[0] = t_lob(u[0], p[0], p[1], p[2], p[3])


@device_kernel
def output(x, p, y):
    y[0] = x[0]


FRICTION_COMPENSATOR = Device(
    name='friction_compensator', description='model-based friction estimate T_lob_hat = T_lob(Omega1)',
    records=(FrictionParams,),
    inputs=('omega1',),
    outputs=(Signal('t_lob_hat', 'N m', 'estimated torque on bit', TORQUE_BOUND),),
    state=('t_lob_hat',),
    pack=pack, initial=initial, update=update, output=output)
