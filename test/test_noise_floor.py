"""The floor that measurement noise sets (issue 7's goal at low speed): the information bound, computed
here independently, and an oracle that knows the rock's friction slope, on the twin's plant device."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import expm, solve_discrete_are

from drill_twin.core.friction import FrictionParams
from drill_twin.core.observer import string_model
from drill_twin.core.plant import DrillstringParams
from drill_twin.study.noise_floor import bound_severity, design, floor, information_bound, predicted_std, simulate

SEVERITY_GOAL = 0.1   # issue 7: stick-slip free means severity < 0.1 over the last 50 s
S = DrillstringParams()
HARD_ROCK = replace(FrictionParams(), t_d=1.3 * FrictionParams().t_d)
SLOPE_1_RAD_S = 1.3 * -393.0   # dT_lob/dOmega1 at 1 rad/s (docs/model.md: -393 N m s/rad at nominal T_d)


def bound_here(slope: float, sigma: float, dt: float) -> float:
    """The a-posteriori std of Omega1 of a Kalman filter without process noise on (twist, Omega1, Omega2),
    measuring Omega2: written out here from the string's equations, not taken from the module."""
    a_c = np.array([[0.0, -1.0, 1.0], [S.k / S.j1, -(S.c1 + slope) / S.j1, 0.0], [-S.k / S.j2, 0.0, -S.c2 / S.j2]])
    a = expm(a_c * dt)
    c, r = np.array([[0.0, 0.0, 1.0]]), np.array([[sigma ** 2]])
    p = solve_discrete_are(a.T, c.T, np.eye(3) * 1e-16, r)
    return math.sqrt((p - p @ c.T @ c @ p / (c @ p @ c.T + r))[1, 1])


@pytest.fixture(scope='module')
def hard() -> object:
    return floor(1.0, 1.3, sigma_omega2=0.05, rate_hz=100.0)


def test_the_oracle_reaches_the_information_bound(hard):
    bound = bound_here(SLOPE_1_RAD_S, 0.05, 0.01)
    assert abs(hard.bound_std_rad_s / bound - 1.0) < 0.01, (hard, bound)
    # the twin's nonlinear plant with its noise generator, under the oracle, against the bound
    assert abs(hard.omega1_std_rad_s / bound - 1.0) < 0.05, (hard, bound)
    assert abs(hard.predicted_std_rad_s / hard.omega1_std_rad_s - 1.0) < 0.15, hard
    assert abs(hard.friction_slope_n_m_s_rad - SLOPE_1_RAD_S) < 2.0, hard
    # the string model the module linearises is the observer's, with the slope in the bit's damping
    a, _ = string_model(S.j1, S.j2, S.c1 + SLOPE_1_RAD_S, S.c2, S.k, 0.01)
    assert np.max(np.abs(np.linalg.eigvals(a[:3, :3]))) > 1.0   # the open string at 1 rad/s grows


def test_no_controller_measuring_the_table_speed_holds_the_goal_at_1_rad_s_on_the_hardest_rock(hard):
    assert hard.severity_min > SEVERITY_GOAL, hard            # every seed of the oracle's best design
    assert hard.bound_severity_median > SEVERITY_GOAL and hard.bound_share_below_goal < 0.05, hard
    # the bound follows the noise density: half the noise, or the same noise a sample at 1 kHz, is in reach
    halved = floor(1.0, 1.3, sigma_omega2=0.025, rate_hz=100.0)
    assert halved.severity_max < SEVERITY_GOAL, halved
    fast_sensor = bound_severity(S, HARD_ROCK, 1.0, 0.001, 0.05, windows=50)
    assert np.median(fast_sensor) < SEVERITY_GOAL and bound_here(SLOPE_1_RAD_S, 0.05, 0.001) < 0.5 * hard.bound_std_rad_s
    fast = floor(10.0, 1.0, sigma_omega2=0.05, rate_hz=100.0)
    assert fast.severity_max < 0.01, fast                    # where friction damps the bit the floor is far below


def test_the_oracles_loop_is_stable():
    o = design(S, HARD_ROCK, 1.0, 0.01, 0.05)
    assert math.isfinite(predicted_std(o, 0.05))
    assert information_bound(S, HARD_ROCK, 1.0, 0.01, 0.05).shape == (3, 3)


def test_the_twins_latency_costs_the_oracle_little():
    """In the twin a controller's command reaches the plant two samples after the measurement it was made
    from (controller -> drive -> plant), one more than the oracle assumes: designed for it, the oracle's
    Omega1 std grows by under 2 % (measured 0.3 % at 2 rad/s)."""
    prompt, late = floor(2.0, 1.0), floor(2.0, 1.0, delay=2)
    assert late.omega1_std_rad_s == pytest.approx(prompt.omega1_std_rad_s, rel=0.02), (prompt, late)
    assert late.omega1_std_rad_s < 1.2 * late.bound_std_rad_s


def test_at_1_rad_s_on_the_nominal_rock_even_the_oracle_is_free_on_only_two_of_the_score_seeds():
    """docs/scorecards: the bound's own severity median is 0.083 there, yet the oracle (the rock known, started
    in its steady state, no torque limit, the twin's latency), with any of its torque weights, is stick-slip free
    on at most 2 of seeds 1-5 (measured with 1e-10, its pick: seeds 1 and 3), while within 1.3x of the bound on
    every seed: being within a few per cent of the bound is not enough for 'free' on these seeds."""
    from drill_twin.analysis.metrics import stick_slip_severity
    from drill_twin.core.modes import SCORE_SEEDS
    from drill_twin.study.noise_floor import RHOS
    rock = FrictionParams()
    assert np.median(bound_severity(S, rock, 1.0, 0.01, 0.05)) < SEVERITY_GOAL
    bound = bound_here(-393.0, 0.05, 0.01)
    for rho in RHOS:
        o = design(S, rock, 1.0, 0.01, 0.05, rho=rho, delay=2)
        runs = [simulate(o, S, rock, 0.01, 0.05, seed, 150.0)[-5000:] for seed in SCORE_SEEDS]
        severities = [stick_slip_severity(r) for r in runs]
        assert sum(s < SEVERITY_GOAL for s in severities) <= 2, (rho, severities)
        if rho == RHOS[0]:
            assert max(np.std(r) for r in runs) < 1.3 * bound, rho   # within 1.3x of the bound on every seed
