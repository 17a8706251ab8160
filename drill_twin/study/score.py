"""The scorecard of one law: the standard map (studies/surface_control.yaml's Omega_ref x T_d, noise on) run
with several noise seeds, each cell measured against the information bound (:mod:`.noise_floor`: the std of
Omega1 that no controller measuring the noisy table speed can beat there, in the steady state) and against
the bound of a run of the map's length on each seed's own noise (:mod:`.finite_bound`). Pure: rows in, rows
out."""
from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, replace
from typing import Any, Callable

from ..core.modes import SCORE_SEEDS
from ..core.plant import DrillstringParams
from .cells import LATE_S, NOMINAL, TRACKING
from .finite_bound import finite_bound_at
from .noise_floor import information_bound, operating_point
from .spec import StudySpec

SEEDS = SCORE_SEEDS
LATE_SETTLING = 0.5   # a free cell that settles after this share of the run is marked late


@dataclass(frozen=True)
class CellScore:
    """One cell of the map over its seeds (medians unless named otherwise)."""

    omega_ref_rad_s: float
    t_d_scale: float
    seeds: int
    free_seeds: int                # seeds on which the cell is stick-slip free
    tracking_seeds: int            # seeds whose late mean of Omega1 is within TRACKING (5 %) of Omega_ref
    std_omega1_rad_s: float        # median over seeds, last 50 s
    bound_std_omega1_rad_s: float  # the information bound there
    friction_feeds_bit: bool       # C1 + dT_lob/dOmega1 < 0 there: the rock feeds energy into the bit
    ratio_to_bound: float          # median over seeds of std / bound
    finite_bound_std_omega1_rad_s: float   # the bound of a run this long, on each seed's noise: median over seeds
    ratio_to_finite_bound: float   # median over seeds of std / that seed's finite bound
    settling_time_s: float         # median over seeds (nan: not settled on most)
    settles_late: bool             # free on most seeds, but settling after LATE_SETTLING of the run
    peak_t2_N_m: float             # largest over seeds
    t2_at_limit_fraction: float    # mean over seeds
    omega1_hat_rms_error_pct: float
    t_lob_hat_rms_error_pct: float


def scored_spec(base: StudySpec, law: str, compensator: str) -> StudySpec:
    """``base``'s map for one law and one compensator, noise on."""
    return replace(base, name=f'score_{law}', controller=(law,), compensator=(compensator,), noise=(True,),
                   friction_model_scale=(1.0,))


def run_seeds(spec: StudySpec, seeds: tuple[int, ...], run: Callable[[StudySpec], list[dict[str, Any]]]
              ) -> list[dict[str, Any]]:
    """Every cell's row for every seed (``run`` runs one spec: local pool or Dask), a ``noise_seed`` column added."""
    rows = []
    for seed in seeds:
        rows += [{**r, 'noise_seed': seed} for r in run(replace(spec, noise_seed=seed))]
    return rows


def bound_std(spec: StudySpec, omega_ref: float, t_d_scale: float) -> float:
    """The information bound on the std of Omega1 [rad/s] at one cell of ``spec``."""
    rock = replace(NOMINAL, t_d=NOMINAL.t_d * t_d_scale)
    cov = information_bound(DrillstringParams(), rock, omega_ref, 1.0 / spec.rate_hz, spec.sigma_omega2)
    return math.sqrt(max(cov[1, 1], 0.0))


def finite_std(spec: StudySpec, omega_ref: float, t_d_scale: float, seed: int) -> float:
    """The bound on the std of Omega1 [rad/s] in the late window of one run of ``spec`` with noise ``seed``
    (:func:`drill_twin.study.finite_bound.finite_bound_at`)."""
    return finite_bound_at(omega_ref, t_d_scale, 1.0 / spec.rate_hz, spec.sigma_omega2, spec.duration_s, LATE_S,
                           seed)


def friction_feeds_bit(omega_ref: float, t_d_scale: float) -> bool:
    """Whether the bit's own damping C1 + dT_lob/dOmega1 is negative at this cell (the bound is far from 0
    only there: where the rock damps the bit, the table speed tells the bit speed almost exactly)."""
    s = DrillstringParams()
    slope = operating_point(s, replace(NOMINAL, t_d=NOMINAL.t_d * t_d_scale), omega_ref)[0]
    return s.c1 + slope < 0.0


def _median(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if len(finite) * 2 > len(values) else math.nan


def score(spec: StudySpec, rows: list[dict[str, Any]]) -> list[CellScore]:
    """Per (Omega_ref, T_d) cell, in map order: the seeds' rows summed up against the bound."""
    cells: dict[tuple[float, float], list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r['omega_ref_rad_s'], r['t_d_scale']), []).append(r)
    out = []
    for (w, td), rs in sorted(cells.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        bound = bound_std(spec, w, td)
        finite = [finite_std(spec, w, td, int(r.get('noise_seed', spec.noise_seed))) for r in rs]
        free = sum(bool(r['stick_slip_free']) for r in rs)
        tracking = sum(abs(r['mean_omega1_late_rad_s'] - w) <= TRACKING * abs(w) for r in rs)
        settle = _median([r['settling_time_s'] for r in rs])
        out.append(CellScore(
            w, td, len(rs), free, tracking, _median([r['std_omega1_late_rad_s'] for r in rs]), bound, friction_feeds_bit(w, td),
            _median([r['std_omega1_late_rad_s'] / bound if bound > 0 else math.inf for r in rs]), _median(finite),
            _median([r['std_omega1_late_rad_s'] / f if f > 0 else math.inf for r, f in zip(rs, finite)]), settle,
            free * 2 > len(rs) and math.isfinite(settle) and settle > LATE_SETTLING * spec.duration_s,
            max(r['peak_t2_N_m'] for r in rs), statistics.fmean(r['t2_at_limit_fraction'] for r in rs),
            _median([r['omega1_hat_rms_error_pct'] for r in rs]), _median([r['t_lob_hat_rms_error_pct'] for r in rs])))
    return out


def free_cells_per_seed(rows: list[dict[str, Any]]) -> dict[int, int]:
    """Stick-slip free cells of the map, per noise seed."""
    out: dict[int, int] = {}
    for r in rows:
        out[r['noise_seed']] = out.get(r['noise_seed'], 0) + bool(r['stick_slip_free'])
    return out


def summary(spec: StudySpec, rows: list[dict[str, Any]], cells: list[CellScore]) -> dict[str, Any]:
    """The card's headline numbers."""
    per_seed = sorted(free_cells_per_seed(rows).values())
    ratios = [c.ratio_to_bound for c in cells if math.isfinite(c.ratio_to_bound) and c.friction_feeds_bit]
    finite = [c.ratio_to_finite_bound for c in cells if math.isfinite(c.ratio_to_finite_bound) and c.friction_feeds_bit]
    at_10 = [c.settling_time_s for c in cells if c.omega_ref_rad_s == 10.0 and c.t_d_scale == 1.0]
    return {'cells': len(cells), 'seeds': sorted({r['noise_seed'] for r in rows}),
            'free_median': statistics.median(per_seed), 'free_worst': per_seed[0],
            'free_late': sum(c.settles_late for c in cells),
            'ratio_median': statistics.median(ratios) if ratios else math.nan,
            'ratio_worst': max(ratios) if ratios else math.nan,
            'within_1_3': sum(r <= 1.3 for r in ratios), 'fed_cells': len(ratios),
            'finite_ratio_median': statistics.median(finite) if finite else math.nan,
            'finite_ratio_worst': max(finite) if finite else math.nan,
            'finite_within_1_3': sum(r <= 1.3 for r in finite), 'finite_cells': len(finite),
            'off_setpoint': sum(c.tracking_seeds * 2 <= c.seeds for c in cells if c.friction_feeds_bit),
            'settling_at_10_s': at_10[0] if at_10 else math.nan,
            'peak_t2_N_m': max(c.peak_t2_N_m for c in cells),
            't2_at_limit_fraction': statistics.fmean(c.t2_at_limit_fraction for c in cells),
            'window_s': LATE_S}
