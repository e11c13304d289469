"""Private: the search behind ``method="min_time"``: starting points, local solves, the best.

Everything here is in unit-bound coordinates (``abs(u1), abs(u2) <= 1``; the planner
scales the states). The starting points come in tiers, and the search stops after the
first tier that yields a solution:

1. the table (:mod:`._min_time_table`): the canonical solutions at the corners of the
   grid cell holding the problem's rest-to-rest positions, and their interpolation
   (exact rest-to-rest solutions up to interpolation); for moving ends also the table's
   guesses for the positions extrapolated along the end velocities;
2. the corners of the neighbouring cells;
3. seeded pseudo-random switching times of both canonical structures.

Each start is refined by :func:`._min_time_sto.optimise`; the shortest result that lands
on the goal is simplified (empty arcs removed) and polished.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray
from ..model import ChainedForm
from ._min_time_flow import Switching
from ._min_time_sto import LocalResult, optimise, polish, simplify
from ._min_time_table import (
    SWITCHES,
    Guess,
    Reduction,
    canonical_switching,
    guesses,
    neighbour_guesses,
    reduce,
)
from ._min_time_xi2 import least_bound, peak, with_rides, xi2_constraints

__all__ = ["Found", "double_integrator_time", "lower_bound", "search"]

#: A local solve counts as landing when its end error (unit-bound coordinates) is below
#: this fraction of the problem's size; :func:`._min_time_sto.polish` then takes it to
#: rounding level.
LANDING_RTOL = 1e-8

#: End error accepted after polishing, relative to the problem's size: rounding only.
POLISHED_RTOL = 1e-12

#: SLSQP iterations per start: from a table guess 5-15 suffice; starts that need more
#: are rarely the best.
MAX_ITER = 40

#: Fractions of the double-integrator bound by which the positions of moving ends are
#: extrapolated along their velocities for further table guesses.
EXTRAPOLATION = (0.25, 0.5, 0.75, 1.0)

#: With ``max_abs_xi2``: unbounded candidates re-solved under the bound (shortest first),
#: the margin kept below the bound (room for the polishing steps), and the iterations.
BOUNDED_CANDIDATES = 3
XI2_MARGIN = 1e-7
BOUNDED_MAX_ITER = 100
BOUND_STEPS = 3
#: A bounded step counts as landing at this end error (relative to the problem's size);
#: the polishing Newton steps then reach rounding level or the candidate is dropped.
BOUNDED_LANDING_RTOL = 1e-6

#: Pseudo-random starts of the last tier, and their seed.
RANDOM_STARTS = 24
SEED = 20260


@dataclass(frozen=True)
class Found:
    """The search's result.

    Attributes
    ----------
    switching : Switching
        Arc values (unit bounds) without empty arcs.
    theta : ndarray, shape (switching.n_params,)
        Switching times of ``u1``, ``u2`` (s), then the duration ``T`` (s).
    residual : float
        End error after polishing (unit-bound coordinates).
    n_starts, n_landed : int
        Starts tried and starts that landed on the goal.
    tier : int
        Tier of starting points that produced the result (1, 2 or 3).
    """

    switching: Switching
    theta: FloatArray
    residual: float
    n_starts: int
    n_landed: int
    tier: int


def double_integrator_time(x0: float, v0: float, xf: float, vf: float) -> float:
    """Least time of ``x'' = u``, ``abs(u) <= 1`` from ``(x0, v0)`` to ``(xf, vf)`` (s).

    The optimum is bang-bang with at most one switch: ``+1`` then ``-1`` through the peak
    speed ``v_m = sqrt(D + (v0**2 + vf**2) / 2)`` (``D = xf - x0``) when
    ``v_m >= max(v0, vf)``, or the mirror image; the shorter admissible one.
    """
    d = xf - x0
    best = math.inf
    for sign in (1.0, -1.0):
        square = sign * d + 0.5 * (v0 * v0 + vf * vf)
        if square < 0.0:
            continue
        peak = sign * math.sqrt(square)
        if sign * peak >= max(sign * v0, sign * vf) - 1e-15 * (1.0 + abs(peak)):
            best = min(best, abs(peak - v0) + abs(peak - vf))
    return best


def lower_bound(model: ChainedForm, start: FloatArray, goal: FloatArray) -> float:
    """``max`` of the least times of ``xi1`` and ``xi2`` alone (unit bounds), s."""
    n = model.length
    return float(
        max(
            double_integrator_time(start[0], start[n], goal[0], goal[n]),
            double_integrator_time(start[1], start[n + 1], goal[1], goal[n + 1]),
        )
    )


def _random_guesses(T_scale: float) -> Iterator[Guess]:
    rng = np.random.default_rng(SEED)
    for k in range(RANDOM_STARTS):
        switching = canonical_switching(1.0 if k % 2 == 0 else -1.0)
        T0 = T_scale * rng.uniform(0.6, 1.6)
        times = [np.sort(rng.uniform(0.0, 1.0, SWITCHES)) for _ in range(2)]
        yield Guess(switching, np.concatenate([times[0] * T0, times[1] * T0, [T0]]))


def _tiers(
    model: ChainedForm, start: FloatArray, goal: FloatArray
) -> Iterator[tuple[int, list[Guess]]]:
    n = model.length
    reduction: Reduction | None = reduce(start[:n], goal[:n])
    first = [] if reduction is None else guesses(reduction)
    if np.any(start[n:]) or np.any(goal[n:]):
        # Moving ends: also the rest-to-rest problems between the positions extrapolated
        # along the end velocities (forwards from the start, backwards from the goal) by
        # fractions of the double-integrator bound, whose optima often have the structure
        # of the moving problem's.
        span = lower_bound(model, start, goal)
        for c in EXTRAPOLATION:
            shifted = reduce(
                start[:n] + c * span * start[n : 2 * n], goal[:n] - c * span * goal[n : 2 * n]
            )
            if shifted is not None:
                first.append(guesses(shifted)[0])
    if first:
        yield 1, first
    if reduction is not None:
        yield 2, neighbour_guesses(reduction)
    # A duration scale for the random starts: the double integrators' times and the
    # time a rest-to-rest xi3 move of the same size needs (about 4 |D3|**(1/4)).
    d3 = abs(goal[2] - start[2]) + abs(goal[1] + start[1]) * abs(goal[0] - start[0])
    T_scale = lower_bound(model, start, goal) + 4.0 * d3**0.25
    yield 3, list(_random_guesses(T_scale if T_scale > 0.0 else 1.0))


def search(
    model: ChainedForm,
    start: FloatArray,
    goal: FloatArray,
    size: float,
    *,
    max_abs_xi2: float | None = None,
) -> Found | None:
    """Shortest bang-bang motion found from ``start`` to ``goal`` (unit bounds), or ``None``.

    ``size`` is the problem's scale (largest magnitude of the boundary states), for the
    landing tolerance; ``max_abs_xi2`` bounds ``abs(xi2)`` (unit-bound coordinates).
    """
    tried = 0
    attempts = 0  # bounded re-solves, over all tiers
    landed: list[LocalResult] = []
    tolerance = LANDING_RTOL * size
    for tier, tier_guesses in _tiers(model, start, goal):
        for guess in tier_guesses:
            tried += 1
            result = optimise(model, guess.switching, guess.theta, start, goal, max_iter=MAX_ITER)
            if result.residual <= tolerance and result.duration > 0.0:
                landed.append(result)
        if not landed:
            continue
        # Shortest first; a candidate whose simplified arcs do not polish back onto the goal
        # (an arc removed that was not quite empty) gives way to the next.
        found: list[Found] = []
        for best in sorted(landed, key=lambda r: r.duration):
            switching, theta = simplify(best.switching, best.theta)
            theta, residual = polish(model, switching, theta, start, goal)
            if not residual <= POLISHED_RTOL * size:
                continue
            if max_abs_xi2 is None or peak(model, switching, theta, start) <= max_abs_xi2:
                return Found(switching, theta, residual, tried, len(landed), tier)
            if attempts < BOUNDED_CANDIDATES:
                attempts += 1
                tried += 1
                bounded = _bounded(model, switching, theta, start, goal, size, max_abs_xi2)
                if bounded is not None:
                    found.append(Found(*bounded, tried, len(landed), tier))
            if found and all(f.theta[-1] <= best.duration for f in found):
                break
        if found:
            return min(found, key=lambda f: float(f.theta[-1]))
    return None


def _xi2(
    model: ChainedForm, switching: Switching, start: FloatArray, bound: float, theta: FloatArray
) -> tuple[FloatArray, FloatArray]:
    return xi2_constraints(model, switching, theta, start, bound)


def _bounded(
    model: ChainedForm,
    switching: Switching,
    theta: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    size: float,
    bound: float,
) -> tuple[Switching, FloatArray, float] | None:
    """Re-solve an unbounded solution under ``abs(xi2) <= bound``: the bound is lowered
    from the solution's peak to ``bound`` in :data:`BOUND_STEPS` steps, each solved from
    the previous one with rides inserted where ``xi2`` exceeds the step's bound."""
    floor = max(bound * (1.0 - XI2_MARGIN), least_bound(model, start, goal, 1.0))
    top = peak(model, switching, theta, start)
    for step in range(1, BOUND_STEPS + 1):
        target = max(top + (floor - top) * step / BOUND_STEPS, floor)
        switching, theta = with_rides(model, switching, theta, start, target)
        result = optimise(
            model,
            switching,
            theta,
            start,
            goal,
            max_iter=BOUNDED_MAX_ITER,
            inequality=functools.partial(_xi2, model, switching, start, target),
        )
        if not result.residual <= BOUNDED_LANDING_RTOL * size:
            return None
        switching, theta = simplify(result.switching, result.theta)
    theta, residual = polish(model, switching, theta, start, goal)
    if residual <= POLISHED_RTOL * size and peak(model, switching, theta, start) <= bound:
        return switching, theta, residual
    return None
