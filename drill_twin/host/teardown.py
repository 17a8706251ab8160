"""An executable's tear-down, as the node runtime writes it to its log and the launcher reads it back
(ROS-free: the launcher imports it without rclpy).

After its work is done, a node tears down its executor, nodes and rclpy under faulthandler's watchdog
(drill_twin.nodes.runtime: every thread's stack, then exit code 1). One hang there is Fast DDS's, not
ours: destroying the last node destroys the DDS participant, and its ``set_listener(nullptr)`` can wait
for ever on a discovery callback for a peer's endpoint that is being removed at that moment (the peers
tear down at the same time; seen about once in 150 four-process runs here, native stacks in
docs/interface.md). A body that ended cleanly says so first (CLEAN_EXIT), so the launcher can tell
that hang from a failure: the node's output was complete and acknowledged, and the run is not failed."""
from __future__ import annotations

import re
from typing import Sequence

CLEAN_EXIT = 'drill_twin: work done (exit code 0), tearing down'
WATCHDOG = re.compile(r'Timeout \((\d+:\d\d:\d\d)[.\d]*\)!$')   # faulthandler's dump, first line


def hung(lines: Sequence[str]) -> tuple[str, bool] | None:
    """If the watchdog ended the process whose log lines these are: how long its tear-down hung
    (h:mm:ss) and whether its body had ended cleanly before; else None."""
    for i in range(len(lines) - 1, -1, -1):
        m = WATCHDOG.match(lines[i].strip())
        if m:
            return m.group(1), any(ln.strip() == CLEAN_EXIT for ln in lines[:i])
    return None
