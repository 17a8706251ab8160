"""The floor that measurement noise sets (issue 7's goal at low speed): an oracle that knows the rock's
friction slope, on the twin's plant device, against its own linear prediction and issue 7's 0.1."""
from __future__ import annotations

import math

import numpy as np

from drill_twin.core.friction import FrictionParams
from drill_twin.core.plant import DrillstringParams
from drill_twin.study.noise_floor import design, floor, predicted_std

SEVERITY_GOAL = 0.1   # issue 7: stick-slip free means severity < 0.1 over the last 50 s


def test_the_oracles_simulated_bit_speed_spread_matches_its_linear_prediction():
    f = floor(1.0, 1.3)
    assert math.isfinite(f.predicted_std_rad_s) and f.predicted_std_rad_s > 0.0
    # a Lyapunov equation on the linear loop against the twin's nonlinear plant with its noise generator
    assert abs(f.omega1_std_rad_s / f.predicted_std_rad_s - 1.0) < 0.15, f
    # the friction slope of Eq. (4) at 1 rad/s, 1.3 x T_d (MODEL-NOTES: -393 N m s/rad at nominal T_d)
    assert abs(f.friction_slope_n_m_s_rad - 1.3 * -393.0) < 2.0, f


def test_no_controller_measuring_the_table_speed_holds_the_goal_at_1_rad_s_on_the_hardest_rock():
    f = floor(1.0, 1.3, sigma_omega2=0.05, rate_hz=100.0)
    assert f.severity_min > SEVERITY_GOAL, f      # every seed of the best design, above the goal
    halved = floor(1.0, 1.3, sigma_omega2=0.025, rate_hz=100.0)
    assert halved.severity_max < SEVERITY_GOAL, halved   # half the noise: the goal is within reach
    fast = floor(10.0, 1.0, sigma_omega2=0.05, rate_hz=100.0)
    assert fast.severity_max < 0.01, fast        # where friction damps the bit the floor is far below it


def test_the_oracles_loop_is_stable_and_unstable_without_feedback():
    s, rock = DrillstringParams(), FrictionParams(t_d=650.0)
    o = design(s, rock, 1.0, 0.01, 0.05)
    assert math.isfinite(predicted_std(o, 0.05))
    assert np.max(np.abs(np.linalg.eigvals(o.f[:3, :3]))) > 1.0   # the open string at 1 rad/s grows (Stribeck)
