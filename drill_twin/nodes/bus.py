"""In-process delivery for nodes composed in one process, and when they still write to DDS."""
from __future__ import annotations

from collections import deque
from typing import Any, Callable


class IntraProcessBus:
    """Delivery between nodes composed in one process (rclpy has no intra-process transport).

    A composed node's publisher still publishes on DDS for everyone outside, and also posts the
    same bytes here; composed subscribers take them from here instead of from DDS. Posting only
    queues: the container drains the queue between executor spins, so no callback runs inside
    another.
    """

    def __init__(self) -> None:
        self.subscribers: dict[str, list[Callable[[tuple], None]]] = {}
        self.queue: deque[tuple[str, tuple]] = deque()

    def subscribe(self, topic: str, callback: Callable[[tuple], None]) -> None:
        """``callback`` gets the message's (sec, nanosec, *values) as its publisher encoded them."""
        self.subscribers.setdefault(topic, []).append(callback)

    def count(self, topic: str) -> int:
        return len(self.subscribers.get(topic, ()))

    def post(self, topic: str, fields: tuple) -> None:
        if topic in self.subscribers:
            self.queue.append((topic, fields))

    def drain(self, limit: int) -> int:
        """Deliver up to ``limit`` queued messages; returns how many."""
        n = 0
        queue, subscribers = self.queue, self.subscribers
        while queue and n < limit:
            topic, fields = queue.popleft()
            for callback in subscribers[topic]:
                callback(fields)
            n += 1
        return n


class OutsideListeners:
    """Composed nodes publish on DDS only while someone outside the process listens (as rclcpp's
    intra-process comms do). The subscriber count is asked again every ``EVERY`` messages and at
    step 0, after the start gate, when a run's observers have matched."""

    EVERY = 64
    FIRST = 64   # the first messages always go to DDS: transient-local history then covers an observer
                 # that matches a moment after step 0

    def __init__(self, pub: Any) -> None:
        self.pub = pub
        self.n = 0
        self.sent = 0
        self.count = pub.get_subscription_count()

    def refresh(self) -> None:
        self.n, self.count = 0, self.pub.get_subscription_count()

    def __call__(self) -> bool:
        self.n += 1
        if self.n >= self.EVERY:
            self.refresh()
        if self.sent < self.FIRST:
            self.sent += 1
            return True
        return self.count > 0
