"""An executable's tear-down, as the node runtime writes it to its log and the launcher reads it back
(ROS-free: the launcher imports it without rclpy).

After its body returned, a node tears down its executor, nodes and rclpy under faulthandler's watchdog
(drill_twin.nodes.runtime: every thread's stack, then exit code 1). One hang there is Fast DDS's, not
ours: destroying the last node destroys the DDS participant, and its ``set_listener(nullptr)`` can wait
for ever on a discovery callback for a peer's endpoint that is being removed at that moment (the peers
tear down at the same time; seen about once in 150 four-process runs here, native stacks in
docs/interface.md). The body's own exit code is written first (ENDED), so the launcher can tell a
tear-down hang after a clean run from a failure, and keeps a failure's own code."""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Sequence

ENDED = 'drill_twin: the body ended with exit code {code}; tearing down'
_ENDED = re.compile(re.escape(ENDED).replace(re.escape('{code}'), r'(\d+)') + '$')
WATCHDOG = re.compile(r'Timeout \((\d+:\d\d:\d\d)[.\d]*\)!$')   # faulthandler's dump, first line
FRAME = re.compile(r'File "([^"]+)", line (\d+) in (\S+)$')


@dataclass(frozen=True)
class Hang:
    """A tear-down that the watchdog ended."""

    at_line: int            # where the watchdog's dump begins among the log lines
    duration: str           # h:mm:ss
    body_code: int | None   # the body's exit code, if it said (None: it did not)
    where: str              # the innermost frame of the first thread dumped, e.g. "destroy_node (rclpy/node.py:1965)"


def hung(lines: Sequence[str]) -> Hang | None:
    """If the watchdog ended the process whose log lines these are: how; else None."""
    for i in range(len(lines) - 1, -1, -1):
        m = WATCHDOG.match(lines[i].strip())
        if m:
            ended = [int(e.group(1)) for e in map(_ENDED.match, (ln.strip() for ln in lines[:i])) if e]
            frame = next((f for f in map(FRAME.search, lines[i + 1:]) if f), None)
            where = '' if frame is None else \
                f"{frame.group(3)} ({'/'.join(frame.group(1).split('/')[-2:])}:{frame.group(2)})"
            return Hang(i, m.group(1), ended[-1] if ended else None, where)
    return None


def ended_cleanly(lines: Sequence[str]) -> bool:
    """Did the body say it ended with exit code 0 (its tear-down may still be running)?"""
    return any(ln.strip() == ENDED.format(code=0) for ln in lines)


def is_ended_line(line: str) -> bool:
    """Is ``line`` the body's ENDED line (any exit code)?"""
    return _ENDED.match(line.strip()) is not None
