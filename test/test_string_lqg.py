"""string_lqg, the surface-only law designed on the string file (core/string_lqg.py, core/string_lqg_device.py),
and the floor below which no surface-only law holds the bit on that string (study/string_floor.py).

Expected values come from the string file itself (test/string_analytic.py), from Eq. (4), or from closed forms
derived here; the twin's runs are the plant's own (its grid and integrator are tested in test_string_model.py).
"""
from __future__ import annotations

import math
import subprocess
from dataclasses import replace

import numpy as np
import pytest
import yaml

from conftest import BIN, ROOT
from string_analytic import contact_sums
from drill_twin.core.config import ConfigError, load_scenario, resolve, twin_config, with_timing
from drill_twin.core.string_file import load_string
from drill_twin.core.string_lqg import design_chain, equilibrium
from drill_twin.core.friction import FrictionParams
from drill_twin.core.twin import run_monolithic
from drill_twin.processes.launcher import run_scenario
from drill_twin.study.cells import cell_config, run_cell
from drill_twin.study.spec import Cell, load
from drill_twin.study.string_floor import estimation_floor, floor

STRING = ROOT / 'strings' / 'realistic_deviated.yaml'
SPEC = ROOT / 'studies' / 'string_tuned_control.yaml'
CONFIG = ROOT / 'config' / 'twin.yaml'
CELL_M = 20.0   # the full Kalman check's cells (a 321-state Riccati equation: about 10 s)


def polar(od, id_):
    return math.pi * (od ** 4 - id_ ** 4) / 32.0


def test_the_design_chain_keeps_the_strings_inertia_and_the_drill_pipes_compliance(tmp_path):
    raw = yaml.safe_load(STRING.read_text())['string']
    pipe, *bottom = raw['sections']
    chain = design_chain(load_string(STRING), 20)
    sections = sum(x['rho_kg_m3'] * polar(x['od_m'], x['id_m']) * x['length_m'] for x in raw['sections'])
    total = sections + raw['top_drive']['inertia_kg_m2'] + raw['bit']['inertia_kg_m2']
    assert chain.springs == 20
    assert chain.inertia.sum() == pytest.approx(total, rel=1e-12)
    # the sections below the drill pipe are one rigid inertia at the bit, with the bit's
    rigid = sum(x['rho_kg_m3'] * polar(x['od_m'], x['id_m']) * x['length_m'] for x in bottom)
    assert chain.inertia[-1] > rigid + raw['bit']['inertia_kg_m2']
    assert chain.inertia[-1] < rigid + raw['bit']['inertia_kg_m2'] + sections / 20   # plus a half cell of pipe
    compliance = pipe['length_m'] / (pipe['g_pa'] * polar(pipe['od_m'], pipe['id_m']))
    assert np.sum(1.0 / chain.stiffness) == pytest.approx(compliance, rel=1e-12)
    assert chain.damping[0] == pytest.approx(raw['top_drive']['damping_n_m_s_per_rad']
                                             + raw['friction']['damping_n_m_s_per_rad_m'] * 75.0, rel=1e-9)
    # a tapered string: 1000 m of 5 1/2 in pipe under 2000 m of 5 in stays flexible, the BHA is still rigid
    taper = yaml.safe_load(STRING.read_text())
    upper = dict(pipe, length_m=2000.0)
    lower = dict(pipe, name='drill_pipe_5.5in', length_m=1000.0, od_m=0.1397, id_m=0.1186)
    taper['string']['sections'] = [upper, lower, *bottom]
    path = tmp_path / 'taper.yaml'
    path.write_text(yaml.safe_dump(taper))
    both = sum(x['length_m'] / (x['g_pa'] * polar(x['od_m'], x['id_m'])) for x in (upper, lower))
    assert np.sum(1.0 / design_chain(load_string(path), 20).stiffness) == pytest.approx(both, rel=1e-12)


def test_its_steady_state_is_the_wellbores_torque_and_the_rocks():
    sliding, _, slope = contact_sums(STRING)
    rock = FrictionParams()
    chain = design_chain(load_string(STRING), 20)
    for omega in (2.0, 4.0, 10.0):
        t_lob = rock.t_d * 2.0 / math.pi * (rock.alpha1 * omega * math.exp(-rock.alpha2 * omega)
                                            + math.atan(rock.alpha3 * omega))
        twist, t2 = equilibrium(chain, rock, omega)
        # the grid's 10 m cells integrate the contact torque by the midpoint rule: 3e-4 of it here
        assert t2 == pytest.approx(sliding + slope * omega + t_lob, rel=5e-4)
        # the lowest spring carries the bit's load and its node's wellbore torque, the top one all but the top's
        assert twist[-1] * chain.stiffness[-1] == pytest.approx(
            t_lob + chain.damping[-1] * omega + chain.sliding[-1], rel=1e-12)
        assert np.all(np.diff(twist * chain.stiffness) < 0.0)


def cell(omega_ref, t_d_scale, seed=1, duration_s=None):
    spec = replace(load(SPEC), noise_seed=seed)
    if duration_s:
        spec = replace(spec, duration_s=duration_s)
    return spec, Cell(index=0, omega_ref=omega_ref, t_d_scale=t_d_scale, controller='string_lqg',
                      compensator='observer', friction_model_scale=1.0, noise=True)


def test_at_3_rad_s_on_the_heaviest_rock_string_lqg_is_free_for_good_and_no_other_surface_law_is():
    spec, c = cell(3.0, 1.3, duration_s=400.0)
    row = run_cell(spec, c)                   # the last 50 s of 400
    assert row['error'] == '' and row['stick_slip_free'] and row['severity'] < 0.05, row
    pendulum_designed = replace(load(ROOT / 'studies' / 'string_surface_control.yaml'), noise_seed=1)
    tuned = replace(load(SPEC), noise_seed=1)
    for spec, law in ((pendulum_designed, 'soft_torque'), (pendulum_designed, 'z_torque'), (pendulum_designed, 'lqr'),
                      (tuned, 'z_torque'), (tuned, 'lqr')):
        assert not run_cell(spec, replace(c, controller=law))['stick_slip_free'], law


@pytest.mark.parametrize('omega_ref,t_d_scale', [(3.0, 0.7), (4.5, 0.7), (5.5, 1.3)])
def test_string_lqg_is_free_on_the_realistic_string_from_3_rad_s_to_the_ceiling(omega_ref, t_d_scale):
    row = run_cell(*cell(omega_ref, t_d_scale))
    assert row['error'] == '' and row['stick_slip_free'], row
    assert abs(row['mean_omega1_late_rad_s'] - omega_ref) < 0.01 * omega_ref
    assert row['t2_at_limit_fraction'] == 0.0


def test_the_floor_of_a_growing_mode_is_the_kalman_filters_error_in_closed_form():
    # scalar x+ = mu x, y = c x + v (var R): information Y = Y / mu^2 + c^2 / R -> P = R (mu^2 - 1) / (c^2 mu^2)
    mu, c, sigma = 1.01, 0.002, 0.05
    assert estimation_floor(np.array([[mu]]), np.array([c]), np.array([1.0]), sigma) == pytest.approx(
        math.sqrt(sigma ** 2 * (mu ** 2 - 1) / (c ** 2 * mu ** 2)), rel=1e-9)
    # a growing rotation: against the Riccati recursion run to its end
    r, th = 1.002, 0.9
    a = r * np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    m, w = np.array([0.003, -0.001]), np.array([1.0, 0.0])
    p = np.eye(2) * 1e3
    for _ in range(60000):
        post = p - np.outer(p @ m, m @ p) / (m @ p @ m + sigma ** 2)
        p = a @ post @ a.T
    assert estimation_floor(a, m, w, sigma) == pytest.approx(math.sqrt(w @ post @ w), rel=1e-6)


def test_the_floor_equals_the_full_kalman_filter_of_the_whole_linearised_string():
    """floor() keeps only the growing modes; the steady-state Kalman filter of every state of the string
    (built here from the grid's arrays, 50 m cells to keep it small; tiny process noise) must give the same."""
    from scipy.linalg import expm, solve_discrete_are

    from drill_twin.core.string_grid import discretise
    s = load_string(STRING)
    g = discretise(s, CELL_M)
    rock = FrictionParams()
    w, dt, sigma = 2.5, 0.01, 0.05
    slope = rock.t_d * 2.0 / math.pi * (rock.alpha1 * math.exp(-rock.alpha2 * w) * (1 - rock.alpha2 * w)
                                        + rock.alpha3 / (1 + (rock.alpha3 * w) ** 2))
    n = g.cells
    j, k, d = g.inertia_kg_m2, g.stiffness_n_m_rad, g.damping_n_m_s_rad.copy()
    d[-1] += slope
    a = np.zeros((2 * n + 1, 2 * n + 1))    # twists phi_i = theta_i - theta_i+1, then node speeds
    for i in range(n):
        a[i, n + i], a[i, n + i + 1] = 1.0, -1.0
        a[n + i, i] -= k[i] / j[i]
        a[n + i + 1, i] += k[i] / j[i + 1]
    a[range(n, 2 * n + 1), range(n, 2 * n + 1)] = -d / j
    f = expm(a * dt)
    c = np.zeros((1, 2 * n + 1))
    c[0, n] = 1.0
    p = solve_discrete_are(f.T, c.T, np.eye(2 * n + 1) * 1e-16, np.array([[sigma ** 2]]))
    post = p - p @ c.T @ c @ p / (c @ p @ c.T + sigma ** 2)
    expected = math.sqrt(post[2 * n, 2 * n])
    assert expected > 0.1
    assert floor(s, w, 1.0, sigma, dt, cell_length_m=CELL_M).bit_speed_floor_rad_s == pytest.approx(expected, rel=1e-3)


def test_below_about_2_7_rad_s_a_drill_pipe_mode_the_table_barely_sees_grows_and_sets_a_floor():
    s = load_string(STRING)
    at2 = floor(s, 2.0, 1.0, 0.05, 0.01)
    pipe = [m for m in at2.modes if 90.0 < m.frequency_rad_s < 105.0]
    fastest = max(pipe, key=lambda m: m.growth_per_s)
    assert 97.0 < fastest.frequency_rad_s < 98.5 and fastest.growth_per_s > 0.2
    # the table is nearly a node: a wave arriving there meets the top drive's inertia, impedance J2 omega,
    # against the pipe's J sqrt(G rho): the speed it lets through is about their ratio
    raw = yaml.safe_load(STRING.read_text())['string']
    pipe = raw['sections'][0]
    zeta = polar(pipe['od_m'], pipe['id_m']) * math.sqrt(pipe['g_pa'] * pipe['rho_kg_m3'])
    assert fastest.top_over_bit == pytest.approx(zeta / (raw['top_drive']['inertia_kg_m2'] * fastest.frequency_rad_s),
                                                 rel=0.1)
    assert at2.bit_speed_floor_rad_s > 2.0     # the bit's speed is not known to better than its mean
    assert floor(s, 2.5, 1.0, 0.05, 0.01).bit_speed_floor_rad_s > 1.0
    assert floor(s, 2.5, 0.7, 0.05, 0.01).bit_speed_floor_rad_s > 0.3
    for t_d_scale in (0.7, 1.0, 1.3):
        assert floor(s, 3.0, t_d_scale, 0.05, 0.01) .modes == ()
    # the same mode with 5 m cells: a mode of the string, not of its grid
    fine = max((m for m in floor(s, 2.0, 1.0, 0.05, 0.01, cell_length_m=5.0).modes if m.frequency_rad_s > 90.0),
               key=lambda m: m.growth_per_s)
    assert fine.frequency_rad_s == pytest.approx(fastest.frequency_rad_s, rel=0.004)
    assert fine.growth_per_s == pytest.approx(fastest.growth_per_s, rel=0.01)
    # the twin: string_lqg at 2 rad/s (noise off) holds the first modes; the bit then swings at that frequency
    # while the table barely moves, and the swing grows at about the predicted rate while it is small
    spec, c = cell(2.0, 1.0)
    run = run_monolithic(cell_config(replace(spec, sigma_omega2=0.0, sigma_t2=0.0), replace(c, noise=False)))
    window = 200                                           # 2 s
    fast = run.omega1 - np.convolve(run.omega1, np.ones(25) / 25, mode='same')   # above ~25 rad/s
    rms = np.array([np.std(fast[i:i + window]) for i in range(0, len(fast) - window, window)])
    grow = np.where((rms > 1e-3) & (rms < 3e-2))[0]
    grow = grow[grow > 30]                                  # after the bring-up (60 s)
    assert len(grow) >= 3
    rate = np.polyfit(grow * window * 0.01, np.log(rms[grow]), 1)[0]
    assert rate == pytest.approx(fastest.growth_per_s, rel=0.3)
    late = slice(len(run.t) - 5000, None)
    spectrum = np.abs(np.fft.rfft((run.omega1[late] - run.omega1[late].mean()) * np.hanning(5000)))
    peak = np.fft.rfftfreq(5000, 0.01)[np.argmax(spectrum[50:]) + 50] * 2 * math.pi
    assert peak == pytest.approx(fastest.frequency_rad_s, rel=0.01)
    assert np.min(run.omega1[late]) < 0.5 and np.ptp(run.omega2[late]) < 0.1 * np.ptp(run.omega1[late])


def test_string_lqg_is_an_installed_device_and_runs_as_a_node_in_lockstep_equal_to_the_monolithic_loop(
        tmp_path, ros_domain):
    listed = subprocess.run([str(BIN / 'drill-twin'), 'devices'], capture_output=True, text=True, timeout=60)
    assert listed.returncode == 0 and 'string_lqg' in listed.stdout and 'descent_rate' in listed.stdout
    seconds = 6.0
    path = tmp_path / 'lqg.yaml'
    path.write_text('scenario:\n  name: lqg\n  duration_s: 6.0\n  clock_mode: lockstep\n  plant_model: string\n'
                    f'  string: {STRING}\n  plant: {{sigma_omega2: 0.05, sigma_t2: 50.0}}\n'
                    '  setpoint: {times: [0.0], values: [3.0]}\n  devices: {controller: string_lqg}\n'
                    '  controller: {handover_s: 0.5, handover_band: 1.0}\n')
    s = load_scenario(path)
    records = resolve(CONFIG, s)
    ref = run_monolithic(twin_config(with_timing(records, duration_s=seconds)))
    mono = np.column_stack([ref.phi2, ref.phi1, ref.omega2, ref.omega1, ref.t2_applied, ref.t_lob])
    result = run_scenario(s, records, tmp_path / 'run', bag_dir=tmp_path / 'bag')
    assert result.exit_code == 0, result.messages
    np.testing.assert_array_equal(result.samples[:, 1:], mono)


def test_its_string_is_the_plants_and_steps_of_the_setpoint_are_followed_with_a_zero_ramp(tmp_path):
    body = ('scenario:\n  name: lqg\n  duration_s: 40.0\n  plant_model: string\n'
            f'  string: {STRING}\n  devices: {{controller: string_lqg}}\n')
    bad = tmp_path / 'bad.yaml'
    bad.write_text(body + '  controller: {string_file: strings/paper_equivalent.yaml}\n')
    with pytest.raises(ConfigError, match=r'controller: string_file: .*plant'):
        load_scenario(bad)
    good = tmp_path / 'good.yaml'
    good.write_text(body + '  setpoint: {times: [0.0, 30.0], values: [5.0, 5.5]}\n'
                           '  controller: {setpoint_ramp: 0.0, handover_s: 1.0}\n')
    run = run_monolithic(twin_config(resolve(CONFIG, load_scenario(good))))
    at = np.searchsorted(run.t, [29.0, 30.5])
    assert run.omega_ref[at[0]] == 5.0 and run.omega_ref[at[1]] == 5.5
