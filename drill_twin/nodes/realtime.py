"""Realtime stepping of a twin node: start-up waits, absolute wall-clock deadlines, held inputs.

Each node ticks on absolute monotonic deadlines at ``rate_hz``; a lag up to MAX_CATCH_UP_S is caught
up tick by tick (the mean rate stays ``rate_hz``), a longer one re-anchors the clock and counts an
overrun. A tick uses the newest sample of every input; an input that brought none since the last
tick is held and counted (``~/input_misses`` and a throttled warning).
"""
from __future__ import annotations

import time
from typing import Callable

from std_msgs.msg import UInt64

MAX_CATCH_UP_S = 0.5  # realtime: a lag up to this is caught up tick by tick; a longer one re-anchors


class RealtimeStepping:
    """Mixed into TwinNode: the realtime half of its stepping."""

    def wait_until(self, condition: Callable[[], bool], what: Callable[[], str],
                   spin_once: Callable[[float], None], stopped: Callable[[], bool]) -> None:
        """Realtime start-up: spin until ``condition`` holds, at most startup_timeout_s, then go on anyway."""
        end = time.monotonic() + self.timing.startup_timeout_s
        while not condition():
            if stopped():
                return
            if time.monotonic() > end:
                self.get_logger().warning(f'starting without {what()}')
                return
            spin_once(0.05)

    def has_all_first_samples(self) -> bool:
        return all(p.newest is not None for p in self.inputs)

    def missing_first_samples(self) -> str:
        missing = [p.topic for p in self.inputs if p.newest is None]
        return f"a sample on {', '.join(missing)} (holding those inputs)"

    def seconds_to_next_tick(self) -> float:
        """Realtime: run every tick that is due (absolute deadlines, no drift); time until the next."""
        period = self.period_ns * 1e-9
        now = time.monotonic()
        due = self._t0 + (self._ticks + 1) * period
        if now >= due:
            if now - due > MAX_CATCH_UP_S:   # far behind: re-anchor rather than burst
                self.overruns += 1
                self.get_logger().warning(f'realtime overrun at tick {self._ticks}: {now - due:.3f} s behind; restarting the clock',
                                          throttle_duration_sec=5.0)
                self._t0, self._ticks = now - period, 0
            self._ticks += 1   # a short lag is caught up tick by tick, so the mean rate stays rate_hz
            self._realtime_tick()
            due = self._t0 + (self._ticks + 1) * period
        return max(0.0, due - time.monotonic())

    def restart_clock(self) -> None:
        self._t0 = time.monotonic()
        self._ticks = 0
        for p in self.inputs:
            p.used_step = p.newest_step

    def _realtime_tick(self) -> None:
        if self.finished or self.error is not None:
            return
        dead_after = self.timing.dead_after_steps
        changed = False
        for p in self.inputs:
            if p.newest_step <= p.used_step:
                p.misses += 1
                p.stale += 1
                if not p.dead and p.stale >= dead_after:
                    p.dead = changed = True
                    self.get_logger().error(f'input {p.topic} is dead: no fresh sample for {p.stale} steps')
            else:
                if p.dead:
                    changed = True
                    self.get_logger().info(f'input {p.topic} is alive again')
                p.stale, p.dead = 0, False
            p.used_step = p.newest_step
        if changed:   # on /diagnostics at once, not at the next 1 Hz report
            self.diagnostics.publish()
        if self.clock_input is not None and self.clock_input.newest_step >= 0:
            self.step = self.clock_input.newest_step + 1   # stamp with the plant's sample time
        if any(p.newest is None for p in self.inputs):
            self.publish_step(self.step, None)   # nothing heard yet: keep the initial output
            self.step += 1
            return
        self._run_step([p.newest for p in self.inputs])

    def _report_misses(self) -> None:
        total = sum(p.misses for p in self.inputs)
        if total != self._reported_misses:
            self._misses_pub.publish(UInt64(data=total))
            if total > 0 and self._reported_misses >= 0:   # the count is on ~/input_misses and /diagnostics
                detail = ', '.join(f'{p.topic}: {p.misses}' for p in self.inputs if p.misses)
                self.get_logger().info(f'inputs held for lack of a fresh sample: {detail}',
                                       throttle_duration_sec=30.0)
            self._reported_misses = total
