"""Compilation of the scalar kernels: numba (the default; a declared dependency) or plain Python.

The kernels are plain Python on ``math``. Which way they run is chosen once per process, by an explicit
call, ``KERNELS.choose(compiled)``, that an entry point makes before it imports a kernel module (the
one-device node executables choose plain Python: drill_twin.nodes.entry). Without a call, the first
kernel built takes numba. A choice that contradicts kernels already built raises: the mode never depends
silently on import order. Either way the same source runs, so the nodes and the monolithic runner share
one implementation of every equation (bit for bit: tested).
"""
from __future__ import annotations

from typing import Any, Callable


class KernelBuilder:
    """Builds every kernel of the process one way: compiled by numba, or the plain function."""

    def __init__(self) -> None:
        self._compiled: bool | None = None   # None: not chosen yet
        self._built = 0                      # kernels built so far

    def choose(self, compiled: bool) -> None:
        """Compile with numba (``True``) or run plain Python; before the first kernel is built, or the same
        way they were. Plain Python never imports numba."""
        if self._built and self._compiled != compiled:
            raise RuntimeError(f'{self._built} kernels are already built '
                               f"{'with numba' if self._compiled else 'as plain Python'}: choose before "
                               'importing a module of drill_twin.core that defines kernels')
        self._compiled = compiled

    @property
    def compiled(self) -> bool:
        """Whether kernels are (or will be) compiled; fixes the default choice, numba, if none was made."""
        if self._compiled is None:
            self._compiled = True
        return self._compiled

    def _build(self, fn: Callable[..., Any], **options: Any) -> Callable[..., Any]:
        compiled = self.compiled
        self._built += 1
        if not compiled:
            return fn
        from numba import njit
        return njit(cache=True, nogil=True, **options)(fn)

    def kernel(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn`` compiled in nopython mode with an on-disk cache, inlined into its callers: the generated
        monolithic loop then keeps the devices' small arrays and scalars in registers (measured: 17 000x
        against 10 800x real time without inlining). Or ``fn`` unchanged."""
        return self._build(fn, inline='always')

    def large_kernel(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        """A kernel too large to inline everywhere (the plant's integrator): called, not inlined, which
        keeps a cold start's compilation to seconds."""
        return self._build(fn)


KERNELS = KernelBuilder()   # the process's one builder
kernel = KERNELS.kernel
large_kernel = KERNELS.large_kernel
device_kernel = kernel   # a device's update and output functions
