"""Parameter validation: a bad value is refused with its name and the allowed range."""
from __future__ import annotations

import math

import pytest

from drill_twin.core.params import (ControllerParams, DrillstringParams, ParameterError, SetpointParams,
                                    TimingParams, from_mapping, validate_value)


@pytest.mark.parametrize('cls, name, value, words', [
    (DrillstringParams, 'j1', -374.0, ['j1', '(0.0, +inf]', 'kg m^2']),
    (DrillstringParams, 'j1', 0.0, ['j1', '(0.0, +inf]']),
    (DrillstringParams, 'k', math.nan, ['k', 'out of range']),
    (TimingParams, 'rate_hz', 0.0, ['rate_hz', '[1.0, 10000.0]', 'Hz']),
    (TimingParams, 'clock_mode', 'fast', ['clock_mode', "'lockstep'", "'realtime'"]),
    (ControllerParams, 'mode', 'pid', ['mode', "'pi'", "'open_loop'"]),
    (ControllerParams, 'friction_compensation', 1, ['friction_compensation', 'boolean']),
    (ControllerParams, 'kp', 'two', ['kp', 'not a number']),
    (SetpointParams, 'setpoint_values', [1.0, math.inf], ['setpoint_values', '[-100.0, 100.0]']),
])
def test_bad_values_are_refused_by_name_and_range(cls, name, value, words):
    with pytest.raises(ParameterError) as exc:
        validate_value(cls, name, value)
    for w in words:
        assert w in str(exc.value)


def test_good_values_pass_and_convert():
    assert validate_value(DrillstringParams, 'j1', 400) == 400.0
    assert validate_value(SetpointParams, 'setpoint_times', [0, 1.5]) == (0.0, 1.5)


def test_cross_field_checks():
    with pytest.raises(ParameterError, match='torque_min'):
        from_mapping(ControllerParams, {'torque_min': 100.0, 'torque_max': 50.0})
    with pytest.raises(ParameterError, match='equal length'):
        from_mapping(SetpointParams, {'setpoint_times': (0.0, 1.0), 'setpoint_values': (1.0,)})
    with pytest.raises(ParameterError, match='non-decreasing'):
        from_mapping(SetpointParams, {'setpoint_times': (2.0, 1.0), 'setpoint_values': (1.0, 2.0)})


def test_unknown_parameter_is_named():
    with pytest.raises(ParameterError, match="unknown parameter 'j3'"):
        from_mapping(DrillstringParams, {'j3': 1.0})


def test_timing_stamps_are_exact_integers():
    t = TimingParams(rate_hz=100.0, duration_s=60.0)
    assert (t.period_ns, t.steps) == (10_000_000, 6000)
    assert TimingParams(rate_hz=1000.0, duration_s=0.5).steps == 500


@pytest.mark.parametrize('name', ['kp', 'ki'])
def test_a_gain_of_1e308_is_refused_naming_its_range(name):
    from drill_twin.core.params import validate_value
    with pytest.raises(ParameterError, match=name):
        validate_value(ControllerParams, name, 1e308)   # it overflowed the command at runtime
    validate_value(ControllerParams, name, 1e6)
