"""``drill-twin study SPEC.yaml``: run a study's grid and write its table and maps."""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..core.errors import ConfigError

if TYPE_CHECKING:
    from .spec import StudySpec
# the rest is imported where it is used: the CLI builds this verb's parser without loading the model


def run_study(spec: StudySpec, scheduler: Any = None, workers: int | None = None,
              progress: bool = False) -> list[dict[str, Any]]:
    """Every cell's row, in cell order: on a Dask cluster when ``scheduler`` is given, else locally."""
    from .runner import Bar, run_dask, run_local
    bar = Bar(spec.name) if progress else None
    cells = spec.cells()
    if scheduler is not None:
        return run_dask(spec, cells, scheduler, bar)
    return run_local(spec, cells, workers, bar)


def where_to_run(workers: int | None, scheduler: str | None) -> int:
    """The local worker count (checked), and the scheduler's address checked if one is given."""
    from ..host.preflight import check_workers
    from .runner import check_scheduler
    count = check_workers(workers)
    if scheduler is not None:
        try:
            check_scheduler(scheduler)
        except ValueError as exc:
            raise ConfigError(f'--scheduler {exc}') from None
    return count


def summary(rows: list[dict[str, Any]]) -> list[str]:
    """Per controller and compensator: how many cells are stick-slip free, and failed runs."""
    free, total = Counter(), Counter()
    for r in rows:
        key = (r['controller'], r['compensator'])
        total[key] += 1
        free[key] += bool(r['stick_slip_free'])
    lines = [f'  {c:<12} {comp:<9} stick-slip free in {free[(c, comp)]:>5} of {total[(c, comp)]:>5} cells'
             for c, comp in total]
    failed = sum(1 for r in rows if r['error'])
    if failed:
        lines.append(f'  {failed} cell(s) failed (see the error column)')
    return lines


def with_sets(spec: StudySpec, items: list[str]) -> StudySpec:
    """The spec with each --set device.param=value as a parameter axis of one value (replacing an axis of
    the same parameter)."""
    from ..host.preflight import parse_sets
    from .spec import parameter_axes
    sets = parse_sets(items)
    if not sets:
        return spec
    fixed = {f'{node}.{name}': [value] for node, values in sets.items() for name, value in values.items()}
    kept = tuple((k, v) for k, v in spec.parameters if k not in fixed)
    return replace(spec, parameters=kept + parameter_axes('--set ', fixed))


def check_cells(spec: StudySpec) -> None:
    """Every cell's configuration built before any runs: a combination of axis values a record refuses as a
    whole (torque_min above torque_max) is a SpecError naming it, not a failed cell at the end."""
    from .cells import cell_config
    from .spec import SpecError
    seen = set()
    for cell in spec.cells():
        key = (cell.controller, cell.compensator, cell.parameters)
        if key not in seen:
            seen.add(key)
            try:
                cell_config(spec, cell)
            except ConfigError as exc:
                raise SpecError(f'study {spec.name}: cell {cell.index} ({cell.controller}, '
                                f"{', '.join(f'{k}={v}' for k, v in cell.parameters)}): {exc}") from None


def cmd_study(args: argparse.Namespace) -> int:
    from ..analysis.style import figure_options
    from ..host.outputs import StagedDir
    from .output import heat_maps, write_csv, write_parquet
    from .runner import StudyInterrupted
    from .spec import load
    spec = with_sets(load(Path(args.spec)), getattr(args, 'set', None) or [])
    check_cells(spec)
    out = Path(args.out or f'results/studies/{spec.name}')
    partial_out = out.with_name(f'{out.name}.partial')   # where the finished cells of an interrupted study go
    inputs = (Path(args.spec),)
    staged, partial = StagedDir(out, True, inputs, '--out'), StagedDir(partial_out, True, inputs, '--out')
    workers = where_to_run(args.workers, args.scheduler)
    where = f'the Dask cluster at {args.scheduler}' if args.scheduler else f'{workers} local process(es)'
    print(f'{spec.name}: {spec.size} cells of {spec.duration_s:g} s on {where}', file=sys.stderr)
    start = time.monotonic()
    try:
        rows = run_study(spec, args.scheduler, workers, progress=not args.quiet)
    except StudyInterrupted as exc:   # the finished cells, in a directory of their own named partial
        with partial as d:
            write_csv(exc.rows, d / 'cells.csv')
            write_parquet(exc.rows, d / 'cells.parquet')
        print(f'\ninterrupted: {len(exc.rows)} of {spec.size} cells finished, written to {partial_out}/ '
              f'({out}/ is unchanged)', file=sys.stderr)
        return 130
    except (OSError, TimeoutError, ValueError) as exc:   # a scheduler that cannot be reached or parsed
        if not args.scheduler:
            raise
        raise ConfigError(f'--scheduler {args.scheduler}: {type(exc).__name__}: {exc}') from None
    elapsed = time.monotonic() - start
    try:
        with staged as d:
            written = [write_csv(rows, d / 'cells.csv'), write_parquet(rows, d / 'cells.parquet')]
            if not args.no_plots:
                with figure_options(getattr(args, 'format', None), getattr(args, 'dpi', None)):
                    written += heat_maps(rows, d, noise_seed=spec.noise_seed)
    except KeyboardInterrupt:
        print(f'\ninterrupted while writing the results: nothing written ({out}/ is unchanged)', file=sys.stderr)
        return 130
    print(f'{len(rows)} cells in {elapsed:.1f} s', *summary(rows), sep='\n')
    for p in written:
        print(f'  wrote {out / p.name}')
    return 1 if any(r['error'] for r in rows) else 0


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'{value} is not a positive number of processes')
    return value


def add_parser(sub: Any) -> None:
    s = sub.add_parser('study', help='run a grid of monolithic cells (local cores or a Dask cluster)',
                       description='Run a study: every cell of the grid in SPEC through the monolithic loop; '
                                   'writes cells.csv, cells.parquet and heat maps. Example: drill-twin study '
                                   'studies/surface_control.yaml --scheduler tcp://10.0.0.5:8786')
    s.add_argument('spec', help='study spec (YAML): see studies/*.yaml')
    s.add_argument('--out', help='output directory (default: results/studies/<name>)')
    s.add_argument('--workers', type=_positive, help='local processes (default: one per core; at most 4 per core)')
    s.add_argument('--scheduler', help='address of a Dask scheduler, e.g. tcp://host:8786 (default: local cores)')
    s.add_argument('--no-plots', action='store_true', help='table only, no heat maps')
    s.add_argument('--quiet', action='store_true', help='no progress bar')
    s.set_defaults(func=cmd_study)
