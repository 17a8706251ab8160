"""realtime_priority: once a realtime node's clock runs, every thread of its process (its executor's
and Fast DDS's) is under SCHED_FIFO at that priority; 0 leaves the default scheduler; a refusal by the
OS is reported, not fatal."""
from __future__ import annotations

import os
import signal
import subprocess
import time

from conftest import BIN
from drill_twin.nodes import scheduling


def _plant_policies(tmp_path, priority: int) -> tuple[set[int], set[int], str]:
    """A realtime plant alone (it starts its clock without peers): the scheduling policies and
    priorities of its threads once it logged its start, and its log."""
    log_path = tmp_path / f'plant_{priority}.log'
    with log_path.open('w') as log:
        p = subprocess.Popen([str(BIN / 'plant'), '--ros-args', '-p', 'clock_mode:=realtime',
                              '-p', 'startup_timeout_s:=0.5', '-p', f'realtime_priority:={priority}'],
                             stdout=log, stderr=subprocess.STDOUT)
        try:
            end = time.monotonic() + 60.0
            while 'starting without' not in log_path.read_text() or \
                    (priority and 'SCHED_FIFO' not in log_path.read_text()):
                assert p.poll() is None and time.monotonic() < end, log_path.read_text()
                time.sleep(0.05)
            tids = [int(t) for t in os.listdir(f'/proc/{p.pid}/task')]
            policies = {os.sched_getscheduler(t) for t in tids}
            priorities = {os.sched_getparam(t).sched_priority for t in tids}
            assert len(tids) > 3   # the executor's thread and Fast DDS's
        finally:
            p.send_signal(signal.SIGINT)
            rc = p.wait(timeout=30)
    assert rc == 0, log_path.read_text()
    return policies, priorities, log_path.read_text()


def test_a_realtime_node_with_a_priority_runs_every_thread_under_sched_fifo(tmp_path, ros_domain):
    policies, priorities, log = _plant_policies(tmp_path, 12)
    assert policies == {os.SCHED_FIFO} and priorities == {12}, log
    assert 'SCHED_FIFO priority 12 on' in log


def test_priority_0_leaves_the_default_scheduler(tmp_path, ros_domain):
    policies, priorities, log = _plant_policies(tmp_path, 0)
    assert policies == {os.SCHED_OTHER} and priorities == {0}, log
    assert 'SCHED_FIFO' not in log


def test_a_refused_priority_is_reported_with_what_it_needs(monkeypatch):
    def refuse(*_args):
        raise PermissionError(1, 'Operation not permitted')
    monkeypatch.setattr(scheduling.os, 'sched_setscheduler', refuse)
    done, refused = scheduling.fifo_every_thread(40)
    assert done == 0 and refused == 'Operation not permitted (needs CAP_SYS_NICE or an rtprio limit, ulimit -r)'
    assert scheduling.fifo_every_thread(0) == (0, None)
