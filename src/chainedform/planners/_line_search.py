"""Private: minimising the two-level cost along lines of fixed level (grid, then Brent).

See :mod:`chainedform.planners._levels` for why the minima lie on these lines. On
each line one level is fixed at ``fx`` and the other, ``y``, is free; the cost
``J(y)`` has a pole at ``y = fx`` and cusps where a phase vanishes.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from ._level_costs import LevelProblem
from ._switching_brent import brent_minimise
from ._switching_line_bounds import LineBounds

__all__ = ["minimise_on_lines"]

#: Grid points per line.
GRID_POINTS = 97
#: Normalised grid on ``[-1, 1]``, denser near 0 (the fixed level, where the ``u1`` terms
#: vary like ``abs(s1 - s2)**(-1/k)``).
UNIT_GRID = np.concatenate(
    [
        -(np.linspace(0.0, 1.0, GRID_POINTS // 2 + 1) ** 2)[::-1],
        np.linspace(0.0, 1.0, GRID_POINTS // 2 + 1)[1:] ** 2,
    ]
)
#: Grid minima refined per line (the best ones over all lines).
KEEP_PER_LINE = 2
#: A grid minimum more than this factor above the best one is not refined.
REFINE_FACTOR = 1.2
#: Points sampled between a cusp and a grid minimum beside it, as fractions of the way
#: from the cusp (geometric: basins next to a cusp come at every scale).
CUSP_FRACTIONS = (1e-5, 1e-3, 0.03, 0.2, 0.5)


def _line_cost_function(wk: int, fx: float, problem: LevelProblem) -> Callable[[float], float]:
    """``y -> J`` on the line with level ``wk`` (0: ``s1``, 1: ``s2``) fixed at ``fx``."""
    cost = problem.cost
    if wk == 0:
        return lambda y: cost(fx, y)
    return lambda y: cost(y, fx)


def minimise_on_lines(
    lines: list[tuple[int, float]],
    problem: LevelProblem,
    b: float,
    best_value: float,
    single: float | None,
    known: tuple[float, float, float] | None = None,
) -> tuple[float, float] | None:
    """The best levels ``(s1, s2)`` found on the lines (``None`` if nothing finite).

    Parameters
    ----------
    lines : list of (int, float)
        ``(index of the fixed level, its value)``.
    problem : LevelProblem
        The problem and the weights of :func:`._level_costs.weighted_cost`.
    b : float
        Bound on every level (``inf`` for none).
    best_value : float
        The cost of the best point known (bounds the search interval).
    single : float or None
        The single level ``D3 / D1`` (a cusp of every line).
    known : (float, float, float), optional
        Levels ``(s1, s2)`` and their cost, already evaluated by the caller.
    """
    lines = [(w, a) for w, a in lines if abs(a) <= b]
    if not lines:
        return None
    x2, g2, d1_total, d3_total, _, w2, order = problem
    # The cusps of every line (where one phase vanishes) and the bound are candidates as
    # they stand; evaluating them first narrows the search interval (a repeated candidate
    # cannot win again: the first of equal costs wins).
    kinks = [x2, g2, x2 if single is None else single]
    if math.isfinite(b):
        kinks += [-b, b]
    kinks = [yk for yk in dict.fromkeys(kinks) if abs(yk) <= b and math.isfinite(yk)]
    best: tuple[float, float, float] | None = None
    line_costs = []
    finite_kinks: list[set[float]] = []  # per line: the kinks of finite cost
    for wk, fx in lines:
        f = _line_cost_function(wk, fx, problem)
        line_costs.append(f)
        finite = set()
        for yk in kinks:
            if yk != fx:
                pair = (fx, yk) if wk == 0 else (yk, fx)
                vk = known[2] if known is not None and pair == known[:2] else f(yk)
                if vk < math.inf:
                    finite.add(yk)
                if best is None or vk < best[0]:
                    best = (vk, *pair)
        finite_kinks.append(finite)
    if best is not None:
        best_value = min(best_value, best[0])
    # Search interval: J >= w2 abs(s1 - s2)**(1/k), so abs(y - fixed) <= (J_best / w2)**k.
    size = 1.0 + abs(x2) + abs(g2) + abs(d3_total) + abs(d1_total)
    if math.isfinite(best_value) and best_value / w2 < 1e100 ** (1.0 / order):
        radius = (best_value / w2) ** order * (1.0 + 1e-9)
    else:
        radius = 16.0 * size**2
    y = np.array([fx for _, fx in lines], dtype=np.float64)[:, None] + radius * UNIT_GRID
    if math.isfinite(b):
        y = np.minimum(np.maximum(y, -b, out=y), b, out=y)  # np.clip, without its wrapper
    s1, s2 = y.copy(), y.copy()  # the free level is y, the fixed one fills its row
    for r, (wk, fx) in enumerate(lines):
        (s1 if wk == 0 else s2)[r] = fx
    values = problem.grid(s1, s2)
    # brackets around the best local minima of the grid of every line (the first point of a
    # plateau only: clipping to the bound repeats levels); the values are inf or finite, so
    # "not right < left" is "left <= right"
    is_min = values < np.inf
    falls = values[:, 1:] < values[:, :-1]
    is_min[:, 1:] &= falls
    is_min[:, :-1] &= ~falls
    flat = is_min.ravel().nonzero()[0]
    if not flat.size:
        return None if best is None or not math.isfinite(best[0]) else (best[1], best[2])
    flat_list = flat.tolist()
    gv = values.ravel()[flat].tolist()
    ranked = sorted(range(len(gv)), key=gv.__getitem__)  # stable: the first of equal values
    level_at = y.item  # Python floats, read only where a bracket needs them
    n_pts = y.shape[1]
    limit = REFINE_FACTOR * gv[ranked[0]]
    per_line = [0] * len(lines)
    bounds: list[LineBounds | None] = [None] * len(lines)
    for rank in ranked:
        v_rc = gv[rank]
        if not v_rc <= limit:
            break  # ranked: the rest is worse
        r, col = divmod(flat_list[rank], n_pts)
        if per_line[r] == KEEP_PER_LINE:
            continue  # the best minima of every line, not only of the best line
        per_line[r] += 1
        wk, fx = lines[r]
        y_c = level_at(r, col)
        # The neighbouring *distinct* grid levels: clipping to the bound repeats levels,
        # and a minimum beside the bound lies between the last free level and the bound.
        i_lo, i_hi = col, col
        while i_lo > 0 and level_at(r, i_lo) == y_c:
            i_lo -= 1
        while i_hi < n_pts - 1 and level_at(r, i_hi) == y_c:
            i_hi += 1
        lo, hi = min(level_at(r, i_lo), y_c), max(level_at(r, i_hi), y_c)
        # The cusps of this line (with s1 fixed: g2 and the single level; with s2 fixed:
        # x2 and the single level) split the bracket into smooth pieces, in order.
        inside = []
        cusp = g2 if wk == 0 else x2
        if lo < cusp < hi:
            inside.append(cusp)
        if single is not None and lo < single < hi:
            if inside and single < inside[0]:
                inside.insert(0, single)
            else:
                inside.append(single)
        line = bounds[r]
        if line is None:
            line = bounds[r] = LineBounds(wk, fx, problem)
        for a, c in itertools.pairwise([lo, *inside, hi]) if inside else ((lo, hi),):
            if line.floor(a, c) > best_value * (1.0 + 1e-12):
                continue  # nothing in this piece can beat the best point found so far
            cusp_a, cusp_c = a in inside, c in inside
            if cusp_a != cusp_c and (a if cusp_a else c) in finite_kinks[r]:
                if line.rises_from_cusp(a, c, cusp_a):
                    continue  # J >= J(cusp) >= best_value on the piece
            found = _refine_piece(line_costs[r], a, c, cusp_a, cusp_c, y_c, v_rc, best_value)
            if found is not None and found[1] < best_value:
                best_value = found[1]
                best = (found[1], fx, found[0]) if wk == 0 else (found[1], found[0], fx)
    if best is None or not math.isfinite(best[0]):
        return None
    return best[1], best[2]


def _refine_piece(
    f: Callable[[float], float],
    a: float,
    c: float,
    cusp_a: bool,
    cusp_c: bool,
    y_c: float,
    v_c: float,
    best_value: float,
) -> tuple[float, float] | None:
    """The least ``f`` found on ``[a, c]``, a smooth piece of a line (``None``: nothing new).

    ``J`` leaves a cusp like ``abs(y - cusp)**(1/k)``, and a basin of the smooth part may
    hide next to it at any scale: points geometrically closer to each cusp end are
    sampled, then Brent's method refines the best point if it beats ``best_value``.
    """
    inside = a <= y_c <= c
    if not (cusp_a or cusp_c):
        if inside:
            y0, v0 = y_c, v_c
        else:
            y0 = 0.5 * (a + c)
            v0 = f(y0)
        return brent_minimise(f, a, c, y0, v0) if a < c else (y0, v0)
    span = c - a
    if cusp_a and cusp_c:
        ys = []
        for q in CUSP_FRACTIONS:
            ys.append(a + span * q)
            ys.append(c - span * q)
    elif cusp_a:
        ys = [a + span * q for q in CUSP_FRACTIONS]
    else:
        ys = [c - span * q for q in CUSP_FRACTIONS]
    if inside:
        ys.insert(0, y_c)
        vs = [v_c, *map(f, ys[1:])]
    else:
        vs = list(map(f, ys))
    v0 = min(vs)
    if not v0 < best_value:
        return None  # the cusp ends (candidates already) are the best here
    y0 = ys[vs.index(v0)]  # the first of equal values
    # bracket: the sampled neighbours of the best point
    left = max([a, *(y for y in ys if y < y0)])
    right = min([c, *(y for y in ys if y > y0)])
    if not left < right:
        return y0, v0
    return brent_minimise(f, left, right, y0, v0)


def _bracket_floor(wk: int, fx: float, lo: float, hi: float, problem: LevelProblem) -> float:
    """A lower bound of ``J`` on ``[lo, hi]`` of a line (``-inf`` if the pole is inside):
    :meth:`._switching_line_bounds.LineBounds.floor`."""
    return LineBounds(wk, fx, problem).floor(lo, hi)
