"""``drill-twin``: run scenarios through the four-process twin or the monolithic loop.

    drill-twin run SCENARIO [--params FILE] [--name NAME] [--namespace NS]
    drill-twin monolithic SCENARIO [--params FILE]
    drill-twin paper                      # the paper's experiments, four processes each
    drill-twin analyze BAG | compare BAG BAG... | export BAG | repair BAG
    drill-twin benchmark [--quick]        # real-time factors, bag reading speed

SCENARIO is a scenario file or the name of one shipped in ``scenarios/``. Exit codes: 0 done,
1 the run failed, 2 bad input (file, parameter), 3 a lockstep time-out, 130 interrupted.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from .bag.reader import BagError
from .bag.writer import BagExistsError
from .core.config import ConfigError, Scenario, load_scenario, resolve, twin_config
from .core.summary import summarize
from .core.twin import NonFiniteStateError, run_monolithic

PAPER_SCENARIOS = ('paper_pi_compensation', 'paper_open_loop')


def share_dir() -> Path:
    """The source tree when running from it, else the installed package's share directory."""
    source = Path(__file__).resolve().parents[1]
    if (source / 'config' / 'twin.yaml').exists():
        return source
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('drill_twin'))
    except (ImportError, LookupError, OSError):
        return source


def default_params_file() -> Path:
    return share_dir() / 'config' / 'twin.yaml'


def scenario_path(arg: str) -> Path:
    p = Path(arg)
    if p.exists() or p.suffix in ('.yaml', '.yml') or '/' in arg:
        return p
    return share_dir() / 'scenarios' / f'{arg}.yaml'


def _load(args: argparse.Namespace) -> tuple[Scenario, dict]:
    scenario = load_scenario(scenario_path(args.scenario))
    params = Path(args.params) if args.params else default_params_file()
    return scenario, resolve(params, scenario)


def cmd_monolithic(args: argparse.Namespace) -> int:
    scenario, records = _load(args)
    t0 = time.perf_counter()
    traj = run_monolithic(twin_config(records))
    wall = time.perf_counter() - t0
    print(f'{scenario.name}: monolithic, {len(traj.t) - 1} steps in {wall:.3f} s wall')
    for line in summarize(traj.t, traj.omega1, traj.omega2).lines():
        print('  ' + line)
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from .launcher import run_scenario
    scenario, records = _load(args)
    name = args.name or scenario.name
    run_dir = Path(args.log_dir) / name
    print(f'{name}: {scenario.description or scenario.name}')
    layout = 'composed in one process' if args.one_process else 'in four processes'
    print(f'  four nodes {layout}, namespace /{args.namespace}, logs in {run_dir}/')
    bag_dir = None if args.no_record else Path(args.bag_dir) / name
    if bag_dir is not None:
        print(f'  recording to {bag_dir}/')
    result = run_scenario(scenario, records, run_dir, namespace=args.namespace,
                          progress=None if args.quiet else sys.stdout, bag_dir=bag_dir, overwrite=args.overwrite,
                          one_process=args.one_process)
    for m in result.messages:
        print(f'  error: {m}' if result.exit_code else f'  {m}', file=sys.stderr if result.exit_code else sys.stdout)
    if result.summary is not None:
        for line in result.summary.lines():
            print('  ' + line)
    print(f'  wall time        {result.wall_s:.2f} s in all; the loop ran at {result.real_time_factor:.1f}x '
          'real time (start-up excluded)')
    _write_csv(run_dir / 'joint_states.csv', result.samples, records)
    return result.exit_code


def _write_csv(path: Path, samples, records) -> None:
    from .core.params import TimingParams
    dt = records['plant'][TimingParams].dt
    with open(path, 'w') as f:
        f.write('t_s,phi2_rad,phi1_rad,omega2_rad_s,omega1_rad_s,t2_applied_Nm,t_lob_Nm\n')
        for row in samples:
            f.write(','.join([f'{row[0] * dt:.9f}'] + [repr(float(v)) for v in row[1:]]) + '\n')


def cmd_paper(args: argparse.Namespace) -> int:
    args.overwrite = True   # the canonical paper runs replace their own bags from a previous call
    worst = 0
    for name in PAPER_SCENARIOS:
        args.scenario, args.name = name, None
        code = cmd_run(args)
        worst = worst or code
        print()
    if worst == 0:
        print('analyse a run: drill-twin analyze bags/paper_pi_compensation; '
              'the full comparison with the paper: drill-twin report')
    return worst


def _window(text: str | None):
    if not text:
        return None
    try:
        lo, hi = (float(x) if x else None for x in text.split(':'))
    except ValueError:
        raise ConfigError(f'--window {text!r}: expected START:END in seconds (either may be empty)') from None
    return lo, hi


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis.analyze import analyze, metric_lines
    bag = Path(args.bag)
    out = Path(args.out) if args.out else Path('results') / (bag.stem if bag.is_file() else bag.name)
    m, pngs = analyze(bag, out, _window(args.window))
    print(f'{bag}: {m["samples"]} samples, {m["duration_s"]:.2f} s')
    for line in metric_lines(m):
        print('  ' + line)
    print(f'  wrote {out / "metrics.json"}, ' + ', '.join(str(p) for p in pngs))
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from .analysis.analyze import compare, compare_table
    bags = [Path(b) for b in args.bags]
    out = Path(args.out)
    ms, pngs = compare(bags, out, _window(args.window))
    names = [b.stem if b.is_file() else b.name for b in bags]
    table = compare_table(names, ms)
    (out / 'compare.md').write_text(table + '\n')
    print(table)
    print(f'wrote {out / "compare.json"}, {out / "compare.md"}, ' + ', '.join(str(p) for p in pngs))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from .analysis.analyze import export_csv
    bag = Path(args.bag)
    out = Path(args.out) if args.out else Path('results') / f'{bag.stem if bag.is_file() else bag.name}.csv'
    print(f'wrote {export_csv(bag, out)}')
    return 0


def cmd_repair(args: argparse.Namespace) -> int:
    from .bag.repair import repair_bag
    r = repair_bag(Path(args.bag))
    print(f'{r.bag_dir}: rebuilt with {r.messages} messages'
          + (f' (the damaged file ended: {r.stopped_at})' if r.stopped_at else ''))
    for topic, n in sorted(r.per_topic.items()):
        print(f'  {topic}: {n}')
    print(f'  the damaged original is kept as {r.bag_dir}/*.mcap.orig')
    return 0


def _sets(items: list[str]) -> dict[str, dict]:
    """--set node.param=value (YAML value) -> {node: {param: value}}."""
    import yaml
    out: dict[str, dict] = {}
    for item in items:
        key, sep, value = item.partition('=')
        node, dot, name = key.partition('.')
        if not sep or not dot or node not in ('friction_compensator', 'controller'):
            raise ConfigError(f'--set {item!r}: expected friction_compensator.NAME=VALUE or controller.NAME=VALUE')
        out.setdefault(node, {})[name] = yaml.safe_load(value)
    return out


def cmd_redrive(args: argparse.Namespace) -> int:
    import numpy as np

    from .analysis.recording import read_recording
    from .launcher import redrive
    bag = Path(args.bag)
    name = args.name or f'{bag.name}_redrive'
    out = Path(args.bag_dir) / name
    code, messages = redrive(bag, out, Path(args.log_dir) / name, _sets(args.set), overwrite=args.overwrite)
    for m in messages:
        print(f'  error: {m}', file=sys.stderr)
    if code != 0:
        return code
    old, new = read_recording(bag)['/torque_command'], read_recording(out)['/torque_command']
    n = min(len(old.t), len(new.t))
    diff = np.abs(old.columns['t2_command'][:n] - new.columns['t2_command'][:n])
    print(f'{out}: {n} torque commands re-computed from the recorded joint_states of {bag}')
    print(f'  largest change of the torque command: {diff.max():.6g} N m (mean {diff.mean():.6g} N m)')
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Run the paper's experiments through the four-process twin, record, analyse, write the report."""
    from .analysis.recording import read_recording
    from .analysis.report import PAPER_RUNS, write_report
    from .launcher import run_scenario
    out = Path(args.out)
    recs, wall = {}, {}
    params = Path(args.params) if args.params else default_params_file()
    for name in PAPER_RUNS:
        scenario = load_scenario(scenario_path(name))
        records = resolve(params, scenario)
        bag = Path(args.bag_dir) / name
        print(f'{name}: four processes, recording to {bag}/')
        result = run_scenario(scenario, records, Path(args.log_dir) / name, namespace=args.namespace,
                              bag_dir=bag, overwrite=True)
        for m in result.messages:
            print(f'  error: {m}', file=sys.stderr)
        if result.exit_code != 0:
            return result.exit_code
        recs[name] = read_recording(bag)
        wall[name] = result.wall_s
    base = twin_config(resolve(params, load_scenario(scenario_path(PAPER_RUNS[2]))))
    report = write_report(recs, out, base, wall)
    print(f'wrote {report} (figures beside it)')
    return 0


def cmd_benchmark(args: argparse.Namespace) -> int:
    from .benchmark import main as bench_main
    return bench_main(quick=args.quick)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='drill-twin', description=__doc__.split('\n')[0])
    sub = p.add_subparsers(dest='command', required=True)

    def scenario_cmd(name: str, help_: str, func) -> argparse.ArgumentParser:
        s = sub.add_parser(name, help=help_)
        s.add_argument('scenario', help='scenario file, or the name of a shipped scenario')
        s.add_argument('--params', help='ROS 2 parameter file (default: the package config/twin.yaml)')
        s.set_defaults(func=func)
        return s

    for s in (scenario_cmd('run', 'run a scenario through the four-process twin', cmd_run),):
        s.add_argument('--name', help='run name (default: the scenario name)')
    r = sub.choices['run']
    paper = sub.add_parser('paper', help="run the paper's experiments through the four-process twin")
    paper.add_argument('--params')
    paper.set_defaults(func=cmd_paper)
    for s in (r, paper):
        s.add_argument('--namespace', default='drill', help='namespace of the twin (default: drill)')
        s.add_argument('--log-dir', default='log/drill_twin', help='where node logs and CSV go')
        s.add_argument('--quiet', action='store_true', help='no progress lines')
        s.add_argument('--bag-dir', default='bags', help='where run bags go: <bag-dir>/<run>/ (default: bags)')
        s.add_argument('--no-record', action='store_true', help='do not record the run')
        s.add_argument('--overwrite', action='store_true', help='replace an existing bag of the same name')
        s.add_argument('--one-process', action='store_true',
                       help='run the four nodes composed in one process (the `twin` executable)')
    scenario_cmd('monolithic', 'run a scenario in this process, without ROS', cmd_monolithic)
    a = sub.add_parser('analyze', help='metrics (printed and JSON) and plots of a recorded run')
    a.add_argument('bag', help='bag directory or .mcap file')
    a.add_argument('--out', help='output directory (default: results/<bag name>)')
    a.add_argument('--window', help='START:END [s] for the late-window metrics (default: the last third)')
    a.set_defaults(func=cmd_analyze)
    c = sub.add_parser('compare', help='overlay runs in one figure and one table')
    c.add_argument('bags', nargs='+')
    c.add_argument('--out', default='results/compare')
    c.add_argument('--window')
    c.set_defaults(func=cmd_compare)
    e = sub.add_parser('export', help='write the signals of a run as CSV')
    e.add_argument('bag')
    e.add_argument('--out', help='CSV file (default: results/<bag name>.csv)')
    e.set_defaults(func=cmd_export)
    rp = sub.add_parser('repair', help='rebuild a bag whose recorder was killed (metadata.yaml and the MCAP summary)')
    rp.add_argument('bag')
    rp.set_defaults(func=cmd_repair)
    rl = sub.add_parser('replay', help='publish a bag back on ROS 2 (as `ros2 run drill_twin replay`)',
                        add_help=False)
    rl.add_argument('rest', nargs=argparse.REMAINDER)
    rl.set_defaults(func=lambda a: __import__('drill_twin.nodes.replay', fromlist=['run']).run(['replay', *a.rest]))
    rep = sub.add_parser('report', help="the paper's experiments through the twin, recorded, analysed, reported")
    rep.add_argument('--out', default='results/paper', help='report directory (default: results/paper)')
    rep.add_argument('--params')
    rep.add_argument('--bag-dir', default='bags')
    rep.add_argument('--log-dir', default='log/drill_twin')
    rep.add_argument('--namespace', default='drill')
    rep.set_defaults(func=cmd_report)
    rd = sub.add_parser('redrive', help="feed a recorded run's joint_states into a live compensator and controller")
    rd.add_argument('bag')
    rd.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                    help='change a parameter of friction_compensator or controller (repeatable)')
    rd.add_argument('--name', help='name of the new bag (default: <bag>_redrive)')
    rd.add_argument('--bag-dir', default='bags')
    rd.add_argument('--log-dir', default='log/drill_twin')
    rd.add_argument('--overwrite', action='store_true')
    rd.set_defaults(func=cmd_redrive)
    b = sub.add_parser('benchmark', help='measure real-time factors')
    b.add_argument('--quick', action='store_true', help='fewer repeats')
    b.set_defaults(func=cmd_benchmark)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--window' in argv[:-1] and argv[argv.index('--window') + 1].startswith('-'):   # argparse: an option
        i = argv.index('--window')
        argv[i:i + 2] = [f'--window={argv[i + 1]}']
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, BagError, BagExistsError) as exc:   # bad input: one line, exit 2
        print(f'drill-twin: error: {exc}', file=sys.stderr)
        return 2
    except NonFiniteStateError as exc:
        print(f'drill-twin: error: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
