"""Realtime scheduling of a node process: once its clock runs, every thread (the executor's and Fast
DDS's) under SCHED_FIFO at ``realtime_priority``, as ros2_control's controller manager does for its
loop, so that ordinary processes on the machine no longer delay a tick. Start-up (imports, discovery)
stays under the default scheduler: four FIFO processes importing on two cores starve everything else.
The OS refuses it without CAP_SYS_NICE or an rtprio limit (``ulimit -r``); the node then says so
and runs on under the default scheduler. Linux's real-time throttling (95 % of each second by
default) still leaves the rest of the machine a share."""
from __future__ import annotations

import os

TASKS = '/proc/self/task'


def fifo_every_thread(priority: int) -> tuple[int, str | None]:
    """Put every thread of this process under SCHED_FIFO at ``priority`` (0: leave them); returns
    (threads set, the OS's refusal or None)."""
    if priority <= 0:
        return 0, None
    done = 0
    for tid in sorted(int(t) for t in os.listdir(TASKS)):
        try:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
        except ProcessLookupError:   # a thread that ended meanwhile
            continue
        except OSError as exc:
            return done, f'{exc.strerror or exc} (needs CAP_SYS_NICE or an rtprio limit, ulimit -r)'
        done += 1
    return done, None
