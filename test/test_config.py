"""Parameter files and scenario files."""
from __future__ import annotations

import re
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
    ('scenario:\n  duraton_s: 10.0\n', ["unknown key 'duraton_s' (did you mean 'duration_s'?)"]),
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


def generated(path: str, block: str) -> str:
    from drill_twin.cli.docs import generated_block
    return generated_block((ROOT / path).read_text(), block)


STALE = 'is stale: python -m drill_twin.cli.docs --write'


def test_docs_parameter_table_is_current():
    from drill_twin.cli.docs import parameter_table
    assert generated('docs/parameters.md', 'parameters') == parameter_table(), f'docs/parameters.md {STALE}'


def test_docs_interface_table_is_current():
    from drill_twin.cli.docs import interface_table
    assert generated('docs/interface.md', 'interface') == interface_table(), f'docs/interface.md {STALE}'


def test_docs_layer_table_is_current():
    from drill_twin.cli.docs import layer_table
    assert generated('docs/architecture.md', 'layers') == layer_table(), f'docs/architecture.md {STALE}'


def test_readme_verb_table_and_cli_reference_are_current():
    from drill_twin.cli.docs import cli_reference, cli_table
    assert generated('README.md', 'cli-verbs') == cli_table(), f'README.md {STALE}'
    assert generated('docs/cli.md', 'cli-reference') == cli_reference(), f'docs/cli.md {STALE}'


def test_every_verb_and_option_of_the_cli_is_documented():
    import argparse
    from drill_twin.cli.main import build_parser
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    readme, cli = generated('README.md', 'cli-verbs'), generated('docs/cli.md', 'cli-reference')
    assert len(sub.choices) >= 13
    for verb, parser in sub.choices.items():
        assert f'| `{verb}` |' in readme and f'### `drill-twin {verb}`' in cli, verb
        section = cli.split(f'### `drill-twin {verb}`')[1].split('\n### ')[0]
        for option in (o for a in parser._actions for o in a.option_strings if o not in ('-h', '--help')):
            assert f'`{option}' in section or f', {option}' in section, (verb, option)


def test_the_ci_runs_exactly_the_readmes_test_command():
    readme = (ROOT / 'README.md').read_text()
    commands = [line.split()[0] for line in readme.split('## The two commands')[1].split('```bash')[1]
                .split('```')[0].splitlines() if line.strip() and not line.lstrip().startswith('#')]
    assert commands == ['scripts/run-paper', 'scripts/run-tests']
    ci = [line for line in (ROOT / '.ci/run').read_text().splitlines() if line and not line.startswith(('#', 'set ', 'cd '))]
    assert ci == ['scripts/run-tests']


def _prose(path: Path) -> str:
    """A Markdown file without its code blocks."""
    return re.sub(r'```.*?```', '', path.read_text(), flags=re.S)


def _anchors(path: Path) -> set[str]:
    """GitHub's anchors of the headings of a Markdown file."""
    return {re.sub(r'[^\w\- ]', '', h.lstrip('#').strip().lower()).replace(' ', '-')
            for h in re.findall(r'^#+ .*$', _prose(path), flags=re.M)}


def test_every_relative_link_in_the_docs_resolves_to_a_file_and_heading():
    pages = [ROOT / 'README.md', ROOT / 'CHANGELOG.md', *sorted((ROOT / 'docs').rglob('*.md'))]
    assert len(pages) >= 14
    for page in pages:
        for target in re.findall(r'\]\(([^)\s]+)\)', _prose(page)):
            if re.match(r'[a-z]+:', target):
                continue
            path, _, anchor = target.partition('#')
            dest = (page.parent / path).resolve() if path else page
            assert dest.exists(), f'{page.relative_to(ROOT)}: {target} does not exist'
            assert not anchor or anchor in _anchors(dest), f'{page.relative_to(ROOT)}: {target}: no such heading'
