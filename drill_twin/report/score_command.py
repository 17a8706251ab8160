"""``drill-twin score NAME``: a law's scorecard on the standard map, over several noise seeds."""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..core.errors import ConfigError
from ..core.modes import COMPENSATOR_MODES, CONTROLLER_MODES, SCORE_SEEDS

STANDARD_MAP = 'studies/surface_control.yaml'


def _seeds(text: str) -> tuple[int, ...]:
    try:
        seeds = tuple(int(v) for v in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r}: expected seeds as integers, e.g. 1,2,3,4,5') from None
    if len(seeds) < 1 or len(set(seeds)) != len(seeds) or min(seeds) < 0 or max(seeds) >= 2**31:
        raise argparse.ArgumentTypeError(f'{text!r}: expected distinct seeds from 0 to 2^31 - 1')
    return seeds


def cmd_score(args: argparse.Namespace) -> int:
    from ..analysis.style import figure_options
    from ..core.paths import share_dir
    from ..core.plugins import installed
    from ..core.yaml_file import unknown_name
    from ..host.outputs import StagedDir
    from ..study.command import run_study, where_to_run
    from ..study.runner import StudyInterrupted
    from ..study.score import run_seeds, score, scored_spec, summary
    from ..study.spec import load
    from .scorecard import write_card
    laws = (*CONTROLLER_MODES, *installed())
    unknown = unknown_name([args.law], laws, 'law')
    if unknown is not None:
        raise ConfigError(f'score: {unknown}')
    map_file = Path(args.map) if args.map else share_dir() / STANDARD_MAP
    spec = scored_spec(load(map_file), args.law, args.compensator)
    if args.omega_ref:
        spec = replace(spec, omega_ref=tuple(float(v) for v in args.omega_ref.split(',')))
    out = Path(args.out or f'results/score/{args.law}')
    staged = StagedDir(out, True, (map_file,), '--out')
    workers = where_to_run(args.workers, args.scheduler)
    print(f'score {args.law}: {spec.size} cells × {len(args.seeds)} seeds of {spec.duration_s:g} s', file=sys.stderr)
    start = time.monotonic()
    try:
        rows = run_seeds(spec, args.seeds, lambda s: run_study(s, args.scheduler, workers))
    except StudyInterrupted:
        print(f'\ninterrupted: nothing written ({out}/ is unchanged)', file=sys.stderr)
        return 130
    cells = score(spec, rows)
    head = summary(spec, rows, cells)
    elapsed = time.monotonic() - start
    with figure_options(args.format, args.dpi), staged as d:
        written = write_card(d, args.law, args.compensator, spec, rows, cells, head)
    print(f"{len(rows)} runs in {elapsed:.1f} s: free cells median {head['free_median']:g}, worst "
          f"{head['free_worst']} of {head['cells']}; Ω1 std ÷ bound median {head['ratio_median']:.3g}")
    for p in written:
        print(f'  wrote {out / p.name}')
    return 1 if any(r['error'] for r in rows) else 0


def add_parser(sub: Any) -> None:
    s = sub.add_parser('score', help="a law's scorecard: the standard map over noise seeds, against the "
                                     'information bound',
                       description='Run the standard map (Omega_ref 0.5-15 rad/s x T_d 0.7-1.3 x nominal, noise on) '
                                   'with LAW on several noise seeds and write one page: free cells (median and '
                                   'worst over seeds), Omega1 std over the information bound per cell, settling, '
                                   'torque, observer errors, heat maps.')
    s.add_argument('law', help=f"a controller mode ({', '.join(CONTROLLER_MODES)}) or an installed plugin")
    s.add_argument('--compensator', choices=COMPENSATOR_MODES, default='observer',
                   help='where the friction estimate comes from (default: observer, surface only)')
    s.add_argument('--seeds', type=_seeds, default=SCORE_SEEDS,
                   help=f"noise seeds, comma separated (default: {','.join(map(str, SCORE_SEEDS))})")
    s.add_argument('--map', help=f'the study spec whose Omega_ref x T_d grid is the map (default: {STANDARD_MAP})')
    s.add_argument('--omega-ref', help='Omega_ref values [rad/s], comma separated, instead of the map\'s')
    s.add_argument('--out', help='output directory (default: results/score/<law>)')
    s.add_argument('--workers', type=int, help='local processes (default: one per core)')
    s.add_argument('--scheduler', help='address of a Dask scheduler (default: local cores)')
    s.set_defaults(func=cmd_score)
