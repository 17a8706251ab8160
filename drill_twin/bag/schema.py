"""Message definitions as rosbag2 stores them: ros2msg text with dependencies, and RIHS01 hashes.

The text comes from the ``.msg`` files the message packages install under ``share/<pkg>/msg/``
(a ROS install or the PyPI wheels); the hash from the ``.json`` type descriptions beside them.
"""
from __future__ import annotations

import json
import os
import re
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
              'uint32', 'int64', 'uint64', 'string', 'wstring'}
SEPARATOR = '=' * 80


class SchemaError(LookupError):
    """A message type whose definition cannot be found."""


@dataclass(frozen=True)
class MessageDefinition:
    type_name: str      # pkg/msg/Type
    text: str           # ros2msg schema data (the .msg text plus dependencies)
    type_hash: str      # RIHS01_... or ''


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / 'share' for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    dirs.append(Path(sys.prefix) / 'share')
    return dirs


def _msg_file(pkg: str, name: str, suffix: str) -> Path | None:
    for share in _share_dirs():
        p = share / pkg / 'msg' / f'{name}{suffix}'
        if p.is_file():
            return p
    return None


def _split(type_name: str) -> tuple[str, str]:
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise SchemaError(f'{type_name!r} is not a message type name (expected pkg/msg/Type)')


def _dependencies(pkg: str, text: str) -> list[str]:
    deps = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line or '=' in line.split()[0]:
            continue
        field_type = re.sub(r'\[.*\]$', '', line.split()[0])
        field_type = re.sub(r'<=\d+$', '', field_type)
        if field_type in PRIMITIVES or field_type.startswith(('string<', 'wstring<')):
            continue
        deps.append(field_type if '/' in field_type else f'{pkg}/{field_type}')
    return deps


@lru_cache(maxsize=None)
def message_definition(type_name: str) -> MessageDefinition:
    """The rosbag2 schema of ``type_name``; raises SchemaError when it is not installed."""
    pkg, name = _split(type_name)
    path = _msg_file(pkg, name, '.msg')
    if path is None:
        raise SchemaError(f'no definition of {type_name} under share/{pkg}/msg/ in {_share_dirs()}')
    text = path.read_text()
    seen: list[str] = []

    def visit(p: str, body: str) -> None:
        for dep in _dependencies(p, body):
            dpkg, dname = _split(dep)
            key = f'{dpkg}/{dname}'
            if key in seen:
                continue
            seen.append(key)
            dpath = _msg_file(dpkg, dname, '.msg')
            if dpath is None:
                raise SchemaError(f'no definition of {key} (needed by {type_name})')
            visit(dpkg, dpath.read_text())

    visit(pkg, text)
    parts = [text.rstrip('\n')]
    for key in seen:
        dpkg, dname = _split(key)
        parts += [SEPARATOR, f'MSG: {key}', _msg_file(dpkg, dname, '.msg').read_text().rstrip('\n')]
    return MessageDefinition(f'{pkg}/msg/{name}', '\n'.join(parts) + '\n', _type_hash(pkg, name))


def _type_hash(pkg: str, name: str) -> str:
    path = _msg_file(pkg, name, '.json')
    if path is None:
        return ''
    try:
        hashes = json.loads(path.read_text())['type_hashes']
        return next(h['hash_string'] for h in hashes if h['type_name'] == f'{pkg}/msg/{name}')
    except (ValueError, KeyError, StopIteration):
        return ''
