"""Typed parameter records of the twin, with units, allowed ranges and provenance.

Every record is a frozen dataclass whose fields carry a :class:`Spec` in their metadata.
The same specs drive validation here and the ROS parameter descriptors of the nodes, so
a range is written down exactly once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Mapping

__all__ = [
    'Spec', 'param', 'ParameterError', 'spec_of', 'validate_value', 'from_mapping',
    'DrillstringParams', 'FrictionParams', 'InitialState', 'DriveParams',
    'ControllerParams', 'TimingParams', 'StartGateParams', 'CLOCK_MODES', 'CONTROLLER_MODES',
    'ERROR_SIGNS', 'INTERPOLATIONS',
]

CLOCK_MODES = ('lockstep', 'realtime')
CONTROLLER_MODES = ('pi', 'open_loop')
ERROR_SIGNS = ('reference_minus_measured', 'paper')
INTERPOLATIONS = ('step', 'linear')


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


def _p(default: Any, unit: str, description: str, source: str, **kw: Any) -> Any:
    return field(default=default, metadata={'spec': Spec(unit, description, source, **kw)})


param = _p   # public: other modules declare their records' fields with it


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
        try:
            seq = tuple(float(v) for v in value)
        except (TypeError, ValueError):
            raise ParameterError(f'{name}={value!r} is not a list of numbers') from None
        for v in seq:
            _check_number(name, v, spec)
        return seq
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f'{name}={value!r} is not a number (expected {spec.allowed()} {spec.unit})')
    number = float(value) if isinstance(default, float) else value
    if isinstance(default, int) and not isinstance(value, int):
        raise ParameterError(f'{name}={value!r} is not an integer (expected {spec.allowed()})')
    _check_number(name, number, spec)
    return number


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
ASSUMED = 'assumption (not in the seed); see README "Drive model"'


@dataclass(frozen=True)
class DrillstringParams:
    """Two-inertia torsional drillstring, Eqs. (1)-(2)."""

    j1: float = _p(374.0, 'kg m^2', 'J1: BHA + 1/3 drillstring inertia', PAPER, min=0.0, min_exclusive=True)
    j2: float = _p(2122.0, 'kg m^2', 'J2: rotary table + drive inertia (J_rot + n^2 J_m)', PAPER,
                   min=0.0, min_exclusive=True)
    c1: float = _p(0.5, 'N m s/rad', 'C1: BHA viscous damping', PAPER, min=0.0)
    c2: float = _p(425.0, 'N m s/rad', 'C2: rotary table viscous damping', PAPER, min=0.0)
    k: float = _p(473.0, 'N m/rad', 'k: drillstring torsional stiffness', PAPER, min=0.0, min_exclusive=True)


@dataclass(frozen=True)
class FrictionParams:
    """Torque on bit T_lob(Omega1), Eq. (4)."""

    t_d: float = _p(500.0, 'N m', 'T_lobdyn: friction torque scale', EQ4, min=0.0)
    alpha1: float = _p(9.5, 's/rad', 'alpha1: Stribeck hump gain', EQ4, min=0.0)
    alpha2: float = _p(2.2, 's/rad', 'alpha2: Stribeck decay rate', EQ4, min=0.0)
    alpha3: float = _p(35.0, 's/rad', 'alpha3: atan steepness at zero speed', EQ4, min=0.0)


@dataclass(frozen=True)
class InitialState:
    """Plant state at t = 0."""

    omega1_0: float = _p(0.0, 'rad/s', 'initial bit speed Omega1', 'seed: rig at rest')
    phi_0: float = _p(0.0, 'rad', 'initial twist phi = phi2 - phi1', 'seed: rig at rest')
    omega2_0: float = _p(0.0, 'rad/s', 'initial table speed Omega2', 'seed: rig at rest')


@dataclass(frozen=True)
class StartGateParams:
    """Lockstep start barrier of the plant, so that observers see a run from its first step."""

    joint_states_subscribers: int = _p(0, '-', 'lockstep: hold step 0 until joint_states has this many '
                                       'subscribers (the launcher counts the twin nodes and its observers)',
                                       'chosen', min=0, max=1000)


@dataclass(frozen=True)
class DriveParams:
    """Separately excited DC motor at the table (K = n K_m) with a current-regulating drive."""

    k_m: float = _p(2.5, 'N m/A', 'K_m: motor torque/back-EMF constant (motor side)', ASSUMED,
                    min=0.0, min_exclusive=True)
    gear_ratio: float = _p(7.2, '-', 'n: gearbox ratio 1:n (table side K = n K_m)',
                           'Serrarens et al. 1998 via J2 = 930 + 7.2^2 * 23', min=0.0, min_exclusive=True)
    resistance: float = _p(0.05, 'ohm', 'R: armature resistance', ASSUMED, min=0.0, min_exclusive=True)
    inductance: float = _p(0.001, 'H', 'L: armature inductance', ASSUMED, min=0.0, min_exclusive=True)
    voltage_limit: float = _p(600.0, 'V', 'armature voltage limit |V_m| <= V_max', ASSUMED,
                              min=0.0, min_exclusive=True)
    current_limit: float = _p(800.0, 'A', 'armature current limit |I| <= I_max', ASSUMED,
                              min=0.0, min_exclusive=True)
    current_loop_time_constant: float = _p(0.005, 's', 'closed-loop time constant of the current regulator',
                                           ASSUMED, min=1e-5, max=1.0)
    current_loop_rate_hz: float = _p(2000.0, 'Hz', 'rate at which the current regulator updates the voltage',
                                     ASSUMED, min=1.0, max=1e6)

    @property
    def torque_constant(self) -> float:
        """K = n K_m [N m/A] seen at the table."""
        return self.gear_ratio * self.k_m


@dataclass(frozen=True)
class ControllerParams:
    """PI speed controller with model-based friction compensation, Eq. (3) and Section 4."""

    mode: str = _p('pi', '-', "'pi': T2 = C2 Omega_ref + u; 'open_loop': T2 = C2 Omega_ref (paper Fig. 5)",
                   'seed, Sections 4-5', choices=CONTROLLER_MODES, runtime=True)
    kp: float = _p(2.0, 'N m s/rad', 'k_p: proportional gain', 'seed, Section 5', min=0.0, runtime=True)
    ki: float = _p(9.0, 'N m/rad', 'k_i: integral gain', 'seed, Section 5', min=0.0, runtime=True)
    c2_feedforward: float = _p(425.0, 'N m s/rad', 'C2 used in the feedforward C2 Omega_ref of Eq. (3)',
                               PAPER, min=0.0, runtime=True)
    error_sign: str = _p('reference_minus_measured', '-',
                         "'reference_minus_measured': e = Omega_ref - Omega1 (stabilising); "
                         "'paper': e = Omega1 - Omega_ref as printed (positive feedback)",
                         'MODEL-NOTES: known problems', choices=ERROR_SIGNS, runtime=True)
    friction_compensation: bool = _p(True, '-', 'add the friction estimate T_lob_hat to u', 'seed, Section 3',
                                     runtime=True)
    torque_min: float = _p(-14400.0, 'N m', 'lowest torque command (anti-windup clamp)',
                           'drive: -n K_m I_max', runtime=True)
    torque_max: float = _p(14400.0, 'N m', 'highest torque command (anti-windup clamp)',
                           'drive: n K_m I_max', runtime=True)

    def check(self) -> None:
        if not self.torque_min < self.torque_max:
            raise ParameterError(f'torque_min={self.torque_min!r} must be below torque_max={self.torque_max!r}')


@dataclass(frozen=True)
class TimingParams:
    """How the nodes exchange samples."""

    rate_hz: float = _p(100.0, 'Hz', 'exchange rate of all nodes', 'seed: 100 Hz chosen here',
                        min=1.0, max=10000.0)
    clock_mode: str = _p('realtime', '-', "'lockstep': simulation time, every step once, as fast as possible; "
                         "'realtime': wall clock at rate_hz", 'issue 2', choices=CLOCK_MODES)
    duration_s: float = _p(0.0, 's', 'simulated time after which the node stops (0: run until stopped)',
                           'scenario', min=0.0)
    step_timeout_s: float = _p(5.0, 's', 'lockstep: longest wall-time wait for one step input',
                               'chosen', min=0.01, max=3600.0)
    startup_timeout_s: float = _p(30.0, 's', 'lockstep: longest wall-time wait for the first inputs',
                                  'chosen', min=0.1, max=3600.0)
    observers: int = _p(0, '-', 'hold step 0 until every output topic has this many subscribers beyond the '
                        "twin's own (a recorder: 1), so that observers see a run from its first sample",
                        'chosen', min=0, max=1000)
    ack_timeout_s: float = _p(30.0, 's', 'end of a run: longest wait for every reliable subscriber to acknowledge '
                              'every sample; past it the node reports the loss and exits 1', 'chosen',
                              min=0.0, max=3600.0)

    @property
    def period_ns(self) -> int:
        """Exchange period in integer nanoseconds; stamps are k * period_ns exactly."""
        return int(round(1e9 / self.rate_hz))

    @property
    def dt(self) -> float:
        return self.period_ns * 1e-9

    @property
    def steps(self) -> int:
        """Number of steps after step 0 in a run of duration_s (0 when unlimited)."""
        return int(round(self.duration_s * 1e9 / self.period_ns))


@dataclass(frozen=True)
class SetpointParams:
    """Speed setpoint Omega_ref(t): a piecewise profile (step, ramps, sequences).

    Before ``setpoint_times[0]`` Omega_ref is 0 (rig at rest); between breakpoints it holds
    (``step``) or interpolates (``linear``); after the last it holds the last value.
    """

    setpoint_times: tuple = _p((0.0,), 's', 'breakpoint times of Omega_ref, non-decreasing',
                               'seed, Section 5: step at t = 0', min=0.0, runtime=True)
    setpoint_values: tuple = _p((10.0,), 'rad/s', 'Omega_ref at each breakpoint',
                                'seed, Section 5: 10 rad/s', min=-100.0, max=100.0, runtime=True)
    setpoint_interpolation: str = _p('step', '-', "'step': hold between breakpoints; 'linear': ramp",
                                     'chosen', choices=INTERPOLATIONS, runtime=True)

    def check(self) -> None:
        t, v = self.setpoint_times, self.setpoint_values
        if len(t) == 0 or len(t) != len(v):
            raise ParameterError(f'setpoint_times ({len(t)} values) and setpoint_values ({len(v)} values) '
                                 'must be non-empty and of equal length')
        if any(b < a for a, b in zip(t, t[1:])):
            raise ParameterError(f'setpoint_times={list(t)!r} must be non-decreasing')
