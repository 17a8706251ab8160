"""The bound of one run (drill_twin/study/finite_bound.py): the twin's own noise, the steady-state bound where the
estimate converges fast, the expectation from an independent covariance recursion, and the nearly undamped mode."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from drill_twin.core.friction import FrictionParams
from drill_twin.core.lqg import operating_point
from drill_twin.core.observer import string_model
from drill_twin.core.plant import DrillstringParams
from drill_twin.study.finite_bound import PRIOR, filter_gains, finite_bound_at, late_error_std, omega2_draws
from drill_twin.study.spec import parse

from test_noise_floor import bound_here

S = DrillstringParams()
DT, SIGMA, DURATION, LATE = 0.01, 0.05, 150.0, 50.0


def _a(omega_ref: float, t_d_scale: float) -> np.ndarray:
    rock = replace(FrictionParams(), t_d=FrictionParams().t_d * t_d_scale)
    return string_model(S.j1, S.j2, S.c1 + operating_point(S, rock, omega_ref)[0], S.c2, S.k, DT)[0]


def _slope(omega_ref: float, t_d_scale: float) -> float:
    return operating_point(S, replace(FrictionParams(), t_d=FrictionParams().t_d * t_d_scale), omega_ref)[0]


def test_the_noise_is_the_plants_own():
    """The draws the bound runs on are the table-speed noise of a twin run with that seed."""
    from drill_twin.core.twin import run_monolithic
    from drill_twin.study.cells import cell_config
    spec = parse({'study': {'name': 'x', 'duration_s': 60.0, 'omega_ref': [2.0], 't_d_scale': [1.0],
                            'controller': ['pi'], 'compensator': ['off'], 'noise': [True], 'noise_seed': 7}})
    (cell,) = spec.cells()
    run = run_monolithic(cell_config(spec, cell))
    noise = (run.omega2_measured - run.omega2)[1:]
    assert np.allclose(noise, spec.sigma_omega2 * omega2_draws(7, noise.size), rtol=0, atol=1e-9)


def test_where_the_bit_is_unstable_a_run_reaches_the_steady_state_bound():
    """At 1 rad/s the estimate converges in seconds: over seeds the run's bound is the steady-state one."""
    steady = bound_here(_slope(1.0, 1.0), SIGMA, DT)
    runs = [finite_bound_at(1.0, 1.0, DT, SIGMA, DURATION, LATE, seed) for seed in range(1, 21)]
    assert math.sqrt(np.mean(np.square(runs))) == pytest.approx(steady, rel=0.1), (runs, steady)


def test_over_seeds_it_is_the_expectation_of_an_independent_covariance_recursion():
    """The mean late-window variance over 200 seeds at 3 rad/s on the 0.7x rock against E[window variance]
    from the covariance of (error, its sum over the window), propagated here in numpy."""
    a = _a(3.0, 0.7)
    n, late, r = 4, int(LATE / DT) + 1, SIGMA ** 2
    steps = int(DURATION / DT)
    p = np.diag(np.square(PRIOR))
    x, v, mean_p = np.zeros(n), 0.0, 0.0   # E[e S], E[S^2], sum of E[e1^2] over the window
    for k in range(steps):
        p = a @ p @ a.T + np.eye(n) * 1e-16
        g = p[:, 2] / (p[2, 2] + r)
        p = p - np.outer(g, p[2, :])
        x = a @ x
        x = x - g * x[2]
        if k >= steps - late:
            v += 2 * x[1] + p[1, 1]
            x = x + p[:, 1]
            mean_p += p[1, 1]
    expected = mean_p / late - v / late ** 2
    runs = [finite_bound_at(3.0, 0.7, DT, SIGMA, DURATION, LATE, seed) ** 2 for seed in range(1, 201)]
    assert np.mean(runs) == pytest.approx(expected, rel=0.2), (np.mean(runs), expected)


def test_where_the_strings_mode_is_nearly_undamped_the_runs_length_sets_the_bound():
    """At 3.5 rad/s the string's 0.19 Hz mode decays over minutes. The steady-state bound is all but zero there
    (a stable mode without process noise is known exactly in the end: 1e-6 rad/s, set by the filter's 1e-16
    floor), but in one 150 s run no estimate converges: about 1e-3 rad/s, and a run four times as long
    more than halves it (the estimate converges with the run's length, not in seconds)."""
    mode = max(np.linalg.eigvals(_a(3.5, 1.0)[:3, :3]), key=lambda e: abs(np.angle(e)))
    assert 0.9 < abs(mode) < 1.0 and -DT / math.log(abs(mode)) > 120.0, mode   # time constant over 2 min
    assert bound_here(_slope(3.5, 1.0), SIGMA, DT) < 1e-5
    runs = [finite_bound_at(3.5, 1.0, DT, SIGMA, DURATION, LATE, seed) for seed in range(1, 6)]
    longer = [finite_bound_at(3.5, 1.0, DT, SIGMA, 4 * DURATION, LATE, seed) for seed in range(1, 6)]
    assert 3e-4 < np.median(runs) < 3e-3 and np.median(longer) < 0.5 * np.median(runs), (runs, longer)


@pytest.mark.parametrize('omega_ref, t_d_scale, change', [(3.0, 0.7, 0.03), (4.0, 1.0, 0.15)])
def test_a_narrower_prior_lowers_the_bound_a_little(omega_ref, t_d_scale, change):
    """A tenth of PRIOR lowers the run's bound by 2-3 % at 3 rad/s and by 4-12 % at 4 rad/s (the docstring:
    where the mode is stable what the prior tells lasts; measured on seeds 1-5, here seed 4)."""
    a, draws = _a(omega_ref, t_d_scale), omega2_draws(4, int(DURATION / DT))
    late = int(LATE / DT) + 1
    wide = late_error_std(a, filter_gains(a, np.array(PRIOR), SIGMA, draws.size), SIGMA, draws, late)
    narrow = late_error_std(a, filter_gains(a, np.array(PRIOR) / 10.0, SIGMA, draws.size), SIGMA, draws, late)
    assert (1.0 - change) * wide < narrow <= wide, (narrow, wide)
