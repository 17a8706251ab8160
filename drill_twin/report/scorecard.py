"""A law's scorecard as one page: score.md with its heat maps, cells.csv (one row per cell of the map, over
its seeds) and runs.csv (every run). Written from :mod:`drill_twin.study.score`'s numbers."""
from __future__ import annotations

import csv
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..host.outputs import atomic_path, write_text
from ..analysis.plots import save
from ..study.output import _ticks, cell_text, columns_of
from ..study.score import LATE_SETTLING, CellScore
from ..study.spec import StudySpec


def write_table(rows: list[dict[str, Any]], columns: tuple[str, ...], path: Path) -> Path:
    with atomic_path(path) as tmp, open(tmp, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(columns)
        w.writerows([cell_text(r[c]) for c in columns] for r in rows)
    return path


def heat_map(cells: list[CellScore], name: str, title: str, label: str, path: Path, log: bool = False,
             outline_free: bool = True) -> Path:
    """``name`` of every cell over Omega_ref x T_d (one cell per axis value), cells free on most seeds outlined."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    refs = sorted({c.omega_ref_rad_s for c in cells})
    scales = sorted({c.t_d_scale for c in cells})
    grid = np.full((len(scales), len(refs)), np.nan)
    for c in cells:
        grid[scales.index(c.t_d_scale), refs.index(c.omega_ref_rad_s)] = getattr(c, name)
    fig, ax = plt.subplots(figsize=(7.0, 3.6), constrained_layout=True)
    finite = grid[np.isfinite(grid) & (grid > 0)]
    norm = LogNorm(vmin=max(1.0, float(finite.min())), vmax=max(10.0, float(finite.max()))) if log and finite.size \
        else None
    image = ax.pcolormesh(np.arange(len(refs) + 1) - 0.5, np.arange(len(scales) + 1) - 0.5, grid, cmap='magma_r',
                          norm=norm, edgecolors='0.85', linewidth=0.3)
    if outline_free:
        for c in cells:
            if c.free_seeds * 2 > c.seeds:
                j, i = refs.index(c.omega_ref_rad_s), scales.index(c.t_d_scale)
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1.0, 1.0, fill=False, edgecolor='tab:green',
                                           linewidth=1.2,
                                           label='stick-slip free on most seeds' if not ax.patches else None))
        if ax.patches:
            ax.legend(loc='upper right', fontsize=8, framealpha=0.9)
    _ticks(ax.set_xticks, ax.set_xticklabels, refs)
    _ticks(ax.set_yticks, ax.set_yticklabels, scales)
    ax.set_xlabel('Ω_ref [rad/s]')
    ax.set_ylabel('T_d / nominal 500 N m [-]')
    ax.set_title(title, fontsize=10)
    fig.colorbar(image, ax=ax, label=label)
    return save(fig, path, layout=False)


def page(law: str, compensator: str, spec: StudySpec, head: dict[str, Any], figures: list[Path]) -> str:
    seeds = ', '.join(map(str, head['seeds']))
    lines = [
        f'# Scorecard: {law} (compensator {compensator})', '',
        f"The standard map: Ω_ref {min(spec.omega_ref):g}–{max(spec.omega_ref):g} rad/s ({len(spec.omega_ref)} values) "
        f"× T_d {min(spec.t_d_scale):g}–{max(spec.t_d_scale):g} × nominal ({len(spec.t_d_scale)} values), "
        f'{spec.duration_s:g} s a run, noise on (σ Ω2 {spec.sigma_omega2:g} rad/s, σ T2 {spec.sigma_t2:g} N m a '
        f"sample at {spec.rate_hz:g} Hz), noise seeds {seeds}: {head['cells']} cells × {len(head['seeds'])} seeds. "
        f"Metrics over the last {head['window_s']:g} s of each run.", '',
        '| measure | value |', '|---|---|',
        f"| stick-slip free cells, median over seeds | {head['free_median']:g} of {head['cells']} |",
        f"| stick-slip free cells, worst seed | {head['free_worst']} of {head['cells']} |",
        f"| free on most seeds but settling only after {LATE_SETTLING:.0%} of the run | {head['free_late']} |",
        f"| Ω1 std ÷ information bound, median over the {head['fed_cells']} cells where the rock feeds the bit "
        f"(each cell: median over seeds) | {head['ratio_median']:.3g} |",
        f"| the same, worst of those cells | {head['ratio_worst']:.3g} |",
        f"| of those cells, within 1.3× the bound | {head['within_1_3']} of {head['fed_cells']} |",
        f"| Ω1 std ÷ the bound of a {spec.duration_s:g} s run on the seed's own noise, median over those cells | "
        f"{head['finite_ratio_median']:.3g} |",
        f"| the same, worst of those cells | {head['finite_ratio_worst']:.3g} |",
        f"| of those cells, within 1.3× the bound of the run | {head['finite_within_1_3']} of {head['finite_cells']} |",
        f"| of those cells, the late mean of Ω1 more than 5 % off Ω_ref on most seeds (a ratio there is of a bit "
        f"held at another speed) | {head['off_setpoint']} |",
        f"| settling time at Ω_ref 10 rad/s, nominal rock (median over seeds) | {head['settling_at_10_s']:.3g} s |",
        f"| peak \\|T2\\| over the map | {head['peak_t2_N_m']:.0f} N m |",
        f"| time with the command at its torque limit (mean share of the late window) | "
        f"{100 * head['t2_at_limit_fraction']:.2g} % |", '',
        'The information bound (drill_twin/study/noise_floor.py) is the std of Ω1 that no controller measuring the '
        'noisy table speed can beat at that operating point. It is far from zero only where the rock feeds energy '
        'into the bit (C1 + dT_lob/dΩ1 < 0: low speed), so the ratios above count those cells. Where the rock '
        'damps the bit the table speed tells the bit speed almost exactly and the bound is nearly zero (1e-6 '
        'rad/s at 10 rad/s): there the ratio (in cells.csv and the heat map) measures how much sensor noise a '
        'law passes to the bit, not how close it is to a limit.', '',
        'The bound of the run (drill_twin/study/finite_bound.py) is the same limit for a run of this length: the '
        'error of the best estimate that starts measuring at t = 0, already at the operating point, knowing the '
        "friction slope but not the rock's torque, on each seed's own noise. Where the string's mode is nearly "
        'undamped (about 3 rad/s and above: a time constant of minutes) no estimate converges in one run; where '
        'that mode is stable (3.5 rad/s and above) the steady-state bound is all but zero (its 1e-6 rad/s is the '
        "bound filter's numerical floor) and the ratio to it says nothing. At low speed, where the bit is unstable "
        'and the estimate converges in seconds, the two agree. Both are yardsticks of a linearised string.', '']
    lines += [f'![{p.stem}]({p.name})' for p in figures]
    lines += ['', 'Per cell: `cells.csv`; every run: `runs.csv`.']
    return '\n'.join(lines) + '\n'


def write_card(out: Path, law: str, compensator: str, spec: StudySpec, rows: list[dict[str, Any]],
               cells: list[CellScore], head: dict[str, Any]) -> list[Path]:
    """Every file of the card into the directory ``out`` (made by the caller); figures in the format of
    :func:`drill_twin.analysis.style.figure_options`."""
    figures = [
        heat_map(cells, 'ratio_to_bound', f'{law}: Ω1 std ÷ information bound (median over seeds)',
                 'ratio [-] (log scale)', out / 'ratio_to_bound.png', log=True),
        heat_map(cells, 'ratio_to_finite_bound', f'{law}: Ω1 std ÷ the bound of the run (median over seeds)',
                 'ratio [-] (log scale)', out / 'ratio_to_finite_bound.png', log=True),
        heat_map(cells, 'free_seeds', f'{law}: seeds on which the cell is stick-slip free (of {cells[0].seeds})',
                 'seeds [-]', out / 'free_seeds.png', outline_free=False)]
    written = [write_table([asdict(c) for c in cells], tuple(f.name for f in fields(CellScore)), out / 'cells.csv'),
               write_table(rows, columns_of(rows), out / 'runs.csv'), *figures]
    written.append(write_text(out / 'score.md', page(law, compensator, spec, head, figures)))
    return written
