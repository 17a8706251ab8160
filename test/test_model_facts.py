"""The model facts of docs/model.md, computed by the core."""
from __future__ import annotations

import math

import numpy as np
import pytest

from drill_twin.core.friction import t_lob, t_lob_slope
from drill_twin.core.params import (ControllerParams, DrillstringParams, FrictionParams, SetpointParams,
                                    TimingParams)
from drill_twin.core.plant import plant_rhs
from drill_twin.core.twin import TwinConfig, run_monolithic

D, F = DrillstringParams(), FrictionParams()
FP = (F.t_d, F.alpha1, F.alpha2, F.alpha3)


def test_string_eigenfrequency():
    assert math.sqrt(D.k / D.j1) == pytest.approx(1.1246, abs=5e-5)


def test_friction_peak_and_steepest_descent():
    w = np.linspace(0.0, 3.0, 300001)
    torque = np.array([t_lob(x, *FP) for x in w])
    i = torque.argmax()
    assert torque[i] == pytest.approx(986.0, abs=0.1)
    assert w[i] == pytest.approx(0.472, abs=1e-3)
    slope = np.array([t_lob_slope(x, *FP) for x in w])
    j = slope.argmin()
    assert slope[j] == pytest.approx(-398.0, abs=1.0)
    assert w[j] == pytest.approx(0.921, abs=1e-3)


def test_slope_function_is_the_derivative():
    for x in (-2.0, -0.3, 0.01, 0.5, 0.9, 4.0):
        h = 1e-6
        numeric = (t_lob(x + h, *FP) - t_lob(x - h, *FP)) / (2 * h)
        assert t_lob_slope(x, *FP) == pytest.approx(numeric, rel=1e-6)


def test_stiff_near_zero_speed():
    slope0 = t_lob_slope(0.0, *FP)
    assert slope0 == pytest.approx(F.t_d * 2 / math.pi * (F.alpha1 + F.alpha3), rel=1e-12)
    assert slope0 == pytest.approx(1.42e4, rel=5e-3)
    assert D.j1 / slope0 == pytest.approx(0.026, abs=5e-4)


def test_friction_is_odd_and_saturates():
    assert t_lob(10.0, *FP) == pytest.approx(499.1, abs=0.05)
    assert t_lob(-3.0, *FP) == -t_lob(3.0, *FP)
    assert t_lob(0.0, *FP) == 0.0


def test_steady_twist_at_10_rad_s_is_an_equilibrium():
    w = 10.0
    phi = (t_lob(w, *FP) + D.c1 * w) / D.k
    assert phi == pytest.approx(1.0657, abs=1e-4)
    t2 = D.c2 * w + D.k * phi
    derivs = plant_rhs(w, phi, w, t2, D.j1, D.j2, D.c1, D.c2, D.k, *FP)
    assert derivs[1] == pytest.approx(0.0, abs=1e-12)
    assert derivs[2] == 0.0
    assert derivs[3] == pytest.approx(0.0, abs=1e-12)


def _run(mode: str, ref: float, seconds: float, **ctrl) -> object:
    cfg = TwinConfig(controller=ControllerParams(mode=mode, **ctrl), setpoint=SetpointParams(setpoint_values=(ref,)),
                     timing=TimingParams(clock_mode='lockstep', duration_s=seconds))
    return run_monolithic(cfg)


def test_open_loop_cannot_reach_the_setpoint():
    # u = 0: at any equilibrium C2 (Omega_ref - Omega) = k phi = T_lob(Omega) + C1 Omega > 0
    tr = _run('open_loop', 10.0, 400.0)
    late = tr.t > 300.0
    w1, w2 = tr.omega1[late].mean(), tr.omega2[late].mean()
    phi = (tr.phi2 - tr.phi1)[late].mean()
    assert w1 < 9.5 and w2 < 9.5
    assert D.c2 * (10.0 - w2) == pytest.approx(D.k * phi, rel=0.02)


@pytest.mark.parametrize('mode, ref', [('open_loop', 4.0), ('pi', 2.0)])
def test_low_speed_stick_slip_limit_cycle(mode, ref):
    tr = _run(mode, ref, 120.0)
    late = tr.t > 60.0
    w = tr.omega1[late]
    assert w.min() < 0.05                   # the bit stops ...
    assert w.max() > 1.4 * ref              # ... and spins up to well above the setpoint
    x = w - w.mean()
    ups = tr.t[late][1:][(x[:-1] < 0) & (x[1:] >= 0)]
    assert 5.0 <= np.diff(ups).mean() <= 6.5


def test_paper_controller_at_10_rad_s_leaves_long_bit_oscillations():
    tr = _run('pi', 10.0, 60.0)
    late = tr.t > 40.0
    assert tr.omega1[late].max() - tr.omega1[late].min() > 1.0   # not "without much oscillation"
    assert tr.omega1[late].min() > 0.1                            # but no sticking at 10 rad/s


def test_paper_error_sign_is_positive_feedback():
    tr = _run('pi', 10.0, 60.0, error_sign='paper', friction_compensation=False)
    good = _run('pi', 10.0, 60.0, friction_compensation=False)
    # with e = Omega1 - Omega_ref the integral drives the torque down: the bit ends far below the setpoint
    assert tr.omega1[-500:].mean() < good.omega1[-500:].mean() - 2.0
