"""The report's section "on a real string": the surface-control map of the pendulum beside the same map
on the rig's own string (``studies/string_surface_control.yaml``) and, if run, a law tuned from the
string's description (``studies/string_tuned_control.yaml``), with why they differ. The counts and speeds
are read from the studies' rows, the string's torques and impedances from its file (:func:`budget`).

It reads study results and runs only the paper's step on the pendulum and on ``strings/paper_equivalent.yaml``
(two 60 s monolithic runs, :func:`reduction`): ``drill-twin report --string-study DIR`` (DIR holds the
``cells.parquet`` that ``drill-twin study studies/string_surface_control.yaml`` wrote) adds it to the paper
report, beside the pendulum rows the report computes anyway; without the flag the report is as before.
Alone: ``python -m drill_twin.report.on_string PENDULUM_DIR STRING_DIR [TUNED_DIR] --out DIR``.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.fmt import num
from ..analysis.metrics import STUCK_SPEED
from ..core.config import ConfigError, load_scenario, resolve, twin_config
from ..core.paths import share_dir
from ..core.friction import FrictionParams, t_lob_slope
from ..core.string_equivalent import two_inertia_equivalent
from ..core.string_plant import string_of
from ..core.twin import run_monolithic
from ..host.outputs import write_text
from ..study.output import heat_maps, read_parquet
from ..study.cells import SEVERITY_MAX
from ..study.spec import FAIR, load
from ..study.string_floor import floor

Rows = list[dict[str, Any]]


def _free(rows: Rows, ctrl: str) -> tuple[int, int, list[float]]:
    """(free cells, cells, setpoints free at every T_d) of one controller, observer compensator."""
    mine = [r for r in rows if r['controller'] == ctrl and r['compensator'] == 'observer']
    refs = sorted({r['omega_ref_rad_s'] for r in mine})
    band = [w for w in refs if all(r['stick_slip_free'] for r in mine if r['omega_ref_rad_s'] == w)]
    return sum(r['stick_slip_free'] for r in mine), len(mine), band


def _span(band: list[float]) -> str:
    return f'{band[0]:g}–{band[-1]:g}' if len(band) > 1 else (f'{band[0]:g}' if band else 'none')


def budget(spec_path: Path) -> dict[str, float]:
    """The string's own numbers behind the comparison, from its file: the wellbore's sliding and static
    torque summed over the string [N m]; the slope of the steady surface torque, top + along-string + bit
    damping [N m s/rad]; the nominal T_d [N m]; the bit end's damping C1 [N m s/rad]; the top section's
    characteristic impedance J sqrt(G rho) and the equivalent's
    sqrt(k J1) [N m s/rad]; the equivalent's mode sqrt(k (1/J1 + 1/J2)) [rad/s]."""
    spec = load(spec_path)
    s, grid = string_of(spec.string)
    eq = two_inertia_equivalent(s)
    top = s.sections[0]
    sliding, slope = float(grid.sliding_n_m.sum()), float(grid.damping_n_m_s_rad.sum())
    return {'sliding': sliding, 'static': float(grid.static_n_m.sum()), 'slope': slope,
            't_d': FrictionParams().t_d, 'c1': s.bit.damping_n_m_s_per_rad,
            'zeta': top.polar_moment_m4 * math.sqrt(top.g_pa * top.rho_kg_m3), 'z_pendulum': math.sqrt(eq.k * eq.j1),
            'mode': equivalent_mode(s)}


def study_results(string_study: str | None, string_tuned: str | None) -> dict[str, Path | None]:
    """The report's ``--string-study`` and ``--string-tuned`` result directories, each holding cells.parquet
    (ConfigError naming the flag otherwise), as write_report's keywords."""
    out: dict[str, Path | None] = {}
    for key, name in (('string_study', string_study), ('string_tuned', string_tuned)):
        flag = f"--{key.replace('_', '-')}"
        if name is not None and not (Path(name) / 'cells.parquet').is_file():
            raise ConfigError(f'{flag} {name}: no cells.parquet there (run drill-twin study SPEC --out {name} first)')
        out[key] = None if name is None else Path(name)
    if out['string_tuned'] and not out['string_study']:
        raise ConfigError('--string-tuned needs --string-study (the string map it is set beside)')
    return out


def section(pendulum: Rows, string: Rows, out_dir: Path, tuned: Rows | None = None,
            spec_path: Path | None = None) -> list[str]:
    """The section's markdown lines; the string study's heat maps are written to ``out_dir`` (the pendulum's
    are the report's own). ``spec_path``: the string study's spec (default: the shipped one)."""
    b = budget(spec_path or share_dir() / 'studies' / 'string_surface_control.yaml')
    refs = sorted({r['omega_ref_rad_s'] for r in string})
    scales = sorted({r['t_d_scale'] for r in string})
    same = [r for r in pendulum if r['omega_ref_rad_s'] in refs and r['t_d_scale'] in scales]   # the same cells
    maps = [p.rename(p.with_name(f'{label}_{p.name}')) for label, rows in (('pendulum', same), ('string', string))
            for p in heat_maps([r for r in rows if r['compensator'] == 'observer'], out_dir)]
    if tuned:
        maps += [p.rename(p.with_name(f'string_tuned_{p.name}')) for p in heat_maps(tuned, out_dir)]
    lines = ['## On a real string', '',
             f"The same map (Ω_ref {refs[0]:g}–{refs[-1]:g} rad/s × T_d {', '.join(f'{s:g}' for s in scales)} × nominal, "
             'noise on, the same limits and criterion) on the distributed string plant of `strings/realistic_deviated.yaml` '
             '(3200 m, building to 50°, bit on bottom), the observer and the controllers on its two-inertia equivalent '
             '(docs/string.md). T̂_lob from the observer.', '',
             *(f'![{p.stem}]({p.name})' for p in maps), '',
             '| controller | pendulum: cells free | pendulum: free at every T_d [rad/s] | string: cells free | '
             'string: free at every T_d [rad/s] |', '|---|---|---|---|---|']
    for ctrl in dict.fromkeys(r['controller'] for r in string):
        pf, pn, pb = _free(same, ctrl)
        sf, sn, sb = _free(string, ctrl)
        lines.append(f'| {ctrl} | {pf} of {pn} | {_span(pb)} | {sf} of {sn} | {_span(sb)} |')
    for ctrl in dict.fromkeys(r['controller'] for r in tuned or []):
        tf, tn, tb = _free(tuned, ctrl)
        lines.append(f'| {ctrl}, tuned from the string | – | – | {tf} of {tn} | {_span(tb)} |')
    def ceiling(scale: float) -> float:   # the speed at which the steady surface torque reaches the limit
        return (FAIR['torque_max'] - b['sliding'] - b['t_d'] * scale) / b['slope']
    obs = [r for r in string if r['compensator'] == 'observer']
    late = [r for r in obs if r['omega_ref_rad_s'] > ceiling(r['t_d_scale'])]
    over = max((r['mean_omega1_late_rad_s'] - ceiling(r['t_d_scale']) for r in late), default=math.nan)
    at_limit = min((r['t2_at_limit_fraction'] for r in late), default=math.nan)
    lowest = min((r['omega_ref_rad_s'] for r in obs + (tuned or []) if r['stick_slip_free']), default=math.inf)
    low = [r for r in obs if r['omega_ref_rad_s'] < lowest]
    slips = [r for r in low if 0.01 < r['stuck_fraction'] < 0.99 or (r['stuck_fraction'] <= 0.01 and r['min_omega1_late_rad_s'] < 0.1)]
    never = [r for r in low if r['stuck_fraction'] >= 0.99]
    def slope(w: float) -> float:   # dT_lob/dOmega of Eq. (4) at the nominal rock
        f = FrictionParams()
        return t_lob_slope(w, f.t_d, f.alpha1, f.alpha2, f.alpha3)
    band = [r for r in obs if r['controller'] == 'lqr' and lowest <= r['omega_ref_rad_s'] <= ceiling(r['t_d_scale'])]
    chatter = min((r['t2_at_limit_fraction'] for r in band), default=math.nan)
    lines += ['', "**Why they differ** (read from the rows, the string's file, and two runs):", _reduction_text(),
              f"- A ceiling: in steady rotation |T2| ≤ {num(FAIR['torque_max'], 'N m')} pays the wellbore's sliding "
              f"friction ({num(b['sliding'], 'N m')}) + T_d ({num(b['t_d'], 'N m')} × the rock's scale) + "
              f"{num(b['slope'], 'N m s/rad')} (top drive, along-string and bit damping) × Ω, which reaches the limit at "
              f"Ω = {num(ceiling(max(scales)))} to {num(ceiling(min(scales)), 'rad/s')} (T_d × {max(scales):g} to "
              f"× {min(scales):g}). In the {len(late)} cells above it the bit's late mean is at most "
              f"{num(over, 'rad/s')} above it, with the command at its limit at least {num(100.0 * at_limit, '%')} of "
              'the last 50 s: physics of this string and drive, no law can pass it.',
              f"- Low speed: no cell of any law is free below Ω_ref = {num(lowest, 'rad/s')}; of the {len(low)} "
              f"cells there {len(slips)} stick-slip, {len(never)} never break free (bit stuck ≥ 99 % of the "
              f"last 50 s) and {len(low) - len(slips) - len(never)} turn without stopping but off the setpoint or "
              f"too unevenly. Where the bit turns, the rock's T_lob falls with speed faster (slope {num(slope(lowest - 0.5))} "
              f"N m s/rad at {num(lowest - 0.5, 'rad/s')}, nominal rock) than the bit's damping "
              f"({num(b['c1'], 'N m s/rad')}) takes out, and that negative damping drives the string's modes. The "
              f"first (the equivalent's √(k (1/J1 + 1/J2)) = {num(b['mode'], 'rad/s')}) the top sees at about a fifth "
              "of the bit's amplitude; more damping at the bit, above the slope, frees it (measured: 150 N m s/rad "
              "frees 2 rad/s at the nominal rock), and a law designed on the string holds it once it comes down to "
              "Ω_ref from above (string_lqg, docs/string.md). " + _floor_text(spec_path, lowest),
              f"- The pendulum-designed z_torque and lqr lose even the band below the ceiling: z_torque's impedance "
              f"√(k J1) = {num(b['z_pendulum'], 'N m s/rad')} is below the pipe's characteristic impedance J √(Gρ) = "
              f"{num(b['zeta'], 'N m s/rad')} and its 10 s mean torque lags the wellbore torque; the lqr, designed for "
              "the pendulum's Stribeck slope of −520 N m s/rad (near 1 rad/s, a band the string cannot reach), holds "
              f"its command at a limit at least {num(100.0 * chatter, '%')} of the last 50 s there."
              + (" Tuned from the string (`studies/string_tuned_control.yaml`: Z = J √(Gρ), the mean over the round "
                 "trip 2L/c; the lqr designed for slope 0, the friction slope of the reachable band; string_lqg an LQG on a "
                 "lumped model of the string file): the rows above."
                 if tuned else ''),
              '']
    return lines


def reduction(share: Path | None = None) -> dict[str, dict[str, float]]:
    """The paper's step (PI + compensation, 10 rad/s, 60 s) on the pendulum and on strings/paper_equivalent.yaml
    (the shipped scenarios paper_pi_compensation and string_paper_step, monolithic): the bit speed over 40-60 s,
    its lowest, highest and mean [rad/s] and the share of the time below 0.1 rad/s."""
    root = share or share_dir()
    out = {}
    for label, name in (('pendulum', 'paper_pi_compensation'), ('string', 'string_paper_step')):
        scenario = load_scenario(root / 'scenarios' / f'{name}.yaml')
        run = run_monolithic(twin_config(resolve(root / 'config' / 'twin.yaml', scenario)))
        w = run.omega1[run.t >= 40.0]
        out[label] = {'min': float(w.min()), 'max': float(w.max()), 'mean': float(w.mean()),
                      'stuck': float(np.mean(w < STUCK_SPEED))}
    return out


def _reduction_text() -> str:
    """The section's bullet on :func:`reduction`."""
    r = reduction()
    p, q = r['pendulum'], r['string']
    return (f"- The reduction: the paper's step (PI + compensation to 10 rad/s) on `strings/paper_equivalent.yaml`, "
            f"the uniform string whose lumped equivalent is Table 1, against the pendulum: bit speed from 40 to 60 s "
            f"{num(q['min'])} to {num(q['max'], 'rad/s')}, mean {num(q['mean'], 'rad/s')} on the string; "
            f"{num(p['min'])} to {num(p['max'], 'rad/s')}, mean {num(p['mean'], 'rad/s')} on the pendulum (the "
            f"means {num(100.0 * (q['mean'] / p['mean'] - 1.0), '%')} apart; below 0.1 rad/s "
            f"{num(100.0 * q['stuck'], '%')} and {num(100.0 * p['stuck'], '%')} of the time): the distributed model "
            "of a uniform string is the pendulum, so what separates the realistic string's map from the pendulum's "
            "lies in that string (its wellbore, BHA, length and modes).")


def _floor_text(spec_path: Path | None, lowest: float) -> str:
    """What the string's growing modes allow a law that measures the table speed, just below and at ``lowest``
    [rad/s] (nominal rock, the string study's noise and rate): :mod:`drill_twin.study.string_floor`."""
    if not math.isfinite(lowest):
        return ''
    spec = load(spec_path or share_dir() / 'studies' / 'string_surface_control.yaml')
    s = string_of(spec.string)[0]
    at = {w: floor(s, w, 1.0, spec.sigma_omega2, 1.0 / spec.rate_hz) for w in (lowest - 0.5, lowest) if w > 0.0}
    pipe = [m for f in at.values() for m in f.modes if m.frequency_rad_s > 10.0 * equivalent_mode(s)]
    if not pipe:
        return (f"No higher mode of the string grows at {' or '.join(num(w, 'rad/s') for w in at)} without a law "
                '(`drill_twin.study.string_floor`).')
    m = max(pipe, key=lambda x: x.growth_per_s)
    out = {w: f.bit_speed_floor_rad_s for w, f in at.items() if f.bit_speed_floor_rad_s / w > SEVERITY_MAX}
    text = (f"The other is a mode of the drill pipe at {num(m.frequency_rad_s, 'rad/s')} whose speed at the table "
            f"is {num(m.top_over_bit)} of the bit's (the top drive's inertia makes the table a node of it).")
    if out:
        floors = ', '.join(f"{num(f, 'rad/s')} at {num(w, 'rad/s')}" for w, f in out.items())
        text += (f" From the table speed as measured here ({num(spec.sigma_omega2, 'rad/s')} a sample at "
                 f"{num(spec.rate_hz, 'Hz')}), no law knows the bit's speed better (std) than {floors} (nominal "
                 "rock, linearised, once the mode has had time to grow: `drill_twin.study.string_floor`): a "
                 "severity of at least std / Ω_ref, above the criterion's, so no law measuring the table speed holds "
                 "the bit there.")
    if lowest in out:
        text += (f" The map's free cells at {num(lowest, 'rad/s')} are free because in its {num(spec.duration_s, 's')} "
                 "the mode, growing from almost nothing, has not grown yet (in 400 s runs on the nominal and "
                 "1.3× rocks it has: docs/string.md).")
    return text


def equivalent_mode(s) -> float:
    """The two-inertia equivalent's mode sqrt(k (1/J1 + 1/J2)) [rad/s] of the string ``s``."""
    eq = two_inertia_equivalent(s)
    return math.sqrt(eq.k * (1.0 / eq.j1 + 1.0 / eq.j2))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='python -m drill_twin.report.on_string', description=__doc__.split('\n\n')[0])
    ap.add_argument('pendulum', help='result directory of a pendulum study on the same grid (cells.parquet)')
    ap.add_argument('string', help='result directory of studies/string_surface_control.yaml')
    ap.add_argument('tuned', nargs='?', help='result directory of studies/string_tuned_control.yaml')
    ap.add_argument('--out', required=True, help='directory for on_string.md and the heat maps')
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = {k: read_parquet(Path(d) / 'cells.parquet') for k, d in (('p', a.pendulum), ('s', a.string),
                                                                    ('t', a.tuned)) if d}
    write_text(out / 'on_string.md', '\n'.join(section(rows['p'], rows['s'], out, rows.get('t'))))
    print(f'wrote {out / "on_string.md"}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
