# PYTHON_ARGCOMPLETE_OK
"""``drill-twin``: run scenarios through the four-process twin or the monolithic loop.

    drill-twin run SCENARIO [--params FILE] [--name NAME] [--namespace NS]
    drill-twin monolithic SCENARIO [--params FILE]
    drill-twin paper                      # the paper's experiments, four processes each
    drill-twin analyze BAG | compare BAG BAG... | export BAG | repair BAG | info BAG
    drill-twin scenarios                  # the shipped scenarios: names, clock modes, titles
    drill-twin benchmark [--quick]        # real-time factors, bag reading speed
    drill-twin soak [--runs 20] [--hogs 2]   # recorded runs beside CPU hogs: every bag complete?
    drill-twin study SPEC.yaml [--scheduler tcp://host:8786]   # a grid of monolithic cells, CSV/Parquet/maps
    drill-twin devices                    # the devices, built in and installed as plugins

SCENARIO is a scenario file or the name of one shipped in ``scenarios/``. Exit codes: 0 done,
1 the run failed, 2 bad input (file, parameter), 3 a lockstep time-out, 130 interrupted.
Shell completion (argcomplete, as ros2cli): ``eval "$(register-python-argcomplete drill-twin)"``.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
from typing import Sequence

from ..bag.errors import BagError
from ..core.errors import ConfigError, NonFiniteStateError
from ..host.pipes import stacks_on_signal, without_broken_pipe
from ..core.wiring import NAMESPACE
from .verbs import (PLAIN_KERNEL_VERBS, cmd_analyze, cmd_benchmark, cmd_compare, cmd_devices,
                    cmd_export, cmd_info, cmd_monolithic, cmd_paper, cmd_redrive, cmd_repair, cmd_report,
                    cmd_run, cmd_scenarios, cmd_soak)


EXAMPLES = {   # verb -> what its --help shows under "examples"
    'run': ['drill-twin run paper_pi_compensation', 'drill-twin run paper_pi_compensation --set controller.kp=40 '
            '--name kp40', 'drill-twin run my_scenario.yaml --name trial3 --no-record',
            'drill-twin run paper_pi_compensation --external controller   # and start your controller node'],
    'paper': ['drill-twin paper --bag-dir bags/paper'],
    'monolithic': ['drill-twin monolithic paper_pi_compensation --bag bags/mono',
                   'drill-twin monolithic paper_pi_compensation --set plant.j1=400 --set controller.ki=6'],
    'analyze': ['drill-twin analyze bags/paper_pi_compensation --window 40:60',
                'drill-twin analyze bags/paper_pi_compensation --format pdf'],
    'compare': ['drill-twin compare bags/paper_open_loop bags/paper_pi_compensation --out results/cmp',
                'drill-twin compare bags/paper_pi_compensation bags/kp40 --format svg --dpi 300'],
    'export': ['drill-twin export bags/paper_pi_compensation --format parquet'],
    'repair': ['drill-twin repair bags/killed_run'],
    'info': ['drill-twin info bags/paper_pi_compensation'],
    'scenarios': ['drill-twin scenarios'],
    'replay': ['drill-twin replay bags/paper_pi_compensation --rate 2'],
    'report': ['drill-twin report --out results/paper --overwrite'],
    'redrive': ['drill-twin redrive bags/paper_pi_compensation --set controller.kp=40.0 --name kp40'],
    'benchmark': ['drill-twin benchmark --quick'],
    'soak': ['drill-twin soak --runs 5 --hogs 2'],
    'study': ['drill-twin study studies/surface_control.yaml --scheduler tcp://10.0.0.5:8786'],
    'devices': ['drill-twin devices'],
    'score': ['drill-twin score lqr', 'drill-twin score my_plugin_law --seeds 1,2,3 --format pdf'],
}


OVERWRITE_HELP = ('replace an existing output of the same name (default: a new numbered name, <name>-2, -3, ...; '
                  'nothing existing is touched)')


def add_set(s: argparse.ArgumentParser, what: str = 'change a parameter of any device for this run (repeatable)') -> None:
    s.add_argument('--set', action='append', default=[], metavar='DEVICE.PARAM=VALUE',
                   help=f'{what}, e.g. controller.kp=40 or plant.j1=400; every name and value is checked first')


def add_figures(s: argparse.ArgumentParser) -> None:
    from ..analysis.style import DEFAULT_DPI, FORMATS
    s.add_argument('--format', dest='format', choices=FORMATS, default='png',
                   help='figure file format (default: png)')
    s.add_argument('--dpi', type=float, default=None, help=f'figure resolution (default: {DEFAULT_DPI})')


def epilog(verb: str) -> str:
    return 'examples:\n' + '\n'.join(f'  {line}' for line in EXAMPLES[verb])


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='drill-twin', description=__doc__.split('\n')[0],
                                epilog='verbs:\n' + __doc__.split('\n\n', 1)[1].replace('``', '').rstrip(),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    from .. import __version__
    p.add_argument('--version', action='version', version=f'drill-twin {__version__}')
    sub = p.add_subparsers(dest='command', required=True, metavar='VERB')

    def scenario_cmd(name: str, help_: str, func) -> argparse.ArgumentParser:
        s = sub.add_parser(name, help=help_)
        s.add_argument('scenario', help='scenario file, or the name of a shipped scenario')
        s.add_argument('--params', help='ROS 2 parameter file (default: the package config/twin.yaml)')
        add_set(s)
        s.set_defaults(func=func)
        return s

    for s in (scenario_cmd('run', 'run a scenario through the four-process twin', cmd_run),):
        s.add_argument('--name', help='run name (default: the scenario name; a new numbered one, <name>-2, when '
                                      'its bag exists)')
        s.description = ('Run a scenario through the four nodes and a recorder. A scenario file runs in lockstep '
                         '(every step once, as fast as the loop allows) unless it says clock_mode: realtime.')
    r = sub.choices['run']
    from ..core.wiring import TWIN
    r.add_argument('--external', action='append', default=[], choices=TWIN.names, metavar='NODE',
                   help='do not start the node NODE: a node of your own takes its place (docs/interface.md, '
                        '"A node of your own"; repeatable)')
    paper = sub.add_parser('paper', help="run the paper's experiments through the four-process twin")
    paper.add_argument('--params', help='ROS 2 parameter file (default: the package config/twin.yaml)')
    paper.set_defaults(func=cmd_paper)
    add_set(paper)
    add_figures(paper)
    for s in (r, paper):
        s.add_argument('--namespace', default=NAMESPACE, help=f'namespace of the twin (default: {NAMESPACE})')
        s.add_argument('--log-dir', default='log/drill_twin', help='where node logs and CSV go')
        s.add_argument('--quiet', action='store_true', help='no progress lines')
        s.add_argument('--bag-dir', default='bags', help='where run bags go: <bag-dir>/<run>/ (default: bags)')
        s.add_argument('--no-record', action='store_true', help='do not record the run')
        s.add_argument('--overwrite', action='store_true', help=OVERWRITE_HELP)
        s.add_argument('--one-process', action='store_true',
                       help='run the four nodes composed in one process (the `twin` executable)')
    mono = scenario_cmd('monolithic', 'run a scenario in this process, without ROS', cmd_monolithic)
    mono.add_argument('--bag', help='also write the run as a bag with the topics of a recorded run, e.g. '
                                    'bags/mono (analyze, compare and export read it)')
    mono.add_argument('--overwrite', action='store_true', help='replace an existing bag at --bag')
    a = sub.add_parser('analyze', help='metrics (printed and JSON) and plots of a recorded run')
    a.add_argument('bag', help='bag directory or .mcap file')
    a.add_argument('--out', help='output directory (default: results/<bag name>)')
    a.add_argument('--window', help='START:END [s] for the late-window metrics (default: the last third)')
    add_figures(a)
    a.set_defaults(func=cmd_analyze)
    c = sub.add_parser('compare', help='overlay runs in one figure and one table')
    c.add_argument('bags', nargs='+', help='two or more bag directories or .mcap files')
    c.add_argument('--out', default='results/compare', help='output directory (default: results/compare)')
    c.add_argument('--window', help='START:END [s] for the late-window metrics (default: the last third)')
    add_figures(c)
    c.set_defaults(func=cmd_compare)
    e = sub.add_parser('export', help='write every signal of a run as CSV or Parquet (units in the column names)',
                       description='Every recorded signal on the joint_states time base. Example: drill-twin export '
                                   'bags/paper_pi_compensation --format parquet. In Python: drill_twin.load(bag) '
                                   'gives the same columns as a pandas DataFrame.')
    e.add_argument('bag', help='bag directory or .mcap file')
    e.add_argument('--out', help='output file (default: results/export/<bag name>.csv or .parquet)')
    e.add_argument('--format', choices=('csv', 'parquet'), help='default: from --out, else csv')
    e.set_defaults(func=cmd_export)
    rp = sub.add_parser('repair', help='rebuild a bag whose recorder was killed (metadata.yaml and the MCAP summary)')
    rp.add_argument('bag', help='bag directory or .mcap file')
    rp.set_defaults(func=cmd_repair)
    inf = sub.add_parser('info', help="what a bag holds (topics, types, counts, duration) and the run's scenario, "
                                      'clock, missing steps and parameters')
    inf.add_argument('bag', help='bag directory or .mcap file')
    inf.set_defaults(func=cmd_info)
    sc = sub.add_parser('scenarios', help='list the shipped scenarios with their clock modes and titles')
    sc.set_defaults(func=cmd_scenarios)
    rl = sub.add_parser('replay', help='publish a bag back on ROS 2 (as `ros2 run drill_twin replay`)',
                        add_help=False)
    rl.add_argument('rest', nargs=argparse.REMAINDER, help='the replay executable\'s arguments (drill-twin replay --help)')
    rl.set_defaults(func=lambda a: __import__('drill_twin.nodes.replay', fromlist=['run']).run(['replay', *a.rest]))
    rep = sub.add_parser('report', help="the paper's experiments through the twin, recorded, analysed, reported")
    rep.add_argument('--out', default='results/paper', help='report directory (default: results/paper)')
    rep.add_argument('--params', help='ROS 2 parameter file (default: the package config/twin.yaml)')
    rep.add_argument('--bag-dir', default='bags', help='where the runs\' bags go (default: bags)')
    rep.add_argument('--log-dir', default='log/drill_twin', help='where node logs go (default: log/drill_twin)')
    rep.add_argument('--namespace', default=NAMESPACE, help=f'namespace of the twin (default: {NAMESPACE})')
    rep.add_argument('--overwrite', action='store_true', help=OVERWRITE_HELP + ' (the runs\' bags; --out is replaced '
                     'when drill_twin wrote it)')
    add_figures(rep)
    rep.add_argument('--string-study', metavar='DIR', help='add the section "on a real string", read from DIR/cells.parquet '
                     'of `drill-twin study studies/string_surface_control.yaml` (nothing more runs; default: no section)')
    rep.add_argument('--string-tuned', metavar='DIR', help='with --string-study: also the rows of '
                     'studies/string_tuned_control.yaml from DIR/cells.parquet')
    rep.set_defaults(func=cmd_report)
    rd = sub.add_parser('redrive', help="feed a recorded run's joint_states into a live compensator and controller")
    rd.add_argument('bag', help='a recorded lockstep run (bag directory or .mcap file)')
    rd.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                    help='change a parameter of friction_compensator or controller (repeatable)')
    rd.add_argument('--name', help='name of the new bag (default: <bag>_redrive)')
    rd.add_argument('--bag-dir', default='bags', help='where the new bag goes (default: bags)')
    rd.add_argument('--log-dir', default='log/drill_twin', help='where node logs go (default: log/drill_twin)')
    rd.add_argument('--overwrite', action='store_true', help=OVERWRITE_HELP)
    rd.set_defaults(func=cmd_redrive)
    b = sub.add_parser('benchmark', help='measure real-time factors')
    b.add_argument('--quick', action='store_true', help='fewer repeats')
    b.set_defaults(func=cmd_benchmark)
    so = sub.add_parser('soak', help='recorded lockstep runs beside CPU hogs: is every bag complete?')
    so.add_argument('--runs', type=int, default=20, help='how many runs (default 20)')
    so.add_argument('--hogs', type=int, default=2, help='busy-loop processes beside them (default 2)')
    so.add_argument('--duration', type=float, default=30.0, help='simulated seconds per run (default 30)')
    so.add_argument('--keep', help='keep the runs (bags, logs) in this directory')
    so.set_defaults(func=cmd_soak)
    dv = sub.add_parser('devices', help="the twin's devices and the installed plugin devices (entry point group "
                                        'drill_twin.devices): inputs, outputs, parameters')
    dv.set_defaults(func=cmd_devices)
    from ..study.command import add_parser as add_study
    add_study(sub)
    from ..report.score_command import add_parser as add_score
    add_score(sub)
    add_figures(sub.choices['score'])
    add_set(sub.choices['study'], 'every cell: a parameter of any device (repeatable); a study axis of one value')
    add_figures(sub.choices['study'])
    for name, verb in sub.choices.items():   # every verb's --help ends with its examples
        verb.epilog, verb.formatter_class = epilog(name), argparse.RawDescriptionHelpFormatter
    return p


def _complete(parser: argparse.ArgumentParser) -> None:
    """Shell completion when the shell asks (argcomplete); nothing otherwise, or without argcomplete."""
    try:
        import argcomplete
    except ImportError:
        return
    argcomplete.autocomplete(parser)


def main(argv: Sequence[str] | None = None) -> int:
    """The command's exit code. In the executable (:mod:`.entry`), Ctrl-C ends it without a traceback at any
    point: before and after the verb by SIGINT's default action (death by SIGINT, which a shell shows as 130),
    during the verb as KeyboardInterrupt, exit 130 once the verb's clean-up ran."""
    stacks_on_signal()
    return without_broken_pipe(lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    entry_point = argv is None   # the drill-twin executable: a fresh process, whose kernels it chooses
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ['replay']:   # the replay executable's own arguments, --help included
        from ..nodes.replay import run as replay
        if not {'-h', '--help'} & set(argv):
            from ..host.preflight import check_ros_environment
            try:
                check_ros_environment()
            except ConfigError as exc:
                return _error(str(exc), 2)
        return replay(['replay', *argv[1:]])
    if '--window' in argv[:-1] and argv[argv.index('--window') + 1].startswith('-'):   # argparse: an option
        i = argv.index('--window')
        argv[i:i + 2] = [f'--window={argv[i + 1]}']
    parser = build_parser()
    _complete(parser)
    args = parser.parse_args(argv)
    if entry_point:   # main([...]) called in a Python session leaves the session's kernels as they are
        from ..core.jit import KERNELS
        KERNELS.choose(args.command not in PLAIN_KERNEL_VERBS)
        if KERNELS.compiled:   # loaded while Ctrl-C still has its default action (.entry): an interrupt raised
            import numba  # noqa: F401  # inside numpy's or llvmlite's C extensions can come out as an ImportError
    ours = entry_point and signal.getsignal(signal.SIGINT) is signal.SIG_DFL   # .entry's, not a job's SIG_IGN
    try:
        try:
            if ours:   # the verb's clean-up needs KeyboardInterrupt
                signal.signal(signal.SIGINT, signal.default_int_handler)
            return args.func(args)
        finally:   # an interrupt until this is done is still caught below
            if ours:
                signal.signal(signal.SIGINT, signal.SIG_DFL)
    except (ConfigError, BagError) as exc:   # bad input: one line, exit 2
        return _error(str(exc), 2)
    except NonFiniteStateError as exc:
        return _error(str(exc), 1)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:   # the reader of stdout left (drill-twin info BAG | head): without_broken_pipe's
        raise
    except OSError as exc:   # the system refused a file (read-only, full, missing): the environment, exit 2
        where = f'{exc.filename}: ' if exc.filename else ''
        return _error(f'{where}{exc.strerror or exc}', 2)
    except Exception as exc:   # a bug: its traceback into a log file, one line here
        return _error(f'internal error ({type(exc).__name__}: {exc}); the traceback is in {_crash_log()}; '
                      'please report it', 1)


def _error(text: str, code: int) -> int:
    print('drill-twin: error: ' + ' '.join(text.split()), file=sys.stderr)
    return code


def _crash_log() -> str:
    """Write the traceback being handled to a file of its own; its path."""
    import tempfile
    import traceback
    try:
        from ..core.cache import cache_dir
        folder = str(cache_dir('errors'))
    except OSError:
        folder = tempfile.gettempdir()
    fd, path = tempfile.mkstemp(prefix='drill-twin-', suffix='.log', dir=folder)
    with os.fdopen(fd, 'w') as f:
        f.write(' '.join(sys.argv) + '\n' + traceback.format_exc())
    return path


if __name__ == '__main__':   # python -m drill_twin.cli.main: as the executable, Ctrl-C included
    from .entry import main as executable
    sys.exit(executable())
