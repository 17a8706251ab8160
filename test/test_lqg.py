"""lqg, the surface-only law that starts on the nominal rock and learns the rock: where the oracle (which knows the rock) reaches the
information bound, lqg does too and lqr does not; it commands exactly as lqr until the rig is at speed and its
filter has run; a command beyond the limits hands back to lqr without a bump; it needs no friction estimate."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drill_twin.core.controller import X
from drill_twin.core.controller_params import ControllerParams
from drill_twin.core.friction import FrictionParams
from drill_twin.core.twin import run_monolithic
from drill_twin.core.wiring import TWIN
from drill_twin.study.cells import LATE_S, cell_config
from drill_twin.study.score import bound_std
from drill_twin.study.spec import Cell, parse

SPEC = parse({'study': {'name': 't', 'duration_s': 150.0}})   # the map's cells: noise 0.05 rad/s and 50 N m
SEEDS = (1, 2, 3, 4, 5)
LATE = int(LATE_S * SPEC.rate_hz)


def late_std(law: str, omega_ref: float, t_d_scale: float, seed: int, **params) -> float:
    axes = tuple((f'controller.{k}', v) for k, v in params.items())
    run = run_monolithic(cell_config(replace(SPEC, noise_seed=seed), Cell(0, omega_ref, t_d_scale, law, 'observer',
                                                                          1.0, True, axes)))
    return float(np.std(run.omega1[-LATE:]))


@pytest.mark.parametrize('omega_ref, t_d_scale', [(0.5, 1.0), (1.5, 1.0), (2.0, 0.85), (2.5, 1.15)])
def test_lqg_is_within_1_3_of_the_bound_where_lqr_is_not(omega_ref, t_d_scale):
    """Median over five noise seeds of Omega1's std over the last 50 s, against the information bound
    (tested on its own in test_noise_floor). Measured 2026-12-18: lqg 1.01, 1.18, 1.08, 1.04; lqr 1.89, 1.53,
    1.53, 1.88."""
    bound = bound_std(SPEC, omega_ref, t_d_scale)
    lqg = np.median([late_std('lqg', omega_ref, t_d_scale, s) for s in SEEDS]) / bound
    lqr = np.median([late_std('lqr', omega_ref, t_d_scale, s) for s in SEEDS]) / bound
    assert lqg < 1.3 < lqr, (lqg, lqr)


@pytest.mark.parametrize('omega_ref, t_d_scale', [(3.0, 0.7), (4.0, 1.0)])
def test_where_no_run_reaches_the_steady_state_bound_lqg_is_within_1_3_of_the_runs_bound(omega_ref, t_d_scale):
    """At 3 rad/s on the 0.7x rock and at 4 rad/s the string's mode is all but undamped and no estimate converges
    in 150 s (test_finite_bound): against the bound of the run on each seed's own noise lqg is within 1.3x
    (median over five seeds; measured 2026-12-18: 1.04 and 1.28), lqr far from it (7.1 and 32)."""
    from drill_twin.study.score import finite_std
    ratios = {law: np.median([late_std(law, omega_ref, t_d_scale, s) / finite_std(SPEC, omega_ref, t_d_scale, s)
                              for s in SEEDS]) for law in ('lqg', 'lqr')}
    assert ratios['lqg'] < 1.3 and ratios['lqr'] > 3.0, ratios


@pytest.mark.parametrize('t_d_scale', [1.15, 1.3])
def test_on_a_heavier_rock_than_it_is_designed_on_lqg_learns_the_rock_and_reaches_the_bound(t_d_scale):
    """1.0 rad/s, near where the friction slope is steepest (-452 and -511 N m s/rad on these rocks against
    -393 on Table 1's): designed on Table 1's rock and kept there it is several times the bound; estimating the
    rock it is within 1.3x (median over five seeds; measured 2026-12-18: 5.8 and 4.6 against 1.13 and 1.25)."""
    bound = bound_std(SPEC, 1.0, t_d_scale)
    kept = np.median([late_std('lqg', 1.0, t_d_scale, s, lqg_estimate_rock=False) for s in SEEDS]) / bound
    learnt = np.median([late_std('lqg', 1.0, t_d_scale, s) for s in SEEDS]) / bound
    assert learnt < 1.3 < 3.0 < kept, (learnt, kept)


def test_the_rock_estimate_puts_the_estimated_bit_torque_on_the_curve_of_the_rock_it_names():
    """lqg_rock: a bit torque 30 % above Table 1's T_lob at Omega_ref names the 1.3x rock, and the torque
    the estimate stands for (the table's T_lob plus T_bias) is unchanged; beyond the tables' rocks it stops
    at the last one and T_bias keeps the rest."""
    from drill_twin.core.controller import lqg_grid, pack
    from drill_twin.core.friction import t_lob
    from drill_twin.core.lqg import ROCK_SCALES, SCALE, STATE_SIZE, lqg_rock
    cfg = cell_config(SPEC, Cell(0, 1.0, 1.0, 'lqg', 'observer', 1.0, True))
    records = cfg.device_records(TWIN)['controller']
    p = pack(records, 0.01)
    s, rock = cfg.drillstring, FrictionParams()
    nominal = t_lob(1.0, rock.t_d, rock.alpha1, rock.alpha2, rock.alpha3)
    for bias, named in ((0.3 * nominal, 1.3), (1.0 * nominal, ROCK_SCALES[1])):
        z = np.zeros(STATE_SIZE)
        z[SCALE], z[3] = 1.0, bias
        lqg_rock(z, lqg_grid(p), 1.0, s.k, s.c1)
        assert z[SCALE] == pytest.approx(named, rel=1e-9)
        assert named * nominal + z[3] == pytest.approx(nominal + bias, rel=1e-9)


def stepped(cfg, steps: int, switches: dict[int, dict] | None = None) -> np.ndarray:
    """The twin's devices stepped one by one in the monolithic loop's Jacobi order (each reads the others'
    outputs of the step before), with the controller's parameters changed at given steps: per step
    (omega1, t2_command, lqg_engaged)."""
    records = cfg.device_records(TWIN)
    states = {n: TWIN.devices[n].instance(records[n], 0.01) for n in TWIN.names}
    signals = {name: float(v) for n in TWIN.names for name, v in zip(states[n].device.output_names, states[n].y)}
    log = np.empty((steps, 3))
    for k in range(steps):
        if k in (switches or {}):
            changed = dict(states['controller'].records)
            changed[ControllerParams] = replace(changed[ControllerParams], **switches[k])
            states['controller'].set_records(changed)
        signals = {name: float(v) for n in TWIN.names
                   for name, v in zip(states[n].device.output_names,
                                      states[n].step(k * 0.01, [signals[s] for s in TWIN.sources(n)]))}
        log[k] = signals['omega1'], signals['t2_command'], states['controller'].x[X.lqg_engaged]
    return log


def test_lqg_commands_as_lqr_until_the_rig_is_at_speed_and_its_filter_has_run_then_its_own():
    """Bit for bit lqr's run while Omega_ref ramps (1 rad/s^2 to 2 rad/s: 2 s) and the observer's bit speed
    then holds within the band for lqg_handover_s (5 s); then its filter runs on lqr's commands for at least
    lqg_filter_s (10 s) and until its own command is within lqg_handover_step (1 kN m) of the command last
    sent; from then its own commands, the first one step at most that far from the last. With any step
    allowed and limits out of reach it takes over lqg_filter_s after the handover (0, 10 or 20 s, to a step)."""
    defaults = ControllerParams()
    assert (defaults.lqg_handover_s, defaults.lqg_filter_s, defaults.lqg_handover_step) == (5.0, 10.0, 1000.0)
    cfg = cell_config(SPEC, Cell(0, 2.0, 1.0, 'lqg', 'observer', 1.0, True))
    lqr = run_monolithic(replace(cfg, controller=replace(cfg.controller, mode='lqr'))).t2_command[1:]
    log = stepped(cfg, 15000)
    filtering, commanding = int(np.argmax(log[:, 2] > 0.0)), int(np.argmax(log[:, 2] == 1.0))
    assert filtering >= int((2.0 + 5.0) * SPEC.rate_hz) and commanding >= filtering + int(10.0 * SPEC.rate_hz)
    assert log[:commanding, 1].tobytes() == lqr[:commanding].tobytes()
    assert 0.0 < abs(log[commanding, 1] - log[commanding - 1, 1]) <= 1000.0
    for filter_s in (0.0, 10.0, 20.0):   # any step, limits out of reach: it takes over when the filter time is up
        free = replace(cfg.controller, lqg_filter_s=filter_s, lqg_handover_step=1e5, torque_min=-1e5, torque_max=1e5)
        engaged = stepped(replace(cfg, controller=free), filtering + 2500)[:, 2]
        assert int(np.argmax(engaged > 0.0)) == filtering
        assert abs(int(np.argmax(engaged == 1.0)) - filtering - filter_s * SPEC.rate_hz) <= 1, filter_s


def test_the_stepped_devices_are_the_monolithic_loop():
    cfg = cell_config(SPEC, Cell(0, 2.0, 1.0, 'lqg', 'observer', 1.0, True))
    assert stepped(cfg, 1500)[:, 1].tobytes() == run_monolithic(cfg, steps=1500).t2_command[1:].tobytes()


def test_a_command_beyond_the_limits_hands_back_to_lqr_without_a_bump():
    """2 rad/s with torque_max 2500 N m, which lqg's commands (about 1.3 kN m, std about 0.6 kN m) cross: each
    time its command leaves the limits it hands back to lqr, which goes on from the command last sent (lqr's
    integrator tracks lqg's command: no step), and takes over again after a new handover; the bit stays where
    lqr alone keeps it, and the drive is not held at the limit."""
    cfg = cell_config(SPEC, Cell(0, 2.0, 1.0, 'lqg', 'observer', 1.0, True))
    cfg = replace(cfg, controller=replace(cfg.controller, torque_max=2500.0))
    log = stepped(cfg, 15000)
    engaged = log[:, 2]
    back = np.nonzero((engaged[1:] == 0.0) & (engaged[:-1] == 1.0))[0] + 1   # the steps lqr took over again
    again = np.nonzero((engaged[1:] == 1.0) & (engaged[:-1] < 1.0))[0] + 1   # ... and lqg again
    assert back.size >= 2 and again.max() > back.min(), (back, again)
    steps = np.abs(np.diff(log[:, 1]))                                        # command steps at the hand-backs
    assert max(steps[back[:-1] + k - 1].max() for k in range(3)) < 500.0
    lqr = run_monolithic(replace(cfg, controller=replace(cfg.controller, mode='lqr')))
    assert np.abs(log[-LATE:, 0]).max() < 1.5 * np.abs(lqr.omega1[-LATE:]).max() < 5.0
    assert np.mean(log[-LATE:, 1] >= 2500.0) < 0.01


def test_after_another_mode_lqg_starts_with_a_new_handover():
    """The controller switched to open_loop 10 s after lqg took over and back to lqg 10 s later: lqg does not
    resume on the estimate it had (the bit has slowed meanwhile), lqr commands until a new handover and
    filter period."""
    cfg = cell_config(SPEC, Cell(0, 2.0, 1.0, 'lqg', 'observer', 1.0, True))
    start = int(np.argmax(stepped(cfg, 15000)[:, 2] == 1.0))
    off, on = start + 1000, start + 2000
    log = stepped(cfg, 30000, {off: {'mode': 'open_loop'}, on: {'mode': 'lqg'}})
    assert log[off - 1, 2] == 1.0 and log[off:on, 2].max() == 0.0
    assert log[on:on + 1500, 2].max() < 1.0 and log[-1, 2] == 1.0   # 5 s of calm, 10 s of filtering first


def test_lqg_needs_no_friction_estimate_and_stays_out_of_negative_setpoints():
    """Its estimate starts from the observer's string torque and speeds, not from T_lob_hat: with the
    compensator off (T_lob_hat = 0) it takes over as with the observer and holds the bit as calm. It takes
    over only for a positive Omega_ref: at -2 rad/s it is lqr, bit for bit."""
    on = cell_config(SPEC, Cell(0, 2.0, 1.0, 'lqg', 'observer', 1.0, True))
    off = cell_config(SPEC, Cell(0, 2.0, 1.0, 'lqg', 'off', 1.0, True))
    a, b = stepped(on, 15000), stepped(off, 15000)
    assert b[-LATE:, 2].min() == 1.0 and a[-LATE:, 2].min() == 1.0
    assert np.std(b[-LATE:, 0]) < 1.15 * np.std(a[-LATE:, 0])
    backwards = cell_config(SPEC, Cell(0, -2.0, 1.0, 'lqg', 'observer', 1.0, True))
    lqr = run_monolithic(replace(backwards, controller=replace(backwards.controller, mode='lqr')))
    assert run_monolithic(backwards).t2_command.tobytes() == lqr.t2_command.tobytes()


def test_its_time_varying_filter_settles_on_the_riccati_solution():
    """From START_SPREAD at a fixed Omega_ref, the filter's covariance after the measurement converges to the
    steady-state solution of the filter's Riccati equation (solved here with scipy from F, Q and R)."""
    from scipy.linalg import solve_discrete_are
    from drill_twin.core import lqg
    from drill_twin.core.plant import DrillstringParams
    s, rock, dt, sigma, rate = DrillstringParams(), FrictionParams(), 0.01, 0.05, 0.1
    table = lqg.schedule(s, rock, dt, 1e-9, 0.1, 201)
    grid = (table, 0.1, 201, 1.0, 0.1, 1)   # one table: Table 1's rock
    z = np.zeros(lqg.STATE_SIZE)
    lqg.lqg_start(z, grid, 2.0, s.k, s.c1, 2.0, 600.0, 0.0, 1400.0, 1400.0, 1.0)
    for _ in range(60000):
        lqg.lqg_command(z, grid, 2.0, 2.0, sigma ** 2)
        lqg.lqg_predict(z, grid, 2.0, 1400.0, rate ** 2 * dt, 0.0, 398.0)
    f = table[20 * lqg.ROW + 3:20 * lqg.ROW + 3 + lqg.SIZE ** 2].reshape(lqg.SIZE, lqg.SIZE)
    q = np.eye(lqg.SIZE) * lqg.Q_FLOOR
    slope = table[20 * lqg.ROW + 2]   # the friction slope at 2 rad/s: T_bias wanders (slope / 398)^2 as fast
    q[3, 3] += rate ** 2 * dt * (slope / 398.0) ** 2
    c = np.zeros((1, lqg.SIZE))
    c[0, 2] = 1.0
    prior = solve_discrete_are(f.T, c.T, q, np.array([[sigma ** 2]]))
    lqg.lqg_command(z, grid, 2.0, 2.0, sigma ** 2)
    posterior = prior - prior @ c.T @ c @ prior / (prior[2, 2] + sigma ** 2)
    got = z[lqg.SIZE:lqg.SCALE].reshape(lqg.SIZE, lqg.SIZE)
    assert np.allclose(got[:4, :4], posterior[:4, :4], rtol=1e-6, atol=1e-14), (got[:4, :4], posterior[:4, :4])


def test_a_running_controller_refuses_a_switch_into_lqg():
    """Its gain tables take about half a second to build: set at start-up only (a running node refuses the change
    with this reason); out of it, or changes of its runtime parameters, are taken."""
    from drill_twin.core.spec import ParameterError
    with pytest.raises(ParameterError, match="mode='lqg' is set at start-up only"):
        ControllerParams(mode='lqg').check_runtime_change(ControllerParams(mode='lqr'))
    ControllerParams(mode='lqr').check_runtime_change(ControllerParams(mode='lqg'))
    ControllerParams(mode='lqg', lqg_handover_s=2.0).check_runtime_change(ControllerParams(mode='lqg'))
    with pytest.raises(ParameterError, match='at most 2000 grid points'):
        ControllerParams(lqg_grid_step=0.01, lqg_grid_max=200.0).check()
    with pytest.raises(ParameterError, match='lqg_design_t_d_scale=2.0 must be within the rocks lqg has tables for'):
        ControllerParams(lqg_design_t_d_scale=2.0).check()   # it would start on a rock it has no table for
    ControllerParams(lqg_design_t_d_scale=2.0, lqg_estimate_rock=False).check()


def test_the_bias_walk_is_scaled_by_the_steepest_fall_of_table_1s_curve_and_floored():
    """steepest_fall: the largest fall of T_lob with speed on the grid, here from T_lob's own differences (398
    N m s/rad near 0.9 rad/s); a floor above the rate is refused at the door."""
    from drill_twin.core.friction import t_lob
    from drill_twin.core.lqg import steepest_fall
    from drill_twin.core.spec import ParameterError
    r, h = FrictionParams(), 1e-6
    falls = [-(t_lob(w + h, r.t_d, r.alpha1, r.alpha2, r.alpha3) - t_lob(w - h, r.t_d, r.alpha1, r.alpha2, r.alpha3))
             / (2 * h) for w in np.arange(1, 201) * 0.1]
    assert steepest_fall(r, 0.1, 201) == pytest.approx(max(falls), rel=1e-6)
    assert 390.0 < max(falls) < 405.0 and abs(0.1 * (1 + int(np.argmax(falls))) - 0.9) < 1e-9
    with pytest.raises(ParameterError, match='lqg_bias_rate_min=0.2 must be at most lqg_bias_rate=0.1'):
        ControllerParams(mode='lqg', lqg_bias_rate_min=0.2).check()
