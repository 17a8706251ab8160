"""Realtime stepping of a twin node: start-up waits, deadlines on the ROS-time grid, held inputs.

Every node ticks on one grid of ROS time: step K is due at K / rate_hz s since 1970, and each device
ticks at its phase of the period (from the wiring: the clock source at 0, every other device after
its inputs' publishers), so on one machine a sample is in before its subscriber's tick. The clock
source names the run's step 0 START_LEAD_S ahead once it has heard every input (its peers are up),
so every follower ticks from step 1 on; it publishes step K at its deadline, stamped so; a follower
publishes the clock source's newest step + 1 (due at the next grid point). A lag up to MAX_CATCH_UP_S is caught up tick by tick (the mean
rate stays ``rate_hz``); a longer one counts an overrun and restarts the clock (a follower on the
grid again; the clock source goes on step by step, its stamps then trailing ROS time). A tick uses the
newest sample of every input. A tick on time whose input has brought no sample since the last tick
waits for it up to ``grace`` of the period (from the wiring: half the gap between phases, so the output
still comes before the next device's tick): most late samples came within a millisecond. An input
still without one is held and counted (``~/input_misses`` and a throttled warning); one never heard is
not, during ``startup_timeout_s``.
"""
from __future__ import annotations

import time
from typing import Callable

from std_msgs.msg import UInt64

from ..interface.topics import RUN_START
from . import qos
from .scheduling import ThreadScheduling

START_LEAD_S = 0.2    # realtime: the clock source names a step 0 this far ahead (within the stamp window)
PEERS_WAIT_S = 2.0    # realtime: how long the clock source waits for its peers' first samples before step 0
ANNOUNCE_S = 0.1      # realtime start-up: a follower repeats its initial output this often until the run starts
MAX_CATCH_UP_S = 0.5  # realtime: a lag up to this is caught up tick by tick; a longer one re-anchors
CATCH_UP_S = 0.02     # a tick later than this (and two periods) runs in a burst after this process stalled


class RealtimeStepping:
    """Mixed into TwinNode: the realtime half of its stepping."""

    scheduling = ThreadScheduling()   # replaced by the process's own when its realtime clock starts

    def wait_until(self, condition: Callable[[], bool], what: Callable[[], str],
                   spin_once: Callable[[float], None], stopped: Callable[[], bool],
                   timeout_s: float | None = None) -> None:
        """Realtime start-up: spin until ``condition`` holds, at most ``timeout_s`` (startup_timeout_s),
        then go on anyway."""
        end = time.monotonic() + (self.timing.startup_timeout_s if timeout_s is None else timeout_s)
        while not condition():
            if stopped():
                return
            if time.monotonic() > end:
                self.get_logger().warning(f'starting without {what()}')
                return
            spin_once(0.05)

    def wait_for_peers(self, spin_once: Callable[[float], None], stopped: Callable[[], bool]) -> None:
        """The clock source before step 0: every input's first sample (a twin peer publishes its initial
        output once up), at most PEERS_WAIT_S: a peer that waits for the plant instead (a node of the user's,
        the peers of a plant restarted mid-run) is not waited for longer."""
        self.wait_until(self.heard_every_input, lambda: 'a first sample on ' + ', '.join(
            p.topic for p in self.inputs if p.newest is None) + ' (naming step 0 now)', spin_once, stopped,
            min(PEERS_WAIT_S, self.timing.startup_timeout_s))

    def has_all_first_samples(self) -> bool:
        """Start-up: a follower waits for a sample on every input; the clock source starts at once
        (everyone's time base; it keeps its initial output until it has heard every input)."""
        return self.is_clock_source or (self.run_start_heard and all(p.newest is not None for p in self.inputs))

    @property
    def start_lead_steps(self) -> int:
        """Realtime: how far ahead the clock source names the run's step 0 (START_LEAD_S, at least one step,
        at most the stamp window), so that every follower has heard it and ticks from step 1 on."""
        return min(self.window_steps, max(1, round(START_LEAD_S * 1e9 / self.period_ns)))

    def announcing(self, spin_once: Callable[[float], None]) -> Callable[[float], None]:
        """``spin_once`` that, for a follower, repeats its initial output every ANNOUNCE_S while the run's
        step 0 is still ahead (stamped now, before the run): its first can miss a peer whose reader had not
        matched its writer yet (seen in CI: the plant then waited for it in vain)."""
        if self.is_clock_source:
            return spin_once
        last = [time.monotonic()]

        def spin(timeout_s: float) -> None:
            now, step = time.monotonic(), self.grid_step_now()
            if now - last[0] >= ANNOUNCE_S and (self.origin_step is None or step < self.origin_step):
                last[0] = now
                self.publish_step(step, None)
            spin_once(timeout_s)
        return spin

    def heard_every_input(self) -> bool:
        """Start-up of the clock source: a first sample on every input (its peers are up and publish), so
        the run's step 0 does not pass while a follower cannot tick yet."""
        return all(p.newest is not None for p in self.inputs)

    def missing_first_samples(self) -> str:
        missing = [p.topic for p in self.inputs if p.newest is None]
        if not self.run_start_heard:   # then the run's time counts from the plant's first sample it heard
            missing.append(self.resolve_topic_name(RUN_START))
        return f"a sample on {', '.join(missing)} (holding those inputs)"

    def seconds_to_next_tick(self) -> float:
        """Realtime: run every tick that is due (absolute deadlines, no drift); time until the next."""
        period = self.period_ns * 1e-9
        now = time.monotonic()
        due = self._t0 + (self._ticks + 1) * period
        grace_end = due + self.grace * period
        if due <= now < grace_end and self._awaiting_a_sample():
            return grace_end - now   # a message wakes the spin earlier
        if now >= due:
            self.lag_s = max(self.lag_s, now - due)   # on /diagnostics: the worst since its last report
            if now - due > MAX_CATCH_UP_S:   # far behind: re-anchor rather than burst
                self.overruns += 1
                self.get_logger().warning(f'realtime overrun at tick {self._ticks}: {now - due:.3f} s behind; restarting '
                                          'the clock' + (' (stamps now trail ROS time by that)' if self.is_clock_source
                                                         else ''), throttle_duration_sec=5.0)
                dropped = self.scheduling.back_to_default()   # a FIFO node that cannot keep up would never sleep
                if dropped:
                    self.get_logger().warning(f'realtime_priority {dropped} dropped after an overrun: this process '
                                              'could not keep up; the default scheduler from now on')
                if self.is_clock_source:   # its steps go on one by one: each is one simulated period
                    self._grid_step, self._t0, self._ticks = self.step - 1, now - period, 0
                else:
                    self._anchor(now)
                    self._ticks -= 1   # the grid point just passed runs now
            self._ticks += 1   # a short lag is caught up tick by tick, so the mean rate stays rate_hz
            if self.is_clock_source or self.clock_input is None:
                self.step = self._grid_step + self._ticks + (0 if self.is_clock_source else 1)
            self._realtime_tick(catching_up=now - due > max(2 * period, CATCH_UP_S))
            due = self._t0 + (self._ticks + 1) * period
        return max(0.0, due - time.monotonic())

    def _awaiting_a_sample(self) -> bool:
        """Has an input that is neither dead nor unheard brought no sample since the last tick?"""
        return any(p.newest is not None and not p.dead and p.newest_step <= p.used_step for p in self.inputs)

    def setup_run_start(self) -> None:
        """The clock source publishes the run's step 0 (ROS time) once, latched, on run_start; every
        other node takes its run origin from it (also one restarted mid-run), else from the clock
        source's first sample it hears."""
        from builtin_interfaces.msg import Time
        self.run_start_heard = False   # a follower starts its clock once it has (or after startup_timeout_s)
        if self.is_clock_source:
            self._run_start_pub = self.create_publisher(Time, RUN_START, qos.LATCHED)
        else:
            self.create_subscription(Time, RUN_START, self._on_run_start, qos.LATCHED)

    def publish_run_start(self) -> None:
        from builtin_interfaces.msg import Time
        sec, nanosec = divmod(self.origin_step * self.period_ns, 1_000_000_000)
        self._run_start_pub.publish(Time(sec=sec, nanosec=nanosec))

    def _on_run_start(self, msg) -> None:
        stamp = msg.sec * 1_000_000_000 + msg.nanosec
        if stamp < 0 or stamp % self.period_ns or \
                stamp // self.period_ns > self.grid_step_now() + self.window_steps:
            topic = self.resolve_topic_name(RUN_START)
            self.door_counts[(topic, 'stamp')] += 1
            self.get_logger().warning(f'input refused: {topic}: {msg.sec} s {msg.nanosec} ns is not a step of the '
                                      f'ROS-time grid at {self.timing.rate_hz:g} Hz up to now', throttle_duration_sec=5.0)
            return
        self.origin_step, self.run_start_heard = stamp // self.period_ns, True

    def restart_clock(self) -> None:
        """Start ticking on the grid at this node's phase (from the wiring); the clock source once,
        from the run's step 0 (a grid point passed since is caught up, not skipped)."""
        now = time.monotonic()
        if not self.is_clock_source:
            self._anchor(now)
        elif getattr(self, '_t0', None) is None:
            self._grid_step, self._ticks = self.origin_step, 0
            self._t0 = now - (time.time_ns() - self.origin_step * self.period_ns) * 1e-9
        if self.origin_step is None and self.clock_input is None:
            self.origin_step = self._grid_step   # no clock source among its inputs: its run time is its own
        self._started = time.monotonic()
        for p in self.inputs:   # what a node heard before its first tick (peers' initial outputs) is fresh
            p.used_step = -1

    def _anchor(self, now: float) -> None:
        """Tick j falls at ROS time (grid step + j + phase) / rate_hz, held as monotonic time."""
        period = self.period_ns
        offset = int(round(self.phase * period))
        wall = time.time_ns() - offset
        self._grid_step = wall // period   # the grid point whose tick passed last
        if self.origin_step is not None and self._grid_step < self.origin_step - 1:
            self._grid_step = self.origin_step - 1   # the run's step 0 is ahead: the first tick makes step 1
        self._t0 = now - (wall - self._grid_step * period) * 1e-9
        self._ticks = 0

    def _realtime_tick(self, catching_up: bool = False) -> None:
        """One step with the newest inputs. ``catching_up``: a tick run in a burst after this process
        stalled (later than two periods and CATCH_UP_S); its peers stalled too, likely, so an input
        without a fresh sample is not counted as held or stale then (a scheduling delay shorter than
        that, common beside busy cores, still counts: the watchdog must see a stopped peer)."""
        if self.finished or self.error is not None:
            return
        dead_after, alive_after = self.timing.dead_after_steps, self.timing.alive_after_steps
        changed = False
        starting = time.monotonic() - self._started < self.timing.startup_timeout_s
        for p in self.inputs:
            if p.door is not None:
                p.door.new_tick()   # its flood guard counts from this tick
            if (p.newest is None and starting) or (catching_up and p.newest_step <= p.used_step):
                continue   # not heard yet (a peer still starting), or no chance to be: neither held nor stale
            if p.newest_step <= p.used_step:
                p.misses += 1
                p.stale += 1
                p.fresh = 0
                if not p.dead and p.stale >= dead_after:
                    p.dead = changed = True
                    self.get_logger().error(f'input {p.topic} is dead: no fresh sample for {p.stale} steps')
            else:
                p.stale = 0
                p.fresh += 1
                if p.dead and p.fresh >= alive_after:
                    p.dead, changed = False, True
                    self.get_logger().info(f'input {p.topic} is alive again: {p.fresh} fresh samples in a row')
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
