"""A hostile user's corpus against the CLI: every case runs in a temporary directory full of canary files
(beside and inside every output), and must exit with its code and one line, leave every canary as it was
and leave no temporary file. Almost all are refused before anything is simulated; a few run."""
from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import BIN
from drill_twin.cli import main
from drill_twin.outputs import MANIFEST, STAGING_PREFIX, TEMP_MARK

SCENARIO = 'scenario:\n  name: short\n  duration_s: 3.0\n  setpoint: {times: [0.0], values: [10.0]}\n'
STUDY = 'study:\n  name: t\n  duration_s: 60.0\n  omega_ref: [10.0]\n  controller: [pi]\n'
BOMB = 'a: &a [x,x,x,x,x,x,x,x,x]\n' + ''.join(
    f'{n}: &{n} [{",".join([f"*{p}"] * 9)}]\n' for p, n in zip('abcdefgh', 'bcdefghi'))


@pytest.fixture(scope='module')
def good_bag(tmp_path_factory) -> Path:
    """A monolithic run written as a bag (3 s at 100 Hz), copied into every case's directory."""
    d = tmp_path_factory.mktemp('bag')
    (d / 's.yaml').write_text(SCENARIO)
    assert main(['monolithic', str(d / 's.yaml'), '--bag', str(d / 'good')]) == 0
    return d / 'good'


@pytest.fixture
def world(tmp_path, good_bag, monkeypatch) -> Path:
    """The working directory of a case: a scenario, study specs, a bag of the project's, and the user's
    files everywhere an output could land (canaries)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv('ROS_LOG_DIR', str(tmp_path / 'roslog'))
    files = {
        's.yaml': SCENARIO,
        'tiny.yaml': SCENARIO.replace('3.0', '0.001'),
        'endless.yaml': SCENARIO.replace('3.0', '1.0e7'),
        'dup.yaml': SCENARIO + '  duration_s: 9999.0\n',
        'chars.yaml': SCENARIO.replace('{times: [0.0], values: [10.0]}', '{times: "012", values: [1, 2, 3]}'),
        'huge.yaml': SCENARIO.replace('3.0', '1' + '0' * 400),
        'bomb_scenario.yaml': SCENARIO.replace('short', 'bomb') + '  description: *i\n' + BOMB.replace('\n', '\n#', 0),
        'study.yaml': STUDY,
        'dup_study.yaml': STUDY + '  duration_s: 70.0\n',
        'bomb.yaml': BOMB + 'study: {name: t, description: *i}\n',
        'grid.yaml': STUDY.replace('[10.0]', '{start: 0.001, stop: 100.0, step: 0.000005}'),
        'grid2.yaml': STUDY.replace('[10.0]', '{start: 0.1, stop: 100.0, step: 0.01}').replace(
            '[pi]', '[pi, soft_torque, z_torque, lqr]') + '  t_d_scale: {start: 0.1, stop: 25.0, step: 0.1}\n',
        'tiny_step.yaml': STUDY.replace('[10.0]', '{start: 1.0, stop: 2.0, step: 5e-324}'),
        'keep.mcap': 'the user\'s\n', 'keep.mcap.orig': 'the user\'s\n', 'notes.yaml': 'mine: 1\n',
        'foreign/thesis.tex': 'the user\'s\n', 'bags/keep.mcap': 'the user\'s\n',
        'outside.yaml': 'the target of a symlink\n',
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    (tmp_path / 'bomb_scenario.yaml').write_text(BOMB + 'scenario: {name: bomb, duration_s: 3.0, description: *i}\n')
    shutil.copytree(good_bag, tmp_path / 'bags' / 'good')
    os.mkfifo(tmp_path / 'fifo.csv')
    os.mkfifo(tmp_path / 'fifo.yaml')
    fifo_bag = tmp_path / 'fifobag'
    shutil.copytree(good_bag, fifo_bag)
    (fifo_bag / 'good_0.mcap').unlink()
    os.mkfifo(fifo_bag / 'good_0.mcap')
    dir_bag = tmp_path / 'dirbag'
    shutil.copytree(good_bag, dir_bag)
    (dir_bag / 'good_0.mcap').unlink()
    (dir_bag / 'good_0.mcap').mkdir()
    twice = tmp_path / 'twice'
    shutil.copytree(good_bag, twice)
    meta = (twice / 'metadata.yaml').read_text()
    (twice / 'metadata.yaml').write_text(meta.replace('relative_file_paths:\n  - good_0.mcap\n',
                                                      'relative_file_paths:\n  - good_0.mcap\n  - good_0.mcap\n'))
    linked = tmp_path / 'linked'
    shutil.copytree(good_bag, linked)
    (linked / 'metadata.yaml').unlink()
    (linked / 'metadata.yaml').symlink_to(tmp_path / 'outside.yaml')
    badparams = tmp_path / 'badparams'
    shutil.copytree(good_bag, badparams)
    text = (badparams / 'metadata.yaml').read_text()
    (badparams / 'metadata.yaml').write_text(text.replace('t_d: 500.0', 't_d: abc'))
    bombbag = tmp_path / 'bombbag'
    shutil.copytree(good_bag, bombbag)
    (bombbag / 'metadata.yaml').write_text(BOMB + 'rosbag2_bagfile_information: *i\n')
    return tmp_path


def snapshot(root: Path) -> dict[str, str]:
    """Every entry under ``root`` (not following links): its content hash, link target or kind."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = str(p.relative_to(root))
            if p.is_symlink():
                out[rel] = 'link:' + os.readlink(p)
            elif p.is_fifo():
                out[rel] = 'fifo'
            elif p.is_dir():
                out[rel] = 'dir'
            else:
                out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def leftovers(root: Path) -> list[str]:
    return [str(p) for p in root.rglob('*') if TEMP_MARK in p.name or p.name.startswith(STAGING_PREFIX)]


REFUSED = [   # (argv, words in the one line); each exits 2 before any simulation
    (['run', 's.yaml', '--name', '..', '--overwrite'], '--name'),
    (['run', 's.yaml', '--name', '/abs/path'], '--name'),
    (['run', 's.yaml', '--name', 'a/b'], '--name'),
    (['run', 's.yaml', '--namespace', 'a b'], '--namespace'),
    (['run', 's.yaml', '--namespace', '../..'], '--namespace'),
    (['run', 's.yaml', '--namespace', '//abs'], '--namespace'),
    (['run', 's.yaml', '--namespace', '9lives'], '--namespace'),
    (['run', 's.yaml', '--bag-dir', 'keep.mcap'], 'not a directory'),
    (['run', 's.yaml', '--bag-dir', '.', '--name', 'foreign', '--overwrite'], 'did not create'),
    (['run', 's.yaml', '--log-dir', 'keep.mcap'], 'not a directory'),
    (['run', 'dup.yaml'], 'given twice'),
    (['run', 'fifo.yaml'], 'not a regular file'),
    (['run', 's.yaml', '--params', '/dev/zero'], 'not a regular file'),
    (['study', 'fifo.yaml'], 'not a regular file'),
    (['run', 'chars.yaml'], 'setpoint_times'),
    (['run', 'huge.yaml'], 'duration_s'),
    (['run', 'bomb_scenario.yaml'], 'alias'),
    (['paper', '--bag-dir', 'keep.mcap'], 'not a directory'),
    (['redrive', 'bags/good', '--name', 'good', '--bag-dir', 'bags', '--overwrite'], 'input'),
    (['redrive', 'bags/good', '--name', '..', '--overwrite'], '--name'),
    (['redrive', 'bags/good', '--set', 'controller.rate_hz=50.0'], 'timing parameter'),
    (['redrive', 'bags/good', '--set', 'controller.kp=[1'], 'not YAML'),
    (['redrive', 'bags/good', '--set', 'controller.bogus=1'], 'bogus'),
    (['redrive', 'bags/good', '--set', 'controller.kp=1' + '0' * 400], 'kp'),
    (['redrive', 'badparams'], 't_d'),
    (['monolithic', 's.yaml', '--bag', '.', '--overwrite'], 'input'),
    (['monolithic', 's.yaml', '--bag', '..', '--overwrite'], 'bag'),
    (['monolithic', 's.yaml', '--bag', 'foreign', '--overwrite'], 'did not create'),
    (['monolithic', 's.yaml', '--bag', 'bags/good'], 'exists there already'),
    (['monolithic', 's.yaml', '--bag', 'keep.mcap', '--overwrite'], 'not a directory'),
    (['monolithic', 'tiny.yaml'], '0 steps'),
    (['monolithic', 'endless.yaml'], 'in memory'),
    (['export', 'bags/good', '--out', 'bags/good/good_0.mcap'], 'input'),
    (['export', 'bags/good', '--out', 'bags/good/metadata.yaml'], 'input'),
    (['export', 'bags/good', '--out', 'x.parquet', '--format', 'csv'], 'agree'),
    (['export', 'bags/good', '--out', 'foreign'], 'is a directory'),
    (['export', 'bags/good', '--out', 'fifo.csv'], 'special file'),
    (['export', 'bags/good', '--out', 'keep.mcap/x.csv'], 'not a directory'),
    (['analyze', 'bags/good', '--out', 'keep.mcap'], 'not a directory'),
    (['analyze', 'bags/good', '--out', 'foreign'], 'did not create'),
    (['analyze', 'bags/good', '--out', 'bags/good'], 'input'),
    (['analyze', 'twice'], 'more than once'),
    (['analyze', 'dirbag'], 'not a regular file'),
    (['analyze', 'fifobag'], 'not a regular file'),
    (['analyze', 'bombbag'], 'alias'),
    (['repair', 'fifobag'], 'special file'),
    (['repair', 'linked'], 'symlink'),
    (['compare', 'bags/good', 'twice', '--out', 'bags'], 'input'),
    (['report', '--out', 'keep.mcap'], 'not a directory'),
    (['report', '--out', 'foreign'], 'did not create'),
    (['report', '--bag-dir', 'keep.mcap'], 'not a directory'),
    (['study', 'dup_study.yaml'], 'given twice'),
    (['study', 'bomb.yaml'], 'alias'),
    (['study', 'grid.yaml'], 'cells'),
    (['study', 'grid2.yaml'], 'cells'),
    (['study', 'tiny_step.yaml'], 'cells'),
    (['study', 'study.yaml', '--workers', '100000'], '--workers'),
    (['study', 'study.yaml', '--scheduler', ''], '--scheduler'),
    (['study', 'study.yaml', '--scheduler', 'tcp://a b'], '--scheduler'),
    (['study', 'study.yaml', '--out', 'foreign'], 'did not create'),
    (['study', 'study.yaml', '--out', 'keep.mcap'], 'not a directory'),
    (['soak', '--keep', 'foreign'], 'exists there already'),
    (['replay', 'bags/good', '--rate', '1e-300'], '--rate'),
    (['replay', 'bags/good', '--remap', '/a:='], '--remap'),
]


def run_cli(argv: list[str], capfd) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:   # argparse (replay's own parser)
        code = exc.code
    return code, capfd.readouterr().err


@pytest.mark.parametrize('argv, words', REFUSED, ids=[' '.join(a)[:60] for a, _ in REFUSED])
def test_a_bad_input_is_refused_in_one_line_and_touches_nothing(world, capfd, argv, words):
    before = snapshot(world)
    code, err = run_cli(argv, capfd)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, err
    assert len([ln for ln in lines if 'error' in ln]) == 1 and words in err and 'Traceback' not in err, err
    assert snapshot(world) == before
    assert leftovers(world) == []


@pytest.mark.parametrize('env, words', [
    ({'ROS_DOMAIN_ID': 'abc'}, 'ROS_DOMAIN_ID'),
    ({'ROS_DOMAIN_ID': '999'}, 'ROS_DOMAIN_ID'),
    ({'FASTRTPS_DEFAULT_PROFILES_FILE': '/nonexistent/profile.xml'}, 'FASTRTPS_DEFAULT_PROFILES_FILE'),
    ({'HOME': None, 'ROS_LOG_DIR': None, 'ROS_HOME': None}, 'HOME'),
    ({'ROS_LOG_DIR': 'keep.mcap'}, 'keep.mcap'),
])
def test_an_environment_the_nodes_cannot_start_in_is_refused_before_any(world, capfd, monkeypatch, env, words):
    for key, value in env.items():
        monkeypatch.delenv(key, raising=False) if value is None else monkeypatch.setenv(key, value)
    before = snapshot(world)
    code, err = run_cli(['run', 's.yaml'], capfd)
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err
    assert snapshot(world) == before


def test_an_unexpected_error_is_exit_1_with_a_pointer_to_its_log(world, capfd, monkeypatch, tmp_path):
    import drill_twin.commands as commands
    monkeypatch.setenv('DRILL_TWIN_CACHE', str(tmp_path / 'cache'))
    monkeypatch.setattr(commands, 'load_scenario', lambda path: 1 / 0)
    code, err = run_cli(['monolithic', 's.yaml'], capfd)
    assert code == 1 and 'internal error (ZeroDivisionError' in err and len(err.strip().splitlines()) == 1
    log = Path(err.split('the traceback is in ')[1].split(';')[0])
    assert 'Traceback' in log.read_text() and 'ZeroDivisionError' in log.read_text()


def test_an_overwrite_replaces_only_the_projects_files_and_keeps_the_users(world, capfd):
    bag = world / 'bags' / 'good'
    (bag / 'mine.txt').write_text('the user\'s\n')   # beside the project's files: the bag is refused whole
    code, err = run_cli(['monolithic', 's.yaml', '--bag', 'bags/good', '--overwrite'], capfd)
    assert code == 2 and 'mine.txt' in err
    (bag / 'mine.txt').unlink()
    old = snapshot(bag)
    (world / 'tiny_run.yaml').write_text(SCENARIO.replace('3.0', '1.0'))
    before = {k: v for k, v in snapshot(world).items() if not k.startswith('bags/good')}   # the canaries
    code, err = run_cli(['monolithic', 'tiny_run.yaml', '--bag', 'bags/good', '--overwrite'], capfd)
    assert code == 0, err
    assert snapshot(bag) != old and sorted(p.name for p in bag.iterdir()) == sorted([MANIFEST, 'metadata.yaml',
                                                                                       'good_0.mcap'])
    after = {k: v for k, v in snapshot(world).items() if not k.startswith('bags/good')}
    assert after == before
    assert leftovers(world) == []


def test_a_result_directory_is_replaced_whole_and_an_earlier_runs_files_go(world, capfd):
    out = world / 'results' / 'good'
    assert run_cli(['analyze', 'bags/good', '--out', 'results/good'], capfd)[0] == 0
    first = sorted(p.name for p in out.iterdir())
    (out / 'stale_heatmap.png').write_text('from an earlier grid\n')
    from drill_twin.outputs import add_to_manifest
    add_to_manifest(out, ['stale_heatmap.png'])
    code, err = run_cli(['analyze', 'bags/good', '--out', 'results/good'], capfd)
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == first and 'metrics.json' in first and MANIFEST in first
    assert leftovers(world) == []


def test_a_bag_written_before_manifests_is_replaced_and_anything_else_is_not(world, capfd):
    bag = world / 'bags' / 'good'
    (bag / MANIFEST).unlink()   # metadata.yaml and good_0.mcap only: a bag as the project writes it
    assert run_cli(['monolithic', 's.yaml', '--bag', 'bags/good', '--overwrite'], capfd)[0] == 0
    assert (bag / MANIFEST).exists()
    (bag / MANIFEST).unlink()
    (bag / 'study.yaml').write_text('the user\'s\n')
    code, err = run_cli(['monolithic', 's.yaml', '--bag', 'bags/good', '--overwrite'], capfd)
    assert code == 2 and 'did not create' in err and (bag / 'study.yaml').read_text() == 'the user\'s\n'


def test_repair_keeps_the_old_metadata_and_its_missing_steps(world, capfd):
    bag = world / 'bags' / 'good'
    meta = (bag / 'metadata.yaml').read_text()
    marked = meta.replace('custom_data:\n', 'custom_data:\n    drill_twin.missing_steps: "/drill/joint_states: 4710\\n"\n', 1)
    assert marked != meta
    (bag / 'metadata.yaml').write_text(marked)
    code, err = run_cli(['repair', 'bags/good'], capfd)
    assert code == 0, err
    assert (bag / 'metadata.yaml.orig').read_text() == marked
    from drill_twin.analysis.gaps import recorded_missing
    assert recorded_missing(bag) == {'/drill/joint_states': 4710}
    code, err = run_cli(['analyze', 'bags/good', '--out', 'results/good'], capfd)
    assert code == 0 and 'warning: /drill/joint_states: 4710 of its steps are not in the bag' in err


def test_ctrl_c_of_a_study_writes_the_finished_cells_as_partial_and_keeps_the_old_result(world):
    """SIGINT while cells run: exit 130, the finished cells in <out>.partial/, the old result unchanged."""
    out = world / 'results' / 't'
    out.mkdir(parents=True)
    (out / MANIFEST).write_text('{"files": ["cells.csv"]}\n')
    (out / 'cells.csv').write_text('an earlier complete table\n')
    spec = world / 'long.yaml'
    spec.write_text(STUDY.replace('[10.0]', '{start: 1.0, stop: 100.0, step: 1.0}').replace('60.0', '3000.0'))
    p = subprocess.Popen([str(BIN / 'drill-twin'), 'study', str(spec), '--out', str(out), '--workers', '2'],
                         stderr=subprocess.PIPE, text=True, cwd=world)
    seen = ''
    while '/100 cells' not in seen:   # the first batch finished
        char = p.stderr.read(1)
        assert char, seen
        seen += char
    p.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    err = seen + p.stderr.read()
    code = p.wait(timeout=60)
    print(f'study stopped {time.monotonic() - t0:.2f} s after SIGINT')
    assert code == 130, err
    assert 'Traceback' not in err and 'interrupted:' in err
    assert (out / 'cells.csv').read_text() == 'an earlier complete table\n'
    rows = (world / 'results' / 't.partial' / 'cells.csv').read_text().splitlines()
    assert 2 <= len(rows) < 101   # the header and the finished cells, not all of them
    assert leftovers(world) == []


def test_ctrl_c_of_an_overwriting_run_keeps_the_old_bag(world, ros_domain):
    """SIGINT while a recorded run replaces a bag: exit 130, the old bag exactly as it was, no staging."""
    bag = world / 'bags' / 'good'
    old = snapshot(bag)
    (world / 'long.yaml').write_text(SCENARIO.replace('3.0', '600.0'))
    p = subprocess.Popen([str(BIN / 'drill-twin'), 'run', 'long.yaml', '--name', 'good', '--overwrite'],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=world)
    seen = ''
    for line in p.stdout:
        seen += line
        if ' simulated (' in line:   # stepping, and recording beside the old bag
            break
    assert ' simulated (' in seen, seen
    assert any(q.name.startswith(STAGING_PREFIX) for q in (world / 'bags').iterdir())
    p.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    rest = p.stdout.read()
    code = p.wait(timeout=60)
    print(f'run stopped {time.monotonic() - t0:.2f} s after SIGINT')
    assert code == 130, seen + rest
    assert snapshot(bag) == old and leftovers(world) == []


def test_the_recorder_refuses_arguments_of_its_own_instead_of_recording_to_the_default(world):
    r = subprocess.run([str(BIN / 'recorder'), '--bogus'], capture_output=True, text=True, timeout=60, cwd=world)
    assert r.returncode == 2 and '--bogus' in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (world / 'bags' / 'run').exists()


def test_ctrl_c_while_export_writes_keeps_the_old_table_whole(world, capfd, monkeypatch):
    import numpy as np
    old = 'an earlier complete export\n'
    (world / 'table.csv').write_text(old)

    def cut_short(path, *args, **kw):   # half a table written, then Ctrl-C
        Path(path).write_text('t_s,omega1_rad_s\n0.0,1.')
        raise KeyboardInterrupt
    monkeypatch.setattr(np, 'savetxt', cut_short)
    code, _err = run_cli(['export', 'bags/good', '--out', 'table.csv'], capfd)
    assert code == 130 and (world / 'table.csv').read_text() == old and leftovers(world) == []


def test_a_recorder_overwriting_in_place_removes_the_old_bags_files_first(world):
    from drill_twin.bag.writer import prepare_bag_dir
    bag = world / 'bags' / 'good'
    for manifest in (True, False):   # this version's bag, and one from before manifests
        if not manifest:
            (bag / MANIFEST).unlink()
            (bag / 'metadata.yaml').write_text('old\n')
            (bag / 'good_0.mcap').write_text('old\n')
        mcap = prepare_bag_dir(bag, overwrite=True)
        assert mcap == bag / 'good_0.mcap' and sorted(p.name for p in bag.iterdir()) == [MANIFEST]


@pytest.mark.parametrize('after', ['at once', 'once it has threads'])
def test_ctrl_c_of_a_monolithic_run_ends_it_with_130_and_writes_nothing(world, after):
    """Whether SIGINT arrives while the interpreter starts, the modules load or the compiled loop runs:
    exit 130 (or death by SIGINT before Python handles signals, which a shell shows as 130), no traceback."""
    (world / 'long.yaml').write_text(SCENARIO.replace('3.0', '90000.0'))   # 9e6 steps: tens of seconds here
    p = subprocess.Popen([str(BIN / 'drill-twin'), 'monolithic', 'long.yaml', '--bag', 'bags/long'],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=world)
    if after == 'once it has threads':   # numba's and the loop's
        while not Path(f'/proc/{p.pid}/task').exists() or len(os.listdir(f'/proc/{p.pid}/task')) < 2:
            time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode in (130, -signal.SIGINT) and 'Traceback' not in err, err
    assert not (world / 'bags' / 'long').exists() and leftovers(world) == []
