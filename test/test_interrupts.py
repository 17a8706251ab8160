"""Ctrl-C of a command, as a user presses it: it ends at once (exit 130), an old result stays whole, the
finished part of a study is kept (marked partial), and no temporary file is left."""
from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest

from conftest import BIN
from drill_twin.host.outputs import MANIFEST, STAGING_PREFIX
from hostile_world import SCENARIO, STUDY, good_bag, leftovers, run_cli, snapshot, world  # noqa: F401 (fixtures)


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


def test_ctrl_c_while_export_writes_keeps_the_old_table_whole(world, capfd, monkeypatch):
    from drill_twin import data
    old = 'an earlier complete export\n'
    (world / 'table.csv').write_text(old)

    def cut_short(rows):   # the header written, then Ctrl-C while the rows are
        raise KeyboardInterrupt
    monkeypatch.setattr(data, 'csv_text', cut_short)
    code, _err = run_cli(['export', 'bags/good', '--out', 'table.csv'], capfd)
    assert code == 130 and (world / 'table.csv').read_text() == old and leftovers(world) == []


@pytest.mark.parametrize('after', ['at once', 'once it has threads'])
def test_ctrl_c_of_a_monolithic_run_ends_it_with_130_and_writes_nothing(world, after):
    """Whether SIGINT arrives while the interpreter starts, the modules load or the compiled loop runs:
    exit 130 (or death by SIGINT before Python handles signals, which a shell shows as 130), no traceback."""
    (world / 'long.yaml').write_text(SCENARIO.replace('3.0', '90000.0'))   # 9e6 steps: tens of seconds here
    p = subprocess.Popen([str(BIN / 'drill-twin'), 'monolithic', 'long.yaml', '--bag', 'bags/long'],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=world)
    if after == 'once it has threads':   # numba's and the loop's
        while p.poll() is None and len(os.listdir(f'/proc/{p.pid}/task')) < 2:
            time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode in (130, -signal.SIGINT) and 'Traceback' not in err, err
    assert not (world / 'bags' / 'long').exists() and leftovers(world) == []


CTRL_C_AT = {   # where the executable's own code sends itself SIGINT: the moments between the interpreter's start
    # and the verb, and between the verb and the exit, which a user's Ctrl-C can hit as well
    'while it parses': 'm._complete = lambda parser: ctrl_c()',
    'while numba loads': 'import drill_twin.core.jit as j; j.KERNELS.choose = lambda on: ctrl_c()',
    'once the verb returned': 'w = m.without_broken_pipe; m.without_broken_pipe = lambda f: (w(f), ctrl_c())[0]',
    'after main returned': 'm.main = (lambda main: lambda: (main(), ctrl_c())[0])(m.main)',
}


@pytest.mark.parametrize('where', CTRL_C_AT)
def test_ctrl_c_between_start_and_exit_ends_the_executable_with_130_and_no_traceback(world, where):
    """As ``drill-twin monolithic`` runs (argv from the command line, as the executable has it), SIGINT at
    each of those moments: exit 130 (or death by SIGINT, which a shell shows as 130), no traceback, no bag."""
    code = '\n'.join([
        'import os, signal, sys',
        'from drill_twin.cli import main as m',
        'def ctrl_c():',
        '    os.kill(os.getpid(), signal.SIGINT)',
        CTRL_C_AT[where],
        "sys.argv = ['drill-twin', 'monolithic', 'tiny.yaml', '--bag', 'bags/tiny']",
        'sys.exit(m.main())'])
    p = subprocess.run([str(BIN / 'python'), '-c', code], capture_output=True, text=True, cwd=world, timeout=120)
    assert p.returncode in (130, -signal.SIGINT) and 'Traceback' not in p.stderr, (p.returncode, p.stderr)
    if where in ('while it parses', 'while numba loads'):
        assert not (world / 'bags' / 'tiny').exists()
    assert leftovers(world) == []
