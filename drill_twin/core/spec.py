"""Parameter specs: every field of a parameter record carries a :class:`Spec` (unit, meaning,
allowed range or choices, provenance, whether it may change while running). The same specs drive
validation here, the ROS parameter descriptors of the nodes and docs/parameters.md, so a
range is written down exactly once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Mapping


class ParameterError(ValueError):
    """A value outside what a parameter allows; the message names both."""


@dataclass(frozen=True)
class Spec:
    """What a parameter holds: unit, meaning, allowed range or choices, where its default comes from."""

    unit: str
    description: str
    source: str
    min: float | None = None
    max: float | None = None
    min_exclusive: bool = False
    choices: tuple[str, ...] | None = None
    runtime: bool = False  # may be changed while the twin runs

    def allowed(self) -> str:
        if self.choices is not None:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        lo = '-inf' if self.min is None else repr(self.min)
        hi = '+inf' if self.max is None else repr(self.max)
        return f"{'(' if self.min_exclusive else '['}{lo}, {hi}]"


def finite_number(value: Any) -> bool:
    """A number (not a boolean) that is finite as a float: an int too large for a float is not."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def param(default: Any, unit: str, description: str, source: str, **kw: Any) -> Any:
    """A record field with its default and :class:`Spec`."""
    return field(default=default, metadata={'spec': Spec(unit, description, source, **kw)})


def spec_of(cls: type, name: str) -> Spec:
    for f in fields(cls):
        if f.name == name:
            return f.metadata['spec']
    raise KeyError(f'{cls.__name__} has no parameter {name!r}')


def validate_value(cls: type, name: str, value: Any) -> Any:
    """Return ``value`` converted to the field's type, or raise ParameterError naming the range."""
    f = next((f for f in fields(cls) if f.name == name), None)
    if f is None:
        raise ParameterError(f'unknown parameter {name!r} (expected one of: '
                             f"{', '.join(x.name for x in fields(cls))})")
    spec: Spec = f.metadata['spec']
    default = f.default
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ParameterError(f'{name}={value!r} is not a boolean (expected true or false)')
        return value
    if isinstance(default, str):
        if not isinstance(value, str) or (spec.choices is not None and value not in spec.choices):
            raise ParameterError(f'{name}={value!r} is not allowed (expected {spec.allowed()})')
        return value
    if isinstance(default, tuple):
        sequence = hasattr(value, '__iter__') and not isinstance(value, (str, bytes, dict))
        items = list(value) if sequence else []
        if not sequence or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in items):
            raise ParameterError(f'{name}={_short(value)} is not a list of numbers (a string is no list)')
        seq = tuple(float(v) if finite_number(v) else (v if isinstance(v, float) else math.inf) for v in items)
        for v in seq:
            _check_number(name, v, spec)
        return seq
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ' (a quoted number is a string)' if isinstance(value, str) else ''
        raise ParameterError(f'{name}={value!r} is not a number{hint} (expected {spec.allowed()} {spec.unit})')
    if not finite_number(value):
        raise ParameterError(f'{name}={_short(value)} is out of range (expected {spec.allowed()} {spec.unit})'.rstrip())
    number = float(value) if isinstance(default, float) else value
    if isinstance(default, int) and not isinstance(value, int):
        raise ParameterError(f'{name}={value!r} is not an integer (expected {spec.allowed()})')
    _check_number(name, number, spec)
    return number


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f'{text[:20]}...({len(text)} characters)'


def _check_number(name: str, v: float, spec: Spec) -> None:
    bad = not math.isfinite(v)
    if spec.min is not None:
        bad = bad or v < spec.min or (spec.min_exclusive and v == spec.min)
    if spec.max is not None:
        bad = bad or v > spec.max
    if bad:
        raise ParameterError(f'{name}={v!r} is out of range (expected {spec.allowed()} {spec.unit})'.rstrip())


def from_mapping(cls: type, values: Mapping[str, Any], base: Any = None) -> Any:
    """Build a record of ``cls`` from ``values`` (validated), starting from ``base`` or the defaults."""
    checked = {name: validate_value(cls, name, v) for name, v in values.items()}
    record = replace(base, **checked) if base is not None else cls(**checked)
    check = getattr(record, 'check', None)
    if check is not None:
        check()
    return record


PAPER = 'Abdulgalil & Siguerdidjane 2004 (seed), Table 1'
EQ4 = 'seed, Eq. (4)'
ASSUMED = 'assumption (not in the seed); see docs/model.md "Drive model"'
