"""Shared fixtures: every test that touches DDS gets a ROS domain of its own; tests that start ROS
nodes or other processes are marked ``live`` (``scripts/run-tests --quick`` leaves them out)."""
from __future__ import annotations

import inspect
import itertools
import os
import signal
import subprocess
import sys
import types
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import pytest

from drill_twin.host import dds

dds.configure()   # drill_twin's Fast DDS profile for the test process too (its own rclpy nodes)
# A run started as a background job (`scripts/run-tests &`, nohup) ignores SIGINT, and so would every process it
# starts: the tests of Ctrl-C and of realtime runs that end on SIGINT need it back
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
_domains = itertools.count()


# What starts a process, by the names a test's code (or a helper or fixture of its module) uses.
PROCESS_NAMES = frozenset({'subprocess', 'Popen', 'BIN', 'executable', 'LocalCluster', 'local_cluster', 'started',
                           'run_scenario'})
# Pure tests over about 5 s of CPU each (numba compiles, long monolithic sweeps), measured 2026-12-17:
# left out of the quick mode with ``live``. A node id, or a prefix of one.
SLOW = ('test_report_claims.py::', 'test_integrator.py::test_integrator_tracks_reference_through_stick_slip',
        'test_adding_a_device.py::test_monolithic_loop_runs_the_new_device', 'test_linearize.py::',
        # string_lqg: 150-1200 s string runs, a 321-state Riccati equation, its design table (2026-12-18)
        'test_string_lqg.py::test_at_3', 'test_string_lqg.py::test_string_lqg_is_free',
        'test_string_lqg.py::test_the_floor_equals', 'test_string_lqg.py::test_below_about',
        'test_string_lqg.py::test_its_string_is_the_plants', 'test_report_on_string.py::test_the_section_states')


# Tests whose verdict depends on the wall clock (realtime runs, pauses, kills, stops, time-outs): with two
# pytest-xdist workers they run one after another on one worker (an xdist group), each beside at most one
# other test, never beside another of them (two side by side failed realtime and recorder timing tests,
# 2026-12-17). A node id, or a prefix of one.
TIMED = ('test_hostile.py::', 'test_processes.py::', 'test_realtime_time.py::', 'test_realtime_priority.py::',
         'test_across_hosts.py::', 'test_interrupts.py::', 'test_node_exit.py::',
         'test_plain_node_controller.py::test_the_plain_node_in_realtime',
         'test_beyond_paper.py::test_lqr_on_the_observer_in_realtime',
         'test_next_step.py::test_a_realtime_run', 'test_benchmark_parts.py::test_a_realtime_run',
         'test_bag.py::test_killed_recorder', 'test_analyze_cli.py::test_a_run_stamped_with_ros_time',
         'test_replay.py::', 'test_soak.py::', 'test_benchmark_parts.py::test_a_ping_pong',
         'test_supervisor.py::test_observers_that_finish_in_time')


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line('markers', 'live: starts ROS nodes, DDS participants or other processes '
                                       '(marked by conftest; deselect with -m "not live")')
    config.addinivalue_line('markers', 'slow: a pure test over about 5 s of CPU (listed in conftest.SLOW)')


def _names(func, seen: set) -> set[str]:
    """Global and attribute names ``func`` uses, with those of the same-module functions it calls."""
    code = getattr(func, '__code__', None)
    if code is None or code in seen:
        return set()
    seen.add(code)
    names, stack = set(), [code]
    while stack:
        c = stack.pop()
        names.update(c.co_names)
        stack += [k for k in c.co_consts if isinstance(k, types.CodeType)]
    g = func.__globals__
    for n in list(names):
        f = g.get(n)
        if inspect.isfunction(f) and f.__module__ == func.__module__:
            names |= _names(f, seen)
    return names


def starts_processes(item: pytest.Item) -> bool:
    """A test that gets a ROS domain, or whose code or fixtures name a way of starting a process."""
    if 'ros_domain' in getattr(item, 'fixturenames', ()):
        return True
    seen: set = set()
    funcs = [getattr(item, 'function', None)]
    funcs += [d.func for defs in getattr(item, '_fixtureinfo').name2fixturedefs.values() for d in defs]
    return any(_names(f, seen) & PROCESS_NAMES for f in funcs if f is not None)


@pytest.hookimpl(tryfirst=True)   # before pytest-xdist's own, which reads the xdist_group marks
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if starts_processes(item):
            item.add_marker(pytest.mark.live)
        elif item.nodeid.removeprefix('test/').startswith(SLOW):
            item.add_marker(pytest.mark.slow)
        if item.nodeid.removeprefix('test/').startswith(TIMED):
            item.add_marker(pytest.mark.xdist_group('timed'))


def domain_span() -> tuple[int, int]:
    """The ROS domains of this pytest process: DRILL_TWIN_TEST_DOMAINS=FIRST-LAST (e.g. 60-79, a range of
    this run's own, so that pytest runs in other clones never share a domain with it) or 1-100, split
    evenly between pytest-xdist's workers, so that two workers never share one either."""
    span = os.environ.get('DRILL_TWIN_TEST_DOMAINS', '')
    first, last = (int(v) for v in span.split('-')) if span else (1, 100)
    workers = int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1'))
    worker = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0').removeprefix('gw'))
    size = (last - first + 1) // workers
    return first + worker * size, first + (worker + 1) * size - 1


def next_domain() -> int:
    """A ROS domain for one test, from :func:`domain_span`; without DRILL_TWIN_TEST_DOMAINS the pid
    spreads concurrent pytest runs apart inside it."""
    first, last = domain_span()
    spread = 0 if os.environ.get('DRILL_TWIN_TEST_DOMAINS') else os.getpid() * 7
    return first + (spread + next(_domains)) % (last - first + 1)


@pytest.fixture
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> int:
    """A fresh ROS_DOMAIN_ID with localhost-only discovery, for this process and its children."""
    domain = next_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    for key, value in dds.configure({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}).items():
        monkeypatch.setenv(key, value)   # drill_twin's localhost profile, as every drill_twin process sets it
    return domain


@pytest.fixture
def rclpy_context(ros_domain: int):
    """An initialised rclpy context on this test's own domain."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


def pids_with(marker: str, executable: str | None = None) -> list[int]:
    """Processes (not this one) with ``marker`` in their command line, running ``executable`` if given."""
    out = []
    for d in Path('/proc').iterdir():
        if d.name.isdigit() and int(d.name) != os.getpid():
            try:
                argv = (d / 'cmdline').read_bytes().decode(errors='replace').split('\0')
            except OSError:
                continue
            if any(marker in a for a in argv) and (
                    executable is None or any(a.endswith('/' + executable) for a in argv[:2])):
                out.append(int(d.name))
    return out


@pytest.fixture(autouse=True)
def no_leftover_processes(request):
    """After each test, no process started under its tmp_path may live on (killed and reported)."""
    yield
    tmp = request.node.funcargs.get('tmp_path')
    if tmp is None:
        return
    marker = str(tmp)
    import signal as _signal
    left = pids_with(marker)
    for pid in left:
        try:
            os.kill(pid, _signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert not left, f'processes left running by the test: {left}'


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """With DRILL_TWIN_TEST_CPU=FILE, each test's CPU seconds (this process and the children it waited
    for) and wall seconds, a line each, appended to FILE: where the suite's time goes."""
    path = os.environ.get('DRILL_TWIN_TEST_CPU')
    if not path:
        yield
        return
    import resource
    import time

    def cpu() -> float:
        own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime
    start_cpu, start = cpu(), time.monotonic()
    yield
    with open(path, 'a') as out:
        out.write(f'{cpu() - start_cpu:.2f} {time.monotonic() - start:.2f} {item.nodeid}\n')


@contextmanager
def started(cmd: list[str], **kw) -> Iterator[subprocess.Popen]:
    """A child process (stdout and stderr together, as text on a pipe), killed if still running when the
    block ends."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
