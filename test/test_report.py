"""One command runs the paper's experiments through the four-process twin, records, analyses, reports."""
from __future__ import annotations

import csv
import re
import subprocess

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from conftest import BIN

RUNS = ('paper_open_loop', 'paper_pi_only', 'paper_pi_compensation', 'paper_printed_sign')


def test_report_from_recorded_runs(tmp_path, ros_domain):
    out, bags = tmp_path / 'report', tmp_path / 'bags'
    r = subprocess.run([str(BIN / 'drill-twin'), 'report', '--out', str(out), '--bag-dir', str(bags),
                        '--log-dir', str(tmp_path / 'logs')], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    text = (out / 'report.md').read_text()
    for fig in re.findall(r'!\[[^]]*\]\(([^)]+)\)', text):
        assert (out / fig).stat().st_size > 10_000, fig
    # Figs. 5-7, all runs, the printed sign over 400 s, the map, and the surface-control heat maps (2)
    assert len(re.findall(r'!\[', text)) == 8
    # beyond the paper: each controller's count of free cells is that of the study table written beside it
    with open(out / 'surface_control_cells.csv') as f:
        cells = list(csv.DictReader(f))
    for ctrl in ('pi', 'lqr'):
        free = sum(c['stick_slip_free'] == 'True' for c in cells if (c['controller'], c['compensator']) == (ctrl, 'observer'))
        assert f'| {ctrl} | observer | {free} of 150 |' in text, ctrl
    # the table's late-window bit-speed means are those of the recorded bags, read by rosbags
    store = get_typestore(Stores.ROS2_JAZZY)
    for run in RUNS:
        with Reader(bags / run) as reader:
            conns = [c for c in reader.connections if c.topic == '/drill/joint_states']
            w = [(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.velocity[1])
                 for m in (store.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages(conns))]
        assert len(w) == 6001
        late = [v for t, v in w if t >= 40.0]
        row = next(line for line in text.splitlines() if line.startswith(f'| {run} |'))
        mean_in_table = float(row.split('|')[4])
        assert abs(mean_in_table - sum(late) / len(late)) < 5e-4 * abs(mean_in_table), (run, row)
    assert "e = Ω1 − Ω_ref" in text and 'without much oscillation' in text
    # settling is to the setpoint: with PI + compensation neither speed settles in 60 s (bags, four processes)
    row = next(line for line in text.splitlines() if line.startswith('| paper_pi_compensation |'))
    assert row.split('|')[7:9] == [' not settled ', ' not settled ']
    assert '**Fails**: Fig. 6' in text and '**Fails**: Fig. 7' in text
    for label in ('open loop', "paper's PI + compensation"):   # stick-slip at low setpoints, none at 10 and above
        row = next(line for line in text.splitlines() if line.startswith(f'| {label}: '))
        cells = row.strip('|').split('|')[1:]
        assert any('stick-slip' in c for c in cells[:5]), row
        assert not any('stick-slip' in c for c in cells[9:]), row
