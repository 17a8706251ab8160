"""analyze / compare / export: a bag in, metrics (JSON), plots (PNG) and CSV out."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from .metrics import run_metrics
from .plots import plot_run, plot_signal
from .recording import Recording, read_recording


def metrics_of(rec: Recording, window: tuple[float | None, float | None] | None = None) -> dict:
    js = rec.joint_states
    c = js.columns
    ref = rec.reference_at_joint_states()
    return {'bag': str(rec.path), 'samples': int(len(js.t)), 'duration_s': float(js.t[-1] - js.t[0]),
            **run_metrics(js.t, c['omega1'], c['omega2'], ref, c['t2_applied'], c['phi2'] - c['phi1'], window)}


def _clean(value):
    """JSON without NaN: not-reached times become null."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return 'n/a'
    return f'{v:.4g}' if isinstance(v, float) else str(v)


def _secs(v) -> str:
    s = _fmt(v)
    return s if s == 'n/a' else f'{s} s'


def metric_lines(m: dict) -> list[str]:
    b, t = m['bit_speed'], m['table_speed']
    return [
        f"window                 {m['window_s'][0]:.2f} .. {m['window_s'][1]:.2f} s",
        f"stick-slip severity    {_fmt(m['stick_slip_severity'])}  ((max-min)/(2 mean) of Omega1)",
        f"time stuck             {100 * m['stuck_fraction']:.1f} % (|Omega1| < {m['stuck_threshold_rad_s']} rad/s)",
        f"bit   Omega1           mean {_fmt(b['final_mean'])} rad/s, min {_fmt(b['min'])}, max {_fmt(b['max'])}; "
        f"rise {_secs(b['rise_time_s'])}, 5 % settling {_secs(b['settling_time_5pct_s'])}, "
        f"overshoot {_fmt(100 * b['overshoot'])} %, steady-state error {_fmt(b['steady_state_error'])} rad/s",
        f"table Omega2           mean {_fmt(t['final_mean'])} rad/s; rise {_secs(t['rise_time_s'])}, "
        f"5 % settling {_secs(t['settling_time_5pct_s'])}, overshoot {_fmt(100 * t['overshoot'])} %, "
        f"steady-state error {_fmt(t['steady_state_error'])} rad/s",
        f"table torque T2        peak {_fmt(m['table_torque']['peak_abs_Nm'])} N m, "
        f"oscillation amplitude {_fmt(m['table_torque']['amplitude_Nm'])} N m",
        f"twist phi2 - phi1      peak {_fmt(m['twist']['peak_abs_rad'])} rad, "
        f"oscillation amplitude {_fmt(m['twist']['amplitude_rad'])} rad",
    ]


def analyze(bag: Path, out_dir: Path, window=None) -> tuple[dict, list[Path]]:
    rec = read_recording(bag)
    m = metrics_of(rec, window)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / 'metrics.json').write_text(json.dumps(_clean(m), indent=2) + '\n')
    return m, [plot_run(rec, out_dir / f'{rec.name}.png')]


def compare(bags: Sequence[Path], out_dir: Path, window=None) -> tuple[list[dict], list[Path]]:
    recs = [read_recording(b) for b in bags]
    ms = [metrics_of(r, window) for r in recs]
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / 'compare.json').write_text(json.dumps(_clean(ms), indent=2) + '\n')
    pngs = [plot_signal(recs, 'omega1', out_dir / 'compare_bit_speed.png', 'Bit speed Ω1', 'Ω1 [rad/s]'),
            plot_signal(recs, 'omega2', out_dir / 'compare_table_speed.png', 'Table speed Ω2', 'Ω2 [rad/s]')]
    return ms, pngs


def compare_table(names: Sequence[str], ms: Sequence[dict]) -> str:
    head = '| run | SSI | stuck | Ω1 mean | Ω1 min | Ω1 max | Ω2 settling 5 % | T2 peak | twist amplitude |'
    lines = [head, '|' + '---|' * 9]
    for n, m in zip(names, ms):
        b = m['bit_speed']
        lines.append(f"| {n} | {_fmt(m['stick_slip_severity'])} | {100 * m['stuck_fraction']:.1f} % | "
                     f"{_fmt(b['final_mean'])} | {_fmt(b['min'])} | {_fmt(b['max'])} | "
                     f"{_secs(m['table_speed']['settling_time_5pct_s'])} | "
                     f"{_fmt(m['table_torque']['peak_abs_Nm'])} N m | {_fmt(m['twist']['amplitude_rad'])} rad |")
    return '\n'.join(lines)


def export_csv(bag: Path, out: Path) -> Path:
    """joint_states (and the reference) as CSV, one row per sample."""
    rec = read_recording(bag)
    js = rec.joint_states
    cols = ['phi2', 'phi1', 'omega2', 'omega1', 't2_applied', 't_lob']
    data = np.column_stack([js.t] + [js.columns[c] for c in cols] + [rec.reference_at_joint_states()])
    out.parent.mkdir(parents=True, exist_ok=True)
    header = 't_s,phi2_rad,phi1_rad,omega2_rad_s,omega1_rad_s,t2_applied_Nm,t_lob_Nm,omega_ref_rad_s'
    np.savetxt(out, data, delimiter=',', header=header, comments='', fmt='%.17g')
    return out
