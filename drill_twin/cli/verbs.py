"""The ``drill-twin`` verbs' functions, each imported from its module when it runs (building the parser, and
so ``--help``, loads no model, bag or plotting code), and which verbs run their kernels as plain Python."""
from __future__ import annotations

import argparse
import importlib
from typing import Callable


def verb(module: str, name: str) -> Callable[[argparse.Namespace], int]:
    """The verb ``name`` of ``module`` (relative to this package), imported when it runs: building the
    parser, and so ``--help``, loads no model, bag or plotting code."""
    def run(args: argparse.Namespace) -> int:
        return getattr(importlib.import_module(module, __package__), name)(args)
    run.__name__ = run.__qualname__ = name
    return run


cmd_run, cmd_paper, cmd_monolithic = (verb('.run_verbs', n) for n in ('cmd_run', 'cmd_paper', 'cmd_monolithic'))
cmd_analyze, cmd_benchmark, cmd_soak, cmd_compare, cmd_devices, cmd_export, cmd_redrive, cmd_repair, cmd_report = (
    verb('.commands', n) for n in ('cmd_analyze', 'cmd_benchmark', 'cmd_soak', 'cmd_compare', 'cmd_devices',
                                   'cmd_export', 'cmd_redrive', 'cmd_repair', 'cmd_report'))
cmd_info, cmd_scenarios = verb('.listing', 'cmd_info'), verb('.listing', 'cmd_scenarios')
# Verbs that step no model in this process (they start node processes, or read bags): their kernels run as
# plain Python, the same source and numbers, so this process never loads numba (about 0.3-1 s of CPU at
# start-up). The others (monolithic, study, score, report, benchmark) compile them.
PLAIN_KERNEL_VERBS = frozenset({'run', 'paper', 'analyze', 'compare', 'export', 'repair', 'info', 'scenarios',
                                'devices', 'redrive', 'soak'})
