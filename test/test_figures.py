"""Every figure the project writes, read as a reviewer would from the matplotlib Figure objects (the
style hook sees each one before it is saved): a title, axis labels with units, a legend naming every
labelled line, a colorbar with its unit for a map; and what the figures must show (the ±5 % band, the
run's own setpoint, one reference per run, the window, heat-map cells over their own values, the PSD)."""
from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drill_twin.analysis.style import watching
from drill_twin.cli.main import main

UNIT = re.compile(r'\[[^\]]+\]')
SHORT = '''scenario:
  name: {name}
  description: {title}
  duration_s: 30.0
  clock_mode: lockstep
  setpoint: {{times: [0.0], values: [{w}], interpolation: step}}
  controller: {{mode: pi, kp: 2.0, ki: 9.0, friction_compensation: true}}
'''


def _titled(fig) -> str:
    return (fig._suptitle.get_text() if fig._suptitle else '') + ' '.join(a.get_title() for a in fig.axes)


def check_figure(fig, path: Path) -> None:
    """A title; every data axes labelled with units on x and y (or sharing a labelled axis); every
    labelled line in a legend; a map with a colorbar labelled with its unit."""
    assert _titled(fig).strip(), f'{path.name}: no title'
    bars = [a for a in fig.axes if a.get_label() == '<colorbar>']
    for bar in bars:
        assert UNIT.search(bar.get_ylabel() or bar.get_xlabel()), f'{path.name}: colorbar without a unit'
    legends = [t.get_text() for a in fig.axes if a.get_legend() for t in a.get_legend().get_texts()]
    for ax in (a for a in fig.axes if a not in bars):
        if not (ax.lines or ax.collections or ax.images):
            continue   # an empty panel (a bag without that topic) says so in text
        xs = [s for s in ax.get_shared_x_axes().get_siblings(ax)]
        ys = [s for s in ax.get_shared_y_axes().get_siblings(ax)]
        assert any(UNIT.search(s.get_xlabel()) for s in xs), f'{path.name}: x label without a unit'
        assert UNIT.search(ax.get_ylabel()) or any(UNIT.search(s.get_ylabel()) for s in ys), \
            f'{path.name}: y label without a unit ({ax.get_ylabel()!r})'
        for line in ax.lines:
            if not line.get_label().startswith('_'):
                assert line.get_label() in legends, f'{path.name}: {line.get_label()!r} is in no legend'
        if any(type(c).__name__ == 'QuadMesh' for c in ax.collections):
            assert bars, f'{path.name}: a map without a colorbar'


@pytest.fixture(scope='module')
def runs(tmp_path_factory) -> Path:
    """Three bags written by the monolithic verb: the paper's run, a kp 40 run of the same scenario, and a
    run with another setpoint (5 rad/s) and another length."""
    root = tmp_path_factory.mktemp('figs')
    (root / 'slow.yaml').write_text(SHORT.format(name='slow', title='step to 5 rad/s, short', w=5.0))
    for argv in (['monolithic', 'paper_pi_compensation', '--bag', str(root / 'paper')],
                 ['monolithic', 'paper_pi_compensation', '--set', 'controller.kp=40', '--bag', str(root / 'kp40')],
                 ['monolithic', str(root / 'slow.yaml'), '--bag', str(root / 'slow')]):
        assert main(argv) == 0
    return root


def test_every_figure_of_analyze_and_compare_has_a_title_units_and_legends(runs, tmp_path):
    seen = []
    with watching(lambda fig, path: (check_figure(fig, path), seen.append((fig, path)))):
        assert main(['analyze', str(runs / 'paper'), '--out', str(tmp_path / 'a'), '--format', 'pdf']) == 0
        assert main(['compare', str(runs / 'paper'), str(runs / 'kp40'), str(runs / 'slow'), '--out',
                     str(tmp_path / 'c'), '--format', 'svg', '--dpi', '300']) == 0
    names = sorted(p.name for _, p in seen)
    assert names == sorted(['paper.pdf', 'paper_phase.pdf', 'compare_bit_speed.svg', 'compare_table_speed.svg',
                            'compare_table_torque.svg', 'compare_torque_on_bit.svg', 'compare_twist.svg'])
    assert (tmp_path / 'a' / 'paper.pdf').read_bytes()[:5] == b'%PDF-'
    assert b'<svg' in (tmp_path / 'c' / 'compare_bit_speed.svg').read_bytes()[:400]
    figs = {p.name: f for f, p in seen}
    # the run figure: titled with the scenario's title and its own setpoint, the band the metrics use drawn
    run = figs['paper.pdf']
    assert run._suptitle.get_text().startswith('step to 10 rad/s, PI + model-based friction compensation')
    assert 'Ω_ref 10 rad/s' in run._suptitle.get_text()
    band = [c for c in run.axes[0].collections if '± 5 %' in c.get_label()]
    assert len(band) == 1
    lo, hi = band[0].get_paths()[0].get_extents().y0, band[0].get_paths()[0].get_extents().y1
    assert (lo, hi) == pytest.approx((9.5, 10.5))
    # the spectral panel: Omega1's PSD with the stick-slip period marked (about 5 s in the paper's run)
    psd = next(a for a in figs['paper_phase.pdf'].axes if a.get_title() == 'bit speed spectrum')
    mark = next(line for line in psd.lines if line.get_label().startswith('highest peak: period'))
    import drill_twin
    late = drill_twin.load(runs / 'paper')['omega1_rad_s'].loc[40.0:]   # the metrics window, 40-60 s
    x, t = late.values - late.values.mean(), late.index.values
    upward = t[1:][(x[:-1] < 0) & (x[1:] >= 0)]   # the period from its upward zero crossings, independently
    period = float(np.mean(np.diff(upward)))
    assert 1.0 / mark.get_xdata()[0] == pytest.approx(period, rel=0.02)
    metrics = json.loads((tmp_path / 'a' / 'metrics.json').read_text())
    assert metrics['omega1_period_s'] == pytest.approx(period, rel=0.02)
    arm = next(a for a in figs['paper_phase.pdf'].axes if a.get_title() == 'top drive armature')
    assert arm.get_legend() is not None
    # compare: each run's own setpoint (10, 10 and 5 rad/s: the paper's and kp40's recorded the same one and
    # share its line, named after both), labels from the titles told apart by what differs, the window stated
    bit = figs['compare_bit_speed.svg'].axes[0]
    refs = {line.get_label(): float(line.get_ydata()[-1]) for line in bit.lines
            if line.get_label().startswith('Ω_ref of ')}
    assert refs == {'Ω_ref of paper, kp40 (± 5 % settling band shaded)': 10.0,
                    'Ω_ref of slow (± 5 % settling band shaded)': 5.0}
    labels = [line.get_label() for line in bit.lines if not line.get_label().startswith(('Ω_ref', '_'))]
    assert labels == ['step to 10 rad/s, PI + model-based friction compensation (paper Figs. 6-7) '
                      '[paper: controller.kp=2]',
                      'step to 10 rad/s, PI + model-based friction compensation (paper Figs. 6-7) '
                      '[kp40: controller.kp=40]', 'step to 5 rad/s, short']
    assert 'metrics windows: paper 40–60 s, kp40 40–60 s, slow 20–30 s' in bit.get_title()


def test_study_heat_maps_put_each_cell_over_its_own_value_on_any_grid(tmp_path):
    from drill_twin.study.output import heat_maps
    rows = [{'cell': i, 'omega_ref_rad_s': w, 't_d_scale': 1.0, 't_d_N_m': 500.0, 'controller': 'pi',
             'compensator': 'model', 'friction_model_scale': 1.0, 'noise': False, 'severity': s,
             'stick_slip_free': s < 0.1, 'error': ''} for i, (w, s) in enumerate(((2.0, 1.5), (10.0, 0.05)))]
    seen = []
    with watching(lambda fig, path: (check_figure(fig, path), seen.append(fig))):
        paths = heat_maps(rows, tmp_path)
    assert [p.name for p in paths] == ['heatmap_severity_model_model1_noiseoff.png']
    ax = seen[0].axes[0]
    mesh = next(c for c in ax.collections if type(c).__name__ == 'QuadMesh')
    assert mesh.get_array().shape == (1, 2)   # one T_d row, two Omega_ref columns: no band, no split at 6
    assert [t.get_text() for t in ax.get_xticklabels()] == ['2', '10']
    assert [t.get_text() for t in ax.get_yticklabels()] == ['1']
    assert list(mesh.get_array().ravel()) == [1.5, 0.05]


def test_the_report_figures_have_titles_units_and_legends(runs, tmp_path):
    from drill_twin.analysis.plots import plot_map, plot_signal
    from drill_twin.analysis.recording import read_recording
    seen = []
    recs = [read_recording(runs / n) for n in ('paper', 'kp40')]
    with watching(lambda fig, path: (check_figure(fig, path), seen.append(path))):
        plot_signal(recs, 'omega1', tmp_path / 'all_bit_speed.png', 'Bit speed Ω1', 'Ω1 [rad/s]')
        refs = np.array([2.0, 5.0, 10.0])
        plot_map(refs, {'PI': (refs - 1, refs + 1, np.array([True, False, False]))}, tmp_path / 'map.png')
    assert len(seen) == 2


def test_analyze_on_a_bag_that_starts_mid_run_reports_no_step_response(runs, tmp_path):
    """The last 20 s of the paper's run, stamped from 0 (as a recorder that joined late): the setpoint step
    is not in it, so rise, settling and overshoot are n/a, not a 'peak beyond the setpoint' of a few 100 %."""
    from drill_twin.bag.from_run import write_run_bag
    from drill_twin.core.config import load_scenario, resolve
    from drill_twin.core.paths import default_params_file, scenario_path
    from drill_twin.core.twin import run_monolithic
    from drill_twin.core.config import twin_config
    records = resolve(default_params_file(), load_scenario(scenario_path('paper_pi_compensation')))
    traj = run_monolithic(twin_config(records))
    late = replace(traj, data=traj.data[4000:].copy())
    late.data[:, 0] -= late.data[0, 0]
    write_run_bag(late, records, tmp_path / 'late', 10_000_000)
    assert main(['analyze', str(tmp_path / 'late'), '--out', str(tmp_path / 'out')]) == 0
    m = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert m['bit_speed']['step_in_record'] is False
    assert m['bit_speed']['overshoot'] is None and m['bit_speed']['rise_time_s'] is None
    assert 9.0 < m['bit_speed']['final_mean'] < 11.0


def test_the_string_profile_figures_have_titles_units_and_legends(tmp_path):
    from drill_twin.analysis.string_profile import Profile, plot_profile
    t, depth = np.linspace(0.0, 10.0, 50), np.linspace(0.0, 3000.0, 12)
    speed = np.outer(1 + np.sin(t), np.ones_like(depth))
    seen = []
    with watching(lambda fig, path: (check_figure(fig, path), seen.append(path.name))):
        plot_profile(Profile(t=t, depth_m=depth, speed=speed, torque=1000.0 * speed), tmp_path)
    assert seen == ['string_profile_heatmap.png', 'string_profile_snapshots.png']


def test_a_kp_by_ki_study_maps_kp_by_ki(tmp_path):
    from drill_twin.study.output import heat_maps
    rows = [{'cell': i, 'omega_ref_rad_s': 10.0, 't_d_scale': 1.0, 't_d_N_m': 500.0, 'controller': 'pi',
             'compensator': 'model', 'friction_model_scale': 1.0, 'noise': False, 'controller.kp_N_m_s_rad': kp,
             'controller.ki_N_m_rad': ki, 'severity': kp / 10 + ki / 100, 'stick_slip_free': False, 'error': ''}
            for i, (kp, ki) in enumerate((kp, ki) for kp in (1.0, 2.0, 8.0) for ki in (3.0, 6.0))]
    seen = []
    with watching(lambda fig, path: (check_figure(fig, path), seen.append(fig))):
        paths = heat_maps(rows, tmp_path)
    assert len(paths) == 1
    ax = seen[0].axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ('controller.kp [N m s/rad]', 'controller.ki [N m/rad]')
    mesh = next(c for c in ax.collections if type(c).__name__ == 'QuadMesh')
    assert mesh.get_array().shape == (2, 3)
    assert mesh.get_array()[1, 2] == pytest.approx(8.0 / 10 + 6.0 / 100)   # ki 6 (row 1), kp 8 (column 2)
    assert 'Ω_ref 10 rad/s, T_d ×1' in seen[0]._suptitle.get_text()


def test_the_scorecard_maps_have_titles_units_and_the_free_cells_in_a_legend(tmp_path):
    from drill_twin.report.scorecard import heat_map
    from drill_twin.study.score import CellScore
    cells = [CellScore(omega_ref_rad_s=w, t_d_scale=1.0, seeds=5, free_seeds=free, tracking_seeds=5,
                       std_omega1_rad_s=0.03, bound_std_omega1_rad_s=0.01, friction_feeds_bit=True,
                       ratio_to_bound=ratio, finite_bound_std_omega1_rad_s=0.02, ratio_to_finite_bound=ratio / 2,
                       settling_time_s=20.0, settles_late=False, peak_t2_N_m=5000.0, t2_at_limit_fraction=0.0,
                       omega1_hat_rms_error_pct=1.0, t_lob_hat_rms_error_pct=2.0)
             for w, free, ratio in ((1.0, 0, 8.0), (2.0, 5, 2.0))]
    seen = []
    with watching(lambda fig, path: (check_figure(fig, path), seen.append(fig))):
        heat_map(cells, 'ratio_to_bound', 'lqr: ratio', 'ratio [-]', tmp_path / 'r.png', log=True)
        heat_map(cells, 'free_seeds', 'lqr: free seeds', 'seeds [-]', tmp_path / 'f.png', outline_free=False)
    ax = seen[0].axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ['stick-slip free on most seeds']
    assert len(ax.patches) == 1   # the 2 rad/s cell, free on 5 of 5 seeds
    mesh = next(c for c in ax.collections if type(c).__name__ == 'QuadMesh')
    assert list(mesh.get_array().ravel()) == [8.0, 2.0]
