"""Private: minimising the two-level cost along lines of fixed level (grid, then Brent).

See :mod:`chainedform.planners._levels` for why the minima lie on these lines. On
each line one level is fixed at ``fx`` and the other, ``y``, is free; the cost
``J(y)`` has a pole at ``y = fx`` and cusps where a phase vanishes.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Callable

import numpy as np

from .._validation import FloatArray
from ._level_costs import MAX_DISPLACEMENT, LevelProblem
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
#: Column of the fixed level itself (the pole) in every grid row.
_CENTRE = GRID_POINTS // 2
#: ``UNIT_GRID`` as Python floats (the levels of the unclipped grid, read one at a time).
_UNIT_LIST = UNIT_GRID.tolist()


def _padded(row: FloatArray, pad: float) -> FloatArray:
    """``row`` with one ``pad`` column on each side; its pole column set to 0."""
    out = np.concatenate([[pad], row, [pad]])
    out[_CENTRE + 1] = 0.0
    return out


#: Rows ``1``, ``1 / unit`` and ``unit`` over the padded unit grid (0 at the pads and the
#: pole): the affine basis of the slots ``D1 - K / u`` and ``beta - u``.
_SLOT_BASIS = np.stack(
    [
        _padded(np.ones(GRID_POINTS), 0.0),
        _padded(np.divide(1.0, UNIT_GRID, out=np.zeros(GRID_POINTS), where=UNIT_GRID != 0.0), 0.0),
        _padded(UNIT_GRID, 0.0),
    ]
)
#: Per order ``k``: rows ``abs(unit)**(-1/k)``, ``abs(unit)**(1/k)`` and ones over the padded
#: grid (0 at the pole; ``inf`` in the pads of the second row, whose weight is positive).
_UNIT_POWERS: dict[int, FloatArray] = {}
#: The free grid is used only while every slot stays this far below the admissible limit.
_FREE_LIMIT = 0.5 * MAX_DISPLACEMENT


def _unit_powers(order: int) -> FloatArray:
    """The rows of :data:`_UNIT_POWERS` for ``order``, computed once."""
    powers = _UNIT_POWERS.get(order)
    if powers is None:
        root = np.abs(UNIT_GRID) ** (1.0 / order)
        inverse = np.divide(1.0, root, out=np.zeros(GRID_POINTS), where=root != 0.0)
        powers = np.stack(
            [_padded(inverse, 0.0), _padded(root, np.inf), _padded(np.ones(GRID_POINTS), 0.0)]
        )
        _UNIT_POWERS[order] = powers
    return powers


def _free_grid(
    lines: list[tuple[int, float]], problem: LevelProblem, radius: float
) -> FloatArray | None:
    """``J`` on the unclipped grid ``y = fx + radius * UNIT_GRID`` of every line, padded.

    On a line with one level fixed at ``fx`` and ``u = y - fx``, the slots are a constant
    ``u2`` slot, ``u`` (between the levels), ``beta - u`` (the free ``u2`` slot), and the
    ``u1`` slots ``q = K / u`` and ``D1 - q`` with ``K = D3 - fx D1`` (see
    :mod:`._switching_line_bounds`). With ``u`` the same row on every line,
    ``abs(u)**e`` and ``abs(q)**e = abs(K)**e / abs(u)**e`` are multiples of cached powers
    of the unit grid, so only the two slots ``D1 - q`` and ``beta - u`` (affine in the
    rows ``1, 1 / unit, unit``: one matrix product) are raised to the power ``e = 1/k``,
    and one more matrix product weighs and adds every term of every line.

    Parameters
    ----------
    lines : list of (int, float)
        ``(index of the fixed level, its value)``, ``L`` lines.
    problem : LevelProblem
        The problem and its weights.
    radius : float
        Half-width of the grid.

    Returns
    -------
    ndarray, shape (L, GRID_POINTS + 2), or None
        ``J``, ``inf`` at the pole and in one pad column on each side; ``None`` when a
        slot could come near the admissible limit or the grid could underflow (the caller
        then takes the general grid).
    """
    x2, g2, d1_total, d3_total, w1, w2, order = problem
    e = 1.0 / order
    u_min = radius * UNIT_GRID[_CENTRE + 1]
    if not (u_min > 1e-300 and radius < _FREE_LIMIT):
        return None
    n_lines = len(lines)
    scale_e = radius**e
    affine = []  # per line: the slots D1 - q and beta - u in the basis 1, 1 / unit, unit
    weights = []  # per line: weights of the power rows and of the 2 L powered slots
    zeros = [0.0] * (2 * n_lines)
    for r, (wk, fx) in enumerate(lines):
        k = d3_total - fx * d1_total
        if wk == 0:  # the free u2 phase goes from s2 to g2; the constant one from x2 to s1
            beta, const = g2 - fx, abs(fx - x2)
        else:  # the free u2 phase goes from x2 to s1; the constant one from s2 to g2
            beta, const = x2 - fx, abs(g2 - fx)
        if not (
            abs(beta) + radius < _FREE_LIMIT
            and abs(k) / u_min + abs(d1_total) < _FREE_LIMIT
            and const < _FREE_LIMIT
        ):
            return None
        affine.append((d1_total, -k / radius, 0.0))
        affine.append((beta, 0.0, -radius))
        row = [w1 * abs(k) ** e / scale_e, w2 * scale_e, w2 * const**e, *zeros]
        row[3 + 2 * r], row[4 + 2 * r] = w1, w2
        weights.append(row)
    stacked = np.empty((3 + 2 * n_lines, GRID_POINTS + 2))
    stacked[:3] = _unit_powers(order)
    slots = stacked[3:]
    np.dot(affine, _SLOT_BASIS, out=slots)
    np.abs(slots, out=slots)
    if order == 2:
        np.sqrt(slots, out=slots)
    elif order != 1:
        np.power(slots, e, out=slots)
    values = np.dot(weights, stacked)
    values[:, _CENTRE + 1] = np.inf
    return values


def _clip_row(
    row: FloatArray, fx: float, radius: float, bound: float, at_kinks: dict[float, float]
) -> None:
    """Set the padded grid ``row`` of the line fixed at ``fx`` to ``J`` at the bound where
    its level ``fx + radius * unit`` lies beyond ``[-bound, bound]``.

    ``at_kinks`` holds ``J`` at the levels ``-bound`` and ``bound`` (absent: the pole).
    """
    level = fx + radius * UNIT_GRID[0]
    if level < -bound:  # the first column at or above -bound
        first = bisect.bisect_left(
            range(GRID_POINTS), -bound, key=lambda col: fx + radius * _UNIT_LIST[col]
        )
        row[1 : 1 + first] = at_kinks.get(-bound, math.inf)
    level = fx + radius * UNIT_GRID[-1]
    if level > bound:  # the first column above bound
        last = bisect.bisect_right(
            range(GRID_POINTS), bound, key=lambda col: fx + radius * _UNIT_LIST[col]
        )
        row[1 + last : 1 + GRID_POINTS] = at_kinks.get(bound, math.inf)


def _general_grid(
    lines: list[tuple[int, float]], problem: LevelProblem, radius: float, bound: float | None
) -> tuple[FloatArray, FloatArray]:
    """``J`` on the grid of every line, levels clipped to ``[-bound, bound]``.

    Returns the values padded like :func:`_free_grid`'s, shape ``(L, GRID_POINTS + 2)``,
    and the free levels, shape ``(L, GRID_POINTS)``.
    """
    y = np.add.outer([fx for _, fx in lines], radius * UNIT_GRID)
    if bound is not None:
        y = np.minimum(np.maximum(y, -bound, out=y), bound, out=y)  # np.clip, without its wrapper
    s1, s2 = y.copy(), y.copy()  # the free level is y, the fixed one fills its row
    for r, (wk, fx) in enumerate(lines):
        (s1 if wk == 0 else s2)[r] = fx
    padded = np.full((len(lines), GRID_POINTS + 2), np.inf)
    padded[:, 1:-1] = problem.grid(s1, s2)
    return padded, y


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
    padded = _free_grid(lines, problem, radius)
    level_at: Callable[[int, int], float]
    if padded is not None and not clipped:

        def level_at(r: int, col: int) -> float:
            """The grid level ``fx + radius * unit`` (as numpy rounds it)."""
            return fixed[r] + radius * _UNIT_LIST[col]

    elif padded is not None:
        # levels beyond the bound are clipped to it: J there is J at the bound, a kink
        for r, fx in enumerate(fixed):
            _clip_row(padded[r], fx, radius, b, kink_values[r])

        def level_at(r: int, col: int) -> float:
            """The grid level ``fx + radius * unit`` clipped to the bound."""
            return min(max(fixed[r] + radius * _UNIT_LIST[col], -b), b)

    else:
        padded, y = _general_grid(lines, problem, radius, b if clipped else None)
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
