"""The plant integrator against a high-accuracy solution of the same equations, through stick-slip."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from drill_twin.core.friction import t_lob
from drill_twin.core.params import DrillstringParams, FrictionParams, InitialState
from drill_twin.core.device import NonFiniteStateError
from drill_twin.core.plant import PLANT

D, F = DrillstringParams(), FrictionParams()


def reference(t2: float, t_end: float, t_eval: np.ndarray) -> np.ndarray:
    def f(_t, x):
        _phi1, w1, phi, w2 = x
        return [w1, (-D.c1 * w1 + D.k * phi - t_lob(w1, F.t_d, F.alpha1, F.alpha2, F.alpha3)) / D.j1,
                w2 - w1, (-D.c2 * w2 - D.k * phi + t2) / D.j2]
    sol = solve_ivp(f, (0.0, t_end), [0.0, 0.0, 0.0, 0.0], method='Radau', rtol=1e-12, atol=1e-12,
                    t_eval=t_eval, max_step=1e-3)
    assert sol.success
    return sol.y.T


@pytest.mark.parametrize('rate_hz', [100.0, 1000.0])
def test_integrator_tracks_reference_through_stick_slip(rate_hz):
    t2 = 425.0 * 4.0          # open loop at Omega_ref = 4 rad/s: stick-slip from the first cycle
    t_end = 25.0
    dt = 1.0 / rate_hz
    plant = PLANT.instance({DrillstringParams: D, FrictionParams: F, InitialState: InitialState()}, dt)
    n = int(round(t_end / dt))
    got = np.array([plant.step(0.0, [t2]) is not None and plant.x[:4].copy() for _ in range(n)])  # phi1, w1, phi, w2
    ref = reference(t2, t_end, dt * np.arange(1, n + 1))
    w1 = ref[:, 1]
    assert w1.min() < 0.02 and w1.max() > 5.0      # the episode really sticks and slips
    stuck = np.abs(w1) < 0.1
    assert stuck.any()
    err = np.abs(got - ref)
    assert err[:, 1].max() < 1e-6                  # bit speed [rad/s]
    assert err[:, 3].max() < 1e-6                  # table speed [rad/s]
    assert err[:, 2].max() < 1e-6                  # twist [rad]
    assert err[stuck, 1].max() < 1e-6              # in particular in the stiff region


def test_integrator_refuses_a_non_finite_state():
    plant = PLANT.instance({DrillstringParams: DrillstringParams(j1=1e-300), FrictionParams: F,
                            InitialState: InitialState(omega1_0=1.0)}, 0.01)
    with pytest.raises(NonFiniteStateError, match='not finite'):
        plant.step(0.0, [1e308])
