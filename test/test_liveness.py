"""Liveness with hysteresis, on a realtime node's own bookkeeping (no DDS): an input is dead after
dead_after_steps ticks without a fresh sample and alive again only after alive_after_steps ticks in
a row with one, so samples that come and go (a flood, a stalling peer) cannot make it flap."""
from __future__ import annotations

from types import SimpleNamespace

from drill_twin.core.params import TimingParams
from drill_twin.nodes.realtime import RealtimeStepping
from drill_twin.nodes.stepping import Input


class Log:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def error(self, text: str, **_kw) -> None:
        self.lines.append(text)

    info = warning = error


class Node(RealtimeStepping):
    """A follower with one input, ticked by hand."""

    clock_input = None
    finished = False
    error = None

    def __init__(self, timing: TimingParams) -> None:
        self.timing = timing
        self.inputs = [Input('/drill/torque_command', ('t2_command',), {}, newest=(1.0,), newest_step=0, used_step=0)]
        self._started = -1e9   # long past start-up
        self.step = 1
        self.log = Log()
        self.diagnostics = SimpleNamespace(publish=lambda: None)
        self.used: list[bool] = []   # per tick: was the input dead

    def get_logger(self) -> Log:
        return self.log

    def _run_step(self, values) -> None:
        self.used.append(self.inputs[0].dead)

    def tick(self, fresh: bool) -> bool:
        if fresh:
            self.inputs[0].newest_step += 1
        self._realtime_tick()
        return self.inputs[0].dead


def pattern(node: Node, fresh: str) -> str:
    """Dead (D) or alive (a) after each tick, for a string of fresh (1) and missing (0) samples."""
    return ''.join('D' if node.tick(c == '1') else 'a' for c in fresh)


def test_dead_after_five_misses_alive_after_three_fresh_samples_in_a_row():
    node = Node(TimingParams(clock_mode='realtime'))
    assert pattern(node, '0000' '0' '11' '0' '111' '1') == 'aaaa' 'D' 'DD' 'D' 'DDa' 'a'
    assert sum('is dead' in ln for ln in node.log.lines) == 1
    assert sum('is alive again' in ln for ln in node.log.lines) == 1


def test_samples_that_come_and_go_do_not_flap():
    node = Node(TimingParams(clock_mode='realtime', dead_after_steps=2, alive_after_steps=3))
    got = pattern(node, '00' + '110' * 10)
    assert got == 'aD' + 'DDD' * 10   # dead once, never alive again while one sample in three is missing
    assert len(node.log.lines) == 1


def test_one_fresh_sample_revives_with_alive_after_steps_1():
    node = Node(TimingParams(clock_mode='realtime', dead_after_steps=2, alive_after_steps=1))
    assert pattern(node, '00' '1' '00' '1') == 'aD' 'a' 'aD' 'a'
