"""Private: choosing the switching levels of a state-switching plan for a time split.

Rest to rest the two-level form (:mod:`._level_costs`) moves through the five
slots ``(s1 - x2, d1, s2 - s1, d2, g2 - s2)`` with
``d1 = (D3 - s2 D1) / (s1 - s2)``, on a chain of any order ``k``; the paper is
``(s1, s2) = (c, 0)``. A single level ``s1 = s2 = D3 / D1`` also works
(``d1 = D1``, ``d2 = 0``).

Every objective with a chosen time split (energy or peak input over a fixed
total time, shortest time under input bounds) is an increasing function of the
weighted cost ``J = sum_i w_i abs(D_i)**(1/k)`` (see :mod:`._timing`), with
``w = 1`` (energy, peak) or ``w_i = U_input(i)**(-1/k)`` (time, normalised peak).
Each term is concave in its displacement with a cusp at zero, so the minima lie
where a phase vanishes: on the lines ``s1 = x2`` or ``s2 = g2`` (or on the box
``abs(s) <= b``), at the single level, or at the three-phase point
``(x2, g2)``. :func:`best_levels` evaluates those points exactly and minimises
along those lines (:mod:`._line_search`): one vectorised grid pass over all
lines, then Brent's method on the best grid brackets, skipping brackets whose
lower bound cannot win. Equal phases have another figure
(:mod:`._switching_equal`).
"""

from __future__ import annotations

import math

from ._level_costs import LevelChoice, LevelProblem, cost, displacements
from ._line_search import minimise_on_lines

__all__ = ["LevelChoice", "best_levels", "cost", "displacements"]

#: Level families of :func:`best_levels`.
FAMILIES = ("paper", "two_level", "four_phase", "three_phase")


def best_levels(
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    *,
    w1: float = 1.0,
    w2: float = 1.0,
    bound: float | None = None,
    family: str = "two_level",
    order: int = 2,
) -> LevelChoice:
    """The levels of least weighted cost ``J`` within a family of sequences.

    Parameters
    ----------
    x2, g2 : float
        ``xi2`` at the start and at the goal (within ``bound``).
    d1_total, d3_total : float
        Required changes ``D1`` of ``xi1`` and ``D3`` of ``xi3``.
    w1, w2 : float
        Weights of the ``u1`` and ``u2`` phases in ``J``.
    bound : float, optional
        Keep every level in ``[-bound, bound]`` (``max_abs_xi2``).
    family : {"two_level", "four_phase", "three_phase", "paper"}
        ``"two_level"``: both levels free; ``"four_phase"``: one level at
        ``x2`` or ``g2`` and one free; ``"three_phase"``: ``(x2, g2)``;
        ``"paper"``: ``(c, 0)`` with ``c`` free.
    order : int
        Order ``k`` of the chain: the cost exponent is ``1 / k``.

    Returns
    -------
    LevelChoice

    Raises
    ------
    ValueError
        If the family has no admissible member (the caller turns it into a clear message).
    """
    b = math.inf if bound is None else float(bound)
    assert abs(x2) <= b and abs(g2) <= b, "the caller checks the end levels against the bound"
    e = 1.0 / order
    problem = LevelProblem(x2, g2, d1_total, d3_total, w1, w2, order)
    points: list[tuple[float, float]] = []
    lines: list[tuple[int, float]] = []  # (index of the fixed level, its value)
    single = None
    if d1_total != 0.0:
        single = d3_total / d1_total
    elif d3_total == 0.0:
        single = x2 if x2 != 0.0 or family != "paper" else 0.0
    if family == "three_phase":
        points.append((x2, g2))
    elif family == "paper":
        lines.append((1, 0.0))
        if d3_total == 0.0:
            # step 2 vanishes for every c; c = x2 also empties step 1
            points.append((x2, 0.0) if x2 != 0.0 else (0.0, 0.0))
    else:
        points.append((x2, g2))
        lines.extend([(0, x2), (1, g2)])
        # well-conditioned members (a unit gap of levels) bound the search interval
        unit = 1.0 if bound is None else min(1.0, b)
        points.extend([(x2, x2 + unit), (x2, x2 - unit), (g2 + unit, g2), (g2 - unit, g2)])
        if family == "two_level":
            if single is not None:
                points.append((single, single))
            if bound is not None:
                lines.extend([(0, -b), (0, b), (1, -b), (1, b)])
    # candidates in order (the first of equal costs wins)
    best_value = math.inf
    best_pt: tuple[float, float] | None = None
    best_choice: LevelChoice | None = None  # the best point's choice, where already built
    choice: LevelChoice | None
    known = None  # the three-phase point's cost, a candidate of the line search too
    bounded = bound is not None
    for s1, s2 in points:
        if bounded and (abs(s1) > b or abs(s2) > b):
            continue
        if s1 == s2:
            if not ((d1_total != 0.0 and s1 == single) or (d1_total == 0.0 and d3_total == 0.0)):
                continue
            if family == "paper" and s1 != 0.0:
                continue
            single_choice = problem.choice(s1, s2)
            choice, value = single_choice, single_choice.cost
        else:
            choice, value = None, problem.cost(s1, s2)
            if known is None and s1 == x2 and s2 == g2:
                known = (s1, s2, value)
        if best_pt is None or value < best_value:
            best_value, best_pt, best_choice = value, (s1, s2), choice
    # Lower bound on a line with one level fixed at a: the u2 phases travel at least
    # x2 -> a -> g2 and abs(d1)**e + abs(d2)**e >= abs(D1)**e (subadditivity of concave
    # powers), so J >= w2 (abs(a - x2)**e + abs(g2 - a)**e) + w1 abs(D1)**e; lines that cannot
    # beat the best candidate point are skipped.
    u1_floor = w1 * abs(d1_total) ** e
    lines = [
        (wk, a)
        for wk, a in lines
        if w2 * (abs(a - x2) ** e + abs(g2 - a) ** e) + u1_floor < best_value * (1.0 - 1e-12)
    ]
    if lines:
        found = minimise_on_lines(lines, problem, b, best_value, single, known)
        # (the pole s1 == s2 costs inf: never better)
        if found is not None and found[0] != found[1]:
            if problem.cost(found[0], found[1]) < best_value:
                return problem.choice(found[0], found[1])
    if best_pt is None or not math.isfinite(best_value):
        raise ValueError(
            f"sequence={family!r} has no admissible levels here (the u1 displacements would "
            "overflow: xi2_0 and xi2_f are too close); use sequence='two_level'"
        )
    return best_choice if best_choice is not None else problem.choice(best_pt[0], best_pt[1])
