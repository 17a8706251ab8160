"""The launcher's supervisor with real child processes: an observer that outlives its grace is named,
with what it said it lacked."""
from __future__ import annotations

import sys

from drill_twin.processes.supervisor import Supervisor

LATE_OBSERVER = ("import sys, time\n"
                 "print('[WARN] [1.0] [drill.recorder]: /drill/clock: 59 of its steps are not in the bag', flush=True)\n"
                 "time.sleep(60)\n")


def test_an_observer_still_running_after_its_grace_fails_the_run_with_its_last_warning(tmp_path):
    supervisor = Supervisor(tmp_path, [('plant', [sys.executable, '-c', 'pass']),
                                       ('recorder', [sys.executable, '-c', LATE_OBSERVER])],
                            observers=('recorder',), observer_grace_s=0.5)
    assert supervisor.run() == 1
    assert supervisor.messages[0] == ('recorder did not finish within 0.5 s of the others '
                                      '(the recording is incomplete)')
    assert any(m.startswith('recorder: [WARN]') and '59 of its steps are not in the bag' in m
               for m in supervisor.messages), supervisor.messages
    assert all(p.poll() is not None for p in supervisor.procs.values())   # nothing left running


def test_observers_that_finish_in_time_leave_the_run_successful(tmp_path):
    supervisor = Supervisor(tmp_path, [('plant', [sys.executable, '-c', 'pass']),
                                       ('recorder', [sys.executable, '-c', 'import time; time.sleep(0.3)'])],
                            observers=('recorder',), observer_grace_s=5.0)
    assert supervisor.run() == 0
    assert supervisor.messages == []


def test_a_starting_run_says_which_nodes_it_still_waits_for():
    from drill_twin.processes.launcher import starting
    expected = ('plant', 'top_drive', 'friction_compensator', 'controller', 'recorder')
    assert starting({'plant', 'controller', 'launcher_monitor'}, expected) == \
        '2 of 5 nodes up; waiting for top_drive, friction_compensator, recorder'
    assert starting(set(expected), expected).startswith('every node is up; waiting for the first joint_states')


def test_an_observer_whose_run_ended_but_whose_tear_down_runs_on_does_not_fail_the_run(tmp_path):
    """A realtime recorder is told to stop only once the nodes are gone; if its tear-down then hangs (as
    Fast DDS's can), its bag is closed already: a note, not a failure (it is stopped)."""
    from drill_twin.host.teardown import ENDED
    ended = f"import sys, time\nprint({ENDED.format(code=0)!r}, file=sys.stderr, flush=True)\ntime.sleep(60)\n"
    supervisor = Supervisor(tmp_path, [('plant', [sys.executable, '-c', 'pass']),
                                       ('recorder', [sys.executable, '-c', ended])],
                            observers=('recorder',), observer_grace_s=0.5)
    assert supervisor.run() == 0, supervisor.messages
    assert supervisor.messages == ['recorder: its run ended cleanly (exit code 0), but its tear-down was still '
                                   'running 0.5 s after the others (stopped)'], supervisor.messages
    assert all(p.poll() is not None for p in supervisor.procs.values())
