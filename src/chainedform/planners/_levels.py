"""Private: choosing the switching levels of a two-level state-switching plan.

Rest to rest, with ``D1 = xi1_f - xi1_0`` and ``D3 = xi3_f - xi3_0``, the
two-level form moves ``xi2`` through the levels ``x2 -> s1 -> s2 -> g2`` with
``u2`` phases and moves ``xi1`` by ``d1`` at ``xi2 = s1`` and by ``d2`` at
``xi2 = s2`` with ``u1`` phases::

    d1 + d2 = D1,   s1 d1 + s2 d2 = D3   =>   d1 = (D3 - s2 D1) / (s1 - s2)

so the five displacements (inputs 2, 1, 2, 1, 2) are
``(s1 - x2, d1, s2 - s1, d2, g2 - s2)``; the paper is ``(s1, s2) = (c, 0)``.
A single level ``s1 = s2 = D3 / D1`` also works (``d1 = D1``, ``d2 = 0``).

Every objective of the planner (energy or peak input over a fixed total time,
shortest time under input bounds) is an increasing function of the weighted
cost ``J = sum_i w_i sqrt(abs(D_i))`` (see ``docs/state_switching.md``), with
``w = 1`` (energy, peak) or ``w_i = 1 / sqrt(U_input(i))`` (time, normalised peak).
Each term is concave in its displacement with a cusp at zero, so the minima lie
where a phase vanishes: on the lines ``s1 = x2`` or ``s2 = g2`` (or on the box
``abs(s) <= b``), at the single level, or at the three-phase point
``(x2, g2)``. :func:`best_levels` evaluates those points exactly and minimises
along those lines by one vectorised grid pass over all lines, then Brent's method
on the best grid brackets (skipping brackets whose lower bound cannot win): a
robust scalar method, no general-purpose optimiser. Planning calls it once per
plan (dozens of times for a moving start over a fixed time), so the hot path is
plain floats and a handful of array passes, bit-identical to the reference
arithmetic of :func:`cost` and :func:`displacements`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray

__all__ = ["INPUTS", "LevelChoice", "best_levels", "cost", "displacements"]

#: Moving input of the five slots of the two-level form.
INPUTS = (2, 1, 2, 1, 2)

_GRID = 97
# normalised search grid on [-1, 1], denser near 0 (the fixed level, where the u1 terms
# vary like 1 / sqrt(|s1 - s2|))
_UNIT_GRID = np.concatenate(
    [
        -(np.linspace(0.0, 1.0, _GRID // 2 + 1) ** 2)[::-1],
        np.linspace(0.0, 1.0, _GRID // 2 + 1)[1:] ** 2,
    ]
)
#: Largest displacement accepted in a phase; beyond it durations and energies overflow.
MAX_DISPLACEMENT = 1e100
_KEEP = 2


@dataclass(frozen=True)
class LevelChoice:
    """Levels ``(s1, s2)`` and the five slot displacements they give (zeros are dropped later)."""

    s1: float
    s2: float
    displacements: tuple[float, float, float, float, float]
    cost: float


def displacements(
    s1: FloatArray | float,
    s2: FloatArray | float,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
) -> FloatArray:
    """Slot displacements for levels ``s1 != s2`` (vectorised), shape ``s1.shape + (5,)``."""
    s1 = np.asarray(s1, dtype=np.float64)
    s2 = np.asarray(s2, dtype=np.float64)
    h = s1 - s2
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        d1 = (d3_total - s2 * d1_total) / h
        return np.stack([s1 - x2, d1, s2 - s1, d1_total - d1, g2 - s2], axis=-1)


def cost(disp: FloatArray, w1: float, w2: float) -> FloatArray:
    """``sum w_i sqrt(abs(D_i))`` over the last axis (``inf`` where undefined)."""
    with np.errstate(invalid="ignore", over="ignore"):
        a = np.sqrt(np.abs(disp))
        out = w2 * (a[..., 0] + a[..., 2] + a[..., 4]) + w1 * (a[..., 1] + a[..., 3])
    # displacements beyond MAX_DISPLACEMENT (levels nearly equal) count as inadmissible
    ok = np.isfinite(out) & np.all(np.abs(disp) <= MAX_DISPLACEMENT, axis=-1)
    return np.where(ok, out, np.inf)


def _scalar_choice(
    s1: float,
    s2: float,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    w1: float,
    w2: float,
) -> LevelChoice:
    if s1 == s2:
        # single level: valid only when D3 = s D1 (callers guarantee it)
        disp = (s1 - x2, d1_total, 0.0, 0.0, g2 - s1)
    else:
        d1 = (d3_total - s2 * d1_total) / (s1 - s2)
        if s2 == 0.0:
            d1 = d3_total / s1  # bit-identical to the paper's step 2
        disp = (s1 - x2, d1, s2 - s1, d1_total - d1, g2 - s2)
    value = _disp_cost(disp, w1, w2)
    return LevelChoice(float(s1), float(s2), disp, value)


def _disp_cost(disp: tuple[float, ...], w1: float, w2: float) -> float:
    """Scalar :func:`cost` of one displacement 5-tuple (pure Python: no array overhead)."""
    a0, a1, a2, a3, a4 = abs(disp[0]), abs(disp[1]), abs(disp[2]), abs(disp[3]), abs(disp[4])
    big = MAX_DISPLACEMENT
    if not (a0 <= big and a1 <= big and a2 <= big and a3 <= big and a4 <= big):
        return math.inf
    sq = math.sqrt
    return w2 * (sq(a0) + sq(a2) + sq(a4)) + w1 * (sq(a1) + sq(a3))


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
) -> LevelChoice:
    """The levels of least weighted cost ``J`` within a family of sequences.

    Parameters
    ----------
    x2, g2 : float
        ``xi2`` at the start and at the goal.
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

    Returns
    -------
    LevelChoice

    Raises
    ------
    ValueError
        If the family has no admissible member (the caller turns it into a clear message).
    """
    b = math.inf if bound is None else float(bound)
    if abs(x2) > b or abs(g2) > b:
        raise ValueError(f"the start and goal levels of xi2 must lie within the bound {b!r}")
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
            # steps 2 vanishes for every c; c = x2 also empties step 1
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
    # candidates as (cost, s1, s2) in order (the first of equal costs wins); the
    # LevelChoice is built once, for the winner
    best_value = math.inf
    best_pt: tuple[float, float] | None = None
    for s1, s2 in points:
        if abs(s1) > b or abs(s2) > b:
            continue
        if s1 == s2 and not (
            (d1_total != 0.0 and s1 == single) or (d1_total == 0.0 and d3_total == 0.0)
        ):
            continue
        if s1 == s2 and family == "paper" and s1 != 0.0:
            continue
        value = _point_cost(s1, s2, x2, g2, d1_total, d3_total, w1, w2)
        if best_pt is None or value < best_value:
            best_value, best_pt = value, (s1, s2)
    # Lower bound on a line with one level fixed at a: the u2 phases travel at least
    # x2 -> a -> g2 and sqrt(|d1|) + sqrt(|d2|) >= sqrt(|D1|) (subadditivity), so
    # J >= w2 (sqrt|a - x2| + sqrt|g2 - a|) + w1 sqrt|D1|; lines that cannot beat the best
    # candidate point are skipped.
    u1_floor = w1 * math.sqrt(abs(d1_total))
    sq = math.sqrt
    lines = [
        (wk, a)
        for wk, a in lines
        if w2 * (sq(abs(a - x2)) + sq(abs(g2 - a))) + u1_floor < best_value * (1.0 - 1e-12)
    ]
    if lines:
        found = _minimise_on_lines(lines, x2, g2, d1_total, d3_total, w1, w2, b, best_value, single)
        if found is not None:
            value = _point_cost(found[0], found[1], x2, g2, d1_total, d3_total, w1, w2)
            if value < best_value:
                best_value, best_pt = value, found
    if best_pt is None or not math.isfinite(best_value):
        raise ValueError(
            f"sequence={family!r} has no admissible levels here (the u1 displacements would "
            "overflow: xi2_0 and xi2_f are too close); use sequence='two_level'"
        )
    return _scalar_choice(best_pt[0], best_pt[1], x2, g2, d1_total, d3_total, w1, w2)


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
    if s1 == s2:
        # single level: valid only when D3 = s D1 (callers guarantee it)
        return _disp_cost((s1 - x2, d1_total, 0.0, 0.0, g2 - s1), w1, w2)
    d1 = (d3_total - s2 * d1_total) / (s1 - s2)
    if s2 == 0.0:
        d1 = d3_total / s1  # bit-identical to the paper's step 2
    # _disp_cost of (s1 - x2, d1, s2 - s1, d1_total - d1, g2 - s2), inlined
    a0, a1, a2 = abs(s1 - x2), abs(d1), abs(s2 - s1)
    a3, a4 = abs(d1_total - d1), abs(g2 - s2)
    big = MAX_DISPLACEMENT
    if not (a0 <= big and a1 <= big and a2 <= big and a3 <= big and a4 <= big):
        return math.inf
    sq = math.sqrt
    return w2 * (sq(a0) + sq(a2) + sq(a4)) + w1 * (sq(a1) + sq(a3))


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
            lo = float(y_row[max(c - 1, 0)])
            hi = float(y_row[min(c + 1, n_pts - 1)])
            if any(lo <= yc <= hi and vc <= v_rc for yc, vc in cusps[r]):
                continue  # this grid minimum is the shoulder of a cusp evaluated exactly
            if best is not None and _bracket_floor(
                wk, fx, lo, hi, x2, g2, d1_total, d3_total, w1, w2
            ) > best[0] * (1.0 + 1e-12):
                continue  # nothing in this bracket can beat the best point found so far
            yk, vk = _golden(line_costs[r], lo, hi, float(y_row[c]), v_rc)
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
