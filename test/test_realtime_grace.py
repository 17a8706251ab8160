"""A realtime tick on time whose input is late waits for it up to the grace (from the wiring), then holds
it; a dead input or a tick already late does not wait. The clock and the inputs are the node's own
bookkeeping, driven here without DDS, on a clock that stands still (so a busy machine cannot move it)."""
from __future__ import annotations

import time

import pytest

from drill_twin.core.wiring import TWIN
from drill_twin.nodes.realtime import RealtimeStepping
from drill_twin.nodes.stepping import Input

PERIOD_NS = 10_000_000
NOW = 1000.0   # [s] the monotonic clock while a test runs


@pytest.fixture(autouse=True)
def still_clock(monkeypatch):
    monkeypatch.setattr(time, 'monotonic', lambda: NOW)


class Follower(RealtimeStepping):
    """The state a follower's realtime stepping reads, and a record of its ticks."""

    is_clock_source = False
    clock_input = None
    period_ns = PERIOD_NS
    grace = TWIN.realtime_grace
    lag_s = 0.0

    def __init__(self, late_by_s: float) -> None:
        self.inputs = [Input('/drill/joint_states', ('omega1',), {}, newest=(1.0,), newest_step=7, used_step=7)]
        self._grid_step, self._ticks, self.step = 0, 0, 8
        self._t0 = NOW - PERIOD_NS * 1e-9 - late_by_s   # tick 1 was due late_by_s ago
        self.ticked: list[int] = []

    def _realtime_tick(self, catching_up: bool = False) -> None:
        self.ticked.append(self._ticks)
        for p in self.inputs:
            p.misses += p.newest_step <= p.used_step
            p.used_step = p.newest_step


def test_a_late_input_is_waited_for_up_to_the_grace():
    node = Follower(late_by_s=0.0001)
    wait = node.seconds_to_next_tick()
    assert node.ticked == [] and abs(wait - (TWIN.realtime_grace * PERIOD_NS * 1e-9 - 0.0001)) < 1e-9
    node.inputs[0].newest_step = 8              # the sample comes within the grace: the tick runs on it
    node.seconds_to_next_tick()
    assert node.ticked == [1] and node.inputs[0].misses == 0


def test_past_the_grace_the_input_is_held():
    node = Follower(late_by_s=TWIN.realtime_grace * PERIOD_NS * 1e-9 + 0.0002)
    node.seconds_to_next_tick()
    assert node.ticked == [1] and node.inputs[0].misses == 1


def test_a_dead_input_is_not_waited_for():
    node = Follower(late_by_s=0.0001)
    node.inputs[0].dead = True
    node.seconds_to_next_tick()
    assert node.ticked == [1]
