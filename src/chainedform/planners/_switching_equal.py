"""Private: the levels of least energy for equal phases.

With every phase lasting ``T``, a plan of slot displacements ``D_i`` costs
``c sum_i D_i**2 / T**(2k - 1)`` (``c`` the profile's energy coefficient), so the
levels that give the plan returned its least energy minimise

    F(s1, s2) = sum_i D_i**2,   D = (s1 - x2, d1, s2 - s1, d2, g2 - s2),

whatever the profile, the order and ``T``. ``F`` is smooth away from the pole
``s1 = s2``, so (unlike ``J``) its minima are stationary points:

* one free level (``paper``: ``(c, 0)``; ``four_phase``: ``s1 = x2`` or
  ``s2 = g2``): every slot is ``a + b u + c / u`` in the free variable ``u`` (the
  level, or the gap ``s1 - s2``), and ``d/du sum (a + b u + c/u)**2 = 0`` is the
  quartic ``sum b**2 u**4 + sum a b u**3 - sum a c u - sum c**2 = 0`` times
  ``2 / u**3``: its real roots and the ends of the admissible interval are the
  candidates, evaluated exactly;
* both free (``two_level``): for a fixed gap ``h = s1 - s2`` the figure is a
  convex quadratic in ``s2``, minimised in closed form (and clipped to the bound);
  the gap is then searched on a grid and refined by Brent's method. As
  ``h -> 0`` the figure tends to the single level ``D3 / D1`` with ``xi1`` moved in
  two halves, which is a candidate of its own.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import FloatArray
from ._level_costs import LevelChoice, single_level_displacements, slot_displacements
from ._switching_brent import brent_minimise

__all__ = ["equal_phase_levels"]

Term = tuple[float, float, float]  # a + b u + c / u

#: Gap grid of the two-level search on ``[-1, 1]`` (times the search radius), denser near 0.
_HALF = np.linspace(0.0, 1.0, 49)[1:] ** 2
GAP_GRID = np.concatenate([-_HALF[::-1], _HALF])
#: Grid minima refined by Brent's method.
KEEP = 3


def _figure(disp: tuple[float, ...]) -> float:
    return float(sum(d * d for d in disp))


def _rational_candidates(terms: list[Term], lo: float, hi: float) -> list[float]:
    """Stationary points in ``[lo, hi]`` of ``sum (a + b u + c/u)**2``, and the finite ends."""
    p4 = sum(b * b for _, b, _ in terms)
    p3 = sum(a * b for a, b, _ in terms)
    p1 = -sum(a * c for a, _, c in terms)
    p0 = -sum(c * c for _, _, c in terms)
    coeffs = [p4, p3, 0.0, p1, p0]
    while coeffs and coeffs[0] == 0.0:
        coeffs.pop(0)
    out = [v for v in (lo, hi) if math.isfinite(v)]
    if len(coeffs) > 1:
        for r in np.roots(coeffs):
            if abs(r.imag) <= 1e-9 * max(1.0, abs(r.real)) and lo <= r.real <= hi:
                out.append(float(r.real))
    return out


def _one_free_level(
    terms: list[Term], lo: float, hi: float, pole_allowed: bool, make: object
) -> tuple[float, LevelChoice] | None:
    """The best candidate of a one-variable family; ``make(u)`` gives its displacements."""
    best: tuple[float, LevelChoice] | None = None
    for u in _rational_candidates(terms, lo, hi):
        if u == 0.0 and not pole_allowed:
            continue
        choice = make(u)  # type: ignore[operator]
        if best is None or choice.cost < best[0]:
            best = (choice.cost, choice)
    return best


def _choice(s1: float, s2: float, disp: tuple[float, float, float, float, float]) -> LevelChoice:
    return LevelChoice(float(s1), float(s2), disp, _figure(disp))


def _paper(
    x2: float, g2: float, d1: float, d3: float, b: float
) -> tuple[float, LevelChoice] | None:
    # u = c: slots (c - x2, D3/c, -c, D1 - D3/c, g2)
    terms = [(-x2, 1.0, 0.0), (0.0, 0.0, d3), (0.0, -1.0, 0.0), (d1, 0.0, -d3), (g2, 0.0, 0.0)]

    def make(c: float) -> LevelChoice:
        if c == 0.0:  # D3 = 0: no switch at all
            return _choice(0.0, 0.0, single_level_displacements(0.0, x2, g2, d1))
        return _choice(c, 0.0, slot_displacements(c, 0.0, x2, g2, d1, d3))

    return _one_free_level(terms, -b, b, d3 == 0.0, make)


def _four_phase(
    x2: float, g2: float, d1: float, d3: float, b: float
) -> tuple[float, LevelChoice] | None:
    best: tuple[float, LevelChoice] | None = None
    # s1 = x2, u = s1 - s2: slots (0, D1 + K/u, -u, -K/u, g2 - x2 + u), K = D3 - x2 D1
    k_a = d3 - x2 * d1
    terms_a = [(d1, 0.0, k_a), (0.0, -1.0, 0.0), (0.0, 0.0, -k_a), (g2 - x2, 1.0, 0.0)]

    def make_a(u: float) -> LevelChoice:
        if u == 0.0:
            return _choice(x2, x2, single_level_displacements(x2, x2, g2, d1))
        return _choice(x2, x2 - u, slot_displacements(x2, x2 - u, x2, g2, d1, d3))

    # s2 = g2, u = s1 - s2: slots (g2 - x2 + u, K/u, -u, D1 - K/u, 0), K = D3 - g2 D1
    k_b = d3 - g2 * d1
    terms_b = [(g2 - x2, 1.0, 0.0), (0.0, 0.0, k_b), (0.0, -1.0, 0.0), (d1, 0.0, -k_b)]

    def make_b(u: float) -> LevelChoice:
        if u == 0.0:
            return _choice(g2, g2, single_level_displacements(g2, x2, g2, d1))
        return _choice(g2 + u, g2, slot_displacements(g2 + u, g2, x2, g2, d1, d3))

    for terms, lo, hi, k, make in (
        (terms_a, x2 - b, x2 + b, k_a, make_a),
        (terms_b, -b - g2, b - g2, k_b, make_b),
    ):
        found = _one_free_level(terms, lo, hi, k == 0.0, make)
        if found is not None and (best is None or found[0] < best[0]):
            best = found
    return best


def _gap_figure(
    h: FloatArray, x2: float, g2: float, d1: float, d3: float, b: float
) -> tuple[FloatArray, FloatArray]:
    """Least ``F`` over ``s2`` at each gap ``h = s1 - s2 != 0`` (vectorised), and that ``s2``."""
    beta = d1 / h
    alpha = d3 / h
    gamma = d1 - alpha
    s2 = (x2 - h + g2 + beta * (alpha - gamma)) / (2.0 * (1.0 + beta * beta))
    if math.isfinite(b):
        s2 = np.clip(s2, np.maximum(-b, -b - h), np.minimum(b, b - h))
    disp = slot_displacements(s2 + h, s2, x2, g2, d1, d3)
    figure = disp[0] ** 2 + disp[1] ** 2 + disp[2] ** 2 + disp[3] ** 2 + disp[4] ** 2
    return figure, s2


def _two_level(
    x2: float, g2: float, d1: float, d3: float, b: float, best: tuple[float, LevelChoice] | None
) -> tuple[float, LevelChoice] | None:
    # the limit h -> 0: the single level with xi1 moved in two halves
    if d1 != 0.0:
        level = d3 / d1
        if abs(level) <= b:
            limit = _choice(level, level, single_level_displacements(level, x2, g2, d1, split=True))
            if best is None or limit.cost < best[0]:
                best = (limit.cost, limit)
    elif d3 == 0.0:
        mid = 0.5 * (x2 + g2)
        limit = _choice(mid, mid, single_level_displacements(mid, x2, g2, 0.0))
        if best is None or limit.cost < best[0]:
            best = (limit.cost, limit)
    assert best is not None, "the four-phase family always has a member"
    # F >= h**2 and abs(h) <= 2 b bound the gaps worth searching
    radius = min(math.sqrt(best[0]) * (1.0 + 1e-9), 2.0 * b)
    if not radius > 0.0:
        return best
    gaps = radius * GAP_GRID
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        values, _ = _gap_figure(gaps, x2, g2, d1, d3, b)
    values = np.where(np.isfinite(values), values, np.inf)

    def f(h: float) -> float:
        if h == 0.0:
            return math.inf
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            value, _ = _gap_figure(np.array(h), x2, g2, d1, d3, b)
        v = float(value)
        return v if math.isfinite(v) else math.inf

    is_min = values < np.inf
    is_min[1:] &= values[1:] <= values[:-1]
    is_min[:-1] &= values[:-1] <= values[1:]
    candidates = np.flatnonzero(is_min)
    order = candidates[np.argsort(values[candidates])][:KEEP].tolist()
    for i in order:
        lo = float(gaps[i - 1]) if i > 0 else float(gaps[i])
        hi = float(gaps[i + 1]) if i + 1 < gaps.size else float(gaps[i])
        if lo < 0.0 < hi:  # keep the bracket on one side of the pole
            lo, hi = (lo, -0.0) if gaps[i] < 0.0 else (0.0, hi)
        h, _ = brent_minimise(f, lo, hi, float(gaps[i]), float(values[i]))
        if h == 0.0:
            continue
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            _, s2_arr = _gap_figure(np.array(h), x2, g2, d1, d3, b)
        s2 = float(s2_arr)
        s1 = min(max(s2 + h, -b), b)  # on the bound when s2 was clipped (up to rounding)
        if s1 == s2:
            continue
        choice = _choice(s1, s2, slot_displacements(s1, s2, x2, g2, d1, d3))
        # a gap next to the pole must beat the limit by more than rounding
        if math.isfinite(choice.cost) and choice.cost < best[0] * (1.0 - 1e-12):
            best = (choice.cost, choice)
    return best


def equal_phase_levels(
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    *,
    bound: float | None,
    family: str,
) -> LevelChoice:
    """The levels of least ``F = sum D_i**2`` (least energy with equal phases) in a family.

    Parameters
    ----------
    x2, g2, d1_total, d3_total : float
        ``xi2`` at the start and goal (within ``bound``), and the changes ``D1``, ``D3``.
    bound : float or None
        Keep every level in ``[-bound, bound]``.
    family : {"paper", "two_level", "four_phase", "three_phase"}
        As in :func:`._levels.best_levels`.

    Returns
    -------
    LevelChoice
        ``cost`` is ``F``.

    Raises
    ------
    ValueError
        If the family has no admissible member.
    """
    b = math.inf if bound is None else float(bound)
    found: tuple[float, LevelChoice] | None = None
    if family == "three_phase":
        disp = slot_displacements(x2, g2, x2, g2, d1_total, d3_total)
        found = (_figure(disp), _choice(x2, g2, disp))
    elif family == "paper":
        found = _paper(x2, g2, d1_total, d3_total, b)
    else:
        found = _four_phase(x2, g2, d1_total, d3_total, b)
        if family == "two_level":
            found = _two_level(x2, g2, d1_total, d3_total, b, found)
    if found is None or not math.isfinite(found[0]):
        raise ValueError(
            f"sequence={family!r} has no admissible levels here (the u1 displacements would "
            "overflow); use sequence='two_level'"
        )
    return found[1]
