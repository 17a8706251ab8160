"""The one process supervisor of the launcher: start processes with their logs, watch them, stop
them, and say in one line each what went wrong.

Processes are *main* (the twin's nodes: when one fails, the others get ``peer_grace_s`` to notice
and time out on their own) or *observers* (recorder, replay: once every main process is done they
get ``observer_grace_s`` to finish, and in realtime are told to with SIGINT). Every child gets its own
process group and dies with the launcher (PR_SET_PDEATHSIG).
"""
from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Callable, Mapping, Sequence

from ..host import teardown

STOP_GRACE_S = 1.2   # SIGINT, then SIGKILL after this


def _die_with_parent() -> None:
    try:
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(1, signal.SIGTERM)   # PR_SET_PDEATHSIG: stop cleanly
    except OSError:
        pass


def describe(rc: int) -> str:
    if rc < 0:
        try:
            return f'signal {signal.Signals(-rc).name}'
        except ValueError:
            return f'signal {-rc}'
    return f'exit code {rc}'


def last_error(log: Path, levels: tuple[str, ...] = ('ERROR',)) -> str:
    """What ended the process whose log is ``log``: the last line at one of ``levels`` (else its last
    line), and whether its tear-down watchdog (drill_twin.nodes.runtime) ended it after that."""
    lines = _lines(log)
    if lines is None:
        return '(no log)'
    hang = teardown.hung(lines)
    if hang is not None:
        lines = lines[:hang.at_line]
    errors = [ln for ln in lines if any(level in ln for level in levels) or ln.startswith('error')]
    said = (errors or [ln for ln in lines if not teardown.is_ended_line(ln)] or ['(no output)'])[-1]
    if hang is None:
        return said
    tear_down = f'its tear-down hung for {hang.duration}' + (f' in {hang.where}' if hang.where else '') + \
        " (every thread's stack is in its log)"
    return tear_down if hang.body_code in (None, 0) or not errors else f'{said}; then {tear_down}'


def _lines(log: Path) -> list[str] | None:
    try:
        return [ln.strip() for ln in log.read_text(errors='replace').splitlines() if ln.strip()]
    except OSError:
        return None


def body_code(log: Path, rc: int) -> int:
    """A process's exit code as its body meant it: ``rc``, unless the tear-down watchdog ended it (exit
    code 1) after the body had said its own (host/teardown.py)."""
    hang = teardown.hung(_lines(log) or []) if rc == 1 else None
    return rc if hang is None or hang.body_code is None else hang.body_code


def hung_after_clean_end(log: Path, rc: int) -> str | None:
    """For a process whose body ended with exit code 0 and whose tear-down then hung (as Fast DDS's
    participant destruction can, host/teardown.py), what to say of it; else None."""
    if body_code(log, rc) != 0 or rc == 0:
        return None
    hang = teardown.hung(_lines(log) or [])
    return (f'its run ended cleanly (exit code 0), then its tear-down hung for {hang.duration}'
            + (f' in {hang.where}' if hang.where else '') + " and its watchdog ended it (every thread's stack is "
            'in its log)')


class Supervisor:
    def __init__(self, run_dir: Path, commands: Sequence[tuple[str, list[str]]], observers: Sequence[str] = (),
                 *, peer_grace_s: float = 0.0, observer_grace_s: float = 10.0, interrupt_observers: bool = False,
                 timeout_s: float | None = None, stop_requested: Callable[[], bool] | None = None,
                 wait: Callable[[float], None] = time.sleep, env: Mapping[str, str] | None = None) -> None:
        self.run_dir, self.commands, self.observers = run_dir, list(commands), set(observers)
        self.env = env   # the processes' environment (None: this process's)
        self.peer_grace_s, self.observer_grace_s = peer_grace_s, observer_grace_s
        self.interrupt_observers, self.timeout_s = interrupt_observers, timeout_s
        self.stop_requested, self.wait = stop_requested, wait
        self.procs: dict[str, subprocess.Popen] = {}
        self.logs = {name: run_dir / f'{name}.log' for name, _ in self.commands}
        self.messages: list[str] = []
        self.code = 0
        self.signal: int | None = None
        self.refusal: tuple[str, int] | None = None   # abort(): the run must end now, with this
        self.late: list[str] = []   # observers still running observer_grace_s after the others
        self.hung: set[str] = set()   # processes whose tear-down hung after clean work (not failures)

    def _spawn(self, name: str, cmd: list[str]) -> None:
        with open(self.logs[name], 'wb') as out:
            self.procs[name] = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                                start_new_session=True, preexec_fn=_die_with_parent, env=self.env)

    def _fail(self, message: str, code: int = 1) -> None:
        self.messages.append(message)
        self.code = self.code or code

    def abort(self, message: str, code: int) -> None:
        """End the run at the next look (from ``wait``): every process stopped, ``message`` reported."""
        self.refusal = self.refusal or (message, code)

    def run(self) -> int:
        """Run until every process exited or the run must end; returns the exit code (0 done, 1 a
        process failed, 130 stopped by a signal)."""
        previous = {s: signal.signal(s, lambda signum, _f: setattr(self, 'signal', signum))
                    for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            for name, cmd in self.commands:
                self._spawn(name, cmd)
            self._watch()
        finally:
            self.stop_all()
            for s, handler in previous.items():
                signal.signal(s, handler)
        for name in self.late:   # stopped now: what it said it lacked
            self.messages.append(f"{name}: {last_error(self.logs[name], ('ERROR', 'WARN'))}")
        for name, p in self.procs.items():
            if p.returncode not in (0, None) and name not in self.hung \
                    and not any(m.startswith(name + ' ') for m in self.messages) \
                    and not self._done_but_hung(name, p.returncode):
                self._fail(f'{name} exited with {describe(p.returncode)}: {last_error(self.logs[name])}')
        return self.code

    def _done_but_hung(self, name: str, rc: int) -> bool:
        """A tear-down that hung after a clean end is no failure: said once, as a note."""
        note = hung_after_clean_end(self.logs[name], rc)
        if note is not None and name not in self.hung:
            self.hung.add(name)
            self.messages.append(f'{name}: {note}')
        return note is not None

    def _watch(self) -> None:
        end = None if self.timeout_s is None else time.monotonic() + self.timeout_s
        dead: set[str] = set()
        main_done_at = peers_deadline = None
        while True:
            self.wait(0.05)
            now = time.monotonic()
            if self.refusal is not None:
                self._fail(*self.refusal)
                return
            if self.signal is not None or (self.stop_requested and self.stop_requested()):
                self._fail(f'stopped by signal {self.signal}' if self.signal else 'stopped', 130)
                return
            for name, p in self.procs.items():
                rc = p.poll()
                if rc not in (None, 0) and name not in dead:
                    dead.add(name)
                    if self._done_but_hung(name, rc):
                        continue
                    code = body_code(self.logs[name], rc)
                    self._fail(f'{name} exited with {describe(code)}: {last_error(self.logs[name])}',
                               code if code > 0 else 1)
                    peers_deadline = now + self.peer_grace_s
            if all(p.poll() is not None for p in self.procs.values()):
                return
            if all(p.poll() is not None for n, p in self.procs.items() if n not in self.observers):
                if main_done_at is None:
                    main_done_at = now
                    if self.interrupt_observers:
                        self.signal_all(signal.SIGINT, self.observers)
                elif now - main_done_at > self.observer_grace_s:
                    late = sorted(n for n in self.observers if self.procs[n].poll() is None)
                    for n in [n for n in late if teardown.ended_cleanly(_lines(self.logs[n]) or [])]:
                        late.remove(n)   # its run ended cleanly: only its tear-down is still running
                        self.hung.add(n)
                        self.messages.append(f'{n}: its run ended cleanly (exit code 0), but its tear-down was '
                                             f'still running {self.observer_grace_s:g} s after the others (stopped)')
                    self.late = late
                    if not late:
                        return
                    self._fail(f"{', '.join(late)} did not finish within {self.observer_grace_s:g} s of the "
                               'others (the recording is incomplete)')
                    return
            if peers_deadline is not None and now > peers_deadline:
                self.messages.append('stopping the processes still running after one failed')
                return
            if end is not None and now > end:
                self._fail(f'not finished after {self.timeout_s:g} s')
                return

    def signal_all(self, sig: int, names: set[str] | None = None) -> None:
        for name, p in self.procs.items():
            if (names is None or name in names) and p.poll() is None:
                try:
                    os.killpg(p.pid, sig)
                except ProcessLookupError:
                    pass

    def stop_all(self) -> None:
        self.signal_all(signal.SIGINT)
        end = time.monotonic() + STOP_GRACE_S
        for p in self.procs.values():
            try:
                p.wait(timeout=max(0.0, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
