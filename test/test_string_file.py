"""The string and well description: the shipped files load, the paper-equivalent one matches Table 1,
and a bad file is refused with one line naming the key."""
from __future__ import annotations

import math

import pytest
import yaml

from conftest import ROOT
from drill_twin.core.string_file import StringFileError, load_string

PAPER = ROOT / 'strings' / 'paper_equivalent.yaml'
DEVIATED = ROOT / 'strings' / 'realistic_deviated.yaml'


def raw(path):
    return yaml.safe_load(path.read_text())['string']


def test_paper_equivalent_matches_table_1():
    """k = G J / L with J = pi (OD^4 - ID^4) / 32 and J1 = bit lump + rho J L / 3 (Rayleigh), from the
    file's own numbers (not through the loader's properties)."""
    s = raw(PAPER)
    (sec,) = s['sections']
    g, rho = float(sec['g_pa']), float(sec['rho_kg_m3'])
    j = math.pi * (sec['od_m'] ** 4 - sec['id_m'] ** 4) / 32.0
    assert g * j / sec['length_m'] == pytest.approx(473.0, rel=1e-9)
    assert s['bit']['inertia_kg_m2'] + rho * j * sec['length_m'] / 3.0 == pytest.approx(374.0, rel=1e-9)
    assert s['top_drive']['inertia_kg_m2'] == 2122.0
    d = load_string(PAPER)
    assert d.sections[0].polar_moment_m4 == pytest.approx(j, rel=1e-12)
    assert d.bit.contact == 'on_bottom' and d.friction.mu == 0.0


def test_realistic_string_is_3000_m_of_5_inch_pipe_and_200_m_of_bha_building_to_50_deg():
    d = load_string(DEVIATED)
    pipe, *bha = d.sections
    assert (pipe.od_m, pipe.id_m, pipe.length_m) == (0.127, 0.1086, 3000.0)
    assert sum(s.length_m for s in bha) == 200.0
    assert math.degrees(d.well.inclination_rad(0.0)) == 0.0
    assert math.degrees(d.well.inclination_rad(3200.0)) == pytest.approx(50.0)
    assert math.degrees(d.well.inclination_rad(850.0)) == pytest.approx(25.0)   # halfway up the build
    assert d.sources


def write(tmp_path, change):
    data = yaml.safe_load(DEVIATED.read_text())
    change(data['string'])
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


BAD = {
    'non-positive length': (lambda s: s['sections'][1].update(length_m=0.0), 'string.sections[1].length_m'),
    'ID >= OD': (lambda s: s['sections'][0].update(id_m=0.127), 'string.sections[0].id_m'),
    'inclination above 180': (lambda s: s['well']['inclination_deg'].__setitem__(2, 190.0),
                              'string.well.inclination_deg[2]'),
    'negative inclination': (lambda s: s['well']['inclination_deg'].__setitem__(1, -1.0),
                             'string.well.inclination_deg[1]'),
    'depth not increasing': (lambda s: s['well']['md_m'].__setitem__(2, 600.0), 'string.well.md_m[2]'),
    'unknown key': (lambda s: s['friction'].update(muu=0.3), 'string.friction.muu'),
    'unknown section key': (lambda s: s['sections'][2].update(weight=1.0), 'string.sections[2].weight'),
    'missing key': (lambda s: s['top_drive'].pop('inertia_kg_m2'), 'string.top_drive.inertia_kg_m2'),
    'bad bit contact': (lambda s: s['bit'].update(contact='hovering'), 'string.bit.contact'),
    'not a number': (lambda s: s['friction'].update(mu='a lot'), 'string.friction.mu'),
    'static below dynamic': (lambda s: s['friction'].update(static_over_dynamic=0.8),
                             'string.friction.static_over_dynamic'),
    'points do not pair': (lambda s: s['well']['md_m'].append(4000.0), 'string.well.inclination_deg'),
}


@pytest.mark.parametrize('case', sorted(BAD))
def test_a_bad_file_is_refused_with_one_line_naming_the_key(tmp_path, case):
    change, key = BAD[case]
    with pytest.raises(StringFileError) as err:
        load_string(write(tmp_path, change))
    message = str(err.value)
    assert '\n' not in message
    assert message.startswith(f'{tmp_path / "bad.yaml"}: {key}'), message
    assert f'{key} =' not in message   # key=value, as the parameter messages write it


def test_not_yaml_and_missing_files_are_refused(tmp_path):
    (tmp_path / 'x.yaml').write_text('string: [unclosed')
    with pytest.raises(StringFileError, match='not valid YAML'):
        load_string(tmp_path / 'x.yaml')
    with pytest.raises(StringFileError, match='cannot read'):
        load_string(tmp_path / 'none.yaml')
