"""The verbs of ``drill-twin``: each takes the parsed arguments and returns an exit code."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..core.config import ConfigError, load_scenario, resolve, twin_config
from ..core.paths import default_params_file, scenario_path
from ..core.wiring import TWIN
from ..host.numbered import numbered_names
from ..host.outputs import StagedDir, bag_dir_of, check_dir, check_file, check_name, check_namespace, write_text
from ..host.preflight import check_ros_environment, parse_sets
from ..analysis.style import figure_options
from .run_verbs import check_log_dir


def _window(text: str | None):
    if not text:
        return None
    try:
        lo, hi = (float(x) if x else None for x in text.split(':'))
    except ValueError:
        raise ConfigError(f'--window {text!r}: expected START:END in seconds (either may be empty)') from None
    return lo, hi


def cmd_analyze(args: argparse.Namespace) -> int:
    from ..analysis.analyze import analyze, metric_lines
    bag = Path(args.bag)
    out = Path(args.out) if args.out else Path('results') / (bag.stem if bag.is_file() else bag.name)
    window = _window(args.window)
    name = bag.stem if bag.is_file() else Path(os.path.abspath(bag)).name
    fmt = getattr(args, 'format', None) or 'png'
    with figure_options(fmt, getattr(args, 'dpi', None)), \
            StagedDir(out, True, (bag_dir_of(bag),), '--out', ('metrics.json', f'{name}.{fmt}', f'{name}_phase.{fmt}')) \
            as staging:
        m, pngs = analyze(bag, staging, window)
    print(f'{bag}: {m["samples"]} samples, {m["duration_s"]:.2f} s')
    for line in m['incomplete']:
        print(f'  warning: {line}', file=sys.stderr)
    for line in metric_lines(m):
        print('  ' + line)
    print(f'  wrote {out / "metrics.json"}, ' + ', '.join(str(out / p.name) for p in pngs))
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from ..analysis.analyze import compare, compare_table
    bags = [Path(b) for b in args.bags]
    out = Path(args.out)
    window = _window(args.window)
    with figure_options(getattr(args, 'format', None), getattr(args, 'dpi', None)), \
            StagedDir(out, True, [bag_dir_of(b) for b in bags], '--out') as staging:
        ms, pngs = compare(bags, staging, window)
        names = [b.stem if b.is_file() else b.name for b in bags]
        table = compare_table(names, ms)
        write_text(staging / 'compare.md', table + '\n')
    for bag, m in zip(bags, ms):
        for line in m['incomplete']:
            print(f'warning: {bag}: {line}', file=sys.stderr)
    print(table)
    print(f'wrote {out / "compare.json"}, {out / "compare.md"}, ' + ', '.join(str(out / p.name) for p in pngs))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from ..data import export
    bag = Path(args.bag)
    fmt = args.format or ('parquet' if args.out and args.out.endswith('.parquet') else 'csv')
    out = Path(args.out) if args.out else EXPORT_DIR / f'{bag.stem if bag.is_file() else bag.name}.{fmt}'
    if out.suffix in ('.csv', '.parquet') and out.suffix != f'.{fmt}':
        raise ConfigError(f'--out {out} with --format {fmt}: the name says {out.suffix[1:]}; make them agree')
    check_file(out, (bag_dir_of(bag),))
    print(f'wrote {export(bag, out, fmt)}')
    return 0


EXPORT_DIR = Path('results') / 'export'   # export's default: apart from analyze's results/<bag>/ directories


def cmd_repair(args: argparse.Namespace) -> int:
    from ..bag.repair import repair_bag
    r = repair_bag(Path(args.bag))
    print(f'{r.bag_dir}: rebuilt with {r.messages} messages'
          + (f' (the damaged file ended: {r.stopped_at})' if r.stopped_at else ''))
    for topic, n in sorted(r.per_topic.items()):
        print(f'  {topic}: {n}')
    print(f'  the damaged original is kept as {r.bag_dir}/*.mcap.orig')
    return 0


def cmd_redrive(args: argparse.Namespace) -> int:
    import numpy as np

    from ..analysis.recording import read_recording
    from ..processes.redrive import redrive
    bag = Path(args.bag)
    asked = check_name(args.name) if args.name else check_name(f'{bag_dir_of(bag).resolve().name}_redrive', 'bag')
    name = numbered_names([Path(args.bag_dir)], [asked], args.overwrite)[0]
    out = Path(args.bag_dir) / name
    sets = parse_sets(args.set, (TWIN.roles.estimator, TWIN.roles.controller), why='a re-drive feeds recorded '
                      'joint_states to the compensator and the controller:')
    if name != asked:
        print(f'{Path(args.bag_dir) / asked}/ exists: this re-drive is {name} (--overwrite replaces the old one)')
    run_dir = check_log_dir(Path(args.log_dir) / name)
    check_ros_environment()
    code, messages = redrive(bag, out, run_dir, sets, overwrite=args.overwrite)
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
    from ..analysis.recording import read_recording
    from ..report.report import PAPER_RUNS, study_results, write_report
    from ..processes.launcher import run_scenario
    from ..bag.writer import prepare_bag_dir_check
    recs, wall = {}, {}
    params = Path(args.params) if args.params else default_params_file()
    namespace = check_namespace(args.namespace)
    names = numbered_names([Path(args.bag_dir)], PAPER_RUNS, args.overwrite)
    out = Path(args.out)   # an explicit result directory, as analyze's and compare's: replaced when it is ours
    runs = {name: (load_scenario(scenario_path(name)), Path(args.bag_dir) / numbered)
            for name, numbered in zip(PAPER_RUNS, names)}
    inputs = (params, *(scenario_path(n) for n in PAPER_RUNS))
    string = study_results(args.string_study, args.string_tuned)   # refused now if not there, before any run
    check_dir(out, inputs + tuple(bag for _, bag in runs.values()), '--out')   # every output, before any run
    for name, (_, bag) in runs.items():
        prepare_bag_dir_check(bag, args.overwrite, inputs)
        check_log_dir(Path(args.log_dir) / bag.name)
    check_ros_environment()
    for name, (scenario, bag) in runs.items():
        records = resolve(params, scenario)
        print(f'{name}: four processes, recording to {bag}/')
        result = run_scenario(scenario, records, Path(args.log_dir) / bag.name, namespace=namespace,
                              bag_dir=bag, overwrite=args.overwrite, inputs=inputs)
        for m in result.messages:
            print(f'  error: {m}' if result.exit_code else f'  {m}', file=sys.stderr if result.exit_code else sys.stdout)
        if result.exit_code != 0:
            return result.exit_code
        recs[name] = read_recording(bag)
        wall[name] = result.wall_s
    base = twin_config(resolve(params, load_scenario(scenario_path(PAPER_RUNS[2]))))
    print('report: monolithic runs for the stick-slip map and the printed sign over 400 s, then the '
          'surface-control study (progress below)', flush=True)
    with figure_options(getattr(args, 'format', None), getattr(args, 'dpi', None)), \
            StagedDir(out, True, inputs, '--out') as staging:
        write_report(recs, staging, base, wall, progress=True, **string)
    print(f'wrote {out / "report.md"} (figures beside it)')
    return 0


def cmd_benchmark(args: argparse.Namespace) -> int:
    from ..bench.benchmark import main as bench_main
    check_ros_environment()
    return bench_main(quick=args.quick)


def cmd_soak(args: argparse.Namespace) -> int:
    from ..bench.soak import main as soak_main
    if args.runs < 1 or args.hogs < 0 or not 0 < args.duration <= 3600:
        print('drill-twin soak: --runs >= 1, --hogs >= 0 and 0 < --duration <= 3600 expected', file=sys.stderr)
        return 2
    if args.keep:
        check_dir(Path(args.keep), (), '--keep', overwrite=False)
    check_ros_environment()
    return soak_main(args.runs, args.hogs, args.duration, Path(args.keep) if args.keep else None)


def cmd_devices(args: argparse.Namespace) -> int:
    from ..core.plugins import listing
    print('\n'.join(listing()))
    return 0
