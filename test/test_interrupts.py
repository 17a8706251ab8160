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
    exit 130 (or death by SIGINT before the verb runs, which a shell shows as 130), no traceback."""
    (world / 'long.yaml').write_text(SCENARIO.replace('3.0', '90000.0'))   # 9e6 steps: tens of seconds here
    p = subprocess.Popen([str(BIN / 'drill-twin'), 'monolithic', 'long.yaml', '--bag', 'bags/long'],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=world)
    if after == 'once it has threads':   # numba's and the loop's
        while p.poll() is None and len(os.listdir(f'/proc/{p.pid}/task')) < 2:
            time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, err = _ended_or_stacks(p)
    assert p.returncode in (130, -signal.SIGINT) and 'Traceback' not in err, err
    assert not (world / 'bags' / 'long').exists() and leftovers(world) == []


def _ended_or_stacks(p: subprocess.Popen, timeout_s: float = 60.0) -> tuple[str, str]:
    """The output of a process that was sent SIGINT; if it still runs after ``timeout_s``, the test fails
    with every thread's stack (SIGUSR1: the executable's faulthandler writes them to stderr)."""
    try:
        return p.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGUSR1)
        try:
            p.communicate(timeout=5.0)   # the process goes on: this only waits for the stacks
        except subprocess.TimeoutExpired:
            pass
        p.kill()
        _out, err = p.communicate()
        pytest.fail(f'still running {timeout_s:g} s after SIGINT; its threads then:\n{err[-8000:]}')


CTRL_C_AT = {   # where the executable sends itself SIGINT, and how it must end: by SIGINT's default action
    # outside the verb (nothing is written before it; an exception there could be lost in an import), 130 in it
    'while it parses': ('m._complete = lambda parser: ctrl_c()', -signal.SIGINT),
    'while numba loads': ('import drill_twin.core.jit as j; j.KERNELS.choose = lambda on: ctrl_c()', -signal.SIGINT),
    'as the verb returns': ('v = m.cmd_monolithic; m.cmd_monolithic = lambda args: (v(args), ctrl_c())[0]', 130),
    'once the verb returned': ('w = m.without_broken_pipe; m.without_broken_pipe = lambda f: (w(f), ctrl_c())[0]',
                               -signal.SIGINT),
    'after main returned': ('entry.main = (lambda main: lambda: (main(), ctrl_c())[0])(entry.main)', -signal.SIGINT),
}


def _executable_with_ctrl_c(world, where: str, **popen) -> subprocess.CompletedProcess:
    """``drill-twin monolithic s.yaml --bag bags/s`` (3 s) entered as the executable is (argv from the command
    line), sending itself SIGINT at ``where``."""
    code = '\n'.join([
        'import os, signal, sys',
        'from drill_twin.cli import entry, main as m',
        'def ctrl_c():',
        '    os.kill(os.getpid(), signal.SIGINT)',
        CTRL_C_AT[where][0],
        "sys.argv = ['drill-twin', 'monolithic', 's.yaml', '--bag', 'bags/s']",
        'sys.exit(entry.main())'])
    return subprocess.run([str(BIN / 'python'), '-c', code], capture_output=True, text=True, cwd=world, timeout=120,
                          **popen)


@pytest.mark.parametrize('where', CTRL_C_AT)
def test_ctrl_c_between_start_and_exit_ends_the_executable_without_a_traceback(world, where):
    """SIGINT at each of those moments: the exit expected there (a shell shows both as 130), no traceback,
    no bag from an interrupt before the verb."""
    p = _executable_with_ctrl_c(world, where)
    assert p.returncode == CTRL_C_AT[where][1] and 'Traceback' not in p.stderr, (p.returncode, p.stderr)
    if where in ('while it parses', 'while numba loads'):
        assert not (world / 'bags' / 's').exists()
    assert leftovers(world) == []


@pytest.mark.parametrize('where', ['while it parses', 'after main returned'])
def test_an_ignored_sigint_stays_ignored(world, where):
    """Started with SIGINT ignored (a shell's background job, nohup): the command runs to its end."""
    p = _executable_with_ctrl_c(world, where, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert p.returncode == 0 and 'Traceback' not in p.stderr, (p.returncode, p.stderr)
    assert (world / 'bags' / 's' / 'metadata.yaml').is_file()
