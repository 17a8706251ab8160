"""/diagnostics (diagnostic_msgs/DiagnosticArray, as rqt_robot_monitor and the aggregator expect): each
twin node's input health once a second: samples the input door refused or clamped (per topic and
reason, a realtime flood past the guard as ``flood``), inputs held for lack of a fresh sample, dead
inputs, for a topic with new refusals the nodes that publish on it, and (realtime) the worst lateness
of a tick since the last report."""
from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from . import qos

TOPIC = '/diagnostics'


class InputDiagnostics:
    def __init__(self, node: Any) -> None:
        self.node = node
        self.pub = node.create_publisher(DiagnosticArray, TOPIC, qos.COMMAND)
        self.last_refused = 0
        self.bad_by_topic: dict[str, int] = {}
        self.publish()   # the first publication loads what it needs now, before a realtime clock starts

    def status(self) -> DiagnosticStatus:
        node = self.node
        counts = node.door_counts
        refused = sum(n for (_, reason), n in counts.items() if reason != 'clamped')
        dead = [p.topic for p in node.inputs if p.dead]
        values = [KeyValue(key=f'{topic} {reason}', value=str(n)) for (topic, reason), n in sorted(counts.items())]
        values += [KeyValue(key=f'{p.topic} held', value=str(p.misses)) for p in node.inputs]
        values += [KeyValue(key=f'{p.topic} dead', value='true' if p.dead else 'false') for p in node.inputs]
        values += [KeyValue(key=f'{topic} publishers', value=names) for topic, names in self.publishers(counts)]
        if not node.lockstep:   # the worst lateness of a tick since the last report [ms]
            values.append(KeyValue(key='tick lag ms', value=f'{1e3 * node.lag_s:.3f}'))
            node.lag_s = 0.0
        if dead:
            level, message = DiagnosticStatus.ERROR, f"dead input: {', '.join(dead)}"
        elif refused > self.last_refused:
            level, message = DiagnosticStatus.WARN, f'{refused - self.last_refused} input samples refused'
        else:
            level, message = DiagnosticStatus.OK, 'inputs ok'
        self.last_refused = refused
        return DiagnosticStatus(level=level, name=f'drill_twin: {node.get_fully_qualified_name()} inputs',
                                message=message, hardware_id=node.get_fully_qualified_name(), values=values)

    def publishers(self, counts: Any) -> list[tuple[str, str]]:
        """For each input topic with refusals since the last report: the nodes that publish on it (as
        DDS tells), so that the source of garbage or a flood can be named."""
        out = []
        for p in self.node.inputs:
            bad = sum(n for (topic, reason), n in counts.items() if topic == p.topic and reason != 'clamped')
            if bad > self.bad_by_topic.get(p.topic, 0):
                infos = self.node.get_publishers_info_by_topic(p.topic)
                out.append((p.topic, ', '.join(sorted(f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                                                      for i in infos))))
            self.bad_by_topic[p.topic] = bad
        return out

    def publish(self) -> None:
        msg = DiagnosticArray(status=[self.status()])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.pub.publish(msg)
