"""Reading a YAML input file, with one-line errors of the caller's kind."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


def read_yaml(path: str | Path, error: type[Exception]) -> Any:
    """The parsed content of ``path``; raises ``error`` (one line naming the file) if it cannot be read."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise error(f'{path}: cannot read ({exc.strerror})') from None
    except UnicodeDecodeError:
        raise error(f'{path}: not a text file (expected YAML)') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f'{path}: not valid YAML ({str(exc).splitlines()[0]})') from None
