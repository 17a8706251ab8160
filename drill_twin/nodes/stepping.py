"""What every twin node shares: inputs per step, the start gate, the lockstep and realtime loops.

A node is a thin shell: it turns messages into numbers, calls its core device once per step and
turns the result back into messages. The stepping rule is the core's schedule
(:mod:`drill_twin.core.schedule`): the output of step k is computed from the inputs stamped k-1.

- lockstep: a step runs as soon as every input of step k-1 has arrived; no timer, no sleep.
  A step that waits longer than ``step_timeout_s`` (``startup_timeout_s`` for the first) ends
  the node with an error naming the missing topics.
- realtime: a wall-clock timer at ``rate_hz`` runs a step with the newest inputs; an input that
  has not brought a new sample since the last step is held and counted as a miss
  (``~/input_misses``, std_msgs/UInt64, and a throttled warning). Steps are counted on the ROS-time
  grid (step K is due at K / rate_hz s since 1970, its samples stamped so); a node's run time counts
  from the clock source's first sample it heard (``origin_step``).
"""
from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt64

from ..core.params import TimingParams
from ..core.twin import warm_up
from ..core.wiring import TWIN, Topic, Wiring
from ..interface.door import Door, step_of
from ..interface.topics import INPUT_MISSES, layout
from . import qos
from .bus import IntraProcessBus, OutsideListeners
from .diagnostics import InputDiagnostics
from .params import ParameterBinding
from .lockstep import LockstepStepping
from .realtime import RealtimeStepping
from .runtime import NodeExit
from .stats import report_finished
from ..core.wiring import NAMESPACE



@dataclass
class Input:
    """One subscribed topic: its values (of ``signals``) by step (lockstep) and the newest (realtime)."""

    topic: str
    signals: tuple[str, ...]
    by_step: dict[int, Any]
    newest: Any = None
    newest_step: int = -1
    used_step: int = -1
    misses: int = 0      # realtime: ticks without a fresh sample, in all
    stale: int = 0       # realtime: ticks without a fresh sample, in a row
    dead: bool = False   # realtime: stale for dead_after_steps
    fresh: int = 0       # realtime: ticks with a fresh sample, in a row (a dead input revives after alive_after_steps)
    door: Any = None     # its input door (none for a composed twin's own samples)


class TwinNode(LockstepStepping, RealtimeStepping, Node):
    """Base of the plant, top_drive, friction_compensator and controller nodes."""

    def __init__(self, name: str, records: Sequence[type], intra_process_bus: IntraProcessBus | None = None,
                 wiring: Wiring = TWIN, **kwargs: Any) -> None:
        kwargs.setdefault('namespace', NAMESPACE)
        super().__init__(name, **kwargs)
        self.bus = intra_process_bus
        self._outside: list[OutsideListeners] = []
        self.gated: list[tuple[Any, int]] = []   # (publisher, twin subscribers): held until matched
        if name in wiring.devices:   # no kernel loading once the clock runs: this node's device's kernels
            warm_up(wiring, (name,))
        self.binding = ParameterBinding(self, [TimingParams, *records])
        recs = self.binding.load()   # raises ParameterError for a bad start-up value
        self.timing: TimingParams = recs[TimingParams]
        self.binding.on_change = self.on_parameters_changed
        self.period_ns = self.timing.period_ns
        self.lockstep = self.timing.clock_mode == 'lockstep'
        self.qos = qos.twin(self.lockstep)
        if not self.lockstep:
            self.setup_run_start()
        self.steps = self.timing.steps if self.timing.duration_s > 0 else None   # the run's length
        self.origin_step: int | None = 0 if self.lockstep else None   # realtime: set by the first sample
        self.inputs: list[Input] = []
        self.clock_input: Input | None = None   # realtime: whose sample time output stamps follow
        self.publishers_: list[Any] = []   # every stepped output (and the lockstep clock): awaited at the end
        self.step = 0              # the step whose output is published next
        self.last_progress = time.monotonic()
        self.finished = False
        self.first_step_wall = time.monotonic()
        self._timed = False
        self.error: NodeExit | None = None
        self._misses_pub = None
        self._reported_misses = -1
        self.door_counts: Counter = Counter()   # (topic, reason) -> samples refused or clamped
        self._takers: list[tuple[Any, type, Callable[[bytes], None]]] = []   # (subscription, type, callback)
        self.polled = 0

    # --- set-up helpers for subclasses

    def add_input(self, topic: Topic, signals: tuple[str, ...], bounds: tuple[float, ...]) -> Input:
        """Subscribe (raw bytes) to ``topic`` and keep the values of ``signals`` it carries, each
        admitted by the input door (clamped to ``bounds``)."""
        port = Input(topic=self.resolve_topic_name(topic.name), signals=signals, by_step={})
        period = self.period_ns
        index = [2 + topic.signals.index(s) for s in signals]
        door = Door(topic, signals, bounds, period, self.door_counts, port.topic,
                    guard=None if self.lockstep else self.timing.flood_guard_per_step)
        port.door = door
        step_ok = self._lockstep_step_ok(port) if self.lockstep else self._realtime_step_ok(port)

        def on_sample(k: int, values: tuple) -> None:
            if self.origin_step is None and port is self.clock_input:
                self.origin_step = k   # realtime: run time counts from the clock source's first sample heard
            port.newest = values
            if k > port.newest_step:
                port.newest_step = k
            if self.lockstep:
                port.by_step.setdefault(k, values)   # the first sample of a step wins
                self._advance_lockstep()

        warned_at = [-math.inf]

        def on_message(data: bytes) -> None:
            admitted = door.admit(data, step_ok)
            if admitted is None:
                now = time.monotonic()   # the logger's own throttle costs more than the door
                if now - warned_at[0] >= 5.0:
                    warned_at[0] = now
                    self.get_logger().warning(f'input refused: {door.last_problem}')
                return
            on_sample(*admitted)

        def on_local(fields: tuple) -> None:   # composed: the twin's own numbers, no decoding, no door
            on_sample(step_of(fields[0], fields[1], period), tuple([fields[i] for i in index]))

        if self.bus is not None:
            self.bus.subscribe(port.topic, on_local)
        else:
            sub = self.create_subscription(JointState, topic.name, on_message, self.qos, raw=True)
            self._takers.append((sub, JointState, on_message))
        self.inputs.append(port)
        return port

    def _realtime_step_ok(self, port: Input) -> Callable[[int], bool]:
        window = self.window_steps

        def ok(k: int) -> bool:
            # near ROS time now (also after this node stalled longer than the window: its own step is then
            # stale), or from its own step on, up to ROS time now (the clock source's stamps trail ROS time
            # after it stalled; a peer that stalled too is then behind both: it takes the newer stamps)
            now = self.grid_step_now()
            if abs(k - now) <= window:
                return True
            if port.newest is None:   # a first sample: within this run (a peer started earlier)
                return self.origin_step is not None and k >= self.origin_step
            return self.step - 1 - window <= k <= now + window
        return ok

    def add_output(self, topic: Topic, peers: int) -> Callable[[int, Sequence[float]], None]:
        """A publisher of ``topic`` that ``peers`` twin nodes subscribe to; returns
        publish(step, values in topic.signals order)."""
        pub = self.create_publisher(JointState, topic.name, self.qos)
        encoding = layout(topic)
        self.publishers_.append(pub)
        self.gated.append((pub, peers))
        period = self.period_ns
        bus, name = self.bus, pub.topic_name

        if bus is None:
            def publish(step: int, values: Sequence[float]) -> None:
                sec, nanosec = divmod(step * period, 1_000_000_000)
                pub.publish(encoding.encode(sec, nanosec, values))
            return publish

        outside = self.outside_listeners(pub)

        def publish_composed(step: int, values: Sequence[float]) -> None:
            sec, nanosec = divmod(step * period, 1_000_000_000)
            bus.post(name, (sec, nanosec, *values))
            if outside():
                pub.publish(encoding.encode(sec, nanosec, values))

        return publish_composed

    def outside_listeners(self, pub: Any) -> OutsideListeners:
        check = OutsideListeners(pub)
        self._outside.append(check)
        return check

    def subscription_count(self, pub: Any) -> int:
        """Subscribers of ``pub``: over DDS and, when composed, in this process."""
        return pub.get_subscription_count() + (self.bus.count(pub.topic_name) if self.bus is not None else 0)

    # --- what subclasses provide

    def publish_step(self, step: int, inputs: list[Any] | None) -> None:
        """Publish the output of ``step``; ``inputs`` holds one tuple of values per input topic
        (None at step 0)."""
        raise NotImplementedError

    def on_parameters_changed(self, records: dict[type, Any]) -> None:
        """Called after an accepted runtime parameter change."""

    # --- running

    def start(self) -> None:
        """Publish step 0 (in lockstep once the start gate is open) and, in realtime, start the clock."""
        self.last_progress = time.monotonic()
        self.lag_s = 0.0   # realtime: how late the latest tick ran after its deadline, at worst since the last report
        self.diagnostics = InputDiagnostics(self)
        self.create_timer(1.0, self.diagnostics.publish)
        self.overruns = 0   # realtime: times the clock was re-anchored
        if not self.lockstep:
            self._publish_initial()
            self._misses_pub = self.create_publisher(UInt64, f'~/{INPUT_MISSES}', self.qos)
            self.create_timer(1.0, self._report_misses)
            self.restart_clock()
        else:
            self._advance_lockstep()

    def _publish_initial(self) -> None:
        for check in self._outside:
            check.refresh()
        if self.lockstep:
            first = 0
        elif self.is_clock_source:   # realtime: the run's step 0, a grid point just ahead (start_lead_steps)
            first = self.origin_step = self.grid_step_now() + self.start_lead_steps
            self.publish_run_start()
        else:   # before the run (an initial output stamped inside it would pass for a computed step)
            first = self.origin_step if self.origin_step is not None else self.grid_step_now()
        self.publish_step(first, None)
        self.step = first + 1

    shared_gate: Callable[[], bool] | None = None   # composed: every node waits for the plant's gate
    is_clock_source = False   # its samples set everyone's time base
    phase = 0.0               # realtime: where in the period this node ticks (a fraction)
    grace = 0.0               # realtime: how long past its tick it waits for a late input (a fraction)

    def grid_step_now(self) -> int:
        """Realtime: the step of the ROS-time grid (K / rate_hz s since 1970) that passed last."""
        return time.time_ns() // self.period_ns

    @property
    def window_steps(self) -> int:
        """Realtime: stamp_window_s in steps (at least one)."""
        return max(1, int(round(self.timing.stamp_window_s * 1e9 / self.period_ns)))

    @property
    def last_step(self) -> int | None:
        """The run's last step; None without a duration or before the run's origin is known."""
        return None if self.steps is None or self.origin_step is None else self.origin_step + self.steps

    def start_gate_open(self) -> bool:
        """May step 0 be published? Every output needs its twin subscribers plus ``observers``
        (transient-local history does not reliably reach a reader that matches later)."""
        if self.shared_gate is not None and not self.shared_gate():
            return False
        return not self._short_outputs()

    def _short_outputs(self) -> list[str]:
        want = self.timing.observers
        return [f'{pub.topic_name} ({self.subscription_count(pub)} of {peers + want})'
                for pub, peers in self.gated if self.subscription_count(pub) < peers + want]

    def start_gate_waiting_for(self) -> str:
        short = self._short_outputs()
        return ('subscribers on ' + ', '.join(short) + ' (observers)') if short else 'the plant to start'

    def _run_step(self, values: list[Any]) -> None:
        try:
            self.publish_step(self.step, values)
        except NodeExit as exc:
            self.error = exc
            return
        self.step += 1
        self.last_progress = time.monotonic()
        if not self._timed and self.origin_step is not None and self.step >= self.origin_step + 2:
            self.first_step_wall, self._timed = self.last_progress, True   # step 1 ran: the loop's timing starts
        if self.last_step is not None and self.step > self.last_step:
            self.finished = True
            self.diagnostics.publish()   # the run's final input health
            report_finished(self, self.last_progress - self.first_step_wall, sum(p.misses for p in self.inputs))

    def unacknowledged_topics(self, timeout_s: float) -> list[str]:
        """Wait (at most ``timeout_s`` in all) until every reliable subscriber acknowledged every
        sample this node published; returns the topics where one did not."""
        from rclpy.duration import Duration
        end = time.monotonic() + timeout_s
        late = []
        for pub in self.publishers_:
            left = max(0.0, end - time.monotonic())
            if not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                late.append(pub.topic_name)
        return late
