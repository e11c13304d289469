"""Private: minimising the two-level cost along lines of fixed level (grid, then Brent).

See :mod:`chainedform.planners._levels` for why the minima lie on these lines. On
each line one level is fixed at ``fx`` and the other, ``y``, is free; the cost
``J(y)`` has a pole at ``y = fx`` and cusps where a phase vanishes.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

from ._level_costs import LevelProblem
from ._line_grid import GRID_POINTS, UNIT_LIST, clip_row, free_grid, general_grid
from ._switching_brent import brent_minimise
from ._switching_line_bounds import LineBounds

__all__ = ["minimise_on_lines"]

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
    cost = problem.cost
    known_pair, known_value = (None, math.inf) if known is None else (known[:2], known[2])
    finite_kinks: list[set[float]] = []  # per line: the kinks of finite cost
    kink_values: list[dict[float, float]] = []  # per line: J at every kink (inf: the pole)
    for wk, fx in lines:
        finite = set()
        values_here = {}
        for yk in kinks:
            if yk != fx:
                pair = (fx, yk) if wk == 0 else (yk, fx)
                vk = known_value if pair == known_pair else cost(*pair)
                values_here[yk] = vk
                if vk < math.inf:
                    finite.add(yk)
                if best is None or vk < best[0]:
                    best = (vk, *pair)
        finite_kinks.append(finite)
        kink_values.append(values_here)
    if best is not None:
        best_value = min(best_value, best[0])
    # Search interval: J >= w2 abs(s1 - s2)**(1/k), so abs(y - fixed) <= (J_best / w2)**k.
    size = 1.0 + abs(x2) + abs(g2) + abs(d3_total) + abs(d1_total)
    if math.isfinite(best_value) and best_value / w2 < 1e100 ** (1.0 / order):
        radius = (best_value / w2) ** order * (1.0 + 1e-9)
    else:
        radius = 16.0 * size**2
    fixed = [fx for _, fx in lines]
    clipped = math.isfinite(b) and max(map(abs, fixed)) + radius > b
    padded = free_grid(lines, problem, radius)
    level_at: Callable[[int, int], float]
    if padded is not None and not clipped:

        def level_at(r: int, col: int) -> float:
            """The grid level ``fx + radius * unit`` (as numpy rounds it)."""
            return fixed[r] + radius * UNIT_LIST[col]

    elif padded is not None:
        # levels beyond the bound are clipped to it: J there is J at the bound, a kink
        for r, fx in enumerate(fixed):
            clip_row(padded[r], fx, radius, b, kink_values[r])

        def level_at(r: int, col: int) -> float:
            """The grid level ``fx + radius * unit`` clipped to the bound."""
            return min(max(fixed[r] + radius * UNIT_LIST[col], -b), b)

    else:
        padded, y = general_grid(lines, problem, radius, b if clipped else None)
        level_at = y.item  # Python floats, read only where a bracket needs them
    # brackets around the best local minima of the grid of every line (the first point of a
    # plateau only: clipping to the bound repeats levels); between the inf pads (which also
    # keep the rows apart in the flat array) a local minimum is below its left neighbour
    # and not above its right one
    flat_padded = padded.ravel()
    values = flat_padded[1:-1]
    is_min = values < flat_padded[:-2]
    is_min &= values <= flat_padded[2:]
    flat = is_min.nonzero()[0]
    if not flat.size:
        return None if best is None or not math.isfinite(best[0]) else (best[1], best[2])
    flat_list = flat.tolist()  # values[j] is padded[(j + 1) // (n + 2), (j + 1) % (n + 2)]
    gv = values[flat].tolist()
    ranked = sorted(range(len(gv)), key=gv.__getitem__)  # stable: the first of equal values
    n_pts = GRID_POINTS
    row_size = n_pts + 2
    limit = REFINE_FACTOR * gv[ranked[0]]
    per_line = [0] * len(lines)
    bounds: list[LineBounds | None] = [None] * len(lines)
    for rank in ranked:
        v_rc = gv[rank]
        if not v_rc <= limit:
            break  # ranked: the rest is worse
        r, col = divmod(flat_list[rank] + 1, row_size)
        col -= 1
        if per_line[r] == KEEP_PER_LINE:
            continue  # the best minima of every line, not only of the best line
        per_line[r] += 1
        wk, fx = lines[r]
        y_c = level_at(r, col)
        # The neighbouring *distinct* grid levels: clipping to the bound repeats levels,
        # and a minimum beside the bound lies between the last free level and the bound.
        lo = hi = y_c
        for i in range(col - 1, -1, -1):
            lo = level_at(r, i)
            if lo != y_c:
                break
        for i in range(col + 1, n_pts):
            hi = level_at(r, i)
            if hi != y_c:
                break
        lo, hi = min(lo, y_c), max(hi, y_c)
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
            # two sufficient reasons to skip a piece (the cheaper, more frequent one first)
            cusp_a, cusp_c = a in inside, c in inside
            if cusp_a != cusp_c and (a if cusp_a else c) in finite_kinks[r]:
                if line.rises_from_cusp(a, c, cusp_a):
                    continue  # J >= J(cusp) >= best_value on the piece
            if line.floor(a, c) > best_value * (1.0 + 1e-12):
                continue  # nothing in this piece can beat the best point found so far
            f = _line_cost_function(wk, fx, problem)
            found: tuple[float, float] | None
            if order == 1:  # the least of the ends and the minima in closed form
                found = None
                for level in (a, c, *line.first_order_minima(a, c)):
                    v = f(level)
                    if found is None or v < found[1]:
                        found = (level, v)
            else:
                found = _refine_piece(f, a, c, cusp_a, cusp_c, y_c, v_rc, best_value)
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
