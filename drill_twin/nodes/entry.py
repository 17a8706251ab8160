"""Entry points of the executables that run one device, or no device at all (recorder, replay).

They choose how the model kernels run before anything imports them. Such a process steps at most one
device a period, and DDS, not the kernels, sets its pace: the four devices' kernels take about 56 us a
step as plain Python against 5 us compiled. Loading numba costs each process about 1.4 s of CPU at
start-up and about 110 MB of memory. So these executables run the kernels as plain Python: the same
source, and bit for bit the same numbers (tested against the compiled monolithic loop). The composed
``twin`` executable and the commands that step a model in their own process (``drill-twin monolithic``,
``study``, ``score``, ``report``, ``benchmark``: drill_twin.cli.verbs) keep numba: there the kernels are the cost.
``DRILL_TWIN_NO_JIT=0`` in the environment asks for numba here too. Each entry point makes its choice
explicitly (``KERNELS.choose``) before it imports a kernel. Every executable, ``twin`` too, runs through
:func:`executable`.
"""
from __future__ import annotations

import os
import sys
from typing import Callable, Mapping

from ..host.pipes import stacks_on_signal, without_broken_pipe


def choose_kernels(compiled: bool, env: Mapping[str, str] | None = None) -> None:
    """Compiled or plain kernels for this process, ``DRILL_TWIN_NO_JIT`` (``0``: numba, ``1``: plain)
    overriding ``compiled``; stacks on SIGUSR1 first (a SIGUSR1 during the imports would otherwise end it)."""
    from ..core.jit import KERNELS
    stacks_on_signal()
    override = (os.environ if env is None else env).get('DRILL_TWIN_NO_JIT')
    KERNELS.choose(compiled if override not in ('0', '1') else override == '0')


def _plain_kernels() -> None:
    choose_kernels(compiled=False)


def executable(main: Callable[[], int]) -> int:
    """Run an executable's ``main``: every thread's stack on SIGUSR1, its tear-down watched, a reader
    that left its pipe ignored, and the process ended with main's exit code (runtime.leave)."""
    stacks_on_signal()
    from .runtime import as_executable, leave   # imports no kernel
    as_executable()
    return leave(without_broken_pipe(main))


def _kernels_for(argv: list[str]) -> None:
    """Plain kernels, except for the distributed string plant: its substeps over hundreds of cells are
    the cost (about 1 ms a step compiled against tens of ms as plain Python), so it keeps numba."""
    from ..core.wiring import TWIN
    from .plant_model import plant_model_from_args
    runs_plant = TWIN.clock_source in (os.path.basename(argv[0]) if argv else '', *argv[1:2])
    choose_kernels(compiled=runs_plant and plant_model_from_args(argv) == 'string')


def device_main() -> int:
    _kernels_for(sys.argv)
    from .twin_runner import device_main as main
    return executable(main)


def recorder_main() -> int:
    _plain_kernels()
    from .recorder import main
    return executable(main)


def replay_main() -> int:
    _plain_kernels()
    from .replay import main
    return executable(main)


def main(argv: list[str] | None = None) -> int:
    """``python -m drill_twin.nodes.entry NODE [--ros-args ...]``: what the executable NODE runs (the
    launcher's way when the executables are not installed)."""
    argv = list(sys.argv if argv is None else argv)
    name = argv[1] if len(argv) > 1 else ''
    if name in ('recorder', 'replay'):
        sys.argv = [name, *argv[2:]]
        return recorder_main() if name == 'recorder' else replay_main()
    _kernels_for(argv)
    from .twin_runner import device_main as run_device
    return executable(lambda: run_device(argv))   # a device's name first, or an error naming the devices


if __name__ == '__main__':
    raise SystemExit(main())
