"""The bag layer's error, in a module that imports nothing (the CLI catches it before any bag is read)."""
from __future__ import annotations


class BagError(ValueError):
    """A file or directory that cannot be read as a bag; the message says which and why."""
