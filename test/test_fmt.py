"""Every printed metric: 4 significant figures, fixed-point, with its unit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from drill_twin.analysis.analyze import metric_lines
from drill_twin.analysis.fmt import num, pct
from drill_twin.analysis.metrics import run_metrics


@pytest.mark.parametrize('value, unit, text', [
    (0.17, '', '0.1700'), (0.1616, '', '0.1616'), (70.9776, 'N m', '70.98 N m'), (14400.0, 'N m', '14400 N m'),
    (12345.6, 'N m', '12350 N m'), (9.99996, 'rad/s', '10.00 rad/s'), (-31.2068, 'rad/s', '-31.21 rad/s'),
    (0.001234567, 's', '0.001235 s'), (2.5e-5, 'rad', '2.500e-05 rad'), (0.0, 's', '0 s')])
def test_four_significant_figures(value, unit, text):
    assert num(value, unit) == text


def test_missing_values_are_named():
    assert num(math.nan, 's', 'not settled') == 'not settled'
    assert num(None, 's') == 'n/a'
    assert pct(0.05938) == '5.938 %'


def test_metric_lines_state_not_settled_and_keep_trailing_zeros():
    t = np.arange(0.0, 60.0, 0.01)
    bit = 10.0 + 1.7 * np.sin(2 * math.pi * 0.2 * t)           # SSI 0.17, never settles
    table = 10.0 * (1.0 - np.exp(-t / 2.0))                    # settles at 2 ln 20 = 5.991 s
    m = run_metrics(t, bit, table, np.full_like(t, 10.0), np.full_like(t, 4000.0), np.ones_like(t), (40.0, 60.0))
    lines = metric_lines(m)
    text = '\n'.join(lines)
    assert 'stick-slip severity    0.1700 ' in text
    bit_line = next(x for x in lines if x.startswith('bit'))
    table_line = next(x for x in lines if x.startswith('table Omega2'))
    assert '5 % settling not settled (outside the band at 59.' in bit_line
    assert '5 % settling 5.991 s' in table_line
    assert 'peak 4000 N m' in text
