"""Lockstep stepping of a twin node: a step runs as soon as every input of the step before has
arrived (no timer, no sleep); a wait longer than ``step_timeout_s`` (``startup_timeout_s`` for the
first steps) ends the node naming the missing topics."""
from __future__ import annotations

import time
from typing import Callable

from ..interface.door import LOCKSTEP_AHEAD
from .runtime import EXIT_TIMEOUT, NodeExit, take_unread

POLL_AFTER_S = 0.2   # lockstep: a wait longer than this reads the subscriptions directly


class LockstepStepping:
    """Mixed into TwinNode: the lockstep half of its stepping."""

    def _lockstep_step_ok(self, port) -> Callable[[int], bool]:
        def ok(k: int) -> bool:
            needed = self.step - 1
            return needed <= k <= needed + LOCKSTEP_AHEAD and k not in port.by_step
        return ok

    def _advance_lockstep(self) -> None:
        if self.step == 0:
            if not self.start_gate_open():
                return
            self._publish_initial()
        inputs = self.inputs
        while not self.finished and self.error is None:
            prev = self.step - 1
            for p in inputs:
                if prev not in p.by_step:
                    return
            values = [p.by_step.pop(prev) for p in inputs]
            for p in inputs:   # drop anything older than what we just used (rare: duplicates, history)
                if len(p.by_step) > 8:
                    for k in [k for k in p.by_step if k < prev]:
                        del p.by_step[k]
            self._run_step(values)

    def missing_topics(self) -> list[str]:
        prev = self.step - 1
        return [p.topic for p in self.inputs if prev not in p.by_step]

    def check_timeout(self) -> None:
        if not self.lockstep or self.finished:
            return
        limit = self.timing.startup_timeout_s if self.step <= 1 else self.timing.step_timeout_s
        if self.step == 0:
            limit = self.timing.startup_timeout_s
        waited = time.monotonic() - self.last_progress
        if waited > POLL_AFTER_S and self.step > 0:
            self.take_waiting_samples()
        if waited > limit:
            if self.step == 0 and not self.start_gate_open():
                raise NodeExit(EXIT_TIMEOUT, f'lockstep start timed out after {limit:g} s waiting for '
                               f'{self.start_gate_waiting_for()}')
            raise NodeExit(EXIT_TIMEOUT, (
                f'lockstep step {self.step} timed out after {limit:g} s waiting for step {self.step - 1} on '
                f"{', '.join(self.missing_topics())}"))

    def take_waiting_samples(self) -> None:
        """A lockstep node that waits longer than POLL_AFTER_S reads its subscriptions directly."""
        self.polled += take_unread(self._takers)
