"""Parameter files and scenario files: loading, validation, and the mapping onto nodes.

A parameter file is a ROS 2 YAML parameter file (``/**:`` for every node, ``/**/<node>:`` or
``/<ns>/<node>:`` for one node). A scenario file says what one run does::

    scenario:
      name: paper_pi_compensation
      duration_s: 60.0
      clock_mode: lockstep      # the default for a scenario file (realtime: the wall clock)
      rate_hz: 100.0
      setpoint: {times: [0.0], values: [10.0], interpolation: step}
      controller: {mode: pi, kp: 2.0, ki: 9.0, friction_compensation: true}
      plant: {}                 # any plant parameter
      top_drive: {}             # any top_drive parameter
      friction_compensator: {}  # the compensator's friction model

Both are checked completely (unknown keys, types, ranges) before anything starts.
"""
from __future__ import annotations

import difflib
import re
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Iterable, Mapping

from .params import (CompensatorParams, ControllerParams, DriveParams, DrillstringParams, FrictionParams,
                     InitialState, NoiseParams, ObserverParams, ParameterError, SetpointParams, StartGateParams,
                     TimingParams, from_mapping)
from .spec import finite_number
from .twin import TwinConfig, wiring_of
from .yaml_file import read_yaml, top_section, unknown_name
from .string_file import StringFileError
from .string_equivalent import two_inertia_equivalent
from .string_plant import StringPlantParams, string_of
from .plugins import DeviceChoice, PluginError, plugged
from .wiring import NAMESPACE, PLANT_MODELS, TWIN, Wiring
from .errors import ConfigError  # noqa: F401  (defined there, for the CLI; everything imports it from here)


def node_records(wiring: Wiring = TWIN) -> dict[str, tuple[type, ...]]:
    """Per node: its parameter records, from the wiring's devices (the clock source also holds the start gate,
    a plugin's node its DeviceChoice)."""
    return {name: (*device.records, *((StartGateParams,) if name == wiring.clock_source else ()),
                   *((DeviceChoice,) if wiring.entry(name).plugin else ()))
            for name, device in wiring.devices.items()}


NODE_RECORDS: dict[str, tuple[type, ...]] = node_records(TWIN)
NODES = tuple(NODE_RECORDS)
NAME = re.compile(r'[A-Za-z0-9_.-]{1,100}')   # a scenario (run, bag) name: one path component


def _field_names(classes: tuple[type, ...]) -> set[str]:
    return {f.name for cls in classes for f in fields(cls)}


ALL_PARAMETERS = frozenset(_field_names((TimingParams, *{c for cs in NODE_RECORDS.values() for c in cs})))


def unknown_parameter(names: Iterable[str], allowed: Iterable[str]) -> str | None:
    """The refusal of the first of ``names`` not in ``allowed``, naming the nearest allowed name; or None."""
    return unknown_name(names, allowed)


def _load_yaml(path: Path) -> Any:
    return read_yaml(path, ConfigError)


def node_parameters(path: Path, node: str, wiring: Wiring = TWIN) -> dict[str, Any]:
    """The ros__parameters a node named ``node`` gets from a parameter file (``/**`` first)."""
    data = _load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f'{path}: expected a mapping of node names to ros__parameters')
    merged: dict[str, Any] = {}
    sections = ('recorder', 'replay', *NODES)
    for key in data:
        if key != '/**' and str(key).rstrip('/').split('/')[-1] not in sections:
            near = difflib.get_close_matches(str(key).rstrip('/').split('/')[-1], sections, n=1)
            raise ConfigError(f"{path}: {key!r} names no node of the twin ("
                              + (f'did you mean {near[0]!r}?)' if near else f"expected /** or /**/NODE, NODE one of "
                                 f"{', '.join(sections)})"))
    for key in sorted(data, key=lambda k: k != '/**'):
        section = data[key]
        if not (key == '/**' or str(key).rstrip('/').split('/')[-1] == node):
            continue
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'), dict):
            raise ConfigError(f'{path}: {key!r} has no ros__parameters mapping')
        # /** is for every node: a name of another node's is fine there, a name of no node's is not
        unknown = unknown_parameter(section['ros__parameters'], ALL_PARAMETERS if key == '/**' else
                                    _field_names((TimingParams, *NODE_RECORDS[node])))
        if unknown is not None:
            raise ConfigError(f'{path}: {key}: {unknown}')
        merged.update(section['ros__parameters'])
    allowed = _field_names((TimingParams, *node_records(wiring)[node]))
    return {k: v for k, v in merged.items() if k in allowed}


def records_for(node: str, values: Mapping[str, Any], base: Mapping[type, Any] | None = None,
                origin: str = '', wiring: Wiring = TWIN) -> dict[type, Any]:
    """Validated records of one node from flat parameter values (a string plant's file read and checked too)."""
    out: dict[type, Any] = {}
    for cls in (TimingParams, *node_records(wiring)[node]):
        names = {f.name for f in fields(cls)}
        mine = {k: v for k, v in values.items() if k in names}
        try:
            out[cls] = from_mapping(cls, mine, base=None if base is None else base.get(cls))
        except ParameterError as exc:
            raise ConfigError(f'{origin}{node}: {exc}') from None
    if StringPlantParams in out:
        try:
            string_of(out[StringPlantParams])
        except StringFileError as exc:
            raise ConfigError(f'{origin}{node}: string_file {exc}') from None
    return out


ROLE = TWIN.roles
SCENARIO_KEYS = {'name', 'description', 'duration_s', 'clock_mode', 'rate_hz', 'setpoint', 'step_timeout_s',
                 'startup_timeout_s', 'plant_model', 'string', 'devices', *TWIN.names}   # and a section per device
DEFAULT_CLOCK = 'lockstep'   # a scenario file that names no clock_mode: every step once, as fast as the loop allows
SETPOINT_KEYS = {'times': 'setpoint_times', 'values': 'setpoint_values', 'interpolation': 'setpoint_interpolation'}


@dataclass(frozen=True)
class Scenario:
    """One run: its name, and the parameter values each node gets on top of the parameter file."""

    name: str
    description: str
    duration_s: float
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)  # node -> {param: value}
    plant_model: str = 'two_inertia'   # a key of wiring.PLANT_MODELS
    devices: dict[str, str] = field(default_factory=dict)   # node -> the plugin device it runs (core/plugins.py)
    clock_stated: bool = True          # False: the file names no clock_mode, so it runs in lockstep (DEFAULT_CLOCK)

    @property
    def wiring(self) -> Wiring:
        return plugged(PLANT_MODELS[self.plant_model], self.devices)

    def record(self) -> dict[str, Any]:
        """What a bag keeps of the scenario it was recorded from (custom_data ``drill_twin.scenario``)."""
        return {'name': self.name, 'description': self.description, 'plant_model': self.plant_model,
                'duration_s': self.duration_s}


def load_scenario(path: Path) -> Scenario:
    """Read and check a scenario file; raises ConfigError naming the file and the bad key or value."""
    where = f'{path}: '
    data = _load_yaml(path)
    s = top_section(data, 'scenario', SCENARIO_KEYS, where, ConfigError)
    name = s.get('name', Path(path).stem)
    if not isinstance(name, str) or not NAME.fullmatch(name) or set(name) == {'.'}:
        raise ConfigError(f'{where}name={name!r} must be a file name: letters, digits, _ . - (not only dots), '
                          'no path components')
    if 'duration_s' not in s:
        raise ConfigError(f'{where}duration_s is missing (simulated seconds, > 0)')
    duration = s['duration_s']
    if not finite_number(duration) or not 0 < duration <= 1e7:
        raise ConfigError(f'{where}duration_s={str(duration)[:40]} must be a number in (0, 1e7] [s]')
    model = s.get('plant_model', 'two_inertia')
    if model not in PLANT_MODELS:
        raise ConfigError(f"{where}plant_model={model!r} is not allowed (expected one of: {', '.join(PLANT_MODELS)})")
    if 'string' in s and model != 'string':
        raise ConfigError(f'{where}string is given but plant_model={model!r} (the string file is for plant_model: '
                          'string)')
    devices = s.get('devices') or {}
    if not isinstance(devices, dict) or not all(isinstance(v, str) for v in devices.values()):
        raise ConfigError(f'{where}devices must map a node of the twin to the name of an installed plugin device')
    try:
        wiring = plugged(PLANT_MODELS[model], devices)
    except PluginError as exc:
        raise ConfigError(f'{where}{exc}') from None
    records = node_records(wiring)
    common = {'duration_s': float(duration), 'clock_mode': DEFAULT_CLOCK}
    for key in ('clock_mode', 'rate_hz', 'step_timeout_s', 'startup_timeout_s'):
        if key in s:
            common[key] = s[key]
    overrides: dict[str, dict[str, Any]] = {n: dict(common) for n in NODES}
    for node in NODES:
        section = s.get(node) or {}
        if not isinstance(section, dict):
            raise ConfigError(f'{where}{node} must be a mapping of parameter names to values')
        allowed = _field_names(records[node])
        bad = sorted(set(section) - allowed)
        if bad:
            raise ConfigError(f"{where}{node}: unknown parameter(s) {', '.join(bad)} "
                              f"(allowed: {', '.join(sorted(allowed))})")
        overrides[node].update(section)
    for node, plugin in devices.items():
        overrides[node]['device'] = plugin
    sp = s.get('setpoint') or {}
    if not isinstance(sp, dict) or set(sp) - set(SETPOINT_KEYS):
        raise ConfigError(f"{where}setpoint must be a mapping with keys {', '.join(SETPOINT_KEYS)}")
    overrides[ROLE.controller].update({SETPOINT_KEYS[k]: (list(v) if isinstance(v, (list, tuple)) else v)
                                    for k, v in sp.items()})
    if 'string' in s:
        if not isinstance(s['string'], str) or not s['string']:
            raise ConfigError(f"{where}string={s['string']!r} must be the path of a string description file")
        overrides[ROLE.plant]['string_file'] = _beside(Path(path), s['string'])
    for node in NODES:  # check every value now, before any node starts (the string file too)
        checked = records_for(node, overrides[node], origin=where, wiring=wiring)
        if node == ROLE.plant and StringPlantParams in checked:
            model_of_string = asdict(two_inertia_equivalent(string_of(checked[StringPlantParams])[0]))
    if model == 'string':   # what the observer and controllers assume: the string's two-inertia equivalent
        for node in (ROLE.controller, ROLE.estimator):
            for key, value in model_of_string.items():
                overrides[node].setdefault(key, value)
    for node in NODES:  # a plugin that reads the string file reads the plant's (stated once: `string:`, `plant:`)
        if node != ROLE.plant and StringPlantParams in records[node]:
            given = sorted(_field_names((StringPlantParams,)) & set(overrides[node]))
            if given:
                raise ConfigError(f"{where}{node}: {', '.join(given)}: this device reads the plant's string "
                                  "(set it with string: and plant:)")
            for key in _field_names((StringPlantParams,)):
                overrides[node][key] = overrides[ROLE.plant].get(key, getattr(StringPlantParams(), key))
    return Scenario(name=name, description=str(s.get('description', '')), duration_s=float(duration),
                    overrides=overrides, plant_model=model, devices=dict(devices),
                    clock_stated='clock_mode' in s)


def _beside(scenario: Path, name: str) -> str:
    """A string file named in a scenario: beside the scenario if it is there, else as given (looked up from
    the working directory, then the package share directory)."""
    near = scenario.parent / name
    return str(near) if not Path(name).is_absolute() and near.exists() else name


def resolve(params_file: Path | None, scenario: Scenario | None) -> dict[str, dict[type, Any]]:
    """Per node, the records it will run with: defaults < parameter file < scenario."""
    result = {}
    wiring = scenario.wiring if scenario is not None else TWIN
    for node in NODES:
        values = node_parameters(params_file, node, wiring) if params_file is not None else {}
        if scenario is not None:
            values.update(scenario.overrides.get(node, {}))
        origin = f'{params_file}: ' if params_file is not None else ''
        result[node] = records_for(node, values, origin=origin, wiring=wiring)
    return result


def twin_config(records: dict[str, dict[type, Any]]) -> TwinConfig:
    """The TwinConfig the monolithic runner uses for the same per-node records."""
    def get(node: str, cls: type) -> Any:   # a record of the node (its defaults where a plugin runs instead)
        return records[node].get(cls) or cls()
    plant = records[ROLE.plant]
    timing = plant[TimingParams]
    for node in NODES:
        other = records[node][TimingParams]
        if (other.rate_hz, other.duration_s) != (timing.rate_hz, timing.duration_s):
            raise ConfigError(f'{node} runs at rate_hz={other.rate_hz}, duration_s={other.duration_s} '
                              f'but plant at rate_hz={timing.rate_hz}, duration_s={timing.duration_s}')
    model = get(ROLE.estimator, DrillstringParams)
    if records[ROLE.controller].get(DrillstringParams, model) != model:
        raise ConfigError(f'{ROLE.controller} and {ROLE.estimator} assume different drillstrings (j1, j2, c1, c2, '
                          'k): give both the same model')
    string = plant.get(StringPlantParams)
    plugins = {n: {c: r for c, r in recs.items() if c is not TimingParams}
               for n, recs in records.items() if DeviceChoice in recs}
    return TwinConfig(drillstring=get(ROLE.plant, DrillstringParams), drillstring_model=model,
                      friction=get(ROLE.plant, FrictionParams), friction_model=get(ROLE.estimator, FrictionParams),
                      initial=get(ROLE.plant, InitialState), drive=get(ROLE.drive, DriveParams),
                      controller=get(ROLE.controller, ControllerParams), setpoint=get(ROLE.controller, SetpointParams),
                      timing=timing, noise=get(ROLE.plant, NoiseParams),
                      compensator=get(ROLE.estimator, CompensatorParams),
                      observer=get(ROLE.estimator, ObserverParams),
                      plant_model='two_inertia' if string is None else 'string',
                      string=string or StringPlantParams(), plugins=plugins)


def ros_parameter_file(records: dict[str, dict[type, Any]], namespace: str = NAMESPACE) -> dict[str, Any]:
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
    wiring = wiring_of(records)
    source = dict(records[wiring.clock_source])
    gate = wiring.published_by(wiring.clock_source)[0]
    source[StartGateParams] = StartGateParams(joint_states_subscribers=len(wiring.subscribers(gate)) + observers)
    return {**records, wiring.clock_source: source}
