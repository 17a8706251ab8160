"""The errors a command reports in one line (its exit code says which), in a module that imports nothing:
the CLI catches them before it has loaded any model code."""
from __future__ import annotations


class ConfigError(ValueError):
    """A parameter or scenario file that cannot be used; the message names the file and the problem."""


class NonFiniteStateError(RuntimeError):
    """A device's state became NaN or infinite (or its integrator gave up)."""
