"""Metrics on signals whose answers are known analytically."""
from __future__ import annotations

import math

import numpy as np
import pytest

from drill_twin.analysis.metrics import (amplitude, overshoot, rise_time, run_metrics, settling_time,
                                         stick_slip_severity, stuck_fraction)

T = np.arange(0.0, 60.0, 0.001)


def test_ssi_of_a_sine_is_amplitude_over_mean():
    y = 10.0 + 3.0 * np.sin(2 * math.pi * 0.2 * T)
    assert stick_slip_severity(y) == pytest.approx(0.3, rel=1e-4)
    assert amplitude(y) == pytest.approx(3.0, rel=1e-6)


def test_stuck_fraction_of_a_rectified_sine():
    y = np.maximum(0.0, np.sin(2 * math.pi * 0.5 * T))   # zero half the time
    assert stuck_fraction(y, threshold=1e-9) == pytest.approx(0.5, abs=2e-3)


@pytest.mark.parametrize('tau', [0.5, 2.0, 5.0])
def test_first_order_step_rise_and_settling(tau):
    y = 10.0 * (1.0 - np.exp(-T / tau))
    assert settling_time(T, y, 10.0, 0.05) == pytest.approx(tau * math.log(20.0), rel=1e-4)
    assert rise_time(T, y, 10.0) == pytest.approx(tau * math.log(9.0), rel=1e-4)
    assert overshoot(y, 10.0, 0.0) == 0.0


def test_step_at_a_later_time_is_measured_from_the_step():
    t0, tau = 5.0, 1.0
    y = np.where(T < t0, 0.0, 4.0 * (1.0 - np.exp(-(T - t0) / tau)))
    assert settling_time(T, y, 4.0, 0.05, t0=t0) == pytest.approx(tau * math.log(20.0), rel=1e-3)


def test_underdamped_overshoot_and_no_settling_when_oscillating():
    zeta, wn = 0.2, 2.0
    wd = wn * math.sqrt(1 - zeta ** 2)
    y = 1 - np.exp(-zeta * wn * T) * (np.cos(wd * T) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * T))
    assert overshoot(y, 1.0, 0.0) == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)), rel=1e-3)
    osc = 1.0 + 0.5 * np.sin(T)
    assert math.isnan(settling_time(T, osc, 1.0, 0.05))


def test_run_metrics_window_and_steady_state_error():
    w1 = 9.0 + 0.5 * np.sin(2 * math.pi * 0.2 * T)
    w2 = np.full_like(T, 9.5)
    ref = np.full_like(T, 10.0)
    m = run_metrics(T, w1, w2, ref, np.full_like(T, 4000.0), np.full_like(T, 1.0), window=(40.0, 60.0))
    assert m['window_s'] == [40.0, pytest.approx(59.999)]
    assert m['bit_speed']['steady_state_error'] == pytest.approx(1.0, abs=1e-3)
    assert m['table_speed']['steady_state_error'] == pytest.approx(0.5)
    assert m['stick_slip_severity'] == pytest.approx(0.5 / 9.0, rel=1e-3)
    with pytest.raises(ValueError, match='no samples'):
        run_metrics(T, w1, w2, ref, w2, w2, window=(100.0, 200.0))


# --- against the setpoint, and "not settled"

from drill_twin.analysis.metrics import last_outside, speed_metrics, step_start  # noqa: E402


def test_settling_is_to_the_setpoint_not_to_the_signals_own_mean():
    y = 11.0 * (1.0 - np.exp(-T / 2.0))           # settles at 11, 10 % above the setpoint 10
    assert math.isnan(settling_time(T, y, 10.0, 0.05))
    assert last_outside(T, y, 10.0, 0.05) == T[-1]   # still outside the band at the last sample
    # to its own final value it would settle at 2 ln 20 s: the old, wrong answer
    assert settling_time(T, y, 11.0, 0.05) == pytest.approx(2.0 * math.log(20.0), rel=1e-4)


@pytest.mark.parametrize('margin, settled', [(0.5, False), (1.5, True)])
def test_not_settled_when_the_band_is_entered_within_the_last_second(margin, settled):
    end = T[-1]
    tau = (end - margin) / math.log(20.0)           # enters the +-5 % band margin seconds before the end
    y = 10.0 * (1.0 - np.exp(-T / tau))
    s = settling_time(T, y, 10.0, 0.05)
    if settled:
        assert s == pytest.approx(end - margin, abs=2e-3)
    else:
        assert math.isnan(s)
    assert last_outside(T, y, 10.0, 0.05) == pytest.approx(end - margin, abs=2e-3)


def test_a_signal_inside_the_band_throughout_settles_at_zero_and_a_zero_setpoint_never_settles():
    assert settling_time(T, np.full_like(T, 10.2), 10.0, 0.05) == 0.0
    assert math.isnan(last_outside(T, np.full_like(T, 10.2), 10.0, 0.05))
    assert math.isnan(settling_time(T, np.zeros_like(T), 0.0, 0.05))


def test_step_metrics_from_the_setpoint_step_and_against_the_setpoint():
    t0, tau = 5.0, 1.5
    ref = np.where(T < t0, 0.0, 10.0)
    bit = np.where(T < t0, 0.0, 10.0 * (1.0 - np.exp(-(T - t0) / tau)))
    table = np.where(T < t0, 0.0, 12.0 * (1.0 - np.exp(-(T - t0) / tau)))   # ends 20 % above the setpoint
    slow = np.where(T < t0, 0.0, 8.0 * (1.0 - np.exp(-(T - t0) / tau)))     # never reaches 90 % of it
    b = speed_metrics(T, bit, ref, (40.0, 60.0))
    assert b['step_time_s'] == pytest.approx(t0)
    assert b['setpoint_rad_s'] == 10.0
    assert b['settling_time_5pct_s'] == pytest.approx(tau * math.log(20.0), rel=1e-3)
    assert b['rise_time_s'] == pytest.approx(tau * math.log(9.0), rel=1e-3)
    assert b['overshoot'] == 0.0
    t = speed_metrics(T, table, ref, (40.0, 60.0))
    assert math.isnan(t['settling_time_5pct_s'])
    assert t['overshoot'] == pytest.approx(0.2, abs=1e-6)
    # 10 % and 90 % of the setpoint (1 and 9 rad/s) on 12 (1 - exp(-s/tau)): s = tau ln(12/11), tau ln(12/3)
    assert t['rise_time_s'] == pytest.approx(tau * math.log(11.0 / 3.0), rel=1e-3)
    s = speed_metrics(T, slow, ref, (40.0, 60.0))
    assert math.isnan(s['rise_time_s']) and math.isnan(s['settling_time_5pct_s'])


def test_a_ramped_setpoint_is_measured_from_the_start_of_its_ramp():
    """Ramp 0 -> 10 rad/s over 1..11 s, the speed 0.5 s behind it and 0.2 rad/s over at the end: the step
    starts at 1 s, the overshoot is 0.2 of the whole 10 rad/s step (not of the last ramp increment)."""
    t = np.arange(0.0, 30.0, 0.01)
    ref = np.clip(t - 1.0, 0.0, 10.0)
    y = np.clip(t - 1.5, 0.0, 10.2)
    assert step_start(t, ref) == pytest.approx(1.01)   # the first sample that left the old value
    m = speed_metrics(t, y, ref, (20.0, 30.0))
    assert m["step_time_s"] == pytest.approx(1.01)
    assert m['overshoot'] == pytest.approx(0.02, abs=1e-9)
    assert m['rise_time_s'] == pytest.approx(8.0, abs=0.02)
