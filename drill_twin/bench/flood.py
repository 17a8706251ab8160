"""A realtime run under a flood of garbage, measured: a hostile node in this process publishes
garbage (drill_twin.bench.door) on every twin topic at a set rate a topic, from a set run time on, for
a set time. Measured: the rate reached, each node's worst tick lag while the flood lasted (from its
/diagnostics, ``tick lag ms``), and how far the bit speed is from the undisturbed run's (the compiled
monolithic loop on the same parameters) 10 s after the flood ended, beside the same measure before it."""
from __future__ import annotations

import math
import tempfile
import threading
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from .door import PERIOD_NS, garbage
from ..core.wiring import TWIN
from ..core.wiring import NAMESPACE

Diagnostics = dict[str, dict[str, str]]   # hardware id -> key -> value, the newest report of each node


class Flooder(threading.Thread):
    """A hostile rclpy node in this process: garbage on every twin topic at ``rate_per_topic`` messages
    a second each (five kinds in turn), /diagnostics collected. Realtime: with ``flood_from_s`` it
    floods for ``flood_for_s`` of wall time once joint_states' stamps are that far past the first one
    it saw (the run's own time, however late it starts); else from the start. Its garbage is stamped
    near ROS time now (realtime: with ``flood_from_s``, or ``stamped_now``), else at step k.
    With ``gate`` it also subscribes to every twin topic (so, as the run's observer, lets a lockstep
    run start) once ``gate(diagnostics)`` holds."""

    def __init__(self, rate_per_topic: float = 1250.0, gate: Callable[[Diagnostics], bool] | None = None,
                 flood_from_s: float | None = None, flood_for_s: float = 0.0, namespace: str = NAMESPACE,
                 stamped_now: bool | None = None) -> None:
        super().__init__(daemon=True)
        self.round_s = 5.0 / rate_per_topic   # one message of each kind on every topic a round
        self.gate, self.namespace = gate, namespace
        self.stamped_now = flood_from_s is not None if stamped_now is None else stamped_now   # realtime stamps
        self.flood_from_s, self.flood_for_s = flood_from_s, flood_for_s
        self.flood_began_at_step: int | None = None
        self.flood_window: tuple[float, float] | None = None   # monotonic start and end of the flood
        self.flooding = threading.Event()
        if flood_from_s is None:
            self.flooding.set()
        self.stop = threading.Event()
        self.ready = threading.Event()
        self.sent = 0
        self.observing_at = -1   # messages sent when the gate opened
        self.diagnostics: Diagnostics = {}
        self.sources: dict[str, set[str]] = {}   # hardware id -> every publisher named on a refused input
        self.lags: list[tuple[float, str, float]] = []   # (monotonic time, node, tick lag [ms]) as reported

    def run(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        from ..interface.qos import OBSERVER
        from ..nodes import qos
        context = rclpy.Context()
        rclpy.init(context=context)
        node = rclpy.create_node('flooder', namespace=self.namespace, context=context)
        pubs = [(t, node.create_publisher(JointState, t.name, qos.COMMAND)) for t in TWIN.topics]
        keep_last = qos.profile(replace(OBSERVER, history='keep_last', depth=1))

        def on_diag(msg) -> None:
            for s in msg.status:
                values = {kv.key: kv.value for kv in s.values}
                self.diagnostics[s.hardware_id] = values
                named = self.sources.setdefault(s.hardware_id, set())
                named.update(n for k, v in values.items() if k.endswith(' publishers') for n in v.split(', '))
                if 'tick lag ms' in values:
                    self.lags.append((time.monotonic(), s.hardware_id, float(values['tick lag ms'])))

        node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, qos.COMMAND)
        first_stamp: list[float] = []

        def on_joint_states(msg) -> None:
            stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            first_stamp[:] = first_stamp or [stamp]
            run_s = stamp - first_stamp[0]
            if self.flood_began_at_step is None and run_s >= self.flood_from_s:
                self.flood_began_at_step = round(run_s * 1e9 / PERIOD_NS)
                now = time.monotonic()
                self.flood_window = (now, now + self.flood_for_s)
                self.flooding.set()

        if self.flood_from_s is not None:
            node.create_subscription(JointState, 'joint_states', on_joint_states, keep_last)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        self.ready.set()
        k, observing, due = 0, [], time.monotonic()
        realtime = self.stamped_now
        while not self.stop.is_set():
            if self.gate is not None and not observing and self.gate(self.diagnostics):
                self.observing_at = self.sent
                observing = [node.create_subscription(JointState, t.name, lambda m: None, keep_last)
                             for t in TWIN.topics]
                observing.append(node.create_subscription(Clock, 'clock', lambda m: None, keep_last))
            if self.flooding.is_set():
                for topic, pub in pubs:
                    for _kind, data in garbage(topic, k, time.time_ns() if realtime else None):
                        pub.publish(data)
                        self.sent += 1
            k += 7
            executor.spin_once(timeout_sec=0.0)
            if self.flood_window is not None and time.monotonic() > self.flood_window[1]:
                self.flooding.clear()
            due += self.round_s
            time.sleep(max(0.0, due - time.monotonic()))
            due = max(due, time.monotonic() - 0.1)   # behind: no burst to catch up more than 0.1 s
        end = time.monotonic() + 1.5   # the last diagnostics
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        node.destroy_node()
        rclpy.try_shutdown(context=context)


@dataclass(frozen=True)
class FloodResult:
    rate_per_topic: float                  # garbage messages a second on each topic while flooding
    worst_lag_ms: dict[str, float]         # node -> worst tick lag reported during the flood (+1.5 s)
    before_rad_s: float                    # max |Omega1 - undisturbed| from 5 s to the flood
    after_rad_s: float                     # max |Omega1 - undisturbed| from 10 s after the flood to the end
    held: int                              # samples the monitor missed


def measure(scenario_name: str = 'surface_lqr_realtime', duration_s: float = 40.0, flood_at_s: float = 15.0,
            flood_for_s: float = 3.0, rate_per_topic: float = 1250.0) -> FloodResult:
    from ..core.config import load_scenario, resolve, twin_config, with_timing
    from ..core.twin import run_monolithic
    from ..processes.launcher import run_scenario
    from ..core.paths import default_params_file, scenario_path
    scenario = replace(load_scenario(scenario_path(scenario_name)), duration_s=duration_s)
    records = with_timing(resolve(default_params_file(), scenario), clock_mode='realtime', duration_s=duration_s)
    flood = Flooder(rate_per_topic, flood_from_s=flood_at_s, flood_for_s=flood_for_s)
    flood.start()
    flood.ready.wait(30)
    try:
        with tempfile.TemporaryDirectory() as d:
            result = run_scenario(scenario, records, Path(d) / 'run')
    finally:
        flood.stop.set()
        flood.join(30)
    if result.exit_code != 0 or flood.flood_window is None:
        raise RuntimeError(f'the flooded run failed: {result.messages}')
    ref = run_monolithic(twin_config(with_timing(records, clock_mode='lockstep')))
    steps = result.column('step').astype(int)
    got = result.column('omega1')
    dev = np.abs(got - ref.omega1[steps])
    begin = flood.flood_began_at_step
    end = begin + round(flood_for_s * 1e9 / PERIOD_NS)
    before = dev[(steps >= 500) & (steps < begin)]
    after = dev[steps >= end + round(10.0 * 1e9 / PERIOD_NS)]
    start, stop = flood.flood_window
    worst: dict[str, float] = {}
    for t, node, lag in flood.lags:
        if start <= t <= stop + 1.5:
            worst[node] = max(worst.get(node, 0.0), lag)
    return FloodResult(flood.sent / max(flood_for_s, 1e-9) / len(TWIN.topics), worst,
                       float(before.max()) if len(before) else math.nan,
                       float(after.max()) if len(after) else math.nan, int(steps[-1] + 1 - len(steps)))


def main() -> int:
    r = measure()
    print(f'realtime flood, {r.rate_per_topic:.0f} garbage messages a second on each of {len(TWIN.topics)} topics '
          'for 3 s (surface_lqr_realtime): worst tick lag ' +
          ', '.join(f"{n.rsplit('/', 1)[-1]} {v:.1f} ms" for n, v in sorted(r.worst_lag_ms.items())))
    print(f'  bit speed against the undisturbed run: at most {r.before_rad_s:.3f} rad/s off before the flood, '
          f'{r.after_rad_s:.3f} rad/s from 10 s after it; {r.held} samples unseen by the monitor')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
