"""A node process that hangs says where, and one whose tear-down hangs still ends: ``kill -USR1``
prints every thread's stack to its log, and an executable whose body returned ends within
EXIT_WATCHDOG_S (stacks, exit code 1) however its tear-down hangs."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from conftest import BIN

HANGING_TEAR_DOWN = '''
import sys, time
from drill_twin.nodes import runtime
runtime.EXIT_WATCHDOG_S = 1.0
runtime.as_executable()
def hang_in_tear_down(*_args, **_kw):
    time.sleep(3600)
def body(rt):
    if CODE:
        raise runtime.NodeExit(CODE, 'lockstep step 7 timed out')
    return 0
runtime.rclpy.try_shutdown = hang_in_tear_down   # rclpy's shutdown, after the body returned
runtime.leave(runtime.run(body, ['x']))
'''


def hanging_tear_down(body_code: int) -> str:
    """An executable whose body ends with ``body_code`` and whose tear-down then hangs."""
    return f'CODE = {body_code}\n' + HANGING_TEAR_DOWN

LAST_WORDS = '''
import sys
from drill_twin.nodes import runtime
runtime.as_executable()
code = runtime.run(lambda rt: 3, ['x'])
print('last words')   # stdout is a pipe: block-buffered, not yet written
runtime.leave(code)
print('never')
'''


def _without_unbuffered() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k != 'PYTHONUNBUFFERED'}


def test_a_node_asked_with_sigusr1_prints_its_stacks_and_runs_on(rclpy_context, tmp_path):
    import rclpy
    log_path = tmp_path / 'plant.log'
    with log_path.open('w') as log:
        p = subprocess.Popen([str(BIN / 'plant')], stdout=log, stderr=subprocess.STDOUT)
        try:
            node = rclpy.create_node('probe', context=rclpy_context)
            end = time.monotonic() + 60.0
            while ('plant', '/drill') not in node.get_node_names_and_namespaces():   # up: waits for its peers
                assert p.poll() is None and time.monotonic() < end, log_path.read_text()
                time.sleep(0.1)
            node.destroy_node()
            p.send_signal(signal.SIGUSR1)
            while f'{BIN / "plant"}", line' not in log_path.read_text():   # the main thread's stack, to its bottom
                assert p.poll() is None and time.monotonic() < end, log_path.read_text()
                time.sleep(0.05)
            text = log_path.read_text()
            assert 'Current thread' in text and 'twin_runner.py' in text, text   # where it is
            assert p.poll() is None   # the stacks did not stop it
        finally:
            p.send_signal(signal.SIGINT)
            rc = p.wait(timeout=30)
    assert rc == 0, log_path.read_text()


def test_an_executable_whose_tear_down_hangs_ends_with_its_stacks_and_exit_code_1(ros_domain, tmp_path):
    from drill_twin.processes.supervisor import last_error
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, '-c', hanging_tear_down(0)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, r.stderr
    assert 'Timeout' in r.stderr and 'hang_in_tear_down' in r.stderr, r.stderr   # where it hung
    assert time.monotonic() - t0 < 60.0   # not the hour it would have slept
    log = tmp_path / 'plant.log'
    log.write_text('[ERROR] [1.0] [drill.plant]: input /drill/x is dead: no fresh sample for 5 steps\n' + r.stderr)
    assert last_error(log).startswith('its tear-down hung for 0:00:01 in hang_in_tear_down (<string>:'), \
        last_error(log)   # what the launcher says (the body ended cleanly), not the earlier error


def test_an_executable_leaves_with_its_own_exit_code_and_everything_it_wrote(ros_domain):
    r = subprocess.run([sys.executable, '-c', LAST_WORDS], capture_output=True, text=True, timeout=120,
                       env=_without_unbuffered())
    assert r.returncode == 3, r.stderr
    assert r.stdout == 'last words\n', r.stdout


def test_the_launcher_does_not_fail_a_run_whose_node_did_its_work_and_then_hung_in_tear_down(ros_domain, tmp_path):
    """Fast DDS can deadlock destroying the participant as peers leave (drill_twin/host/teardown.py):
    a node whose body ended cleanly is done, so its watchdog's exit code 1 is a note, not a failure;
    one whose body failed still fails the run, with its own exit code and error."""
    from drill_twin.processes.supervisor import Supervisor
    done = Supervisor(tmp_path / 'done', [('plant', [sys.executable, '-c', hanging_tear_down(0)]),
                                          ('controller', [sys.executable, '-c', 'pass'])])
    assert done.run() == 0, done.messages
    assert len(done.messages) == 1 and done.messages[0].startswith(
        'plant: its run ended cleanly (exit code 0), then its tear-down hung for 0:00:01 in hang_in_tear_down'), \
        done.messages
    failed = Supervisor(tmp_path / 'failed', [('plant', [sys.executable, '-c', hanging_tear_down(3)])])
    assert failed.run() == 3   # the body's own exit code, not the watchdog's 1
    assert len(failed.messages) == 1 and failed.messages[0].startswith(
        'plant exited with exit code 3: error: lockstep step 7 timed out; then its tear-down hung for 0:00:01 in '
        'hang_in_tear_down'), failed.messages
