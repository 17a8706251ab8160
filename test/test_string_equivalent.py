"""The two-inertia model the observer and controllers assume on a string, derived from its description."""
from __future__ import annotations

import copy
import math

import pytest

from conftest import ROOT
from drill_twin.core.config import load_scenario, resolve
from drill_twin.core.params import DrillstringParams
from drill_twin.core.string_equivalent import two_inertia_equivalent
from drill_twin.core.string_file import load_string, parse_string
from test_string_model import DEVIATED, modes

CONFIG = ROOT / 'config' / 'twin.yaml'


def test_paper_equivalent_gives_table_1():
    d = two_inertia_equivalent(load_string(ROOT / 'strings' / 'paper_equivalent.yaml'))
    assert d.k == pytest.approx(473.0, rel=1e-12) and d.j1 == pytest.approx(374.0, rel=1e-9)
    assert (d.j2, d.c1, d.c2) == (2122.0, 0.5, 425.0)


def test_two_sections_by_hand():
    """Twist shape under a bit torque: u = a1 x in section 1 (a = 1 / G J), u = U1 + a2 y in section 2
    (U1 = a1 L1). Rayleigh tip inertia: rho J1 a1^2 L1^3 / 3 + rho J2 (U1^2 L2 + U1 a2 L2^2 + a2^2 L2^3 / 3),
    over u(L)^2 = (U1 + a2 L2)^2; k = 1 / (a1 L1 + a2 L2)."""
    data = copy.deepcopy(DEVIATED)
    s = data['string']
    s['sections'] = s['sections'][::2]   # drill pipe, then collars
    s['bit']['inertia_kg_m2'] = 50.0
    (p, c) = s['sections']
    jp = math.pi * (p['od_m'] ** 4 - p['id_m'] ** 4) / 32.0
    jc = math.pi * (c['od_m'] ** 4 - c['id_m'] ** 4) / 32.0
    a1, a2 = 1.0 / (p['g_pa'] * jp), 1.0 / (c['g_pa'] * jc)
    l1, l2 = p['length_m'], c['length_m']
    u1 = a1 * l1
    tip = p['rho_kg_m3'] * jp * a1 ** 2 * l1 ** 3 / 3.0 + \
        c['rho_kg_m3'] * jc * (u1 ** 2 * l2 + u1 * a2 * l2 ** 2 + a2 ** 2 * l2 ** 3 / 3.0)
    d = two_inertia_equivalent(parse_string(data, 'test'))
    assert d.k == pytest.approx(1.0 / (a1 * l1 + a2 * l2), rel=1e-12)
    assert d.j1 == pytest.approx(50.0 + tip / (u1 + a2 * l2) ** 2, rel=1e-9)


def test_its_mode_is_the_realistic_strings_first_within_2_percent():
    """sqrt(k (1/J1 + 1/J2)) of the equivalent against the string's own first mode (no friction, no damping)."""
    data = copy.deepcopy(DEVIATED)
    s = data['string']
    s['friction'].update(mu=0.0, damping_n_m_s_per_rad_m=0.0)
    s['bit'].update(contact='off_bottom', damping_n_m_s_per_rad=0.0)
    s['top_drive']['damping_n_m_s_per_rad'] = 0.0
    d = two_inertia_equivalent(parse_string(data, 'test'))
    (first,) = modes(data, count=1)
    print('string first mode', first, 'equivalent', math.sqrt(d.k * (1 / d.j1 + 1 / d.j2)))
    assert math.sqrt(d.k * (1.0 / d.j1 + 1.0 / d.j2)) == pytest.approx(first, rel=0.02)


def test_a_string_scenario_gives_observer_and_controller_the_equivalent_unless_told(tmp_path):
    body = ('scenario:\n  name: x\n  duration_s: 1.0\n  plant_model: string\n'
            f"  string: {ROOT / 'strings' / 'realistic_deviated.yaml'}\n")
    path = tmp_path / 'x.yaml'
    path.write_text(body)
    records = resolve(CONFIG, load_scenario(path))
    expected = two_inertia_equivalent(load_string(ROOT / 'strings' / 'realistic_deviated.yaml'))
    assert records['controller'][DrillstringParams] == expected
    assert records['friction_compensator'][DrillstringParams] == expected
    path.write_text(body + '  controller: {j1: 374.0}\n  friction_compensator: {j1: 374.0}\n')
    records = resolve(CONFIG, load_scenario(path))
    assert records['controller'][DrillstringParams].j1 == 374.0
    assert records['controller'][DrillstringParams].k == expected.k
