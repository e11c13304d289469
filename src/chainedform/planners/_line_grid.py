"""Private: the two-level cost on a grid of every line of fixed level at once.

On the line with one level fixed at ``fx`` and the other at ``y = fx + u`` the slots are
the constant ``u2`` slot, the gap ``u`` between the levels, the free ``u2`` slot
``beta - u`` and the ``u1`` slots ``K / u`` and ``D1 - K / u`` (see
:mod:`._switching_line_bounds`). :func:`free_grid` evaluates ``J`` on the unclipped grid
``u = radius * UNIT_GRID`` of every line from cached powers of the unit grid (two matrix
products); :func:`general_grid` is the canonical cost where a slot may come near the
admissible limit; :func:`clip_row` handles a grid that reaches past the bound.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from .._validation import FloatArray
from ._level_costs import MAX_DISPLACEMENT, LevelProblem

__all__ = ["GRID_POINTS", "UNIT_GRID", "UNIT_LIST", "clip_row", "free_grid", "general_grid"]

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
#: Column of the fixed level itself (the pole) in every grid row.
_CENTRE = GRID_POINTS // 2
#: ``UNIT_GRID`` as Python floats (the levels of the unclipped grid, read one at a time).
UNIT_LIST = UNIT_GRID.tolist()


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


def free_grid(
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


def clip_row(
    row: FloatArray, fx: float, radius: float, bound: float, at_kinks: dict[float, float]
) -> None:
    """Set the padded grid ``row`` of the line fixed at ``fx`` to ``J`` at the bound where
    its level ``fx + radius * unit`` lies beyond ``[-bound, bound]``.

    ``at_kinks`` holds ``J`` at the levels ``-bound`` and ``bound`` (absent: the pole).
    """
    level = fx + radius * UNIT_GRID[0]
    if level < -bound:  # the first column at or above -bound
        first = bisect.bisect_left(
            range(GRID_POINTS), -bound, key=lambda col: fx + radius * UNIT_LIST[col]
        )
        row[1 : 1 + first] = at_kinks.get(-bound, math.inf)
    level = fx + radius * UNIT_GRID[-1]
    if level > bound:  # the first column above bound
        last = bisect.bisect_right(
            range(GRID_POINTS), bound, key=lambda col: fx + radius * UNIT_LIST[col]
        )
        row[1 + last : 1 + GRID_POINTS] = at_kinks.get(bound, math.inf)


def general_grid(
    lines: list[tuple[int, float]], problem: LevelProblem, radius: float, bound: float | None
) -> tuple[FloatArray, FloatArray]:
    """``J`` on the grid of every line, levels clipped to ``[-bound, bound]``.

    Returns the values padded like :func:`free_grid`'s, shape ``(L, GRID_POINTS + 2)``,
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
