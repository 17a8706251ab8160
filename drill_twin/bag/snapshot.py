"""The parameter snapshot of a recorded run: every node's parameters, from the bag's metadata.yaml
(``custom_data: drill_twin.parameters``, written by the recorder; ``repair`` restores it)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from ..core.yaml_io import YamlError, load_yaml

from .reader import BagError


def parameter_snapshot(bag: Path) -> dict[str, dict[str, Any]]:
    """Every node's parameters as the recorder wrote them into metadata.yaml ({node: {name: value}});
    raises BagError when the bag has none."""
    meta = (bag if bag.is_dir() else bag.parent) / 'metadata.yaml'
    try:
        info = load_yaml(meta.read_text())['rosbag2_bagfile_information']
        text = (info.get('custom_data') or {}).get('drill_twin.parameters', '')
        snapshot = {n: v.get('ros__parameters', {}) for n, v in (load_yaml(text) or {}).items()}
    except (OSError, UnicodeDecodeError, YamlError, KeyError, TypeError, AttributeError) as exc:
        raise BagError(f'{meta}: no readable parameter snapshot ({type(exc).__name__})') from None
    if not snapshot:   # re-driving with default parameters would silently answer another question
        raise BagError(f"{meta}: no parameter snapshot (custom_data 'drill_twin.parameters'); a bag recorded by "
                       'drill_twin holds one, and `drill-twin repair` restores it from the MCAP file')
    return snapshot
