"""recorder node: every twin topic, the clock and all nodes' parameters into a rosbag2 MCAP bag.

``ros2 run drill_twin recorder --ros-args -p bag_dir:=bags/my_run`` (the scenario launcher starts one
by default). Subscriptions are raw, reliable, keep-all: the bytes go to the bag exactly as received.
In lockstep a message's log time is the simulation time of its sample (rosbag2 recording with
``use_sim_time``); in realtime it is the receive time. The publish time is the receive time too:
rclpy's EventsExecutor, which the recorder needs to keep up, cannot pass the source timestamp. The bag is finished on SIGINT/SIGTERM and
when a lockstep run of ``duration_s`` has delivered its last step on every stepped topic.
"""
from __future__ import annotations

import importlib
import time
from dataclasses import dataclass
from typing import Any

from ..core.yaml_io import dump_yaml
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient

from ..bag.writer import DUPLICATES_KEY, MISSING_KEY, PARAMETERS_KEY, SCENARIO_KEY, BagWriter
from ..core.config import NODES, ConfigError
from ..host.outputs import OVERWRITE_HINT, OutputExistsError
from ..core.wiring import TWIN
from ..core.params import ParameterError, TimingParams, param
from ..interface.topics import CLOCK, CLOCK_TYPE, recorded_topics
from ..interface.wire import JointStateLayout
from . import qos
from .params import ParameterBinding
from .steps_seen import StepsSeen
from .runtime import EXIT_BAD_PARAMETER, EXIT_OK, NodeExit, Runtime, run, take_unread
from ..core.wiring import NAMESPACE
from .usage import start_line

# topic (relative to the namespace) -> (type name, carries a step stamp): from the wiring
TOPICS: dict[str, tuple[str, bool]] = recorded_topics()
PARAMETER_RETRY_S = 3.0   # a parameter request unanswered this long is sent again
GATE_TOPIC = 'joint_states'   # subscribed last: the plant starts once it has this subscriber
CLOCK_SOURCE_TOPICS = {t.name for t in TWIN.published_by(TWIN.clock_source)}   # realtime: the origin's own


@dataclass(frozen=True)
class RecorderParams:
    bag_dir: str = param('bags/run', '-', 'bag directory; the file is <bag_dir>/<name>_0.mcap', 'chosen')
    overwrite: bool = param(False, '-', 'replace an existing bag in bag_dir', 'chosen')
    parameter_nodes: str = param(','.join(NODES), '-', 'comma-separated twin nodes whose parameters go into the '
                                 'bag (lockstep: fetched before joint_states is subscribed)', 'chosen')
    complete_topics: str = param(','.join(t for t, (_, s) in TOPICS.items() if s), '-',
                                 'comma-separated stepped topics whose last step (lockstep, duration_s > 0) '
                                 'ends the recording; their publishers are awaited before joint_states', 'chosen')
    scenario: str = param('', '-', 'the scenario the run was started from, as YAML (name, description, ...): '
                          'kept in the bag as custom_data drill_twin.scenario', 'chosen')


def _stamp_ns(data: bytes) -> int:
    """Header stamp (JointState) or clock (Clock) in ns: both start with int32 sec, uint32 nanosec."""
    sec, nanosec = JointStateLayout.stamp(data)
    return sec * 1_000_000_000 + nanosec


class RecorderNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault('namespace', NAMESPACE)
        super().__init__('recorder', **kwargs)
        self.binding = ParameterBinding(self, [TimingParams, RecorderParams])
        recs = self.binding.load()
        self.timing: TimingParams = recs[TimingParams]
        self.params: RecorderParams = recs[RecorderParams]
        self.lockstep = self.timing.clock_mode == 'lockstep'
        self.channels: dict[str, int] = {}
        self.seen = StepsSeen(self.lockstep)   # per stepped topic: the steps received, copies not written
        self.clock_ns = 0
        self.subscribed: set[str] = set()
        self.parameters: dict[str, dict[str, Any]] = {}
        self._param_requests: dict[str, Any] = {}
        self.ns = self.get_namespace().rstrip('/')
        self._complete_on = [t.strip() for t in self.params.complete_topics.split(',') if t.strip()]
        unknown = [t for t in self._complete_on if t not in TOPICS or not TOPICS[t][1]]
        if unknown:
            raise ParameterError(f"complete_topics: {', '.join(unknown)} (expected stepped topics among "
                                 f"{', '.join(t for t, (_, s) in TOPICS.items() if s)})")
        self._stepped = [self.resolve_topic_name(rel) for rel in self._complete_on]
        self._parameter_nodes = [n.strip() for n in self.params.parameter_nodes.split(',') if n.strip()]
        self.snapshot_written = False
        self.takers: list[tuple[Any, type, Any]] = []   # (subscription, type, callback): see take_unread
        self.last_message = time.monotonic()
        self._param_clients: dict[str, Any] = {}
        self._param_sent: dict[str, float] = {}
        # last: every parameter is valid, so a refused recorder leaves no file behind
        self.writer = BagWriter(self.params.bag_dir, overwrite=self.params.overwrite)   # may raise BagExistsError
        for rel in TOPICS:
            if rel != GATE_TOPIC:
                self._subscribe(rel)
        self.started = time.monotonic()

    # --- subscriptions

    def _subscribe(self, rel: str) -> None:
        type_name, stepped = TOPICS[rel]
        pkg, kind, cls = type_name.split('/')
        msg_type = getattr(importlib.import_module(f'{pkg}.{kind}'), cls)
        topic = self.resolve_topic_name(rel)

        def on_message(data: bytes) -> None:
            # the EventsExecutor cannot pass message info (source timestamps): the receive time is read here
            self.last_message = time.monotonic()
            self.record(topic, type_name, stepped, data, time.time_ns())

        sub = self.create_subscription(msg_type, rel, on_message, qos.OBSERVER, raw=True)
        self.takers.append((sub, msg_type, on_message))
        self.subscribed.add(rel)

    def maybe_open_gate(self) -> None:
        """Subscribe to joint_states once the other stepped topics have publishers (their step 0 then
        reaches us from their transient-local history), or after startup_timeout_s."""
        if GATE_TOPIC in self.subscribed:
            return
        waiting = [rel for rel in self._complete_on if rel not in (GATE_TOPIC, CLOCK)
                   and self.count_publishers(self.resolve_topic_name(rel)) == 0]
        if self.lockstep:   # the plant holds step 0 for us: take the parameters of the run first
            waiting += [n for n in self._parameter_nodes if f'{self.ns}/{n}' not in self.parameters]
        if not waiting or time.monotonic() - self.started > self.timing.startup_timeout_s:
            if waiting:
                self.get_logger().warning(f"recording without waiting any longer for: {', '.join(waiting)}")
            self._subscribe(GATE_TOPIC)

    def record(self, topic: str, type_name: str, stepped: bool, data: bytes, received: int) -> None:
        channel = self.channels.get(topic)
        if channel is None:
            profiles = [qos.of(i.qos_profile).rosbag2() for i in self.get_publishers_info_by_topic(topic)] or \
                [qos.of(qos.OBSERVER).rosbag2()]
            channel = self.channels[topic] = self.writer.add_topic(topic, type_name, profiles)
        log_time = received
        if stepped:
            stamp = _stamp_ns(data)
            if self.expected(stamp):   # a step the twin publishes: counts toward completion
                if not self.seen.admit(topic, stamp // self.timing.period_ns, data):
                    return   # the very sample again (DDS delivered it twice): counted, not written
                if type_name == CLOCK_TYPE:
                    self.clock_ns = max(self.clock_ns, stamp)
                if self.lockstep:
                    log_time = stamp
            elif self.lockstep:   # recorded as received, at the newest valid time: a stamp never breaks the bag
                log_time = self.clock_ns
        elif self.lockstep:
            log_time = self.clock_ns
        self.writer.write(channel, bytes(data), log_time, received)

    def expected(self, stamp_ns: int) -> bool:
        """Is ``stamp_ns`` one of the run's step stamps (k * period exactly; lockstep 0 <= k <= N,
        realtime any step of the ROS-time grid)?"""
        period = self.timing.period_ns
        if stamp_ns < 0 or stamp_ns % period:
            return False
        return not self.lockstep or self.timing.duration_s <= 0 or stamp_ns // period <= self.timing.steps

    # --- completion and parameters

    def complete(self) -> bool:
        """Lockstep with a duration: every topic in complete_topics has delivered every step 0..N
        (a late subscriber's history may arrive after the newest samples, so the last step alone
        says nothing)."""
        if not self.lockstep or self.timing.duration_s <= 0:
            return False
        n = self.timing.steps + 1
        return all(len(self.seen.steps(t)) >= n for t in self._stepped)

    def request_parameters(self) -> None:
        """Ask each node for its parameters (one client per node; a request unanswered for
        PARAMETER_RETRY_S is sent again: a stopped or slow peer may have missed it)."""
        now = time.monotonic()
        for node in self._parameter_nodes:
            name = f'{self.ns}/{node}'
            if name in self.parameters:
                continue
            sent = self._param_sent.get(name)
            if name in self._param_requests and sent is not None and now - sent < PARAMETER_RETRY_S:
                continue
            client = self._param_clients.get(name) or self._param_clients.setdefault(
                name, AsyncParameterClient(self, name))
            if client.services_are_ready():
                self._param_requests[name] = (client, client.list_parameters([], 0), None)
                self._param_sent[name] = now

    def collect_parameters(self) -> None:
        for name, (client, listing, values) in list(self._param_requests.items()):
            if values is None and listing.done():
                names = sorted(listing.result().result.names)
                self._param_requests[name] = (client, listing, (names, client.get_parameters(names)))
            elif values is not None and values[1].done():
                names, future = values
                self.parameters[name] = {n: _value(v) for n, v in zip(names, future.result().values)}
                del self._param_requests[name]

    def snapshot(self) -> str:
        return dump_yaml({n: {'ros__parameters': p} for n, p in sorted(self.parameters.items())},
                              sort_keys=False)

    def write_snapshot_early(self) -> None:
        """Once every node's parameters are in: into the MCAP file now (a SIGKILL keeps them; repair
        restores them), and into metadata.yaml at close."""
        if not self.snapshot_written and all(f'{self.ns}/{n}' in self.parameters for n in self._parameter_nodes):
            self.writer.add_metadata(PARAMETERS_KEY, self.snapshot())
            self.snapshot_written = True

    def missing_steps(self) -> dict[str, int]:
        """Steps that a stepped topic of complete_topics never delivered, per topic (only those with
        any). Lockstep: of steps 0..N (N: the run's last step; without a duration, the topic's newest).
        Realtime (no clock): of the run's steps on the ROS-time grid, from the first joint_states sample
        (the plant's first step, the origin; a follower's first is origin + 1, and its initial output,
        published before it heard the plant, is not counted) to origin + N (without a duration, the
        topic's newest)."""
        out = {}
        origin = min(self.seen.steps(self.resolve_topic_name(GATE_TOPIC)), default=None)
        for rel, topic in zip(self._complete_on, self._stepped):
            seen = self.seen.steps(topic)
            if self.lockstep:
                last = self.timing.steps if self.timing.duration_s > 0 else max(seen, default=-1)
                out[topic] = last + 1 - len(seen)
            elif rel != CLOCK and origin is not None:
                first = origin + (0 if rel in CLOCK_SOURCE_TOPICS else 1)
                last = origin + self.timing.steps if self.timing.duration_s > 0 else max(seen, default=first - 1)
                out[topic] = last + 1 - first - sum(1 for k in seen if first <= k <= last)
        return {t: n for t, n in out.items() if n > 0}

    def close(self) -> None:
        missing = self.missing_steps()
        for topic, n in missing.items():   # never silently: a realtime subscriber more than its QoS depth
            self.get_logger().warning(      # (1 s) behind loses samples; a stopped lockstep run ends early
                f'{topic}: {n} of its steps are not in the bag ({MISSING_KEY} in metadata.yaml)')
        for topic, n in self.seen.duplicates.items():
            self.get_logger().warning(f'{topic}: {n} samples arrived twice; each is in the bag once ({DUPLICATES_KEY})')
        contents = self.writer.close({PARAMETERS_KEY: self.snapshot(), MISSING_KEY: dump_yaml(missing, sort_keys=True),
                                      DUPLICATES_KEY: dump_yaml(self.seen.duplicates, sort_keys=True),
                                      **({SCENARIO_KEY: self.params.scenario} if self.params.scenario else {})})
        self.get_logger().info(f'bag {self.params.bag_dir}: {sum(t.count for t in contents.topics)} messages '
                               f'on {len(contents.topics)} topics, parameters of {len(self.parameters)} nodes')


def _value(v: Any) -> Any:
    from rclpy.parameter import parameter_value_to_python
    value = parameter_value_to_python(v)
    return list(value) if isinstance(value, (tuple, list)) or hasattr(value, 'tolist') else value


def _record(rt: Runtime) -> int:
    try:
        node = rt.adopt(RecorderNode())
    except ConfigError as exc:   # the bag directory exists, or is not one drill_twin created
        text = str(exc).replace(f'with {OVERWRITE_HINT},', 'with -p overwrite:=true,') \
            if isinstance(exc, OutputExistsError) else str(exc)   # a node's parameter, not the CLI's option
        raise NodeExit(EXIT_BAD_PARAMETER, text) from None
    t = node.timing
    node.get_logger().info(start_line('recorder', ('recorder',), node.get_namespace(), t.clock_mode, t.rate_hz,
                                      t.duration_s, node.context.get_domain_id()) + f', bag {node.params.bag_dir}')
    try:
        last_poll = 0.0
        while not rt.stopped() and not node.complete():
            rt.spin(0.05)
            now = time.monotonic()
            if now - last_poll > 0.05:
                last_poll = now
                node.request_parameters()
                node.collect_parameters()
                node.write_snapshot_early()
                node.maybe_open_gate()
                if now - node.last_message > 0.2:   # nothing for a while: anything left unread?
                    take_unread(node.takers)
        take_unread(node.takers)   # stopped (realtime: after the nodes): what DDS delivered is recorded too
        end = time.monotonic() + 1.0   # parameters still on their way
        while node._param_requests and time.monotonic() < end and not rt.stopped():
            rt.spin(0.05)
            node.collect_parameters()
    finally:   # the bag is finished whatever went wrong
        node.close()
    return EXIT_OK


def main(args: list[str] | None = None) -> int:
    import sys

    from .runtime import unknown_arguments, wants_help
    argv = sys.argv if args is None else args
    if not wants_help(argv) and unknown_arguments(argv) is not None:   # starts nothing, creates no bag
        print(unknown_arguments(argv), file=sys.stderr)
        return EXIT_BAD_PARAMETER
    if wants_help(argv):   # starts nothing, creates no bag
        from .usage import recorder_help
        print(recorder_help((RecorderParams, TimingParams)))
        return EXIT_OK
    return run(_record, args)


if __name__ == '__main__':
    raise SystemExit(main())
