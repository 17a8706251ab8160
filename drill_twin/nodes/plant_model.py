"""Which plant model a node process runs, from its ROS arguments: the distributed string plant when
the plant node is given a ``string_file`` parameter (``-p string_file:=FILE``, or in a
``--params-file`` under ``/**`` or the plant's own key), else the two-inertia plant. The other
devices are the same in either wiring."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import yaml

from ..core.wiring import PLANT_MODELS, TWIN, Wiring


def _file_names_string(path: str, node: str) -> bool:
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False   # the node's own parameter loading reports the file
    if not isinstance(data, dict):
        return False
    for key, section in data.items():
        if key == '/**' or str(key).rstrip('/').split('/')[-1] == node:
            params = section.get('ros__parameters') if isinstance(section, dict) else None
            if isinstance(params, dict) and 'string_file' in params:
                return True
    return False


def plant_model_from_args(args: Sequence[str]) -> str:
    """The plant model (a key of PLANT_MODELS) of a process started with ``args``."""
    args = list(args)
    node = TWIN.clock_source
    for i, a in enumerate(args):
        if a in ('-p', '--param') and i + 1 < len(args) and args[i + 1].startswith('string_file:='):
            return 'string'
        if a == '--params-file' and i + 1 < len(args) and _file_names_string(args[i + 1], node):
            return 'string'
    return 'two_inertia'


def wiring_from_args(args: Sequence[str]) -> Wiring:
    """The wiring the plant node of a process started with ``args`` belongs to."""
    return PLANT_MODELS[plant_model_from_args(args)]
