"""Issue 7's devices: surface measurement noise, the surface-only observer, the new controllers (stable on
the code's own linearised loop, stick-slip free where the maps say), and a study cell through the
four-process twin equal to the monolithic loop."""
from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest

from drill_twin.core.config import load_scenario, resolve
from drill_twin.core.params import ControllerParams, NoiseParams
from drill_twin.core.twin import TwinConfig, run_monolithic
from drill_twin.core.wiring import TWIN
from drill_twin.processes.launcher import run_scenario
from drill_twin.study.cells import cell_config
from drill_twin.study.spec import Cell, parse

SPEC = parse({'study': {'name': 't', 'duration_s': 150.0}})   # noise 0.05 rad/s, 50 N m, seed 1


def cell(controller='lqr', omega_ref=10.0, t_d_scale=1.0, compensator='observer', noise=True) -> TwinConfig:
    return cell_config(SPEC, Cell(0, omega_ref, t_d_scale, controller, compensator, 1.0, noise))


def test_noise_is_white_gaussian_with_the_set_deviations_and_repeatable_from_its_seed():
    cfg = replace(cell('open_loop', compensator='model'), noise=NoiseParams(0.05, 50.0, 7))
    run = run_monolithic(cfg)
    dw = (run.omega2_measured - run.omega2)[1:]
    dt2 = (run.t2_measured - run.t2_applied)[1:]
    assert dw.std() == pytest.approx(0.05, rel=0.03) and abs(dw.mean()) < 0.002
    assert dt2.std() == pytest.approx(50.0, rel=0.03) and abs(dt2.mean()) < 2.0
    assert abs(np.corrcoef(dw[:-1], dw[1:])[0, 1]) < 0.03 and abs(np.corrcoef(dw, dt2)[0, 1]) < 0.03
    again = run_monolithic(cfg)
    other = run_monolithic(replace(cfg, noise=NoiseParams(0.05, 50.0, 8)))
    assert again.data.tobytes() == run.data.tobytes()
    assert not np.array_equal(other.omega2_measured, run.omega2_measured)
    quiet = run_monolithic(replace(cfg, noise=NoiseParams()))   # open loop: the truth never sees the noise
    assert quiet.omega1.tobytes() == run.omega1.tobytes()
    assert np.array_equal(quiet.omega2_measured, quiet.omega2)


@pytest.mark.parametrize('controller', ['pi', 'lqr'])
@pytest.mark.parametrize('t_d_scale', [0.7, 1.3])
def test_observer_tracks_the_bit_from_the_surface_with_noise_and_an_unknown_rock(controller, t_d_scale):
    """Rock 30 % below or above nominal, noise on: after 10 s Omega1_hat within 5 % RMS of Omega_ref,
    T_lob_hat within 10 % RMS of T_lob."""
    run = run_monolithic(cell(controller, 10.0, t_d_scale))
    after = run.t >= 10.0
    w_rms = np.sqrt(np.mean((run.omega1_hat - run.omega1)[after] ** 2))
    t_rms = np.sqrt(np.mean((run.t_lob_hat - run.t_lob)[after] ** 2))
    assert w_rms < 0.05 * 10.0
    assert t_rms < 0.10 * np.mean(run.t_lob[after])
    assert np.mean(run.t_lob[after]) == pytest.approx(t_d_scale * 500.0, rel=0.01)   # the rock is the unknown one


def _step(states, ps, t):
    """One Jacobi step of every device, through the devices' own update and output kernels."""
    devices = TWIN.devices
    values = {}
    for name, d in devices.items():
        y = np.zeros(len(d.outputs))
        d.output(states[name], ps[name], y)
        values.update(zip(d.output_names, y))
    new = {}
    for name, d in devices.items():
        x = states[name].copy()
        d.update(t, x, np.array([values[s] for s in TWIN.sources(name)]), ps[name])
        new[name] = x
    return new


# states that are not dynamics: the bit angle (an integrator nobody reads), the integrator's step size,
# the noise generator and the setpoint target
CONSTANT = {'plant': ('phi1', 'h', 'noise_state'), 'controller': ('setpoint_target',)}


def _equilibrium(cfg: TwinConfig, settle_s: float):
    """(packed parameters, states, dynamic-state index) at the loop's equilibrium: the run's states averaged over
    its last 10 s (a limit cycle's centre, or the rest point it converged to), refined by Newton's method on
    F(X) = X (the whole Jacobi step, through the devices' own kernels)."""
    from scipy.optimize import fsolve
    records = cfg.device_records()
    dt = cfg.timing.dt
    ps = {n: d.pack(records[n], dt) for n, d in TWIN.devices.items()}
    states = {n: d.initial(records[n], dt) for n, d in TWIN.devices.items()}
    index = [(n, i) for n, d in TWIN.devices.items() for i, s in enumerate(d.state) if s not in CONSTANT.get(n, ())]
    history = []
    for k in range(int(settle_s / dt)):
        states = _step(states, ps, k * dt)
        if k * dt >= settle_s - 10.0:
            history.append([states[n][i] for n, i in index])
    t = settle_s

    def with_values(values):
        out = {m: x.copy() for m, x in states.items()}
        for (n, i), v in zip(index, values):
            out[n][i] = v
        return out

    def residual(values):
        new = _step(with_values(values), ps, t)
        return np.array([new[n][i] for n, i in index]) - values

    guess = np.mean(history, axis=0)
    solution, info, ok, message = fsolve(residual, guess, full_output=True, xtol=1e-12)
    assert ok == 1 and np.max(np.abs(residual(solution))) < 1e-7, message
    return ps, with_values(solution), index, t


def loop_eigenvalues(cfg: TwinConfig, settle_s: float = 120.0) -> np.ndarray:
    """Eigenvalues of the whole discrete loop linearised (central differences) at its equilibrium; asserts
    that the torque command there is inside its limits (a clamped command would hide the controller)."""
    ps, states, index, t = _equilibrium(cfg, settle_s)
    command = states['controller'][TWIN.devices['controller'].state.index('t2_command')]
    assert cfg.controller.torque_min < command < cfg.controller.torque_max, command
    jac = np.zeros((len(index), len(index)))
    for j, (n, i) in enumerate(index):
        h = 1e-6 * max(1.0, abs(states[n][i]))
        plus = {m: x.copy() for m, x in states.items()}
        minus = {m: x.copy() for m, x in states.items()}
        plus[n][i] += h
        minus[n][i] -= h
        a, b = _step(plus, ps, t), _step(minus, ps, t)
        jac[:, j] = [(a[m][r] - b[m][r]) / (2 * h) for m, r in index]
    # a state that only holds itself and feeds nothing (another mode's, e.g. z_torque's filters under lqr)
    # is no part of this loop: its column is a unit vector
    unit = np.eye(len(index))
    keep = [j for j in range(len(index)) if not np.array_equal(jac[:, j], unit[:, j])]
    return np.linalg.eigvals(jac[np.ix_(keep, keep)])


@pytest.mark.parametrize('controller, omega_ref, t_d_scale', [
    ('pi', 10.0, 1.0), ('soft_torque', 5.0, 1.0), ('soft_torque', 10.0, 1.0), ('z_torque', 5.0, 1.0),
    ('z_torque', 15.0, 1.3), ('lqr', 2.0, 1.0), ('lqr', 2.0, 1.3), ('lqr', 5.0, 0.7), ('lqr', 15.0, 1.3)])
def test_each_controller_is_stable_on_the_linearised_loop(controller, omega_ref, t_d_scale):
    eig = loop_eigenvalues(cell(controller, omega_ref, t_d_scale, noise=False))
    assert np.max(np.abs(eig)) < 1.0 - 1e-5, sorted(np.abs(eig))[-3:]


@pytest.mark.parametrize('controller, compensator, omega_ref', [
    ('pi', 'model', 2.0), ('soft_torque', 'observer', 2.0), ('lqr', 'observer', 1.0)])
def test_the_loop_is_unstable_at_its_equilibrium_where_the_maps_show_stick_slip(controller, compensator, omega_ref):
    """The same linearisation, at the equilibrium the run circles around (found by Newton's method), finds the
    negative friction slope: the paper's PI (model compensation) and soft_torque at 2 rad/s, lqr on the observer
    at 1 rad/s (rock x1.3)."""
    eig = loop_eigenvalues(cell(controller, omega_ref, 1.3, compensator=compensator, noise=False))
    assert np.max(np.abs(eig)) > 1.0


@pytest.mark.parametrize('omega_ref, t_d_scale', [(2.0, 0.7), (2.0, 1.3), (5.0, 1.3), (10.0, 0.7), (15.0, 1.3)])
def test_lqr_on_the_observer_keeps_the_bit_out_of_stick_slip(omega_ref, t_d_scale):
    run = run_monolithic(cell('lqr', omega_ref, t_d_scale))
    late = run.omega1[run.t >= 100.0]
    assert late.min() >= 0.1
    assert (late.max() - late.min()) / (2 * late.mean()) < 0.1
    assert np.abs(run.t2_applied).max() <= 10000.0 + 1e-6


def test_lqr_settles_the_bit_to_5_percent_of_10_rad_s_within_15_s():
    run = run_monolithic(cell('lqr', 10.0, 1.0))
    outside = np.nonzero(np.abs(run.omega1 - 10.0) > 0.5)[0]
    assert run.t[outside[-1]] < 15.0


@pytest.mark.parametrize('controller, compensator, t_d_scale, omega_ref', [
    ('lqr', 'observer', 1.3, 5.0), ('lqg', 'observer', 1.0, 2.0), ('z_torque', 'model', 0.7, 3.0),
    ('soft_torque', 'observer', 1.0, 8.0)])
def test_study_cells_through_four_processes_equal_the_monolithic_cells(tmp_path, ros_domain, controller,
                                                                       compensator, t_d_scale, omega_ref):
    """Map cells as the study runs them (noise on, its seed and limits), their first 50 s (of 150: the same
    code on every step, a third of the CPU), through the lockstep twin, recorded: every sample of the plant's
    topics and of the observer's estimates equals the monolithic cell bit for bit (read back from the bag
    with rosbags)."""
    from rosbags.highlevel import AnyReader
    from drill_twin.core.config import Scenario
    cfg = cell_config(replace(SPEC, duration_s=50.0), Cell(0, omega_ref, t_d_scale, controller, compensator, 1.0, True))
    mono = run_monolithic(cfg)
    bag = tmp_path / 'cell'
    scenario = Scenario(name='cell', description='a study cell', duration_s=50.0)
    result = run_scenario(scenario, cfg.device_records(), tmp_path / 'run', bag_dir=bag)
    assert result.exit_code == 0, result.messages
    with AnyReader([bag]) as reader:
        topics = {c.topic: c for c in reader.connections}
        for topic in ('joint_states', 'measurements', 'friction_estimate'):
            layout = next(t for t in TWIN.topics if t.name == topic)
            msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages([topics[f'/drill/{topic}']])]
            assert len(msgs) == len(mono.t) == 5001, topic
            for field in ('position', 'velocity', 'effort'):
                for j, signal in enumerate(getattr(layout, field)):
                    got = np.array([getattr(m, field)[j] for m in msgs])
                    assert got.tobytes() == getattr(mono, signal).tobytes(), (topic, signal)
    assert np.abs(mono.t2_command).max() > 1000.0 and mono.omega1[-1] > 0.5 * omega_ref   # the law drove it


def test_lqr_on_the_observer_in_realtime_with_noise_recorded_and_analysed(tmp_path, ros_domain):
    """The shipped realtime scenario, 20 s: recorded, read back with rosbags, analysed by the CLI."""
    import json
    import subprocess

    from rosbags.highlevel import AnyReader
    from conftest import BIN, ROOT
    scenario = replace(load_scenario(ROOT / 'scenarios' / 'surface_lqr_realtime.yaml'), duration_s=20.0)
    bag = tmp_path / 'surface_lqr_realtime'
    result = run_scenario(scenario, resolve(None, scenario), tmp_path / 'run', bag_dir=bag)
    assert result.exit_code == 0, result.messages
    with AnyReader([bag]) as reader:
        topics = {c.topic: c for c in reader.connections}
        est = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages([topics['/drill/friction_estimate']])]
        meas = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages([topics['/drill/measurements']])]
    assert est[-1].name == ['bit', 'drillstring_twist'] and 9.0 < est[-1].velocity[0] < 11.0   # Omega1_hat
    assert len(meas) > 1500 and meas[-1].name == ['rotary_table']
    r = subprocess.run([str(BIN / 'drill-twin'), 'analyze', str(bag), '--out', str(tmp_path / 'an'),
                        '--window', '15:20'], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    metrics = json.loads((tmp_path / 'an' / 'metrics.json').read_text())
    assert metrics['window_s'] == [15.0, 20.0]
    assert metrics['stick_slip_severity'] < 0.1 and metrics['stuck_fraction'] == 0.0
    assert abs(metrics['bit_speed']['final_mean'] - 10.0) < 0.5


def test_the_lqr_design_slope_is_the_steepest_stribeck_slope_of_the_rocks_studied():
    """lqr_design_slope's default (-520 N m s/rad) against Eq. (4): its most negative slope for T_d up to 1.3 x
    nominal, over the speeds studied."""
    from drill_twin.core.friction import FrictionParams, t_lob_slope
    f = FrictionParams()
    speeds = np.arange(0.0, 15.0, 0.001)
    slopes = [t_lob_slope(w, 1.3 * f.t_d, f.alpha1, f.alpha2, f.alpha3) for w in speeds]
    steepest = min(slopes)
    assert ControllerParams().lqr_design_slope == pytest.approx(steepest, rel=0.01)
    # the parameter's source names the speed where the steepest slope is (a reader can check it)
    at = speeds[int(np.argmin(slopes))]
    source = next(f for f in fields(ControllerParams) if f.name == 'lqr_design_slope').metadata['spec'].source
    assert f'{at:.3f} rad/s' in source, (at, source)
