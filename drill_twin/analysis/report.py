"""The paper reproduced: its experiments through the twin, figures like its Figs. 5-7, a stick-slip
map over the setpoint, and a plain account of what matches and what does not."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..core.params import SetpointParams
from ..core.summary import STUCK_SPEED
from ..core.twin import TwinConfig, run_monolithic
from .analyze import _fmt, compare_table, metrics_of
from .plots import plot_map, plot_signal
from .recording import Recording

PAPER_RUNS = ('paper_open_loop', 'paper_pi_only', 'paper_pi_compensation', 'paper_printed_sign')
OPEN_LOOP, PAPER_PI = 'open loop', "paper's PI + compensation"
CREEP_MAX = 1.0   # [rad/s] a bit that never exceeds this in the late window creeps rather than slips
PAPER_TABLE_SETTLING_S = 25.0   # seed, Section 5: "time response of about 25s"


def stick_slip_map(base: TwinConfig, omega_refs: np.ndarray, seconds: float = 120.0) -> dict[str, tuple]:
    """Late-window (last third) min/max of Omega1 and whether the bit stops, per setpoint, for the open
    loop and the paper's controller; monolithic runs of the same loop the nodes run."""
    out = {}
    for label, ctrl in ((OPEN_LOOP, replace(base.controller, mode='open_loop')),
                        (PAPER_PI, replace(base.controller, mode='pi'))):
        lo, hi, stuck = [], [], []
        for ref in omega_refs:
            cfg = replace(base, controller=ctrl, setpoint=SetpointParams(setpoint_values=(float(ref),)),
                          timing=replace(base.timing, clock_mode='lockstep', duration_s=seconds))
            tr = run_monolithic(cfg)
            late = tr.t >= seconds * 2.0 / 3.0
            w = tr.omega1[late]
            lo.append(w.min())
            hi.append(w.max())
            stuck.append(bool((np.abs(w) < STUCK_SPEED).any() and w.max() > CREEP_MAX))
        out[label] = (np.array(lo), np.array(hi), np.array(stuck))
    return out


def _status(lo: float, hi: float, slips: bool) -> str:
    return ' stick-slip' if slips else (' creeps' if hi < CREEP_MAX else '')


def _ranges(refs: np.ndarray, flags: np.ndarray) -> str:
    sel = [f'{r:g}' for r, f in zip(refs, flags) if f]
    return ', '.join(sel) + ' rad/s' if sel else 'none'


def write_report(recs: dict[str, Recording], out_dir: Path, base: TwinConfig, wall: dict[str, float]) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    m = {name: metrics_of(rec) for name, rec in recs.items()}
    figs = {
        'fig5': plot_signal([recs['paper_open_loop']], 'omega1', out_dir / 'fig5_bit_speed_open_loop.png',
                            'Fig. 5: bit speed without the controller (T2 = C2 Ω_ref)', 'Ω1 [rad/s]'),
        'fig6': plot_signal([recs['paper_pi_compensation']], 'omega2', out_dir / 'fig6_table_speed_closed_loop.png',
                            'Fig. 6: table speed, PI + friction compensation', 'Ω2 [rad/s]'),
        'fig7': plot_signal([recs['paper_pi_compensation']], 'omega1', out_dir / 'fig7_bit_speed_closed_loop.png',
                            'Fig. 7: bit speed, PI + friction compensation', 'Ω1 [rad/s]'),
        'all': plot_signal([recs[n] for n in PAPER_RUNS], 'omega1', out_dir / 'all_bit_speed.png',
                           'Bit speed, all four runs', 'Ω1 [rad/s]'),
    }
    refs = np.arange(1.0, 16.0)
    smap = stick_slip_map(base, refs)
    figs['map'] = plot_map(refs, smap, out_dir / 'stick_slip_map.png')
    ol, pi, pc, ps = (m[n] for n in PAPER_RUNS)
    table_settle = pc['table_speed']['settling_time_5pct_s']
    bit_settle = pc['bit_speed']['settling_time_5pct_s']
    lines = [
        '# drill_twin: the paper reproduced',
        '',
        'Abdulgalil & Siguerdidjane (IFAC 2004): step to Ω_ref = 10 rad/s at t = 0, 60 s, k_p = 2, k_i = 9,',
        'Table 1 parameters. Each run below went through the four-process twin (plant, top_drive,',
        'friction_compensator, controller as separate ROS 2 processes, lockstep at 100 Hz) and was recorded',
        'to a rosbag2 MCAP bag; the numbers are read from the bags. Late window = the last 20 s.',
        '',
        compare_table(list(PAPER_RUNS), [m[n] for n in PAPER_RUNS]),
        '',
        f"Wall time per run (four processes, recording included): "
        + ', '.join(f'{n} {wall[n]:.1f} s' for n in PAPER_RUNS) + '.',
        '',
        '## Figures',
        '',
        f'![Fig. 5]({figs["fig5"].name})',
        f'![Fig. 6]({figs["fig6"].name})',
        f'![Fig. 7]({figs["fig7"].name})',
        f'![all runs]({figs["all"].name})',
        '',
        '## What matches the paper',
        '',
        f"- Fig. 5 (no controller, T2 = C2 Ω_ref): the bit oscillates and cannot reach the setpoint; over the "
        f"late window Ω1 averages {_fmt(ol['bit_speed']['final_mean'])} rad/s "
        f"(steady-state error {_fmt(ol['bit_speed']['steady_state_error'])} rad/s) and swings between "
        f"{_fmt(ol['bit_speed']['min'])} and {_fmt(ol['bit_speed']['max'])} rad/s. At an equilibrium "
        'C2 (Ω_ref − Ω2) = k φ > 0, so the open loop always falls short.',
        f"- Fig. 6, roughly: the table speed rises to the setpoint region with a 5 % settling time of "
        f"{_fmt(table_settle)} s (PI alone: {_fmt(pi['table_speed']['settling_time_5pct_s'])} s) against the "
        f"paper's 'about {PAPER_TABLE_SETTLING_S:g} s' (rise time {_fmt(pc['table_speed']['rise_time_s'])} s, "
        f"overshoot {_fmt(100 * pc['table_speed']['overshoot'])} %); it still ripples by "
        f"±{_fmt(0.5 * (pc['table_speed']['max'] - pc['table_speed']['min']))} rad/s with the string mode.",
        '- The model facts hold (eigenfrequency √(k/J1) = 1.1246 rad/s, T_lob peak 986.0 N m at 0.472 rad/s): '
        'see test/test_model_facts.py.',
        '',
        '## What does not match',
        '',
        f"- Fig. 7 claims the bit reaches 10 rad/s 'without much oscillation' with the table's settling time. "
        f"With the printed equations it does not: over the late window Ω1 still swings between "
        f"{_fmt(pc['bit_speed']['min'])} and {_fmt(pc['bit_speed']['max'])} rad/s (stick-slip severity "
        f"{_fmt(pc['stick_slip_severity'])}, twist oscillating ±{_fmt(pc['twist']['amplitude_rad'])} rad), and its "
        f"5 % settling time is {_fmt(bit_settle)} s{' (not within the run)' if not math.isfinite(bit_settle) else ''}. "
        'k_p = 2 and k_i = 9 are tiny next to C2 = 425 N m s/rad, and the string mode (1.12 rad/s) is barely '
        'damped (C1 = 0.5). The twin shows what the equations give; the plant was not tuned to the figure.',
        f"- The compensation changes little at 10 rad/s: PI alone swings {_fmt(pi['bit_speed']['min'])} to "
        f"{_fmt(pi['bit_speed']['max'])} rad/s, PI + compensation {_fmt(pc['bit_speed']['min'])} to "
        f"{_fmt(pc['bit_speed']['max'])} rad/s; T_lob(10 rad/s) ≈ 499 N m is nearly constant there, so the "
        'compensation acts as a torque offset.',
        f"- The sign of e: the paper prints e = Ω1 − Ω_ref. Run as printed (paper_printed_sign), the loop is "
        f"positive feedback: the bit ends at a late mean of {_fmt(ps['bit_speed']['final_mean'])} rad/s "
        f"(min {_fmt(ps['bit_speed']['min'])}), {_fmt(ps['bit_speed']['steady_state_error'])} rad/s below the "
        f"setpoint, against {_fmt(pc['bit_speed']['final_mean'])} rad/s with e = Ω_ref − Ω1, the sign the twin "
        'uses by default.',
        '',
        '## Where the bit falls into stick-slip',
        '',
        f'![map]({figs["map"].name})',
        '',
        'Monolithic runs (the same discrete-time loop the nodes execute, tested equal) of 120 s per setpoint; '
        'late window = last 40 s.',
        '',
        '| Ω_ref [rad/s] | ' + ' | '.join(f'{r:g}' for r in refs) + ' |',
        '|---|' + '---|' * len(refs),
    ]
    for label, (lo, hi, stuck) in smap.items():
        lines.append(f'| {label}: Ω1 min..max | ' + ' | '.join(
            f"{a:.2f}..{b:.2f}{_status(a, b, s)}" for a, b, s in zip(lo, hi, stuck)) + ' |')
    lines += ['',
              f"- open loop: stick-slip at Ω_ref = {_ranges(refs, smap[OPEN_LOOP][2])}.",
              f"- the paper's PI + compensation: stick-slip at Ω_ref = {_ranges(refs, smap[PAPER_PI][2])}.",
              '- "stick-slip": the bit stops (|Ω1| < 0.1 rad/s) and spins up again (above 1 rad/s) in the late '
              'window. "creeps": in open loop below about 2.3 rad/s, T2 = C2 Ω_ref stays under the friction peak '
              '(986 N m), so the bit never breaks free and only turns slowly (under 0.2 rad/s).',
              '']
    report = out_dir / 'report.md'
    report.write_text('\n'.join(lines))
    return report
