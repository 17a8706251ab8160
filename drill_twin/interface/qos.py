"""QoS profiles of the twin's topics, and their rosbag2 form (offered_qos_profiles), defined once.

Twin topics are reliable and volatile, so a late subscriber (``ros2 topic echo``) sees the present,
not a replayed history. Lockstep keeps every sample until each subscriber has it (keep-all; with
drill_twin's Fast DDS profile the history has no size limit), so a slow or stopped observer delays
nothing and loses nothing; the start gate holds step 0 until every subscriber has matched.
Realtime keeps the newest REALTIME_DEPTH samples (1 s at 100 Hz) for a subscriber that lags.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

INFINITE = {'sec': 9223372036, 'nsec': 854775807}   # rosbag2's "infinite" duration
REALTIME_DEPTH = 100


@dataclass(frozen=True)
class Qos:
    history: str        # 'keep_last' | 'keep_all'
    depth: int
    reliability: str    # 'reliable' | 'best_effort'
    durability: str     # 'volatile' | 'transient_local'

    def rosbag2(self) -> dict[str, Any]:
        """One entry of offered_qos_profiles as rosbag2 writes it (string enums, infinite durations)."""
        return {'history': self.history, 'depth': int(self.depth), 'reliability': self.reliability,
                'durability': self.durability, 'deadline': dict(INFINITE), 'lifespan': dict(INFINITE),
                'liveliness': 'automatic', 'liveliness_lease_duration': dict(INFINITE),
                'avoid_ros_namespace_conventions': False}

    @classmethod
    def from_rosbag2(cls, entry: Mapping[str, Any] | None) -> 'Qos':
        """The profile of an offered_qos_profiles entry (a missing or odd one reads as reliable, volatile)."""
        e = entry if isinstance(entry, Mapping) else {}
        try:
            depth = max(0, int(e.get('depth') or 0))
        except (TypeError, ValueError):
            depth = 0
        return cls('keep_all' if e.get('history') == 'keep_all' else 'keep_last', depth,
                   'best_effort' if e.get('reliability') == 'best_effort' else 'reliable',
                   'transient_local' if e.get('durability') == 'transient_local' else 'volatile')


LOCKSTEP = Qos('keep_all', 0, 'reliable', 'volatile')
REALTIME = Qos('keep_last', REALTIME_DEPTH, 'reliable', 'volatile')
OBSERVER = LOCKSTEP          # recorder, monitor: lose nothing while lagging
ROS_CLOCK = Qos('keep_last', 1, 'reliable', 'volatile')   # /clock for use_sim_time nodes (best effort ones too)
COMMAND = Qos('keep_last', 10, 'reliable', 'volatile')   # operator input: what `ros2 topic pub` offers
LATCHED = Qos('keep_last', 1, 'reliable', 'transient_local')   # one fact, also for who subscribes late


def twin(lockstep: bool) -> Qos:
    """QoS of the twin's stepped topics (publishers and subscribers alike)."""
    return LOCKSTEP if lockstep else REALTIME


def qos_profile(history: str, depth: int, reliability: str, durability: str) -> dict[str, Any]:
    """An offered_qos_profiles entry from its four policies."""
    return Qos(history, depth, reliability, durability).rosbag2()
