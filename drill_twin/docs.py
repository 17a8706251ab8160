"""Generated documentation: the parameter table of the README, from the parameter specs."""
from __future__ import annotations

from dataclasses import fields

from .core.config import NODE_RECORDS
from .core.params import TimingParams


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


if __name__ == '__main__':
    print(parameter_table())
