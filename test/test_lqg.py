"""lqg, the surface-only law designed on the nominal rock: where the oracle (which knows the rock) reaches the
information bound, lqg does too and lqr does not; it commands exactly as lqr until the rig is at speed; on a
rock it cannot hold it hands back to lqr instead of running away; its gains never read the rig's rock."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drill_twin.core.controller import CONTROLLER
from drill_twin.core.friction import FrictionParams
from drill_twin.core.twin import run_monolithic
from drill_twin.study.cells import LATE_S, cell_config
from drill_twin.study.score import bound_std
from drill_twin.study.spec import Cell, parse

SPEC = parse({'study': {'name': 't', 'duration_s': 150.0}})   # the map's cells: noise 0.05 rad/s and 50 N m
SEEDS = (1, 2, 3, 4, 5)
LATE = int(LATE_S * SPEC.rate_hz)


def late_std(law: str, omega_ref: float, t_d_scale: float, seed: int) -> float:
    run = run_monolithic(cell_config(replace(SPEC, noise_seed=seed), Cell(0, omega_ref, t_d_scale, law, 'observer',
                                                                          1.0, True)))
    return float(np.std(run.omega1[-LATE:]))


@pytest.mark.parametrize('omega_ref, t_d_scale', [(0.5, 1.0), (2.0, 0.85), (2.5, 1.15)])
def test_lqg_is_within_1_3_of_the_bound_where_lqr_is_not(omega_ref, t_d_scale):
    """Median over five noise seeds of Omega1's std over the last 50 s, against the information bound
    (tested on its own in test_noise_floor). Measured 2026-12-18: lqg 1.07, 1.13, 1.07; lqr 1.89, 1.53, 1.88."""
    bound = bound_std(SPEC, omega_ref, t_d_scale)
    lqg = np.median([late_std('lqg', omega_ref, t_d_scale, s) for s in SEEDS]) / bound
    lqr = np.median([late_std('lqr', omega_ref, t_d_scale, s) for s in SEEDS]) / bound
    assert lqg < 1.3 < lqr, (lqg, lqr)


def test_lqg_commands_as_lqr_until_the_rig_is_at_speed_then_its_own():
    """Bit for bit lqr's run while Omega_ref ramps (1 rad/s^2 to 2 rad/s: 2 s) and for lqg_handover_s (5 s)
    after; then its own commands."""
    cfg = cell_config(SPEC, Cell(0, 2.0, 1.0, 'lqg', 'observer', 1.0, True))
    lqg = run_monolithic(cfg)
    lqr = run_monolithic(replace(cfg, controller=replace(cfg.controller, mode='lqr')))
    same = int((2.0 + 5.0) * SPEC.rate_hz)
    assert lqg.t2_command[:same].tobytes() == lqr.t2_command[:same].tobytes()
    assert not np.array_equal(lqg.t2_command[same:same + 500], lqr.t2_command[same:same + 500])


def test_on_a_rock_it_cannot_hold_lqg_hands_back_to_lqr_instead_of_running_away():
    """1 rad/s on the 1.3x rock, where the bound itself is not stick-slip free (test_noise_floor): lqg's
    high gains would saturate and run away (seen: the bit at +-80 rad/s); it hands back to lqr each time its
    command leaves the limits, and the bit stays where lqr keeps it."""
    cfg = cell_config(SPEC, Cell(0, 1.0, 1.3, 'lqg', 'observer', 1.0, True))
    lqg = run_monolithic(cfg)
    lqr = run_monolithic(replace(cfg, controller=replace(cfg.controller, mode='lqr')))
    assert np.isfinite(lqg.omega1).all()
    assert np.abs(lqg.omega1[-LATE:]).max() < 1.5 * np.abs(lqr.omega1[-LATE:]).max() < 5.0
    assert np.mean(np.abs(lqg.t2_command[-LATE:]) >= 10000.0) < 0.01


def test_lqgs_gains_never_read_the_rigs_rock():
    """The controller device is given no friction record: whatever rock the twin runs, lqg's packed
    parameters are those of its own design rock (Table 1's unless lqg_design_t_d_scale says otherwise)."""
    assert FrictionParams not in CONTROLLER.records
    cfg = cell_config(SPEC, Cell(0, 2.0, 1.3, 'lqg', 'observer', 1.0, True))
    soft = replace(cfg, friction=replace(cfg.friction, t_d=0.7 * FrictionParams().t_d))
    packed = [CONTROLLER.pack(c.device_records()['controller'], 0.01) for c in (cfg, soft)]
    assert packed[0].tobytes() == packed[1].tobytes()
    scaled = replace(cfg, controller=replace(cfg.controller, lqg_design_t_d_scale=1.3))
    assert not np.array_equal(CONTROLLER.pack(scaled.device_records()['controller'], 0.01), packed[0])
