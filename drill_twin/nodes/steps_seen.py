"""The recorder's account of a stepped topic's samples: which steps arrived, and copies of a sample
already recorded (DDS once delivered torque_command's step 0 a second time, 9.6 s late, to a recorder
resumed after a 3 s SIGSTOP).

In lockstep every node publishes each step once, so a second sample of a step that is byte for byte one
already recorded is no new sample: it is counted, not written again. A different sample with the same
stamp is new and recorded. In realtime a node may publish a step's stamp again (its clock input held)
with the same values: every sample is recorded there."""
from __future__ import annotations

from zlib import crc32


class StepsSeen:
    def __init__(self, lockstep: bool) -> None:
        self.lockstep = lockstep
        self.by_topic: dict[str, dict[int, int]] = {}   # topic -> step -> crc32 of its first sample
        self._more: dict[tuple[str, int], set[int]] = {}   # (topic, step) -> crc32 of its other samples
        self.duplicates: dict[str, int] = {}   # topic -> copies not written

    def admit(self, topic: str, step: int, data: bytes) -> bool:
        """Take a sample of ``step`` on ``topic``; False for a copy of one already recorded (lockstep)."""
        seen = self.by_topic.setdefault(topic, {})
        if step not in seen:
            seen[step] = crc32(data) if self.lockstep else 0
            return True
        if not self.lockstep:
            return True
        digest = crc32(data)
        if digest != seen[step] and self._new(topic, step, digest):
            return True
        self.duplicates[topic] = self.duplicates.get(topic, 0) + 1
        return False

    def _new(self, topic: str, step: int, digest: int) -> bool:
        more = self._more.setdefault((topic, step), set())
        if digest in more:
            return False
        more.add(digest)
        return True

    def steps(self, topic: str) -> dict[int, int]:
        """The steps ``topic`` delivered (as keys)."""
        return self.by_topic.get(topic, {})
