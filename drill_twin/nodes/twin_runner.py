"""Run device nodes of the twin in this process: one (``ros2 run drill_twin plant``: every device's
executable is :func:`device_main`) or all of them composed (``ros2 run drill_twin twin``), on the
one node runtime. ``python -m drill_twin.nodes.entry plant --ros-args ...`` runs one as the executable
does (``-m drill_twin.nodes.twin_runner plant`` too, but with numba: see :mod:`drill_twin.nodes.entry`)."""
from __future__ import annotations

import gc
import os
import sys
from typing import Sequence

from ..core.wiring import TWIN, Wiring
from .bus import IntraProcessBus
from .device_node import DeviceNode
from .runtime import EXIT_BAD_PARAMETER, EXIT_ERROR, EXIT_OK, NodeExit, Runtime, run, unknown_arguments, wants_help
from .scheduling import ThreadScheduling
from .stepping import TwinNode
from .usage import start_line


def run_twin(names: Sequence[str], args: Sequence[str] | None = None, composed: bool = False,
             wiring: Wiring = TWIN) -> int:
    """Run the devices ``names`` of ``wiring`` as nodes until they finish, fail or are stopped;
    ``composed`` links them by an IntraProcessBus. Returns the exit code."""
    return run(lambda rt: _run(rt, names, composed, wiring), args)


def _run(rt: Runtime, names: Sequence[str], composed: bool, wiring: Wiring) -> int:
    bus = IntraProcessBus() if composed else None
    nodes: list[TwinNode] = [rt.adopt(DeviceNode(n, wiring, intra_process_bus=bus)) for n in names]
    first = nodes[0]
    first.get_logger().info(start_line('twin' if composed else names[0], tuple(names), first.get_namespace(),
                                       first.timing.clock_mode, first.timing.rate_hz, first.timing.duration_s,
                                       first.context.get_domain_id()))
    if bus is not None:   # composed: nobody starts before the clock source's observers are there
        source = next((n for n in nodes if n.get_name() == wiring.clock_source), None)
        for node in nodes:
            if source is not None and node is not source:
                node.shared_gate = source.start_gate_open
    # the loop makes little cyclic garbage; a full collection every few hundred steps cost ~10 %
    gc.collect()
    gc.freeze()
    gc.set_threshold(50_000, 20, 100)

    def spin(timeout: float) -> None:
        rt.spin(0.0 if bus is not None and bus.queue else timeout)
        if bus is not None:
            bus.drain(2000)

    try:
        _loop(nodes, spin, rt.stopped)
    except NodeExit as exc:
        nodes[0].get_logger().error(str(exc))
        return exc.code
    return EXIT_OK


def _loop(nodes: list[TwinNode], spin, stopped) -> None:
    lockstep = nodes[0].lockstep
    if lockstep:
        if any(n.timing.realtime_priority for n in nodes):
            nodes[0].get_logger().warning('realtime_priority is for realtime runs; lockstep ignores it')
        for node in nodes:
            node.start()
    else:
        # realtime start-up: observers first; then every follower's initial output, the clock source's step 0
        # once it heard them all (every peer is up), and the clocks together; a follower publishes its initial
        # output before it waits for its peers' samples (and again until the run starts), so none deadlocks
        for node in nodes:
            node.wait_until(node.start_gate_open, node.start_gate_waiting_for, spin, stopped)
        for node in sorted(nodes, key=lambda n: n.is_clock_source):
            if node.is_clock_source:
                node.wait_for_peers(spin, stopped)
            node.start()
        for node in nodes:
            node.wait_until(node.has_all_first_samples, node.missing_first_samples, node.announcing(spin), stopped)
        for node in nodes:
            node.restart_clock()
        _realtime_scheduling(nodes)
    while not stopped() and not all(n.finished for n in nodes):
        failed = next((n for n in nodes if n.error is not None), None)
        if failed is not None:
            raise failed.error
        if lockstep:
            spin(0.05)
            for node in nodes:
                if node.step == 0:
                    node._advance_lockstep()   # the start gate opens without a message arriving
                node.check_timeout()
        else:
            spin(min([0.05] + [n.seconds_to_next_tick() for n in nodes if not n.finished]))
    failed = next((n for n in nodes if n.error is not None), None)
    if failed is not None:
        raise failed.error
    if all(n.finished for n in nodes):
        for node in nodes:   # exiting now would take unacknowledged samples with us
            late = node.unacknowledged_topics(node.timing.ack_timeout_s)
            if late:
                raise NodeExit(EXIT_ERROR, f"a subscriber of {', '.join(late)} did not acknowledge every "
                               f'sample within ack_timeout_s = {node.timing.ack_timeout_s:g} s: it lost samples')


def _realtime_scheduling(nodes: list[TwinNode]) -> None:
    """The process's threads under SCHED_FIFO at the highest realtime_priority of its nodes; each node
    holds the process's scheduling (an overrun takes it back to the default)."""
    scheduling = ThreadScheduling()
    for n in nodes:
        n.scheduling = scheduling
    node = max(nodes, key=lambda n: n.timing.realtime_priority)
    priority = node.timing.realtime_priority
    threads, refused = scheduling.fifo_every_thread(priority)
    if refused is not None:
        node.get_logger().warning(f'realtime_priority {priority} refused: {refused}; the default scheduler stays')
    elif threads:
        node.get_logger().info(f'SCHED_FIFO priority {priority} on {threads} threads of this process')


def device_name(argv: list[str], wiring: Wiring = TWIN) -> tuple[str | None, list[str]]:
    """The device an executable runs: its own name (``plant``), or the first argument after
    ``python -m drill_twin.nodes.twin_runner``; returns (name, the remaining arguments)."""
    own = os.path.basename(argv[0]) if argv else ''
    if own in wiring.names:
        return own, argv
    if len(argv) > 1 and argv[1] in wiring.names:
        return argv[1], [argv[0], *argv[2:]]
    return None, argv


def device_main(args: list[str] | None = None) -> int:
    """Entry point of every device's executable."""
    argv = list(sys.argv if args is None else args)
    name, argv = device_name(argv)
    if name is None:
        print(f"error: which device? (expected one of: {', '.join(TWIN.names)})", file=sys.stderr)
        return EXIT_BAD_PARAMETER
    if wants_help(argv):   # starts nothing
        from .usage import node_help
        print(node_help(name))
        return EXIT_OK
    refusal = unknown_arguments(argv)
    if refusal is not None:
        print(refusal, file=sys.stderr)
        return EXIT_BAD_PARAMETER
    from .plant_model import wiring_or_refusal
    wiring = wiring_or_refusal(argv)
    return EXIT_BAD_PARAMETER if wiring is None else run_twin([name], argv, wiring=wiring)


if __name__ == '__main__':
    raise SystemExit(device_main())
