"""Studies: bad specs are refused before any work, the local pool and a real Dask cluster give the same
table, and the table reads back from CSV and Parquet (pyarrow) as written."""
from __future__ import annotations

import csv
import math
import subprocess

import pytest
import yaml

from conftest import BIN, ROOT
from drill_twin.study.command import run_study
from drill_twin.study.output import read_parquet, write_csv, write_parquet
from drill_twin.study.spec import SpecError, load, parse

SMALL = {'study': {'name': 'small', 'duration_s': 60.0, 'omega_ref': [2.0, 10.0], 't_d_scale': [0.7, 1.3],
                   'controller': ['pi', 'lqr'], 'compensator': ['observer'], 'noise': [True, False]}}


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _spec(**changes):
    return parse({'study': {**SMALL['study'], **changes}})


@pytest.mark.parametrize('changes, words', [
    ({'omega_ref': []}, 'omega_ref: empty'),
    ({'t_d_scale': [1.0, -0.5]}, 't_d_scale: -0.5 outside'),
    ({'controller': ['pi', 'bang_bang']}, "unknown 'bang_bang'"),
    ({'colour': 'red'}, "unknown key 'colour'"),
    ({'omega_ref': {'start': 1.0, 'stop': 0.5, 'step': 0.5}}, 'stop >= start'),
    ({'noise': ['yes']}, "noise: unknown 'yes'"),
    ({'controller_params': {'lqr': {'kp': -1.0}}}, 'controller_params.lqr: kp=-1.0'),
    ({'controller_params': {'lqr': {'gain': 1.0}}}, "unknown parameter 'gain'"),
    ({'controller_params': {'lqr': {'torque_min': 20000.0}}}, 'torque_min=20000.0 must be below torque_max=10000.0'),
    ({'controller_params': {'z_torque': {'z_speed_gain': 3.0}}}, 'z_torque is not in the grid'),
    ({'compensator': [False]}, "write 'off'"),
    ({'omega_ref': [-2.0, 2.0]}, 'omega_ref: -2.0 outside (0.0, 100.0]'),
    ({'omega_ref': [2.0, 2.0]}, 'given more than once'),
    ({'controller': ['lqr', 'lqr']}, 'more than once'),
    ({'duration_s': 30.0}, 'duration_s: 30.0 outside [60.0'),
    ({'duration_s': 1e6, 'rate_hz': 1000.0}, 'steps a cell, more than'),
    ({'omega_ref': {'start': 0.5, 'stop': 100.0, 'step': 1e-8}}, 'more than 100000'),
])
def test_bad_specs_are_refused_with_the_key_and_what_was_expected(changes, words):
    with pytest.raises(SpecError) as exc:
        _spec(**changes)
    assert words in str(exc.value)


def test_the_cli_refuses_a_bad_spec_before_any_work(tmp_path):
    spec = tmp_path / 'bad.yaml'
    spec.write_text(yaml.safe_dump({'study': {**SMALL['study'], 't_d_scale': [-1.0]}}))
    out = tmp_path / 'out'
    r = subprocess.run([str(BIN / 'drill-twin'), 'study', str(spec), '--out', str(out)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count('\n') == 1 and 't_d_scale: -1.0 outside [0.0, 100.0]' in r.stderr
    assert not out.exists()


def test_grid_is_the_product_of_the_axes_in_a_fixed_order():
    spec = _spec(omega_ref={'start': 0.5, 'stop': 2.0, 'step': 0.5})
    cells = spec.cells()
    assert spec.size == len(cells) == 4 * 2 * 2 * 1 * 2
    assert [c.omega_ref for c in cells[:4]] == [0.5, 1.0, 1.5, 2.0]
    assert [c.index for c in cells] == list(range(len(cells)))


def test_shipped_studies_load():
    for path in sorted((ROOT / 'studies').glob('*.yaml')):
        assert load(path).size > 0, path


def test_local_pool_and_a_dask_cluster_give_identical_tables(tmp_path):
    from distributed import Client
    from drill_twin.study.cluster import local_cluster
    spec = _spec()
    local = run_study(spec, workers=2)
    with local_cluster(2) as cluster, Client(cluster) as client:
        remote = run_study(spec, scheduler=cluster.scheduler_address)
        assert len(client.scheduler_info()['workers']) == 2
    assert len(local) == spec.size == 16
    assert [r['cell'] for r in remote] == list(range(16))
    for a, b in zip(local, remote):
        assert a.keys() == b.keys()
        for k in a:
            assert _same(a[k], b[k]), (a['cell'], k, a[k], b[k])
    # the rows differ where the axes say they should: noise changes the observer's error
    by = {(r['controller'], r['omega_ref_rad_s'], r['t_d_scale'], r['noise']): r for r in local}
    assert by[('lqr', 10.0, 0.7, True)]['omega1_hat_rms_error_rad_s'] > 5 * by[('lqr', 10.0, 0.7, False)][
        'omega1_hat_rms_error_rad_s']


def test_table_reads_back_from_csv_and_parquet(tmp_path):
    rows = run_study(_spec(controller=['lqr'], t_d_scale=[1.0], noise=[True]), workers=1)
    write_csv(rows, tmp_path / 'cells.csv')
    write_parquet(rows, tmp_path / 'cells.parquet')
    back = read_parquet(tmp_path / 'cells.parquet')
    with open(tmp_path / 'cells.csv') as f:
        text = list(csv.DictReader(f))
    assert len(back) == len(text) == len(rows) == 2
    for r, p, c in zip(rows, back, text):
        assert p.keys() == r.keys() and all(_same(p[k], r[k]) for k in r)
        assert float(c['severity']) == r['severity'] and c['controller'] == 'lqr'
        assert c['settling_time_s'] == ('nan' if math.isnan(r['settling_time_s']) else repr(r['settling_time_s']))


def test_study_command_writes_table_and_maps(tmp_path):
    spec = tmp_path / 'small.yaml'
    spec.write_text(yaml.safe_dump({'study': {**SMALL['study'], 'controller': ['soft_torque', 'lqr']}}))
    r = subprocess.run([str(BIN / 'drill-twin'), 'study', str(spec), '--out', str(tmp_path / 'out'),
                        '--workers', '2'], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert '16 cells in' in r.stdout and 'lqr          observer  stick-slip free in' in r.stdout
    assert '16/16 cells' in r.stderr    # the progress bar reached the end
    names = sorted(p.name for p in (tmp_path / 'out').iterdir() if p.name != '.drill_twin-outputs')
    assert names == ['cells.csv', 'cells.parquet', 'heatmap_severity_observer_model1_noiseoff.png',
                     'heatmap_severity_observer_model1_noiseon.png']


@pytest.mark.parametrize('args, words', [
    (['--scheduler', 'notanaddress'], '--scheduler notanaddress: not a scheduler address'),
    (['--workers', '0'], '0 is not a positive number of processes'),
])
def test_the_cli_refuses_bad_options_in_one_line(tmp_path, args, words):
    spec = tmp_path / 'small.yaml'
    spec.write_text(yaml.safe_dump(SMALL))
    r = subprocess.run([str(BIN / 'drill-twin'), 'study', str(spec), '--out', str(tmp_path / 'out'), *args],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and 'Traceback' not in r.stderr, r.stderr
    assert words in r.stderr


def test_the_cli_refuses_an_out_that_is_a_file(tmp_path):
    spec = tmp_path / 'small.yaml'
    spec.write_text(yaml.safe_dump(SMALL))
    (tmp_path / 'out').write_text('')
    r = subprocess.run([str(BIN / 'drill-twin'), 'study', str(spec), '--out', str(tmp_path / 'out')],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.strip().endswith('is a file, not a directory'), r.stderr
