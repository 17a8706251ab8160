"""The compiled monolithic loop, generated from a wiring table.

The schedule is Jacobi (one sample per hop, like devices on a field bus): every device computes
step k from its own state and the outputs *of step k-1* of the devices it listens to, which is
what the nodes do over DDS. For a wiring, :func:`compiled_loop` writes the loop as Python source,
one ``update``/``output`` call per device through the devices' own kernels, and compiles it with
numba (cached on disk, keyed by the source and every module it calls). So there is no second,
hand-written copy of the schedule: a new device in the wiring is in the loop.

The loop is ``loop(out, x_0, .., x_n, p_0, .., p_n, period_ns) -> steps done``: ``out`` has one
row per step (time, then every signal in ``wiring.signals`` order); it returns early (the last
finite step) when a device's state stops being finite.
"""
from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import os
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable

from .jit import JIT_ENABLED
from .wiring import Wiring

_LOOPS: dict[str, Callable[..., int]] = {}
_BY_WIRING: dict[int, tuple[Wiring, Callable[..., int]]] = {}   # id -> (wiring kept alive, loop)


def loop_source(wiring: Wiring) -> str:
    """Python source of the loop for ``wiring`` (see the module docstring)."""
    names = wiring.names
    signals = wiring.signals
    index = {s: i for i, s in enumerate(signals)}
    span, start = {}, 0
    for n in names:
        count = len(wiring.devices[n].outputs)
        span[n] = f'{start}:{start + count}'
        start += count
    xs = ', '.join(f'x{i}' for i in range(len(names)))
    ps = ', '.join(f'p{i}' for i in range(len(names)))
    head = ['import math', 'import importlib', 'import numpy as np', '']
    for i, e in enumerate(wiring.entries):
        module, attr = e.device.split(':')
        head.append(f'_d{i} = getattr(importlib.import_module({module!r}), {attr!r})   # {e.name}')
        head.append(f'update{i}, output{i} = _d{i}.update, _d{i}.output')
    body = [f'def loop(out, {xs}, {ps}, period_ns):',
            f'    y = np.zeros({len(signals)})',
            f'    yp = np.zeros({len(signals)})']
    for i, n in enumerate(names):
        body.append(f'    u{i} = np.zeros({max(1, len(wiring.devices[n].inputs))})')
    body += [f'    output{i}(x{i}, p{i}, y[{span[n]}])' for i, n in enumerate(names)]
    body += ['    n = out.shape[0]',
             '    out[0, 0] = 0 * period_ns * 1e-9',
             f'    for j in range({len(signals)}):',
             '        out[0, 1 + j] = y[j]',
             '    for k in range(1, n):',
             '        t = (k - 1) * period_ns * 1e-9',
             f'        for j in range({len(signals)}):',
             '            yp[j] = y[j]']
    for i, n in enumerate(names):
        for j, source in enumerate(wiring.sources(n)):
            body.append(f'        u{i}[{j}] = yp[{index[source]}]')
        body.append(f'        update{i}(t, x{i}, u{i}, p{i})')
        if wiring.devices[n].finite_state:
            body += [f'        for j in range(x{i}.shape[0]):',
                     f'            if not math.isfinite(x{i}[j]):',
                     '                return k - 1']
    body += [f'        output{i}(x{i}, p{i}, y[{span[n]}])' for i, n in enumerate(names)]
    body += ['        out[k, 0] = k * period_ns * 1e-9',
             f'        for j in range({len(signals)}):',
             '            out[k, 1 + j] = y[j]',
             '    return n - 1']
    return '\n'.join(head + ['', ''] + body) + '\n'


def _fingerprint(wiring: Wiring, source: str) -> str:
    """Hash of the loop's source and of every module its kernels come from (numba's cache does not
    see changes in called functions of other files, so they name the cache file instead)."""
    h = hashlib.sha256(source.encode())
    files = {Path(__file__).parent / f for f in os.listdir(Path(__file__).parent) if f.endswith('.py')}
    for e in wiring.entries:
        files.add(Path(inspect.getsourcefile(importlib.import_module(e.device.split(':')[0]))))
    for f in sorted(files):
        h.update(f.read_bytes())
    return h.hexdigest()[:20]


def _cache_dir() -> Path:
    base = os.environ.get('DRILL_TWIN_CACHE') or os.path.join(
        os.environ.get('XDG_CACHE_HOME') or os.path.expanduser('~/.cache'), 'drill_twin')
    path = Path(base) / 'loops'
    try:
        path.mkdir(parents=True, exist_ok=True)
        return path
    except OSError:
        return Path(tempfile.mkdtemp(prefix='drill_twin_loops_'))


def compiled_loop(wiring: Wiring) -> Callable[..., int]:
    """The loop for ``wiring``, compiled by numba (or plain Python with DRILL_TWIN_NO_JIT=1)."""
    known = _BY_WIRING.get(id(wiring))
    if known is not None and known[0] is wiring:
        return known[1]
    source = loop_source(wiring)
    key = _fingerprint(wiring, source)
    if key in _LOOPS:
        _BY_WIRING[id(wiring)] = (wiring, _LOOPS[key])
        return _LOOPS[key]
    name = f'drill_twin_loop_{key}'
    path = _cache_dir() / f'{name}.py'
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f'.{os.getpid()}.tmp')
        tmp.write_text(source)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    fn: Any = module.loop
    if JIT_ENABLED:
        from numba import njit
        fn = njit(cache=True, nogil=True)(fn)
    _LOOPS[key] = fn
    _BY_WIRING[id(wiring)] = (wiring, fn)
    return fn
