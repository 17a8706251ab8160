"""What a refused or dropped message costs a node's Python: the input door on each kind of garbage,
and the realtime flood guard past its count, timed on the door alone (its callback adds the
executor's own cost per message, measured in the DDS floor's CPU a message)."""
from __future__ import annotations

import time
from collections import Counter
from typing import Any

from ..core.wiring import FIELDS, TWIN
from ..interface.door import Door
from ..interface.wire import encode_joint_state

PERIOD_NS = 10_000_000   # 100 Hz


def garbage(topic: Any, k: int, now_ns: int | None = None) -> list[tuple[str, bytes]]:
    """(kind, message) that every door must refuse: NaN and infinities at a step's stamp, a layout that
    does not match its joints, far-future and negative stamps (with values far out of bounds). The
    step's stamp is step ``k``'s (lockstep), or with ``now_ns`` (realtime) the grid step at that ROS
    time or one or two after it, which a realtime door admits by its stamp."""
    stamp_ns = k * PERIOD_NS if now_ns is None else (now_ns // PERIOD_NS + k % 3) * PERIOD_NS
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    n, joints = len(topic.joints), list(topic.joints)

    def fields(v: float) -> list[list[float]]:
        return [[v] * n if getattr(topic, f) else [] for f in FIELDS]
    return [('NaN', encode_joint_state(sec, nsec, '', joints, *fields(float('nan')))),
            ('-inf', encode_joint_state(sec, nsec, '', joints, *fields(float('-inf')))),
            ('mis-sized', encode_joint_state(sec, nsec, '', [*joints, 'extra'], [1.0], [2.0], [3.0])),
            ('future stamp', encode_joint_state(sec + 10_000, nsec, '', joints, *fields(1e308))),
            ('negative stamp', encode_joint_state(-100, 0, '', joints, *fields(1e308)))]


def door_costs(repeats: int = 20000) -> dict[str, float]:
    """Seconds a message for each kind of garbage at the controller's door on joint_states (a
    realtime door near ROS time now), and for a message dropped past the flood guard."""
    node = 'controller'
    topic = TWIN.carrier(TWIN.sources(node)[0])
    signals = tuple(s for s in TWIN.sources(node) if s in topic.signals)
    bounds = tuple(TWIN.signal(s).bound for s in signals)
    now_step = time.time_ns() // PERIOD_NS

    def near_now(k: int) -> bool:
        return abs(k - now_step) <= 100

    out = {}
    for kind, data in garbage(topic, 0, time.time_ns()):
        door = Door(topic, signals, bounds, PERIOD_NS, Counter())
        start = time.perf_counter()
        for _ in range(repeats):
            door.admit(data, near_now)
        out[kind] = (time.perf_counter() - start) / repeats
        assert sum(door.counts.values()) == repeats and (door.name, 'clamped') not in door.counts, (kind, door.counts)
    door = Door(topic, signals, bounds, PERIOD_NS, Counter(), guard=0)
    data = garbage(topic, 0, time.time_ns())[0][1]
    start = time.perf_counter()
    for _ in range(repeats):
        door.admit(data, near_now)
    out['past the flood guard'] = (time.perf_counter() - start) / repeats
    return out


def main() -> int:
    costs = door_costs()
    print('input door, a refused message (the controller on joint_states): '
          + '; '.join(f'{kind} {s * 1e6:.1f} us' for kind, s in costs.items()))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
