"""The one node runtime: DDS environment, rclpy start and shutdown, SIGINT/SIGTERM, the executor,
and how failures become exit codes. Every executable (device nodes, the composed twin, recorder,
replay) runs its work as ``run(body, args)``.

Exit codes: 0 done; 1 failed (a node failed, a sample was lost, a non-finite state); 2 bad input
(parameter, file); 3 a lockstep time-out. A stop by SIGINT/SIGTERM ends the body's loop (it polls
``stopped()``) and exits 0.

Hangs: ``kill -USR1 PID`` prints every thread's Python stack to the node's stderr (its log). In an
executable (:func:`as_executable`), once the body returned, tearing down (executor, nodes, rclpy) may
take ``EXIT_WATCHDOG_S``; after that the stacks are printed and the process ends with exit code 1, so a
run never waits on a process that did its work but cannot leave. Then :func:`leave` ends it at once,
without the interpreter's own exit (which finalizes rclpy's and Fast DDS's C++ objects once more).
"""
from __future__ import annotations

import faulthandler
import gc
import os
import signal
import sys
from typing import Any, Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException

from ..host import dds, teardown
from ..host.pipes import stacks_on_signal
from ..core.spec import ParameterError

EXIT_OK, EXIT_ERROR, EXIT_BAD_PARAMETER, EXIT_TIMEOUT = 0, 1, 2, 3
EXIT_WATCHDOG_S = 10.0   # an executable's longest tear-down after the body returned


class ExitWatch:
    """Whether this process is an executable (:func:`as_executable`): one that ends when :func:`run` returns,
    its tear-down watched for at most EXIT_WATCHDOG_S. Set once, by the executable's entry point."""

    def __init__(self) -> None:
        self.armed = False


EXIT_WATCH = ExitWatch()


def as_executable() -> None:
    """This process is an executable that ends when :func:`run` returns: watch its tear-down."""
    EXIT_WATCH.armed = True


def leave(code: int) -> int:
    """An executable (:func:`as_executable`) whose :func:`run` returned ends now with ``code``, every
    output stream flushed (Python's and C's); anything else gets ``code`` back."""
    if not EXIT_WATCH.armed:
        return code
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    import ctypes
    ctypes.CDLL(None).fflush(None)   # rcutils' log lines, when they go to a buffered stdout
    os._exit(code)


class NodeExit(Exception):
    """Ends an executable with an exit code and a message."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code


def make_executor(context: Any = None) -> Any:
    """EventsExecutor (about 15 us a callback here, against 200 us), driven with spin_once."""
    try:
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    except ImportError:  # pragma: no cover
        return rclpy.executors.SingleThreadedExecutor(context=context)


def own_arguments(argv: Sequence[str]) -> list[str]:
    """An executable's own arguments: those before ``--ros-args``."""
    own = list(argv[1:])
    return own[:own.index('--ros-args')] if '--ros-args' in own else own


def wants_help(argv: Sequence[str]) -> bool:
    """``-h``/``--help`` among an executable's own arguments (before ``--ros-args``)."""
    own = own_arguments(argv)
    return '-h' in own or '--help' in own


def unknown_arguments(argv: Sequence[str]) -> str | None:
    """The refusal of an executable's own arguments other than -h/--help (``plant --version`` would
    otherwise start a live node), or None."""
    unknown = [a for a in own_arguments(argv) if a not in ('-h', '--help')]
    if not unknown:
        return None
    return (f"error: unknown argument {unknown[0]!r} (expected only -h/--help; ROS arguments go after "
            "--ros-args, e.g. --ros-args -p NAME:=VALUE --params-file FILE -r __ns:=/NS)")


def take_unread(subscriptions: Sequence[tuple[Any, type, Callable[[Any], None]]]) -> int:
    """Take, and hand to its callback, every message a (raw) subscription holds that the executor has
    not delivered; returns how many. rclpy's EventsExecutor was seen to leave samples unread under
    bursts (a flood of foreign messages, a recorder resuming from SIGSTOP), so a node that waits for
    samples calls this when nothing has arrived for a while."""
    taken_count = 0
    for sub, msg_type, callback in subscriptions:
        while True:
            with sub.handle:
                taken = sub.handle.take_message(msg_type, True)
            if taken is None:
                break
            taken_count += 1
            callback(taken[0])
    return taken_count


class Runtime:
    """What a body gets: ``stopped()`` (a SIGINT/SIGTERM arrived), an ``executor``, ``spin(timeout)``,
    and ``adopt(node)`` (spun by the executor, destroyed at shutdown)."""

    def __init__(self) -> None:
        self.signal: int | None = None
        self.executor = make_executor()
        self.nodes: list[Any] = []

    def stopped(self) -> bool:
        return self.signal is not None

    def adopt(self, node: Any) -> Any:
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin(self, timeout_s: float) -> None:
        self.executor.spin_once(timeout_sec=timeout_s)


def _body(body: Callable[[Runtime], int], rt: Runtime) -> int:
    """Run ``body``; its failures as exit codes, each said in one line."""
    try:
        return body(rt)
    except (ParameterError, rclpy.exceptions.InvalidParameterValueException,
            rclpy.exceptions.InvalidParameterTypeException) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return EXIT_BAD_PARAMETER
    except NodeExit as exc:
        print(f'error: {exc}', file=sys.stderr)
        return exc.code
    except (KeyboardInterrupt, ExternalShutdownException):
        return EXIT_OK
    except Exception as exc:   # reported in one line, not as a traceback
        print(f'error: failed: {type(exc).__name__}: {exc}', file=sys.stderr)
        return EXIT_ERROR


def run(body: Callable[[Runtime], int], args: Sequence[str] | None = None) -> int:
    """Start rclpy with ``args`` (``--ros-args ...``), run ``body`` and shut down; returns the exit code."""
    stacks_on_signal()
    dds.configure()
    try:
        rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    except rclpy._rclpy_pybind11.RCLError as exc:   # e.g. a --params-file that does not parse
        print(f'error: bad ROS arguments: {str(exc).splitlines()[0]}', file=sys.stderr)
        return EXIT_BAD_PARAMETER
    rt = Runtime()

    def on_signal(signum: int, _frame: Any) -> None:
        rt.signal = signum

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        code = _body(body, rt)
        if EXIT_WATCH.armed:   # from here to the process's end: at most EXIT_WATCHDOG_S, then stacks and exit 1
            if not sys.stderr.isatty():   # a log: the launcher then tells a tear-down hang from a failure
                print(teardown.ENDED.format(code=code), file=sys.stderr, flush=True)   # (host/teardown.py)
            faulthandler.dump_traceback_later(EXIT_WATCHDOG_S, exit=True)
        return code
    finally:
        waiting = getattr(rt.executor, '_cb_iter', None)   # rclpy's wait generator, perhaps suspended inside
        rt.executor.shutdown(timeout_sec=1.0)   # first, as rclpy's examples do: it holds the nodes' entities
        if waiting is not None:   # ... the block that marks every entity in use (it yields QoS events there):
            waiting.close()       # closed now, or destroy_node waits for those entities for ever (seen twice)
        gc.collect()              # and nothing left in a reference cycle that still holds one
        for node in rt.nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
