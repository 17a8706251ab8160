"""Generated documentation: the README's parameter and interface tables, from the parameter specs and
the wiring table (``python -m drill_twin.docs`` prints both; the tests hold the README to them)."""
from __future__ import annotations

from dataclasses import fields

from .core.config import NODE_RECORDS
from .core.params import TimingParams
from .core.spec import spec_of
from .core.wiring import FIELDS, TWIN, Wiring
from .interface.topics import CLOCK, INPUT_MISSES, ROS_CLOCK, RUN_START


def _row(f) -> str:
    s = f.metadata['spec']
    d = list(f.default) if isinstance(f.default, tuple) else f.default
    return f"| `{f.name}` | {d!r} | {s.unit} | {s.allowed()} | {'yes' if s.runtime else 'no'} | {s.description} |"


def parameter_table() -> str:
    lines = ['| parameter | default | unit | allowed | runtime | meaning |', '|---|---|---|---|---|---|',
             '| **all nodes** | | | | | |']
    lines += [_row(f) for f in fields(TimingParams)]
    for node, records in NODE_RECORDS.items():
        lines.append(f'| **{node}** | | | | | |')
        lines += [_row(f) for rec in records for f in fields(rec)]
    return '\n'.join(lines)


def _signal(wiring: Wiring, name: str) -> str:
    device = next(d for d in wiring.devices.values() if name in d.output_names)
    s = device.outputs[device.output_names.index(name)]
    bound = f', bound ±{s.bound:g}' if s.bound != float('inf') else ''
    return f'`{name}` {s.description} [{s.unit}{bound}]'


def interface_table(wiring: Wiring = TWIN, namespace: str = 'drill') -> str:
    lines = ['| topic | type | from → to | content (SI units) |', '|---|---|---|---|']
    for t in wiring.topics:
        readers = ', '.join(wiring.subscribers(t)) or 'observers'
        joints = ', '.join(f'`{j}`' for j in t.joints)
        content = '; '.join(f"{f}: {', '.join(_signal(wiring, s) for s in getattr(t, f))}"
                            for f in FIELDS if getattr(t, f))
        lines.append(f'| `/{namespace}/{t.name}` | sensor_msgs/JointState | {t.publisher} → {readers} | '
                     f'joint{"s" if len(t.joints) > 1 else ""} {joints}: {content} |')
    for name, device in wiring.devices.items():
        for c in device.commands:
            spec = spec_of(c.record, c.field)
            lines.append(f'| `/{namespace}/{c.topic}` | std_msgs/Float64 | operator → {name} | '
                         f'{c.description}; allowed {spec.allowed()} |')
    lines.append(f'| `/{namespace}/{CLOCK}` | rosgraph_msgs/Clock | {wiring.clock_source} (lockstep only) | '
                 'simulation time of each step (recorded) |')
    lines.append(f'| `{ROS_CLOCK}` | rosgraph_msgs/Clock | {wiring.clock_source} (lockstep only, while subscribed) | '
                 'the same, for `use_sim_time` nodes (not recorded: two twins on one domain both publish it) |')
    lines.append(f'| `/{namespace}/{RUN_START}` | builtin_interfaces/Time | {wiring.clock_source} (realtime only) | '
                 "ROS time of the run's step 0, published once, transient-local depth 1 (`ros2 topic echo "
                 "--qos-durability transient_local`): a node's run time counts from it, also after a restart |")
    lines.append(f'| `/{namespace}/<node>/{INPUT_MISSES}` | std_msgs/UInt64 | each node (realtime only) | '
                 'inputs held for lack of a fresh sample, total (also logged) |')
    return '\n'.join(lines)


def node_help(name: str, wiring: Wiring = TWIN) -> str:
    """``<executable> --help`` of a device node: what it is, its topics and its parameters."""
    device = wiring.devices[name]
    lines = [f'usage: ros2 run drill_twin {name} [--ros-args -p NAME:=VALUE ... | --params-file FILE '
             '| -r __ns:=/NS]', '', f'{name}: {device.description}', '',
             'subscribes (relative to the namespace, default /drill):']
    lines += [f'  {t.name}: {", ".join(s for s in wiring.sources(name) if s in t.signals)}'
              for t in wiring.subscribed_by(name)]
    lines += ['publishes:'] + [f'  {t.name}: {", ".join(t.signals)}' for t in wiring.published_by(name)]
    lines += [f'  {c.topic} (std_msgs/Float64, in): {c.description}' for c in device.commands]
    lines += ['', 'parameters (name = default [unit] allowed; * may change while running):']
    for cls in (TimingParams, *NODE_RECORDS[name]):
        for f in fields(cls):
            s = f.metadata['spec']
            lines.append(f"  {f.name} = {f.default!r} [{s.unit}] {s.allowed()}{' *' if s.runtime else ''}: "
                         f'{s.description}')
    lines += ['', 'example: ros2 run drill_twin ' + name + ' --ros-args -p clock_mode:=lockstep -p duration_s:=60.0']
    return '\n'.join(lines)


def update_readme(path: str = 'README.md') -> None:
    """Replace both tables in the README (each runs from its header row to the next blank line)."""
    text = open(path).read()
    for table in (parameter_table(), interface_table()):
        start = text.index(table.splitlines()[0])
        text = text[:start] + table + text[text.index('\n\n', start):]
    open(path, 'w').write(text)


if __name__ == '__main__':   # python -m drill_twin.docs [--write]: print the tables, or write them into README.md
    import sys
    if sys.argv[1:] == ['--write']:
        update_readme()
    else:
        print(parameter_table(), interface_table(), sep='\n\n')
