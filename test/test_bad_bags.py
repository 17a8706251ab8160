"""Each bad input gets one line naming the file and the problem, and a non-zero exit; never a traceback."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from conftest import BIN
from drill_twin.bag.writer import BagWriter
from test_bag import JOINT_STATES, QOS, synthetic_bag


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / 'drill-twin'), *args], capture_output=True, text=True, timeout=120)


def assert_one_line_error(r: subprocess.CompletedProcess, path: Path, *words: str) -> None:
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert str(path) in lines[0] and 'Traceback' not in r.stderr
    for w in words:
        assert w in lines[0], lines[0]


@pytest.fixture
def bag(tmp_path) -> Path:
    return synthetic_bag(tmp_path / 'good', n=20000)


def test_good_bag_analyzes(bag, tmp_path):
    r = cli('analyze', str(bag), '--out', str(tmp_path / 'out'))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / 'out' / 'metrics.json').exists() and (tmp_path / 'out' / 'good.png').exists()


@pytest.mark.parametrize('verb', ['analyze', 'export', 'compare'])
def test_not_a_bag(tmp_path, verb):
    empty = tmp_path / 'empty'
    empty.mkdir()
    assert_one_line_error(cli(verb, str(empty)), empty, 'not a bag')
    text = tmp_path / 'notes.mcap'
    text.write_text('hello')
    assert_one_line_error(cli(verb, str(text)), text, 'not an MCAP file')
    assert_one_line_error(cli(verb, str(tmp_path / 'missing')), tmp_path / 'missing', 'no such file')


def test_truncated_mid_chunk(bag):
    mcap = bag / 'good_0.mcap'
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2 + 333])
    assert_one_line_error(cli('analyze', str(bag)), mcap, 'truncated')
    assert_one_line_error(cli('analyze', str(mcap)), mcap, 'truncated')


def test_bad_crc(bag):
    mcap = bag / 'good_0.mcap'
    data = bytearray(mcap.read_bytes())
    k = 6666                                   # inside a chunk's records: in the bytes of one message
    sec, nsec = divmod(k * 10_000_000, 1_000_000_000)
    at = data.find(JOINT_STATES.encode(sec, nsec, [float(k), 0.0, 1.0, 2.0, 3.0, 4.0]))
    assert at > 0
    data[at + 40] ^= 0xFF
    mcap.write_bytes(bytes(data))
    assert_one_line_error(cli('analyze', str(bag)), mcap, 'corrupted')


def test_missing_metadata_points_to_repair(bag):
    (bag / 'metadata.yaml').unlink()
    assert_one_line_error(cli('analyze', str(bag)), bag, 'no metadata.yaml', 'repair')


def test_bag_without_twin_topics(tmp_path):
    w = BagWriter(tmp_path / 'clockonly')
    w.add_topic('/clock', 'rosgraph_msgs/msg/Clock', QOS)
    w.close()
    assert_one_line_error(cli('analyze', str(tmp_path / 'clockonly')), tmp_path / 'clockonly', 'no twin topics')


def test_topic_of_unknown_type(tmp_path):
    w = BagWriter(tmp_path / 'twist')
    w.add_topic('/cmd_vel', 'geometry_msgs/msg/Twist', QOS)
    w.close()
    assert_one_line_error(cli('analyze', str(tmp_path / 'twist')), tmp_path / 'twist', 'unknown type', '/cmd_vel')


def test_repair_of_a_directory_without_mcap(tmp_path):
    (tmp_path / 'x').mkdir()
    assert_one_line_error(cli('repair', str(tmp_path / 'x')), tmp_path / 'x', 'no .mcap')


@pytest.mark.parametrize('verb', ['analyze', 'export', 'redrive'])
def test_binary_metadata(bag, verb):
    meta = bag / 'metadata.yaml'
    meta.write_bytes(bytes(range(256)) * 8)
    assert_one_line_error(cli(verb, str(bag)), meta, 'not a rosbag2 metadata file')


def test_redrive_refuses_a_bag_without_parameter_snapshot(bag):
    """A bag without drill_twin's parameter snapshot (e.g. from `ros2 bag record`) is refused rather
    than re-driven with default parameters."""
    assert_one_line_error(cli('redrive', str(bag)), bag / 'metadata.yaml', 'no parameter snapshot', 'repair')


def test_a_lone_mcap_file_gives_its_parameter_snapshot_from_inside_it(tmp_path):
    """Without metadata.yaml beside it, a drill_twin MCAP file still holds the run's parameters (the copy
    of the metadata the writer puts inside it), so it can be re-driven."""
    from drill_twin.bag.snapshot import parameter_snapshot
    r = cli('monolithic', 'paper_pi_compensation', '--bag', str(tmp_path / 'b'))
    assert r.returncode == 0, r.stderr
    with_metadata = parameter_snapshot(tmp_path / 'b')
    assert with_metadata['/drill/controller']['kp'] == 2.0
    (tmp_path / 'b' / 'metadata.yaml').unlink()
    (mcap,) = (tmp_path / 'b').glob('*.mcap')
    assert parameter_snapshot(mcap) == with_metadata
