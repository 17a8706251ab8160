"""``drill-twin score``: a law's map over noise seeds against the information bound."""
from __future__ import annotations

import csv
import math
import subprocess
from dataclasses import replace

import pytest

from conftest import BIN
from drill_twin.study.score import score, summary
from drill_twin.study.spec import StudySpec


def _row(w, td, seed, std, free, settle=20.0, peak=5000.0):
    return {'omega_ref_rad_s': w, 't_d_scale': td, 'noise_seed': seed, 'std_omega1_late_rad_s': std,
            'mean_omega1_late_rad_s': w * (1.0 if free else 0.9),
            'stick_slip_free': free, 'settling_time_s': settle, 'peak_t2_N_m': peak, 't2_at_limit_fraction': 0.1,
            'omega1_hat_rms_error_pct': 1.0, 't_lob_hat_rms_error_pct': 2.0, 'error': ''}


def test_a_cell_is_summed_up_over_its_seeds(monkeypatch):
    """Three seeds of two cells, bound 0.01 rad/s everywhere (patched): medians, worst seed, late settling."""
    import drill_twin.study.score as score_module
    monkeypatch.setattr(score_module, 'bound_std', lambda spec, w, td: 0.01)
    monkeypatch.setattr(score_module, 'friction_feeds_bit', lambda w, td: True)
    monkeypatch.setattr(score_module, 'finite_std', lambda spec, w, td, seed: 0.01 * seed)   # the run's bound
    spec = StudySpec('s', duration_s=150.0)
    rows = [_row(2.0, 1.0, 1, 0.02, True, 100.0), _row(2.0, 1.0, 2, 0.05, False, math.nan),
            _row(2.0, 1.0, 3, 0.03, True, 90.0, peak=9000.0),
            _row(10.0, 1.0, 1, 0.011, True), _row(10.0, 1.0, 2, 0.012, True), _row(10.0, 1.0, 3, 0.013, False)]
    cells = score(spec, rows)
    low, high = cells
    assert (low.omega_ref_rad_s, low.seeds, low.free_seeds) == (2.0, 3, 2)
    assert low.std_omega1_rad_s == pytest.approx(0.03) and low.ratio_to_bound == pytest.approx(3.0)
    assert low.settling_time_s == pytest.approx(95.0) and low.settles_late   # free on 2 of 3, settled after 75 s
    assert low.peak_t2_N_m == 9000.0 and low.tracking_seeds == 2
    assert high.ratio_to_bound == pytest.approx(1.2) and not high.settles_late
    head = summary(spec, rows, cells)
    # free cells per seed: seed 1 two, seed 2 one, seed 3 one
    assert (head['free_median'], head['free_worst'], head['within_1_3']) == (1, 1, 1)
    assert head['settling_at_10_s'] == pytest.approx(20.0)
    assert head['off_setpoint'] == 0        # each cell holds its setpoint on 2 of 3 seeds
    # against each seed's own bound (0.01, 0.02, 0.03): 2, 2.5, 1 -> 2; 1.1, 0.6, 0.43 -> 0.6
    assert low.ratio_to_finite_bound == pytest.approx(2.0) and high.ratio_to_finite_bound == pytest.approx(0.6)
    assert low.finite_bound_std_omega1_rad_s == pytest.approx(0.02)
    assert (head['finite_within_1_3'], head['finite_cells'], head['finite_ratio_worst']) == (1, 2, pytest.approx(2.0))


def test_the_bound_is_the_noise_floors_at_each_cell():
    from drill_twin.core.friction import FrictionParams
    from drill_twin.core.plant import DrillstringParams
    from drill_twin.study.noise_floor import information_bound
    from drill_twin.study.score import bound_std
    spec = StudySpec('s', sigma_omega2=0.05, rate_hz=100.0)
    rock = replace(FrictionParams(), t_d=FrictionParams().t_d * 1.3)
    assert bound_std(spec, 1.0, 1.3) == pytest.approx(math.sqrt(information_bound(
        DrillstringParams(), rock, 1.0, 0.01, 0.05)[1, 1]), rel=1e-12)
    assert bound_std(spec, 1.0, 1.3) > 100 * bound_std(spec, 10.0, 1.3)   # the rock damps the bit at speed


def test_the_rock_feeds_the_bit_below_the_speed_the_model_notes_give():
    """docs/model.md's slopes of the nominal rock: -3.0 N m s/rad at 4 rad/s, -0.14 at 5; with C1 = 0.5 the bit's
    damping is negative at 4 and positive at 5 (and at 10, +0.09)."""
    from drill_twin.study.score import friction_feeds_bit
    assert friction_feeds_bit(1.0, 1.0) and friction_feeds_bit(4.0, 1.0)
    assert not friction_feeds_bit(5.0, 1.0) and not friction_feeds_bit(10.0, 1.0)


def test_the_score_verb_writes_a_card_whose_runs_are_the_studys(tmp_path):
    """A small map through the CLI: every run of every seed in runs.csv, the seed-1 runs equal to the same
    map run as a study (a different path through the code), the seeds different from each other."""
    out = tmp_path / 'card'
    r = subprocess.run([str(BIN / 'drill-twin'), 'score', 'lqr', '--omega-ref', '2,10', '--seeds', '1,2',
                        '--out', str(out)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert {p.name for p in out.iterdir()} >= {'score.md', 'cells.csv', 'runs.csv', 'ratio_to_bound.png',
                                                'free_seeds.png'}
    runs = list(csv.DictReader((out / 'runs.csv').open()))
    cells = list(csv.DictReader((out / 'cells.csv').open()))
    assert len(runs) == 2 * 2 * 5 and len(cells) == 2 * 5
    spec = tmp_path / 'map.yaml'
    spec.write_text('study:\n  name: m\n  duration_s: 150.0\n  omega_ref: [2.0, 10.0]\n'
                    '  t_d_scale: [0.7, 0.85, 1.0, 1.15, 1.3]\n  controller: [lqr]\n  compensator: [observer]\n'
                    '  noise: [true]\n  noise_seed: 1\n')
    s = subprocess.run([str(BIN / 'drill-twin'), 'study', str(spec), '--out', str(tmp_path / 'st'), '--no-plots',
                        '--quiet'], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert s.returncode == 0, s.stderr
    study = {(row['omega_ref_rad_s'], row['t_d_scale']): row for row in csv.DictReader((tmp_path / 'st' / 'cells.csv').open())}
    for row in (r for r in runs if r['noise_seed'] == '1'):
        assert row['std_omega1_late_rad_s'] == study[(row['omega_ref_rad_s'], row['t_d_scale'])]['std_omega1_late_rad_s']
    by_seed = {(r['omega_ref_rad_s'], r['t_d_scale'], r['noise_seed']): r['std_omega1_late_rad_s'] for r in runs}
    assert by_seed[('2.0', '1.0', '1')] != by_seed[('2.0', '1.0', '2')]
    text = (out / 'score.md').read_text()
    assert '# Scorecard: lqr' in text and 'noise seeds 1, 2' in text and '![ratio_to_bound](ratio_to_bound.png)' in text


def test_an_unknown_law_is_refused_in_one_line(tmp_path):
    r = subprocess.run([str(BIN / 'drill-twin'), 'score', 'lqq'], capture_output=True, text=True, timeout=60,
                       cwd=tmp_path)
    assert r.returncode == 2 and "unknown law 'lqq'" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / 'results').exists()
