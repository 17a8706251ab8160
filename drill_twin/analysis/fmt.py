"""How every printed metric is written: 4 significant figures, fixed-point, with its unit."""
from __future__ import annotations

import math

SIG = 4


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def num(v, unit: str = '', missing: str = 'n/a', sig: int = SIG) -> str:
    """``v`` to ``sig`` significant figures (trailing zeros kept: 0.1700), fixed-point from 1e-3 up, plus
    `` unit``; exact 0 is written 0; ``missing`` for None, nan or inf (e.g. 'not settled')."""
    if not _finite(v):
        return missing
    if v == 0:
        s = '0'
    else:
        exp = int(f'{v:.{sig - 1}e}'.split('e')[1])   # exponent after rounding (9.9996 -> 1.000e+01)
        if exp < -3:
            s = f'{v:.{sig - 1}e}'
        elif exp >= sig - 1:
            s = f'{round(v, sig - 1 - exp):.0f}'
        else:
            s = f'{v:.{sig - 1 - exp}f}'
    return f'{s} {unit}' if unit else s


def pct(fraction, missing: str = 'n/a') -> str:
    """A fraction as a percentage, 4 significant figures."""
    return num(100.0 * fraction, '%', missing) if _finite(fraction) else missing


def span(lo, hi, unit: str) -> str:
    """'lo to hi unit', both to 4 significant figures."""
    return f'{num(lo)} to {num(hi, unit)}'


def par(v, unit: str = '') -> str:
    """A parameter or an input of a run (not a result), as given: 2, 425 N m s/rad, 0.25 rad/s."""
    return f'{v:g} {unit}' if unit else f'{v:g}'
