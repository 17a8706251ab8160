"""The report's section "on a real string" (report/on_string.py): read from study rows, the pendulum's map
beside the string's, and its ceiling the string's own torque budget, derived here from the file."""
from __future__ import annotations

import re
import subprocess

import pytest

from conftest import BIN, ROOT
from string_analytic import contact_sums
from drill_twin.report.on_string import section
from drill_twin.study.command import run_study
from drill_twin.study.spec import parse

GRID = {'duration_s': 60.0, 'omega_ref': [4.0, 8.0], 't_d_scale': [1.0], 'controller': ['pi', 'z_torque'],
        'compensator': ['observer'], 'noise': [True]}
STRING = ROOT / 'strings' / 'realistic_deviated.yaml'


def test_the_section_sets_the_pendulum_beside_the_string_and_names_the_torque_ceiling(tmp_path):
    """Steady rotation at Omega on bottom: T2 = sum tau_d + T_d + slope Omega (T_lob tends to T_d at speed), so
    with |T2| <= 10 kN m the bit cannot turn faster than (10000 - sum tau_d - T_d) / slope."""
    pendulum = run_study(parse({'study': {'name': 'p', **GRID}}), workers=1)
    string = run_study(parse({'study': {'name': 's', **GRID, 'plant_model': 'string', 'string': str(STRING)}}), workers=1)
    text = '\n'.join(section(pendulum, string, tmp_path))
    for ctrl in ('pi', 'z_torque'):
        counts = [sum(r['stick_slip_free'] for r in rows if r['controller'] == ctrl) for rows in (pendulum, string)]
        assert f'| {ctrl} | {counts[0]} of 2 |' in text and f'| {counts[1]} of 2 |' in text, ctrl
    sliding, _, slope = contact_sums(STRING)
    ceiling = (10000.0 - sliding - 500.0) / slope
    m = re.search(r'reaches the limit at Ω = ([\d.]+) to ([\d.]+) rad/s', text)
    assert float(m.group(1)) == pytest.approx(ceiling, rel=0.005) and float(m.group(2)) == float(m.group(1))
    fast = [r for r in string if r['omega_ref_rad_s'] == 8.0]
    assert all(r['mean_omega1_late_rad_s'] < ceiling * 1.01 and not r['stick_slip_free'] for r in fast)
    assert any(r['stick_slip_free'] for r in pendulum if r['omega_ref_rad_s'] == 8.0)
    for name in ('pendulum', 'string'):
        assert (tmp_path / f'{name}_heatmap_severity_observer_model1_noiseon.png').stat().st_size > 10_000


def test_the_report_refuses_a_string_study_without_its_table_before_any_run(tmp_path):
    r = subprocess.run([str(BIN / 'drill-twin'), 'report', '--out', str(tmp_path / 'rep'), '--string-study',
                        str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count('\n') == 1 and 'no cells.parquet there' in r.stderr, r.stderr
    assert not (tmp_path / 'rep').exists()


def test_the_section_states_the_paper_step_on_the_paper_equivalent_string_beside_the_pendulum():
    """The reduction (issue: the paper's PI + compensation step on paper_equivalent against the pendulum, the
    difference stated in the report): the two runs' bit-speed bands and means agree within 0.5 %, and the
    section prints them."""
    from drill_twin.analysis.fmt import num
    from drill_twin.report.on_string import _reduction_text, reduction
    r = reduction(ROOT)
    p, q = r['pendulum'], r['string']
    for key in ('min', 'max', 'mean'):
        assert q[key] == pytest.approx(p[key], rel=0.005), key
    assert 9.0 < p['min'] < p['mean'] < p['max'] < 12.5 and p['stuck'] == q['stuck'] == 0.0
    text = _reduction_text()
    for v in (q['min'], q['max'], q['mean'], p['min'], p['max'], p['mean']):
        assert num(v) in text
