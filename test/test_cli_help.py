"""Every executable answers --help without starting anything; drill-twin --version; report refuses to
replace earlier bags without --overwrite."""
from __future__ import annotations

import os
import subprocess

import pytest

from conftest import BIN
from drill_twin.core.wiring import TWIN


@pytest.mark.parametrize('exe', [*TWIN.names, 'twin', 'recorder', 'replay'])
def test_help_starts_nothing(exe, tmp_path):
    r = subprocess.run([str(BIN / exe), '--help'], capture_output=True, text=True, timeout=30, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert 'usage' in r.stdout.lower() or 'example' in r.stdout.lower()
    assert list(tmp_path.iterdir()) == []          # no bag, no log: nothing started
    if exe in TWIN.names:
        for f in ('rate_hz', 'clock_mode', *[p for p in ('kp', 'j1', 'k_m', 't_d') if p in r.stdout]):
            assert f in r.stdout


@pytest.mark.parametrize('exe', [*TWIN.names, 'twin', 'recorder', 'replay'])
def test_help_is_usage_text_for_a_terminal(exe, tmp_path):
    """A usage line naming the executable first; no reStructuredText; prose wrapped to 100 columns."""
    r = subprocess.run([str(BIN / exe), '--help'], capture_output=True, text=True, timeout=30, cwd=tmp_path,
                       env={**os.environ, 'COLUMNS': '100'})
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith('usage: ') and exe in lines[0]
    for markup in ('``', ':class:', ':func:', ':mod:', ':meth:'):
        assert markup not in r.stdout, (exe, markup)
    prose = [line for line in lines if not line.startswith(('usage:', 'example:', '  ros2 run'))]
    assert [line for line in prose if len(line) > 100] == []


@pytest.mark.parametrize('exe', ['plant', 'twin', 'recorder', 'replay', 'drill-twin'])
def test_help_into_a_pipe_whose_reader_left_ends_quietly(exe, tmp_path):
    """``plant --help | head -1``: the reader is gone before the help is written; no traceback."""
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONUNBUFFERED'}   # stdout block-buffered, as in a shell
    p = subprocess.Popen([str(BIN / exe), '--help'], stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path,
                         env=env)
    p.stdout.close()   # before the interpreter has started: its writes get EPIPE
    _out, err = p.communicate(timeout=120)
    assert p.returncode == 0 and b'Traceback' not in err and b'Error' not in err, err.decode()


def test_version_and_replay_help():
    from drill_twin import __version__
    r = subprocess.run([str(BIN / 'drill-twin'), '--version'], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and r.stdout.strip() == f'drill-twin {__version__}'
    r = subprocess.run([str(BIN / 'drill-twin'), 'replay', '--help'], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and '--rate' in r.stdout


def test_report_overwrite_refuses_an_earlier_bag_holding_a_users_file(tmp_path):
    """Without --overwrite report records new numbered runs beside earlier ones (test_next_step: the rule);
    with it, an earlier bag holding a file drill_twin did not write is refused before any run."""
    bags = tmp_path / 'bags'
    (bags / 'paper_open_loop').mkdir(parents=True)
    (bags / 'paper_open_loop' / 'metadata.yaml').write_text('earlier run\n')
    (bags / 'paper_open_loop' / 'notes.txt').write_text('mine\n')
    r = subprocess.run([str(BIN / 'drill-twin'), 'report', '--bag-dir', str(bags), '--out', str(tmp_path / 'out'),
                        '--log-dir', str(tmp_path / 'log'), '--overwrite'], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert 'paper_open_loop' in r.stderr and 'did not create' in r.stderr and 'Traceback' not in r.stderr
    assert (bags / 'paper_open_loop' / 'metadata.yaml').read_text() == 'earlier run\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bags']


def _verbs():
    import argparse

    from drill_twin.cli.main import build_parser
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


@pytest.mark.parametrize('verb', sorted(_verbs()))
def test_every_verb_shows_an_example_and_every_argument_says_what_it_is(verb):
    parser = _verbs()[verb]
    text = parser.format_help()
    assert f'examples:\n  drill-twin {verb}' in text
    for action in parser._actions:
        assert action.help, f'drill-twin {verb}: {action.option_strings or action.dest} has no help text'


def test_the_replay_executable_shows_examples_and_explains_its_arguments():
    r = subprocess.run([str(BIN / 'replay'), '--help'], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and 'examples:\n  ros2 run drill_twin replay' in r.stdout
    assert 'bag directory or .mcap file' in r.stdout


@pytest.mark.parametrize('line, expected', [('drill-twin exp', 'export'), ('drill-twin export b --fo', '--format'),
                                            ('drill-twin study s.yaml --sch', '--scheduler')])
def test_the_shell_completes_verbs_and_options(tmp_path, line, expected):
    """What bash asks of argcomplete (COMP_LINE, COMP_POINT) gets the verb or option back."""
    import os
    out = tmp_path / 'completions'
    env = dict(os.environ, _ARGCOMPLETE='1', _ARGCOMPLETE_IFS='\n', COMP_LINE=line, COMP_POINT=str(len(line)),
               _ARGCOMPLETE_STDOUT_FILENAME=str(out))
    r = subprocess.run([str(BIN / 'drill-twin')], capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 0, r.stderr
    assert expected in [c.strip() for c in out.read_text().split('\n')], out.read_text()


def test_the_start_line_names_what_runs_where_on_which_clock_and_domain():
    from drill_twin.nodes.usage import start_line
    assert start_line('plant', ('plant',), '/drill', 'lockstep', 100.0, 60.0, 42) == (
        'plant starting: namespace /drill, lockstep clock at 100 Hz for 60 s, ROS_DOMAIN_ID 42')
    assert start_line('twin', TWIN.names, '/rig2', 'realtime', 1000.0, 0.0, 0) == (
        f"twin ({', '.join(TWIN.names)}) starting: namespace /rig2, realtime clock at 1000 Hz until stopped, "
        'ROS_DOMAIN_ID 0')


def test_every_verbs_help_loads_no_model_bag_or_plotting_code():
    """The parser of every verb is built, and ``drill-twin VERB --help`` answered, without numba, the kernels,
    mcap or matplotlib in the process (a verb's code is imported when it runs)."""
    import sys
    code = ('import sys\nfrom drill_twin.cli.main import build_parser\n'
            'p = build_parser()\n'
            'for verb in list(p._subparsers._group_actions[0].choices.values()):\n'
            '    verb.format_help()\n'
            "print(' '.join(m for m in ('numba', 'drill_twin.core.friction', 'mcap', 'matplotlib', 'scipy') "
            'if m in sys.modules))')
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == '', (r.stdout, r.stderr)
