"""Parameter files and scenario files."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from drill_twin.core.config import (ConfigError, load_scenario, node_parameters, resolve, ros_parameter_file,
                                    twin_config)
from drill_twin.core.params import (ControllerParams, DriveParams, DrillstringParams, FrictionParams,
                                    SetpointParams, TimingParams)

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config' / 'twin.yaml'


def write(tmp_path: Path, text: str, name: str = 's.yaml') -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_shipped_config_holds_the_paper_values():
    recs = resolve(CONFIG, None)
    assert recs['plant'][DrillstringParams] == DrillstringParams()
    assert recs['plant'][FrictionParams] == FrictionParams()
    assert recs['top_drive'][DriveParams] == DriveParams()
    assert recs['controller'][ControllerParams] == ControllerParams()
    assert recs['plant'][TimingParams].clock_mode == 'realtime'


def test_every_shipped_scenario_loads(tmp_path):
    for path in sorted((ROOT / 'scenarios').glob('*.yaml')):
        s = load_scenario(path)
        cfg = twin_config(resolve(CONFIG, s))
        assert cfg.timing.duration_s == s.duration_s > 0


def test_node_specific_sections_win_over_wildcard(tmp_path):
    p = write(tmp_path, '/**:\n  ros__parameters:\n    rate_hz: 50.0\n    kp: 7.0\n'
                        '/rig2/controller:\n  ros__parameters:\n    kp: 3.0\n', 'p.yaml')
    assert node_parameters(p, 'controller') == {'rate_hz': 50.0, 'kp': 3.0}
    assert node_parameters(p, 'plant') == {'rate_hz': 50.0}


def test_resolved_records_round_trip_through_a_ros_parameter_file(tmp_path):
    s = load_scenario(ROOT / 'scenarios' / 'low_speed_stick_slip.yaml')
    recs = resolve(CONFIG, s)
    p = write(tmp_path, yaml.safe_dump(ros_parameter_file(recs)), 'run.yaml')
    assert resolve(p, None) == recs
    assert recs['controller'][SetpointParams].setpoint_interpolation == 'linear'


@pytest.mark.parametrize('body, words', [
    ('scenario:\n  duration_s: 10.0\n  speed: 3\n', ['unknown key', 'speed']),
    ('scenario:\n  duration_s: -1.0\n', ['duration_s=-1.0']),
    ('scenario:\n  name: x\n', ['duration_s is missing']),
    ('scenario:\n  duration_s: 10.0\n  plant: {j1: -3.0}\n', ['plant', 'j1=-3.0', '(0.0, +inf]']),
    ('scenario:\n  duration_s: 10.0\n  controller: {gain: 2.0}\n', ['controller', 'unknown parameter', 'gain']),
    ('scenario:\n  duration_s: 10.0\n  clock_mode: turbo\n', ['clock_mode', "'lockstep'"]),
    ('scenario:\n  duration_s: 10.0\n  setpoint: {times: [0.0, 1.0], values: [1.0]}\n', ['equal length']),
    ('scenario: [1, 2\n', ['not valid YAML']),
    ('nothing: 1\n', ['top-level key "scenario"']),
])
def test_bad_scenarios_are_refused_naming_file_and_problem(tmp_path, body, words):
    p = write(tmp_path, body)
    with pytest.raises(ConfigError) as exc:
        load_scenario(p)
    assert str(p) in str(exc.value)
    for w in words:
        assert w in str(exc.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match='cannot read'):
        load_scenario(tmp_path / 'nope.yaml')


def test_readme_parameter_table_is_current():
    from drill_twin.docs import parameter_table
    assert parameter_table() in (ROOT / 'README.md').read_text(), \
        'README parameter table is stale: python -m drill_twin.docs --write'


def test_readme_interface_table_is_current():
    from drill_twin.docs import interface_table
    assert interface_table() in (ROOT / 'README.md').read_text(), \
        'README interface table is stale: python -m drill_twin.docs --write'
