"""Private: minimising the two-level cost along lines of fixed level (grid, zoom, Brent).

See :mod:`chainedform.planners._levels` for why the minima lie on these lines.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._validation import FloatArray
from ._level_costs import (
    _KEEP,
    _UNIT_GRID,
    MAX_DISPLACEMENT,
    _disp_cost,
    _slot_displacements,
    cost,
    displacements,
)


def _point_cost(
    s1: float,
    s2: float,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    w1: float,
    w2: float,
) -> float:
    """``_scalar_choice(...).cost`` without building the :class:`LevelChoice`."""
    return _disp_cost(_slot_displacements(s1, s2, x2, g2, d1_total, d3_total), w1, w2)


def _line_levels(
    which: np.ndarray, fixed: FloatArray, y: FloatArray
) -> tuple[FloatArray, FloatArray]:
    s1 = np.where(which[:, None] == 0, fixed[:, None], y)
    s2 = np.where(which[:, None] == 0, y, fixed[:, None])
    return s1, s2


def _line_grid_costs(
    which: list[int],
    fixed: FloatArray,
    y: FloatArray,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    w1: float,
    w2: float,
    levels_small: bool,
) -> FloatArray:
    """``cost(displacements(s1, s2, ...))`` on the line grids, ``inf`` where ``s1 == s2``.

    The same arithmetic as :func:`cost` (bit-identical values) in fewer array passes: the
    five displacements go into one stacked array so that ``abs`` and ``sqrt`` run once,
    and with all levels far below ``MAX_DISPLACEMENT`` (``levels_small``) only the two
    ``u1`` displacements need the admissibility check.
    """
    if not levels_small:
        s1, s2 = _line_levels(np.array(which, dtype=np.intp), fixed, y)
        values = cost(displacements(s1, s2, x2, g2, d1_total, d3_total), w1, w2)
        values[s1 == s2] = np.inf
        return values
    # the levels row by row (a handful of lines): cheaper than two np.where
    s1 = y.copy()
    s2 = y.copy()
    for r, (wk, fx) in enumerate(zip(which, fixed.tolist(), strict=True)):
        if wk == 0:
            s1[r] = fx
        else:
            s2[r] = fx
    disp = np.empty((5, *y.shape))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        np.subtract(s1, x2, out=disp[0])
        np.subtract(s2, s1, out=disp[2])
        # d1 = (D3 - s2 D1) / (s1 - s2) = (s2 D1 - D3) / (s2 - s1), exactly (IEEE negation)
        np.divide(s2 * d1_total - d3_total, disp[2], out=disp[1])
        np.subtract(d1_total, disp[1], out=disp[3])
        np.subtract(g2, s2, out=disp[4])
        np.abs(disp, out=disp)
        # h = 0 (s1 == s2) gives an infinite or undefined d1: inadmissible like the too large
        ok = np.maximum(disp[1], disp[3]) <= MAX_DISPLACEMENT
        np.sqrt(disp, out=disp)
        u2 = disp[0] + disp[2]
        u2 += disp[4]
        u1 = disp[1] + disp[3]
        if w2 != 1.0:
            u2 *= w2
        if w1 != 1.0:
            u1 *= w1
        u2 += u1
    u2[~ok] = np.inf
    return u2


def _minimise_on_lines(
    lines: list[tuple[int, float]],
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    w1: float,
    w2: float,
    b: float,
    best_value: float,
    single: float | None,
) -> tuple[float, float] | None:
    """The best levels ``(s1, s2)`` found on the lines (``None`` if nothing finite)."""
    lines = [(w, a) for w, a in lines if abs(a) <= b]
    if not lines:
        return None
    which_list = [w for w, _ in lines]
    fixed_list = [a for _, a in lines]
    fixed = np.array(fixed_list, dtype=np.float64)
    # Search interval: J >= w2 sqrt(|s1 - s2|), so |y - fixed| <= (J_best / w2)**2.
    size = 1.0 + abs(x2) + abs(g2) + abs(d3_total) + abs(d1_total)
    if math.isfinite(best_value) and best_value / w2 < 1e100:
        radius = (best_value / w2) ** 2 * (1.0 + 1e-9)
    else:
        radius = 16.0 * size**2
    y = fixed[:, None] + radius * _UNIT_GRID
    if math.isfinite(b):
        y = np.clip(y, -b, b)
    # every level on the grids is at most this in magnitude (the radius, the fixed level,
    # or the bound); the other u2 displacements add x2 or g2
    reach = min(radius + max(map(abs, fixed_list)), b) + abs(x2) + abs(g2)
    values = _line_grid_costs(
        which_list, fixed, y, x2, g2, d1_total, d3_total, w1, w2, reach < 1e-3 * MAX_DISPLACEMENT
    )
    best: tuple[float, float, float] | None = None
    # the cusps of every line (where one phase vanishes) are local minima as they stand
    kinks = [x2, g2, x2 if single is None else single, -b, b]
    cusps: list[list[tuple[float, float]]] = []
    kinks = [yk for yk in kinks if math.isfinite(yk) and abs(yk) <= b]
    line_costs = []
    for wk, fx in lines:
        on_line = []
        f = _line_cost_function(wk, fx, x2, g2, d1_total, d3_total, w1, w2)
        line_costs.append(f)
        for yk in kinks:
            if yk != fx:
                vk = f(yk)
                on_line.append((yk, vk))
                if best is None or vk < best[0]:
                    best = (vk, fx, yk) if wk == 0 else (vk, yk, fx)
        cusps.append(on_line)
    # brackets around the best local minima of the grid of every line
    n_lines, n_pts = values.shape
    is_min = values < np.inf
    is_min[:, 1:] &= values[:, 1:] <= values[:, :-1]
    is_min[:, :-1] &= values[:, :-1] <= values[:, 1:]
    flat = np.flatnonzero(is_min)
    if flat.size:
        grid_values = values.ravel()[flat]
        order = np.argsort(grid_values)[: _KEEP * n_lines].tolist()
        gv = grid_values.tolist()
        idx = flat.tolist()
        # a grid minimum far above the best one cannot win after refinement
        limit = 1.2 * gv[order[0]]
        for k in order:
            v_rc = gv[k]
            if not v_rc <= limit:
                continue
            r, c = divmod(idx[k], n_pts)
            fx, wk = fixed_list[r], which_list[r]
            y_row = y[r]
            y_c = float(y_row[c])
            # The neighbouring *distinct* grid levels: clipping to the bound repeats levels,
            # and a minimum beside the bound lies between the last free level and the bound.
            i_lo = int(np.searchsorted(y_row, y_c, side="left"))
            i_hi = int(np.searchsorted(y_row, y_c, side="right"))
            lo = float(y_row[i_lo - 1]) if i_lo > 0 else y_c
            hi = float(y_row[i_hi]) if i_hi < n_pts else y_c
            # the shoulder of a cusp evaluated exactly (the bound is a candidate, not a cusp)
            if any(lo <= yc <= hi and vc <= v_rc for yc, vc in cusps[r] if abs(yc) != b):
                continue
            if best is not None and _bracket_floor(
                wk, fx, lo, hi, x2, g2, d1_total, d3_total, w1, w2
            ) > best[0] * (1.0 + 1e-12):
                continue  # nothing in this bracket can beat the best point found so far
            yk, vk = _golden(line_costs[r], lo, hi, y_c, v_rc)
            if best is None or vk < best[0]:
                best = (vk, fx, yk) if wk == 0 else (vk, yk, fx)
    if best is None or not math.isfinite(best[0]):
        return None
    return best[1], best[2]


def _bracket_floor(
    wk: int,
    fx: float,
    lo: float,
    hi: float,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    w1: float,
    w2: float,
) -> float:
    """A lower bound of ``J`` on ``[lo, hi]`` of a line (``-inf`` if the pole is inside).

    Each of the five terms is bounded separately: ``abs(y - k)`` is least at the end nearer
    ``k`` (0 if ``k`` is inside), and the ``u1`` displacements are Moebius functions of
    ``y`` with the pole ``fx``, so their magnitudes are monotone between the pole and their
    zero (``y = D3 / D1``, where ``d1`` or ``d2`` vanishes).
    """
    if lo <= fx <= hi:
        return -math.inf
    sq = math.sqrt
    near = min(abs(lo - fx), abs(hi - fx))
    far = max(abs(lo - fx), abs(hi - fx))
    k = d3_total - fx * d1_total
    # the u1 displacement that vanishes at the single level y = D3 / D1 ...
    if (d1_total != 0.0 and lo <= d3_total / d1_total <= hi) or (
        d1_total == 0.0 and d3_total == 0.0
    ):
        vanishing = 0.0
    elif wk == 0:  # d1 = (D3 - y D1) / (fx - y)
        vanishing = min(
            abs((d3_total - lo * d1_total) / (fx - lo)), abs((d3_total - hi * d1_total) / (fx - hi))
        )
    else:  # d2 = D1 - K / (y - fx)
        vanishing = min(abs(d1_total - k / (lo - fx)), abs(d1_total - k / (hi - fx)))
    # ... and the other one, K / (y - fx) up to sign: least at the end farther from the pole
    other = abs(k) / far
    free = x2 if wk == 1 else g2  # the u2 phase from x2 to s1 or from s2 to g2
    gap = 0.0 if lo <= free <= hi else min(abs(lo - free), abs(hi - free))
    const = abs(fx - x2) if wk == 0 else abs(g2 - fx)
    return w2 * (sq(const) + sq(near) + sq(gap)) + w1 * (sq(vanishing) + sq(other))


def _line_cost_function(
    wk: int,
    fx: float,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    w1: float,
    w2: float,
) -> Callable[[float], float]:
    """``y -> J`` on the line with level ``wk`` (0: ``s1``, 1: ``s2``) fixed at ``fx``.

    ``inf`` where the levels coincide or ``abs(d1) > MAX_DISPLACEMENT``; the per-line
    constants are computed once (the refinement calls this a few dozen times).
    """
    sq = math.sqrt
    big = MAX_DISPLACEMENT
    inf = math.inf
    if wk == 0:
        c0 = sq(abs(fx - x2))

        def f(yv: float) -> float:
            h = fx - yv
            if h == 0.0:
                return inf
            d1 = (d3_total - yv * d1_total) / h
            if not abs(d1) <= big:
                return inf
            return w2 * (c0 + sq(abs(h)) + sq(abs(g2 - yv))) + w1 * (
                sq(abs(d1)) + sq(abs(d1_total - d1))
            )

        return f
    c4 = sq(abs(g2 - fx))
    k = d3_total - fx * d1_total

    def f1(yv: float) -> float:
        h = yv - fx
        if h == 0.0:
            return inf
        d1 = k / h
        if not abs(d1) <= big:
            return inf
        return w2 * (sq(abs(yv - x2)) + sq(abs(h)) + c4) + w1 * (
            sq(abs(d1)) + sq(abs(d1_total - d1))
        )

    return f1


_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0


def _golden(
    f: Callable[[float], float], a: float, c: float, y0: float, v0: float
) -> tuple[float, float]:
    """Brent's minimisation (golden section with parabolic steps) of ``f`` on ``[a, c]``.

    Returns the best point seen, ``(y0, v0)`` included.
    """
    best_y, best_v = y0, v0
    cgold = 1.0 - _INV_PHI
    x = w = v = y0 if a < y0 < c else a + cgold * (c - a)
    fx = fw = fv = f(x)
    d = e = 0.0
    for _ in range(100):
        m = 0.5 * (a + c)
        tol1 = 1e-9 * abs(x) + 1e-12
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
