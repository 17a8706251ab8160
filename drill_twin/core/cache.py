"""drill_twin's on-disk cache: ``$DRILL_TWIN_CACHE``, else ``$XDG_CACHE_HOME/drill_twin``, else
``~/.cache/drill_twin`` (a fresh temporary directory when none of them can be written)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def cache_dir(sub: str) -> Path:
    """The cache's subdirectory ``sub``, created if needed."""
    base = os.environ.get('DRILL_TWIN_CACHE') or os.path.join(
        os.environ.get('XDG_CACHE_HOME') or os.path.expanduser('~/.cache'), 'drill_twin')
    path = Path(base) / sub
    try:
        path.mkdir(parents=True, exist_ok=True)
        return path
    except OSError:
        return Path(tempfile.mkdtemp(prefix=f'drill_twin_{sub}_'))
