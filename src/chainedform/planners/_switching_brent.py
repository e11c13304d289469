"""Private: Brent's minimisation of a scalar function on a bracket.

Used by the level searches (:mod:`._line_search`, :mod:`._switching_equal`) and
by the brake-duration search of moving starts (:mod:`._two_level`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["brent_minimise"]

_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0
#: Relative and absolute tolerances on the minimiser.
_XTOL_REL, _XTOL_ABS = 1e-9, 1e-12


def brent_minimise(
    f: Callable[[float], float], a: float, c: float, y0: float, v0: float
) -> tuple[float, float]:
    """Brent's method (golden section with parabolic steps) for ``f`` on ``[a, c]``.

    Parameters
    ----------
    f : callable
        ``f(y) -> float`` (``inf`` where undefined).
    a, c : float
        The bracket, ``a < c``.
    y0, v0 : float
        A point of the bracket and ``f(y0)`` (a grid point, say); the search starts
        there when it lies strictly inside.

    Returns
    -------
    (y, value)
        The best point seen, ``(y0, v0)`` included.
    """
    best_y, best_v = y0, v0
    cgold = 1.0 - _INV_PHI
    x = w = v = y0 if a < y0 < c else a + cgold * (c - a)
    fx = fw = fv = f(x)
    d = e = 0.0
    for _ in range(100):
        m = 0.5 * (a + c)
        tol1 = _XTOL_REL * abs(x) + _XTOL_ABS
        tol2 = 2.0 * tol1
        if abs(x - m) <= tol2 - 0.5 * (c - a):
            break
        parabolic = False
        if abs(e) > tol1:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            if abs(p) < abs(0.5 * q * e) and q * (a - x) < p < q * (c - x):
                e, d = d, p / q
                u = x + d
                if u - a < tol2 or c - u < tol2:
                    d = tol1 if m >= x else -tol1
                parabolic = True
        if not parabolic:
            e = (a - x) if x >= m else (c - x)
            d = cgold * e
        u = x + d if abs(d) >= tol1 else x + (tol1 if d > 0 else -tol1)
        fu = f(u)
        if fu <= fx:
            if u >= x:
                a = x
            else:
                c = x
            v, fv, w, fw, x, fx = w, fw, x, fx, u, fu
        else:
            if u < x:
                a = u
            else:
                c = u
            if fu <= fw or w == x:
                v, fv, w, fw = w, fw, u, fu
            elif fu <= fv or v in (x, w):
                v, fv = u, fu
    if fx < best_v:
        best_y, best_v = x, fx
    return best_y, best_v
