"""The distributed string model against what the torsional wave equation says, derived here.

Every expected value is computed in the test from the raw numbers of the string (not through the
model's grid); the model is driven through its own kernel, :func:`string_advance`, as the device does.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml
from scipy.optimize import brentq

from conftest import ROOT
from drill_twin.core.string_file import GRAVITY, parse_string
from drill_twin.core.string_grid import discretise
from drill_twin.core.string_model import (X_HEAD, X_PHI_TOP, X_WORK, energy, pack_grid, speeds, state_size,
                                          string_advance, twists)

DEVIATED = yaml.safe_load((ROOT / 'strings' / 'realistic_deviated.yaml').read_text())
PAPER = yaml.safe_load((ROOT / 'strings' / 'paper_equivalent.yaml').read_text())
PAPER_T_LOB = (500.0, 9.5, 2.2, 35.0)   # T_d, alpha1..3 of Eq. (4)
PIPE = dict(name='pipe', od_m=0.127, id_m=0.1086, g_pa=7.93e10, rho_kg_m3=7850.0)


def uniform(length_m, top_inertia, bit_inertia, cell_m=10.0):
    """A uniform 5-inch pipe, vertical, no friction or damping, off bottom."""
    return {'string': {
        'sections': [dict(PIPE, length_m=length_m)], 'well': {'md_m': [0.0], 'inclination_deg': [0.0]},
        'friction': dict(mu=0.0, static_over_dynamic=1.0, sticking_speed_rad_s=0.01, damping_n_m_s_per_rad_m=0.0,
                         mud_density_kg_m3=0.0),
        'top_drive': {'inertia_kg_m2': top_inertia}, 'bit': {'contact': 'off_bottom', 'inertia_kg_m2': bit_inertia},
        'cells': {'length_m': cell_m}}}


def model(data, dt=0.01, cell_m=None):
    """(p, x0, grid) of the string description mapping ``data`` at exchange period ``dt``."""
    grid = discretise(parse_string(data, 'test'), cell_m)
    p = pack_grid(grid, dt, PAPER_T_LOB, (0.0, 0.0))
    return p, np.zeros(state_size(grid.cells)), grid


def modes(data, cell_m=None, dt=0.01, count=3):
    """The ``count`` lowest non-zero angular frequencies [rad/s] of the model's one-substep map (the
    substep of exchange period ``dt``).

    Without friction and damping one substep is linear in (twists, speeds): its matrix is built column by
    column from the kernel, and each eigenvalue exp(+-i w dt_sub) gives a mode w, so this measures the
    whole scheme (space and time discretisation), not only the grid. (One substep, not one exchange
    step: the highest modes, near 2 c / h, would alias into exp(i w dt) of a longer step.)"""
    grid = discretise(parse_string(data, 'test'), cell_m)
    dt = dt / grid.substeps(dt)
    p, x0, grid = model(data, dt, cell_m)
    assert grid.substeps(dt) == 1
    size = 2 * grid.cells + 1
    phi = np.zeros((size, size))
    for i in range(size):
        x = x0.copy()
        x[X_HEAD + i] = 1.0
        string_advance(x, p, 0.0)
        phi[:, i] = x[X_HEAD:]
    w = np.sort(np.abs(np.angle(np.linalg.eigvals(phi)))) / dt
    w = np.unique(np.round(w[w > 1e-6], 9))
    return w[:count]


def frequency_roots(mu_top, mu_bit, count=3):
    """The first ``count`` roots beta > 0 of (mu_T + mu_B) beta cos(beta) + (1 - mu_T mu_B beta^2) sin(beta) = 0."""
    def f(b):
        return (mu_top + mu_bit) * b * math.cos(b) + (1.0 - mu_top * mu_bit * b * b) * math.sin(b)
    grid = np.linspace(1e-4, (count + 2) * math.pi, 20000)
    vals = [f(b) for b in grid]
    roots = [brentq(f, grid[i], grid[i + 1]) for i in range(len(grid) - 1) if vals[i] * vals[i + 1] < 0]
    return roots[:count]


def test_modes_of_a_uniform_string_with_end_inertias_match_the_frequency_equation():
    """theta_tt = c^2 theta_xx on 0 < x < L, with inertias at both ends:
    J_T theta_tt(0) = G J theta_x(0) and J_B theta_tt(L) = -G J theta_x(L).
    With theta = cos(w t) (A cos(kx) + B sin(kx)), k = w / c, beta = k L, and J_s = rho J L the pipe's own
    inertia: the top gives -J_T w^2 A = G J k B, and J_T w^2 / (G J k) = J_T w / (rho c J) = mu_T beta
    (mu_T = J_T / J_s), so B = -mu_T beta A; the bit gives mu_B beta (A cos beta + B sin beta) =
    -A sin beta + B cos beta (mu_B = J_B / J_s); eliminating B:
        (mu_T + mu_B) beta cos beta + (1 - mu_T mu_B beta^2) sin beta = 0,   w = beta c / L.
    """
    length, j_top, j_bit = 1000.0, 200.0, 50.0
    j_pipe = math.pi * (PIPE['od_m'] ** 4 - PIPE['id_m'] ** 4) / 32.0
    c = math.sqrt(PIPE['g_pa'] / PIPE['rho_kg_m3'])
    j_s = PIPE['rho_kg_m3'] * j_pipe * length
    expected = np.array(frequency_roots(j_top / j_s, j_bit / j_s)) * c / length
    got = modes(uniform(length, j_top, j_bit))
    finer = modes(uniform(length, j_top, j_bit, cell_m=5.0))
    print('modes [rad/s] expected', expected, 'default cells', got, 'half cells', finer)
    np.testing.assert_allclose(got, expected, rtol=0.005)
    np.testing.assert_allclose(finer, got, rtol=0.002)


def test_paper_equivalent_first_mode_is_the_two_inertia_models():
    """The two-inertia model J1 w1' = k phi, J2 w2' = -k phi (no damping) has the non-zero mode
    w = sqrt(k (1/J1 + 1/J2)); with Table 1 (k 473, J1 374, J2 2122) 1.2197 rad/s."""
    data = copy.deepcopy(PAPER)
    s = data['string']
    s['bit'].update(contact='off_bottom', damping_n_m_s_per_rad=0.0)
    s['top_drive'].update(damping_n_m_s_per_rad=0.0)
    expected = math.sqrt(473.0 * (1.0 / 374.0 + 1.0 / 2122.0))
    (got,) = modes(data, count=1)
    print('paper_equivalent first mode', got, 'two-inertia', expected, 'difference', got / expected - 1.0)
    assert got == pytest.approx(expected, rel=0.01)


def test_a_surface_speed_step_reaches_the_bit_after_l_over_c():
    """A torque step T on a light top drive (J_T) of a long pipe sends a speed wave T / Z down it
    (impedance Z = J sqrt(G rho)): the top speed is (T/Z)(1 - exp(-t / tau)), tau = J_T / Z, a step
    within milliseconds. It reaches the free bit at L / c and doubles there, so for L/c < t < 3 L/c the
    bit turns at (2 T / Z)(1 - exp(-(t - L/c) / tau)): half of 2 T / Z at t = L/c + tau ln 2."""
    length, j_top, torque = 3000.0, 1.0, 1000.0
    c = math.sqrt(PIPE['g_pa'] / PIPE['rho_kg_m3'])
    z = math.pi * (PIPE['od_m'] ** 4 - PIPE['id_m'] ** 4) / 32.0 * math.sqrt(PIPE['g_pa'] * PIPE['rho_kg_m3'])
    dt = 0.99 * 10.0 / c   # one substep per exchange step: the bit's speed sampled every substep
    p, x, grid = model(uniform(length, j_top, 0.0), dt)
    assert grid.substeps(dt) == 1
    times, bit = [], []
    for k in range(1, int(2.0 * length / c / dt)):
        string_advance(x, p, torque)
        times.append(k * dt)
        bit.append(speeds(x, grid.cells)[-1])
    bit = np.array(bit)
    half = np.argmax(bit >= torque / z)   # first sample at half the doubled wave
    t_half = np.interp(torque / z, bit[half - 1:half + 1], times[half - 1:half + 1])
    arrival = t_half - j_top / z * math.log(2.0)
    print('arrival', arrival, 'L/c', length / c, 'difference', arrival / (length / c) - 1.0)
    assert arrival == pytest.approx(length / c, rel=0.01)
    assert np.abs(bit[: int(0.9 * length / c / dt)]).max() < 1e-3 * torque / z   # nothing arrives early


def contact_per_metre(s, md):
    """Sliding contact torque per metre [N m/m] at measured depth ``md`` of the raw description ``s``:
    mu * rho A g (1 - rho_mud / rho) * sin(inclination) * OD / 2, sections top to bottom."""
    f = s['friction']
    top = 0.0
    for sec in s['sections']:
        if md <= top + sec['length_m'] or sec is s['sections'][-1]:
            rho, od, idd = float(sec['rho_kg_m3']), sec['od_m'], sec['id_m']
            area = math.pi * (od ** 2 - idd ** 2) / 4.0
            inc = np.interp(md, s['well']['md_m'], s['well']['inclination_deg'])
            return f['mu'] * rho * area * GRAVITY * (1.0 - f['mud_density_kg_m3'] / rho) * \
                math.sin(math.radians(inc)) * od / 2.0
        top += sec['length_m']


def stiffness_at(s, md):
    top = 0.0
    for sec in s['sections']:
        if md <= top + sec['length_m']:
            return float(sec['g_pa']) * math.pi * (sec['od_m'] ** 4 - sec['id_m'] ** 4) / 32.0
        top += sec['length_m']
    return stiffness_at(s, top)


def deviated(**friction):
    data = copy.deepcopy(DEVIATED)
    data['string']['friction'].update(friction)
    return data


def test_off_bottom_the_bit_breaks_free_after_the_analytic_wind_up():
    """Quasi-static wind-up with the static limit tau_s(x) per metre: the torque at depth x is what holds
    everything below, T(x) = int_x^L tau_s ds, and the surface has turned phi = int_0^L T(x) / (G J(x)) dx
    when the bit moves. (With static = sliding limit: a segment that broke free keeps holding tau_s, so the
    torques above the front are the same as at rest.) The top is turned at a slow, steady 0.1 rad/s by a
    heavy top drive; both integrals by the trapezoid rule on 20 000 points of the raw description."""
    data = deviated(static_over_dynamic=1.0, damping_n_m_s_per_rad_m=0.0)
    s = data['string']
    s['bit']['contact'] = 'off_bottom'
    s['top_drive'] = {'inertia_kg_m2': 1e9}
    length = sum(sec['length_m'] for sec in s['sections'])
    xs = np.linspace(0.0, length, 20001)
    tau = np.array([contact_per_metre(s, x) for x in xs])
    below = np.concatenate(([0.0], np.cumsum((tau[1:] + tau[:-1]) / 2 * np.diff(xs))))
    torque = below[-1] - below
    expected = np.trapezoid(torque / np.array([stiffness_at(s, x) for x in xs]), xs)
    p, x, grid = model(data)
    speeds(x, grid.cells)[0] = 0.1
    for _ in range(int(2.0 * expected / 0.1 / 0.01)):
        string_advance(x, p, 0.0)
        if speeds(x, grid.cells)[-1] != 0.0:
            break
    print('wind-up at breakaway', x[X_PHI_TOP], 'analytic', expected, 'top torque', torque[0])
    assert x[X_PHI_TOP] == pytest.approx(expected, rel=0.02)


def test_in_steady_rotation_the_surface_torque_is_the_sliding_friction_plus_damping():
    """At a steady speed w everywhere the string torque at the surface holds everything below it:
    int_0^L tau_d dx + d w L + T_lob(w) + C1 w (sliding contact, viscous damping per metre, the rock and
    the bit's damping), T_lob from Eq. (4): T_d (2/pi)(a1 w exp(-a2 w) + atan(a3 w)). A heavy top drive
    holds 10 rad/s; the string starts at 10 rad/s untwisted and settles (its damping) over 120 s."""
    data = deviated()
    s = data['string']
    s['top_drive'] = {'inertia_kg_m2': 1e9}
    w = 10.0
    length = sum(sec['length_m'] for sec in s['sections'])
    xs = np.linspace(0.0, length, 20001)
    friction = np.trapezoid([contact_per_metre(s, x) for x in xs], xs)
    t_d, a1, a2, a3 = PAPER_T_LOB
    rock = t_d * 2.0 / math.pi * (a1 * w * math.exp(-a2 * w) + math.atan(a3 * w))
    expected = friction + s['friction']['damping_n_m_s_per_rad_m'] * w * length + rock + \
        s['bit']['damping_n_m_s_per_rad'] * w
    p, x, grid = model(data)
    speeds(x, grid.cells)[:] = w
    top = []
    for k in range(12000):
        string_advance(x, p, 0.0)
        if k >= 10000:
            top.append(grid.stiffness_n_m_rad[0] * twists(x, grid.cells)[0])
    got = float(np.mean(top))
    print('surface torque', got, 'analytic', expected, 'friction', friction, 'bit speed', speeds(x, grid.cells)[-1])
    assert abs(speeds(x, grid.cells)[-1] - w) < 0.05 * w   # it does rotate steadily
    assert got == pytest.approx(expected, rel=0.01)


def test_without_friction_and_damping_energy_is_the_top_drives_work():
    """Kinetic + strain energy minus the work T2 dtheta_top of the top drive stays constant (0 from rest)
    to 0.1 % of the energy over 60 s, the top drive pushing a smooth torque 3 + 2 sin(0.7 t) kN m."""
    data = deviated(mu=0.0, damping_n_m_s_per_rad_m=0.0)
    s = data['string']
    s['bit'].update(contact='off_bottom', damping_n_m_s_per_rad=0.0)
    s['top_drive']['damping_n_m_s_per_rad'] = 0.0
    p, x, _grid = model(data)
    worst, peak = 0.0, 0.0
    for k in range(6000):
        string_advance(x, p, 3000.0 + 2000.0 * math.sin(0.7 * k * 0.01))
        e = energy(x, p)
        peak = max(peak, e)
        worst = max(worst, abs(e - x[X_WORK]))
    print('energy', peak, 'worst |E - W|', worst, 'relative', worst / peak)
    assert worst < 1e-3 * peak
