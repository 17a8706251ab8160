"""Parameter files and scenario files: loading, validation, and the mapping onto nodes.

A parameter file is a ROS 2 YAML parameter file (``/**:`` for every node, ``/**/<node>:`` or
``/<ns>/<node>:`` for one node). A scenario file says what one run does::

    scenario:
      name: paper_pi_compensation
      duration_s: 60.0
      clock_mode: lockstep
      rate_hz: 100.0
      setpoint: {times: [0.0], values: [10.0], interpolation: step}
      controller: {mode: pi, kp: 2.0, ki: 9.0, friction_compensation: true}
      plant: {}                 # any plant parameter
      top_drive: {}             # any top_drive parameter
      friction_compensator: {}  # the compensator's friction model

Both are checked completely (unknown keys, types, ranges) before anything starts.
"""
from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Mapping


from .params import (CompensatorParams, ControllerParams, DriveParams, DrillstringParams, FrictionParams,
                     InitialState, NoiseParams, ObserverParams, ParameterError, SetpointParams, StartGateParams,
                     TimingParams, from_mapping)
from .spec import finite_number
from .twin import TwinConfig
from .yaml_io import YamlError, load_yaml
from .wiring import TWIN

# per node: its parameter records, from the wiring's devices (the clock source also holds the start gate)
NODE_RECORDS: dict[str, tuple[type, ...]] = {
    name: (*device.records, *((StartGateParams,) if name == TWIN.clock_source else ()))
    for name, device in TWIN.devices.items()}
NODES = tuple(NODE_RECORDS)
NAME = re.compile(r'[A-Za-z0-9_.-]{1,100}')   # a scenario (run, bag) name: one path component


class ConfigError(ValueError):
    """A parameter or scenario file that cannot be used; the message names the file and the problem."""


def _field_names(classes: tuple[type, ...]) -> set[str]:
    return {f.name for cls in classes for f in fields(cls)}


MAX_FILE_BYTES = 16 * 1024 * 1024   # a scenario, parameter file or study spec is far smaller


def _load_yaml(path: Path) -> Any:
    try:
        if Path(path).exists() and not Path(path).is_file():
            raise ConfigError(f'{path}: not a regular file (a directory, FIFO or device; expected a YAML file)')
        if Path(path).stat().st_size > MAX_FILE_BYTES:
            raise ConfigError(f'{path}: larger than {MAX_FILE_BYTES // 2**20} MiB (expected a YAML file)')
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read ({exc.strerror})') from None
    except UnicodeDecodeError:
        raise ConfigError(f'{path}: not a text file (expected YAML)') from None
    try:
        return load_yaml(text)
    except YamlError as exc:
        raise ConfigError(f'{path}: not valid YAML ({exc})') from None


def node_parameters(path: Path, node: str) -> dict[str, Any]:
    """The ros__parameters a node named ``node`` gets from a parameter file (``/**`` first)."""
    data = _load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f'{path}: expected a mapping of node names to ros__parameters')
    merged: dict[str, Any] = {}
    for key in sorted(data, key=lambda k: k != '/**'):
        section = data[key]
        if not (key == '/**' or str(key).rstrip('/').split('/')[-1] == node):
            continue
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'), dict):
            raise ConfigError(f'{path}: {key!r} has no ros__parameters mapping')
        merged.update(section['ros__parameters'])
    allowed = _field_names((TimingParams, *NODE_RECORDS[node]))
    return {k: v for k, v in merged.items() if k in allowed}


def records_for(node: str, values: Mapping[str, Any], base: Mapping[type, Any] | None = None,
                origin: str = '') -> dict[type, Any]:
    """Validated records of one node from flat parameter values."""
    out: dict[type, Any] = {}
    for cls in (TimingParams, *NODE_RECORDS[node]):
        names = {f.name for f in fields(cls)}
        mine = {k: v for k, v in values.items() if k in names}
        try:
            out[cls] = from_mapping(cls, mine, base=None if base is None else base.get(cls))
        except ParameterError as exc:
            raise ConfigError(f'{origin}{node}: {exc}') from None
    return out


SCENARIO_KEYS = {'name', 'description', 'duration_s', 'clock_mode', 'rate_hz', 'setpoint', 'controller',
                 'plant', 'top_drive', 'friction_compensator', 'step_timeout_s', 'startup_timeout_s'}
SETPOINT_KEYS = {'times': 'setpoint_times', 'values': 'setpoint_values', 'interpolation': 'setpoint_interpolation'}


@dataclass(frozen=True)
class Scenario:
    """One run: its name, and the parameter values each node gets on top of the parameter file."""

    name: str
    description: str
    duration_s: float
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)  # node -> {param: value}


def load_scenario(path: Path) -> Scenario:
    """Read and check a scenario file; raises ConfigError naming the file and the bad key or value."""
    where = f'{path}: '
    data = _load_yaml(path)
    if not isinstance(data, dict) or set(data) != {'scenario'} or not isinstance(data['scenario'], dict):
        raise ConfigError(f'{where}expected a single top-level key "scenario" holding a mapping')
    s = data['scenario']
    unknown = sorted(set(s) - SCENARIO_KEYS)
    if unknown:
        raise ConfigError(f"{where}unknown key(s) {', '.join(unknown)} (allowed: {', '.join(sorted(SCENARIO_KEYS))})")
    name = s.get('name', Path(path).stem)
    if not isinstance(name, str) or not NAME.fullmatch(name) or set(name) == {'.'}:
        raise ConfigError(f'{where}name={name!r} must be a file name: letters, digits, _ . - (not only dots), '
                          'no path components')
    if 'duration_s' not in s:
        raise ConfigError(f'{where}duration_s is missing (simulated seconds, > 0)')
    duration = s['duration_s']
    if not finite_number(duration) or not 0 < duration <= 1e7:
        raise ConfigError(f'{where}duration_s={str(duration)[:40]} must be a number in (0, 1e7] [s]')
    common = {'duration_s': float(duration)}
    for key in ('clock_mode', 'rate_hz', 'step_timeout_s', 'startup_timeout_s'):
        if key in s:
            common[key] = s[key]
    overrides: dict[str, dict[str, Any]] = {n: dict(common) for n in NODES}
    for node in NODES:
        section = s.get(node) or {}
        if not isinstance(section, dict):
            raise ConfigError(f'{where}{node} must be a mapping of parameter names to values')
        allowed = _field_names(NODE_RECORDS[node])
        bad = sorted(set(section) - allowed)
        if bad:
            raise ConfigError(f"{where}{node}: unknown parameter(s) {', '.join(bad)} "
                              f"(allowed: {', '.join(sorted(allowed))})")
        overrides[node].update(section)
    sp = s.get('setpoint') or {}
    if not isinstance(sp, dict) or set(sp) - set(SETPOINT_KEYS):
        raise ConfigError(f"{where}setpoint must be a mapping with keys {', '.join(SETPOINT_KEYS)}")
    overrides['controller'].update({SETPOINT_KEYS[k]: (list(v) if isinstance(v, (list, tuple)) else v)
                                    for k, v in sp.items()})
    for node in NODES:  # check every value now, before any node starts
        records_for(node, overrides[node], origin=where)
    return Scenario(name=name, description=str(s.get('description', '')), duration_s=float(duration),
                    overrides=overrides)


def resolve(params_file: Path | None, scenario: Scenario | None) -> dict[str, dict[type, Any]]:
    """Per node, the records it will run with: defaults < parameter file < scenario."""
    result = {}
    for node in NODES:
        values = node_parameters(params_file, node) if params_file is not None else {}
        if scenario is not None:
            values.update(scenario.overrides.get(node, {}))
        origin = f'{params_file}: ' if params_file is not None else ''
        result[node] = records_for(node, values, origin=origin)
    return result


def twin_config(records: dict[str, dict[type, Any]]) -> TwinConfig:
    """The TwinConfig the monolithic runner uses for the same per-node records."""
    plant, ctrl = records['plant'], records['controller']
    timing = plant[TimingParams]
    for node in NODES:
        other = records[node][TimingParams]
        if (other.rate_hz, other.duration_s) != (timing.rate_hz, timing.duration_s):
            raise ConfigError(f'{node} runs at rate_hz={other.rate_hz}, duration_s={other.duration_s} '
                              f'but plant at rate_hz={timing.rate_hz}, duration_s={timing.duration_s}')
    model = records['friction_compensator'][DrillstringParams]
    if ctrl[DrillstringParams] != model:
        raise ConfigError('controller and friction_compensator assume different drillstrings (j1, j2, c1, c2, k): '
                          'give both the same model')
    return TwinConfig(drillstring=plant[DrillstringParams], drillstring_model=model, friction=plant[FrictionParams],
                      friction_model=records['friction_compensator'][FrictionParams],
                      initial=plant[InitialState], drive=records['top_drive'][DriveParams],
                      controller=ctrl[ControllerParams], setpoint=ctrl[SetpointParams], timing=timing,
                      noise=plant[NoiseParams], compensator=records['friction_compensator'][CompensatorParams],
                      observer=records['friction_compensator'][ObserverParams])


def ros_parameter_file(records: dict[str, dict[type, Any]], namespace: str = 'drill') -> dict[str, Any]:
    """A ROS 2 YAML parameter mapping that gives every node exactly these records."""
    out: dict[str, Any] = {}
    for node, recs in records.items():
        params: dict[str, Any] = {}
        for rec in recs.values():
            for k, v in asdict(rec).items():
                params[k] = list(v) if isinstance(v, tuple) else v
        out[f'/{namespace}/{node}'] = {'ros__parameters': params}
    return out


def with_timing(records: dict[str, dict[type, Any]], **changes: Any) -> dict[str, dict[type, Any]]:
    """The same records with TimingParams fields changed on every node."""
    return {node: {cls: (replace(rec, **changes) if cls is TimingParams else rec) for cls, rec in recs.items()}
            for node, recs in records.items()}


def gated_records(records: dict[str, dict[type, Any]], observers: int) -> dict[str, dict[type, Any]]:
    """The records with the clock source's start gate counting its twin peers (from the wiring)
    plus ``observers`` more subscribers of its first topic."""
    source = dict(records[TWIN.clock_source])
    gate = TWIN.published_by(TWIN.clock_source)[0]
    source[StartGateParams] = StartGateParams(joint_states_subscribers=len(TWIN.subscribers(gate)) + observers)
    return {**records, TWIN.clock_source: source}
