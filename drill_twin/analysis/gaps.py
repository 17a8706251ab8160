"""What a recorded run lacks: the steps the recorder said it never received (``drill_twin.missing_steps``
in metadata.yaml) and the gaps in its joint_states stamps, in lines a verb prints as warnings."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..bag.writer import MISSING_KEY
from ..core.yaml_io import YamlError, load_yaml
from .recording import Recording

MAX_GAPS_NAMED = 5


def recorded_missing(bag: Path) -> dict[str, int]:
    """{topic: steps not in the bag} from the bag's metadata.yaml ({} when it says none or has none)."""
    meta = (bag if bag.is_dir() else bag.parent) / 'metadata.yaml'
    try:
        info = load_yaml(meta.read_text())['rosbag2_bagfile_information']
        missing = load_yaml((info.get('custom_data') or {}).get(MISSING_KEY) or '{}') or {}
        return {str(t): int(n) for t, n in missing.items() if int(n) > 0}
    except (OSError, UnicodeDecodeError, YamlError, KeyError, TypeError, AttributeError, ValueError):
        return {}


def stamp_gaps(t: np.ndarray) -> list[tuple[float, float]]:
    """(from, to) [s] where consecutive joint_states stamps are more than 1.5 periods apart."""
    if len(t) < 3:
        return []
    dt = np.diff(t)
    period = float(np.median(dt))
    at = np.flatnonzero(dt > 1.5 * period) if period > 0 else np.array([], dtype=int)
    return [(float(t[i]), float(t[i + 1])) for i in at]


def incomplete_lines(rec: Recording, bag: Path) -> list[str]:
    """Warnings naming what the run lacks (empty for a complete one)."""
    lines = [f'{topic}: {n} of its steps are not in the bag (the recorder said so in metadata.yaml)'
             for topic, n in sorted(recorded_missing(Path(bag)).items())]
    gaps = stamp_gaps(rec.joint_states.t)
    if gaps:
        named = ', '.join(f'{a:.3f}-{b:.3f} s' for a, b in gaps[:MAX_GAPS_NAMED])
        more = f' and {len(gaps) - MAX_GAPS_NAMED} more' if len(gaps) > MAX_GAPS_NAMED else ''
        lines.append(f'joint_states: {len(gaps)} gap(s) in its stamps: {named}{more}; the metrics span them')
    return lines
