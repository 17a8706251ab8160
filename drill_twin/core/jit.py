"""Optional JIT compilation of the scalar kernels.

The kernels are plain Python on ``math``; numba compiles them when it is installed (it is a
declared dependency) unless ``DRILL_TWIN_NO_JIT=1``. Either way the same source runs, so the
nodes and the monolithic runner share one implementation of every equation.
"""
from __future__ import annotations

import os
from typing import Any, Callable

try:  # pragma: no cover - exercised by whichever branch the machine has
    if os.environ.get('DRILL_TWIN_NO_JIT') == '1':
        raise ImportError('disabled by DRILL_TWIN_NO_JIT=1')
    from numba import njit as _njit
    JIT_ENABLED = True
except ImportError:  # pragma: no cover
    _njit = None
    JIT_ENABLED = False


def kernel(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Compile ``fn`` in nopython mode with an on-disk cache (or return it unchanged), inlined into
    its callers: the generated monolithic loop then keeps the devices' small arrays and scalars in
    registers (measured: 17 000x against 10 800x real time without inlining)."""
    if _njit is None:
        return fn
    return _njit(cache=True, nogil=True, inline='always')(fn)


def large_kernel(fn: Callable[..., Any]) -> Callable[..., Any]:
    """A kernel too large to inline everywhere (the plant's integrator): called, not inlined, which
    keeps a cold start's compilation to seconds."""
    if _njit is None:
        return fn
    return _njit(cache=True, nogil=True)(fn)


device_kernel = kernel   # a device's update and output functions
