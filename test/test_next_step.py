"""The next step works: one rule for an existing output (a new numbered run, --overwrite to replace), --set
on every verb that runs the twin, the clock a scenario file runs on, and progress with an ETA."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent
SHORT = '''scenario:
  name: short
  duration_s: 20.0
  setpoint: {times: [0.0], values: [5.0], interpolation: step}
  controller: {mode: pi, kp: 2.0, ki: 9.0, friction_compensation: true}
'''


def cli(args: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / 'drill-twin'), *args], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob('*')) if p.is_file()}


def test_numbered_names_step_around_existing_runs_and_never_around_a_file(tmp_path):
    from drill_twin.host.numbered import numbered_names
    bags = tmp_path / 'bags'
    assert numbered_names([bags], ['a', 'b'], False) == ['a', 'b']   # nothing there yet
    (bags / 'b').mkdir(parents=True)
    assert numbered_names([bags], ['a', 'b'], False) == ['a', 'b']   # an empty directory is free
    (bags / 'b' / 'metadata.yaml').write_text('x')
    assert numbered_names([bags], ['a', 'b'], False) == ['a-2', 'b-2']   # one number for the runs of one call
    (bags / 'a-2').write_text('a file of the user')
    assert numbered_names([bags], ['a', 'b'], False) == ['a-3', 'b-3']
    assert numbered_names([bags], ['a', 'b'], True) == ['a', 'b']   # --overwrite: the names as asked
    (bags / 'c').write_text('a file where a run directory would go')
    assert numbered_names([bags], ['c'], False) == ['c']   # not stepped around: the verb refuses it by name


def test_run_with_set_twice_records_a_second_numbered_run_and_keeps_the_first(tmp_path, ros_domain):
    # 60 s: its loop takes seconds of wall time even on a fast machine, so that progress lines with a speed come
    (tmp_path / 'short.yaml').write_text(SHORT.replace('duration_s: 20.0', 'duration_s: 60.0'))
    first = cli(['run', 'short.yaml', '--set', 'controller.kp=40'], tmp_path)
    assert first.returncode == 0, first.stderr
    assert 'lockstep clock (the default for scenario files)' in first.stdout
    assert re.search(r'\d+\.\dx real time, about \d+ s left', first.stdout), first.stdout   # progress with an ETA
    kept = tree(tmp_path / 'bags' / 'short')
    # numbering and --overwrite are the launcher's: the next two runs composed in one process (cheaper)
    second = cli(['run', 'short.yaml', '--set', 'controller.kp=40', '--quiet', '--one-process'], tmp_path)
    assert second.returncode == 0, second.stderr
    assert 'bags/short/ exists: this run is short-2 (--overwrite replaces the old one)' in second.stdout
    assert tree(tmp_path / 'bags' / 'short') == kept
    import drill_twin
    for name in ('short', 'short-2'):
        df = drill_twin.load(tmp_path / 'bags' / name)
        assert df.attrs['parameters']['controller']['kp'] == 40.0
        assert df.attrs['parameters']['plant']['clock_mode'] == 'lockstep'
    again = cli(['run', 'short.yaml', '--overwrite', '--quiet', '--one-process'], tmp_path)   # replaces short, kp 2
    assert again.returncode == 0, again.stderr
    assert drill_twin.load(tmp_path / 'bags' / 'short').attrs['parameters']['controller']['kp'] == 2.0
    assert sorted(p.name for p in (tmp_path / 'bags').iterdir()) == ['short', 'short-2']


@pytest.mark.parametrize('verb', [['run', 'short.yaml'], ['monolithic', 'short.yaml'], ['paper'],
                                  ['study', 'studies/surface_control.yaml']])
@pytest.mark.parametrize('item,words', [('controler.kp=4', "no device 'controler' (did you mean 'controller'?)"),
                                        ('controller.kpp=4', "unknown parameter 'kpp' (did you mean 'kp'?)"),
                                        ('plant.j1=-3', 'j1=-3.0 is out of range'),
                                        ('plant.rate_hz=50', 'timing parameter')])
def test_set_names_and_values_are_checked_before_anything_runs(tmp_path, verb, item, words):
    (tmp_path / 'short.yaml').write_text(SHORT)
    (tmp_path / 'studies').mkdir()
    (tmp_path / 'studies' / 'surface_control.yaml').write_text('study:\n  name: s\n  duration_s: 60.0\n')
    before = tree(tmp_path)
    out = cli([*verb, '--set', item], tmp_path, timeout=60)
    assert out.returncode == 2 and words in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert tree(tmp_path) == before


def test_monolithic_set_changes_the_run_as_the_same_change_in_a_scenario_file(tmp_path):
    (tmp_path / 'short.yaml').write_text(SHORT)
    (tmp_path / 'kp40.yaml').write_text(SHORT.replace('kp: 2.0', 'kp: 40.0'))
    by_set = cli(['monolithic', 'short.yaml', '--set', 'controller.kp=40', '--set', 'plant.j1=400'], tmp_path)
    (tmp_path / 'kp40.yaml').write_text(SHORT.replace('kp: 2.0', 'kp: 40.0') + '  plant: {j1: 400.0}\n')
    by_file = cli(['monolithic', 'kp40.yaml'], tmp_path)
    plain = cli(['monolithic', 'short.yaml'], tmp_path)
    assert by_set.returncode == by_file.returncode == plain.returncode == 0, by_set.stderr

    def speeds(out: str) -> str:
        return next(line for line in out.splitlines() if 'final speeds' in line)
    assert speeds(by_set.stdout) == speeds(by_file.stdout) != speeds(plain.stdout)


def test_a_scenario_file_without_a_clock_runs_in_lockstep_and_one_that_says_realtime_stays_realtime(tmp_path):
    from drill_twin.core.config import load_scenario, resolve
    from drill_twin.core.params import TimingParams
    from drill_twin.core.paths import default_params_file, scenario_path
    (tmp_path / 'short.yaml').write_text(SHORT)
    (tmp_path / 'live.yaml').write_text(SHORT.replace('  duration_s', '  clock_mode: realtime\n  duration_s'))
    params = default_params_file()   # its /** says clock_mode: realtime (the nodes' own default)
    for path, mode, stated in ((tmp_path / 'short.yaml', 'lockstep', False), (tmp_path / 'live.yaml', 'realtime', True),
                               (scenario_path('surface_lqr_realtime'), 'realtime', True),
                               (scenario_path('paper_pi_compensation'), 'lockstep', True)):
        scenario = load_scenario(path)
        assert scenario.clock_stated is stated
        for records in resolve(params, scenario).values():
            assert records[TimingParams].clock_mode == mode, path
    listed = cli(['scenarios'], tmp_path, timeout=60).stdout
    assert re.search(r'surface_lqr_realtime\s+realtime 100 Hz', listed), listed


def test_progress_says_the_speed_and_the_wall_time_left():
    from drill_twin.processes.launcher import progress_text
    line = progress_text(500, 1000, 0.01, 4.0, (2.0, 500))   # 250 steps a wall second at 100 Hz
    assert line.strip() == 't =    5.00 / 10 s simulated ( 50.0 %),    4.0 s wall, 2.5x real time, about 2 s left'
    assert 'left' not in progress_text(10, 1000, 0.01, 1.0, (0.0, 0))   # nothing measured yet
    assert 'about 3.0 h left' in progress_text(0, 1_080_000, 0.01, 1.0, (1.0, 100))   # a realtime run of 3 h


def test_paper_ends_with_the_analysis_of_its_runs_and_a_hint_that_works_as_printed(tmp_path, ros_domain):
    out = cli(['paper'], tmp_path, timeout=600)
    assert out.returncode == 0, out.stderr
    for name in ('paper_pi_compensation', 'paper_open_loop'):
        assert {p.name for p in (tmp_path / 'results' / name).iterdir()} >= {'metrics.json', f'{name}.png',
                                                                             f'{name}_phase.png'}
    assert (tmp_path / 'results' / 'paper_compare' / 'compare_bit_speed.png').is_file()
    hint = out.stdout.split('\nnext: ', 1)[1].splitlines()
    commands = [line.strip().split() for line in hint if line.startswith('  drill-twin ')]
    assert len(commands) == 2 and 'drill-twin report' in hint[-1]
    for command in commands:   # exactly as printed
        done = cli(command[1:], tmp_path)
        assert done.returncode == 0, (command, done.stderr)
    assert (tmp_path / 'results' / 'kp40' / 'compare_bit_speed.pdf').read_bytes()[:5] == b'%PDF-'
    # the earlier runs stay; these are numbered (composed in one process: the same runs, bit for bit, and cheaper)
    again = cli(['paper', '--quiet', '--one-process'], tmp_path, timeout=600)
    assert again.returncode == 0, again.stderr
    assert {p.name for p in (tmp_path / 'bags').iterdir()} == {'paper_pi_compensation', 'paper_open_loop', 'kp40',
                                                               'paper_pi_compensation-2', 'paper_open_loop-2'}
    assert (tmp_path / 'results' / 'paper_compare-2' / 'compare_bit_speed.png').is_file()


def test_any_device_parameter_is_a_study_axis_checked_before_any_cell_runs():
    from drill_twin.study.cells import run_cell
    from drill_twin.study.spec import SpecError, parse
    base = {'name': 's', 'duration_s': 60.0, 'omega_ref': [10.0], 'noise': [False]}
    spec = parse({'study': {**base, 'parameters': {'controller.kp': [2.0, 40.0],
                                                   'plant.j1': {'start': 300.0, 'stop': 400.0, 'step': 50.0}}}})
    assert spec.size == len(spec.cells()) == 6
    assert {c.parameters for c in spec.cells()} == {(('controller.kp', kp), ('plant.j1', j1))
                                                    for kp in (2.0, 40.0) for j1 in (300.0, 350.0, 400.0)}
    for axes, words in (({'controller.kpp': [1.0]}, "did you mean 'kp'?"), ({'plant.j1': [0.0, 374.0]}, 'out of range'),
                        ({'plant.j1': {'start': -100.0, 'stop': 100.0, 'step': 100.0}}, 'out of range'),
                        ({'rig.kp': [1.0]}, 'no device'), ({'controller.rate_hz': [50.0]}, 'timing parameter'),
                        ({'controller.kp': []}, 'empty')):
        with pytest.raises(SpecError, match=re.escape(words)):
            parse({'study': {**base, 'parameters': axes}})
    # an axis value is the same run as that value given by controller_params (the older, separate way)
    by_axis = parse({'study': {**base, 'parameters': {'controller.kp': [40.0]}}})
    by_params = parse({'study': {**base, 'controller_params': {'pi': {'kp': 40.0}}}})
    row, ref = run_cell(by_axis, by_axis.cells()[0]), run_cell(by_params, by_params.cells()[0])
    assert row['controller.kp_N_m_s_rad'] == 40.0
    assert {k: v for k, v in row.items() if k != 'controller.kp_N_m_s_rad'} == ref


def test_redrive_into_an_existing_name_makes_a_numbered_bag_and_keeps_the_first(tmp_path, ros_domain):
    (tmp_path / 'short.yaml').write_text(SHORT)
    assert cli(['monolithic', 'short.yaml', '--bag', 'bags/short'], tmp_path).returncode == 0
    first = cli(['redrive', 'bags/short', '--set', 'controller.kp=4'], tmp_path)
    assert first.returncode == 0, first.stderr
    kept = tree(tmp_path / 'bags' / 'short_redrive')
    second = cli(['redrive', 'bags/short', '--set', 'controller.kp=8'], tmp_path)
    assert second.returncode == 0, second.stderr
    assert 'bags/short_redrive/ exists: this re-drive is short_redrive-2' in second.stdout
    assert tree(tmp_path / 'bags' / 'short_redrive') == kept
    import drill_twin
    assert drill_twin.load(tmp_path / 'bags' / 'short_redrive-2').attrs['parameters']['controller']['kp'] == 8.0
    refused = cli(['redrive', 'bags/short', '--set', 'plant.j1=400'], tmp_path)
    assert refused.returncode == 2 and 'only friction_compensator, controller can be changed' in refused.stderr


def test_a_study_whose_axis_values_a_record_refuses_together_is_refused_before_any_cell_runs(tmp_path):
    (tmp_path / 's.yaml').write_text('study:\n  name: s\n  duration_s: 60.0\n  omega_ref: [5.0]\n  parameters:\n'
                                     '    controller.torque_max: [-20000.0, 5000.0]\n')
    out = cli(['study', 's.yaml'], tmp_path, timeout=60)
    assert out.returncode == 2 and 'torque_min=-10000.0 must be below torque_max=-20000.0' in out.stderr, out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ['s.yaml']


def test_a_long_realtime_run_says_how_long_it_takes_on_the_wall_clock(tmp_path):
    from drill_twin.cli.run_verbs import clock_line
    from drill_twin.core.config import load_scenario, resolve
    (tmp_path / 'long.yaml').write_text(SHORT.replace('duration_s: 20.0', 'duration_s: 60000.0\n  clock_mode: realtime'))
    scenario = load_scenario(tmp_path / 'long.yaml')
    line = clock_line(scenario, resolve(None, scenario))
    assert 'realtime clock (as the scenario says)' in line and '60000 s simulated take about as long' in line
    assert 'clock_mode: lockstep' in line


def test_a_realtime_run_shows_progress_at_about_real_time_with_the_time_left(tmp_path, ros_domain):
    (tmp_path / 'live.yaml').write_text(SHORT.replace('duration_s: 20.0', 'duration_s: 5.0\n  clock_mode: realtime'))
    out = cli(['run', 'live.yaml', '--no-record'], tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    assert 'realtime clock (as the scenario says)' in out.stdout
    speeds = [float(x) for x in re.findall(r'(\d+\.\d)x real time, about \d+ s left', out.stdout)]
    assert speeds and all(0.8 <= s <= 1.2 for s in speeds), out.stdout
