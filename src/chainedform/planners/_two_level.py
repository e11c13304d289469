"""Private: the phases of a state-switching plan (levels, time split, bounds, any start).

:func:`rest_part` plans rest to rest on a chain of any order with length 3: the
levels (fixed, :mod:`._levels` for a time split, :mod:`._switching_equal` for
equal phases), the slot displacements (:mod:`._level_costs`) and the durations
(:mod:`._timing`). :func:`plan_segments` adds the brake prefix of
:mod:`._any_start` for moving starts of the second-order chain and, for the
energy and peak objectives, chooses the brake duration by a bounded scalar
search (grid, then Brent) of the whole plan's objective.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from .._validation import FloatArray
from ..errors import InfeasibleError
from ..segments import Phase, Segment
from . import _timing
from ._any_start import BrakeSpec, brake, brake_piece_count
from ._level_costs import STEP_INPUTS, LevelChoice, slot_displacements
from ._levels import best_levels
from ._switching_brent import brent_minimise
from ._switching_equal import equal_phase_levels
from ._switching_options import SwitchingOptions
from ._verify import TINY_SCALE as TINY_PROBLEM

__all__ = ["BOUND_RTOL", "PlannedSegments", "RestPart", "plan_segments", "rest_part"]

#: Relative slack when checking a plan against the bounds it was given (rounding only).
BOUND_RTOL = 1e-9
#: With an optimised time split, displacements below this fraction of the problem's size
#: are dropped (their phase would last a root of nothing, below the resolution of time).
NEGLIGIBLE = 1e-14
#: Brake-duration search over ``total_duration``: geometric grid (fractions of the time
#: available per brake piece), then Brent's method on the best bracket.
BRAKE_GRID = np.geomspace(1e-3, 0.999, 11)


_EQUAL_WEIGHTS = (1.0, 1.0)


#: Rest-to-rest phases and their levels (a plain tuple: built on every planning call).
RestPart = tuple[tuple[Phase, ...], LevelChoice]


class PlannedSegments(NamedTuple):
    """The segments of a plan, its levels, and the brake's part of it.

    ``rest_start`` holds the positions where the rest-to-rest phases begin (the
    start's, or the brake's end) and ``brake_states`` the states after each brake piece.
    """

    segments: tuple[Segment, ...]
    levels: LevelChoice
    rest_start: Sequence[float]
    rest_phases: tuple[Phase, ...]
    brake_states: tuple[FloatArray, ...] = ()


def _weights(opts: SwitchingOptions) -> tuple[float, float]:
    """Weights of the ``u1`` and ``u2`` phases in ``J``: ``U**(-1/k)`` for time and peak."""
    if opts.max_input is not None and opts.objective in ("time", "peak"):
        e = -1.0 / opts.order
        return opts.max_input[0] ** e, opts.max_input[1] ** e
    return 1.0, 1.0


def _levels(
    opts: SwitchingOptions, p0: Sequence[float], pf: Sequence[float], w: tuple[float, float]
) -> LevelChoice:
    a1, x2, a3 = p0
    f1, g2, f3 = pf
    d1, d3 = f1 - a1, f3 - a3
    b = opts.max_abs_xi2
    if b is not None and (abs(x2) > b or abs(g2) > b):
        need = max(abs(x2), abs(g2))
        raise InfeasibleError(
            f"max_abs_xi2={b!r} is too small: xi2 is {x2!r} at the start (of the rest-to-rest "
            f"part) and {g2!r} at the goal; the smallest bound that works is max_abs_xi2={need!r}"
        )
    if opts.fixed_levels:
        c = opts.switch_value
        assert isinstance(c, float)
        if b is not None and abs(c) > b:
            raise InfeasibleError(
                f"switch_value={c!r} violates max_abs_xi2={b!r}; use |switch_value| <= {b!r}, "
                f"switch_value='optimal', or max_abs_xi2 >= {abs(c)!r}"
            )
        # Nothing is chosen: the cost would go unused (the fixed level's slots only).
        return LevelChoice(c, 0.0, slot_displacements(c, 0.0, x2, g2, d1, d3), math.nan)
    if opts.sequence == "three_phase" and x2 == g2:
        raise ValueError(
            "sequence='three_phase' needs xi2 to differ between start and goal (it uses them as "
            "the two levels); use sequence='four_phase' or 'two_level'"
        )
    if opts.objective is None:
        return equal_phase_levels(x2, g2, d1, d3, bound=b, family=opts.sequence)
    return best_levels(
        x2, g2, d1, d3, w1=w[0], w2=w[1], bound=b, family=opts.sequence, order=opts.order
    )


def _phases(
    disp: Sequence[float], durations: Sequence[float], t0: float, opts: SwitchingOptions
) -> tuple[tuple[Phase, ...], float]:
    """The phases of the non-empty slots from ``t0`` (Python floats), and the end time."""
    phases: list[Phase] = []
    append = phases.append
    t = t0
    prof, order = opts.profile, opts.order
    trusted = Phase._trusted
    for moving, d, dur in zip(STEP_INPUTS, disp, durations, strict=True):
        if d != 0.0 and dur > 0.0:
            if not (d - d == 0.0 and dur - dur == 0.0):  # inf or NaN
                Phase(moving, t, dur, d, prof, order)  # raises its readable error
            append(trusted(moving, t, dur, d, prof, order))
            t += dur
    return tuple(phases), t


def _negligible_to_zero(
    disp: Sequence[float], p0: Sequence[float], pf: Sequence[float]
) -> list[float]:
    """The displacements, those below rounding of their own channel zeroed.

    A ``u2`` slot is compared with the sizes of ``xi2`` (start, goal and both levels); a
    ``u1`` slot with those of ``xi1`` and, through its level, of ``xi3``: a ``u1`` move too
    small for ``xi1`` may still carry ``xi3`` at a large level, and a small ``xi2`` move
    matters however large the ``u1`` moves are.
    """
    tiny = TINY_PROBLEM  # no absolute floor: a problem at any scale keeps its phases
    d0, d1, d2, d3, _ = disp
    s1, s2 = p0[1] + d0, p0[1] + d0 + d2  # the levels of the two u1 slots
    size2 = max(abs(p0[1]), abs(pf[1]), abs(s1), abs(s2), tiny)
    size1 = max(abs(p0[0]), abs(pf[0]), abs(d1), abs(d3), tiny)
    size3 = max(abs(p0[2]), abs(pf[2]), tiny)
    # the slots move u2, u1, u2, u1, u2 (STEP_INPUTS); the u1 slots at the levels s1, s2
    tiny2, tiny1, tiny3 = NEGLIGIBLE * size2, NEGLIGIBLE * size1, NEGLIGIBLE * size3
    return [
        0.0 if abs(d0) <= tiny2 else d0,
        0.0 if abs(d1) <= tiny1 and abs(d1 * s1) <= tiny3 else d1,
        0.0 if abs(d2) <= tiny2 else d2,
        0.0 if abs(d3) <= tiny1 and abs(d3 * s2) <= tiny3 else d3,
        0.0 if abs(disp[4]) <= tiny2 else disp[4],
    ]


def _too_short(total: float, t_min: float) -> InfeasibleError:
    return InfeasibleError(
        f"total_duration={total!r} s is too short for the input bounds: the shortest plan of this "
        f"sequence lasts {t_min!r} s (objective='time'); give total_duration >= {t_min!r}"
    )


def _min_time(opts: SwitchingOptions, disp: Sequence[float]) -> tuple[float, ...]:
    assert opts.max_input is not None
    return _timing.min_time_split(
        disp, STEP_INPUTS, opts.max_input, opts.peak_coefficient, opts.order
    )


def _exceeds(peaks: FloatArray, bounds: tuple[float, float]) -> bool:
    return bool(
        peaks[0] > bounds[0] * (1.0 + BOUND_RTOL) or peaks[1] > bounds[1] * (1.0 + BOUND_RTOL)
    )


def _equal_phases(
    opts: SwitchingOptions, choice: LevelChoice, t0: float
) -> tuple[tuple[Phase, ...], float]:
    assert opts.phase_duration is not None
    dur = opts.phase_duration
    phases, t = _phases(choice.displacements, (dur, dur, dur, dur, dur), t0, opts)
    if opts.max_input is not None:
        peak = np.zeros(2)
        for seg in phases:
            peak = np.maximum(peak, seg.peak_inputs())
        if _exceeds(peak, opts.max_input):
            need = max(_min_time(opts, choice.displacements))
            raise InfeasibleError(
                f"phase_duration={dur!r} s is too short for max_input={opts.max_input!r} "
                f"(peaks {peak.tolist()}); the smallest phase_duration that works is {need!r} s "
                "(or use objective='time')"
            )
    return phases, t


def rest_part(
    opts: SwitchingOptions,
    p0: Sequence[float],
    pf: Sequence[float],
    t0: float,
    total: float | None,
) -> RestPart:
    """Phases from rest at positions ``p0`` to rest at ``pf`` (floats) starting at ``t0``.

    ``total`` is the duration for the energy and peak objectives. Returns the phases and
    their levels.

    Raises
    ------
    InfeasibleError
        When the bounds cannot be met; the message gives the smallest bound or
        duration that works.
    """
    choice = _levels(opts, p0, pf, _weights(opts) if opts.objective else _EQUAL_WEIGHTS)
    if opts.objective is None:
        return _equal_phases(opts, choice, t0)[0], choice
    disp = _negligible_to_zero(choice.displacements, p0, pf)
    order = opts.order
    if opts.objective == "time":
        durations = _min_time(opts, disp)
    else:
        assert total is not None
        if opts.objective == "peak":
            durations = _timing.peak_split(disp, total, STEP_INPUTS, opts.max_input, order)
            if opts.max_input is not None:
                t_min = _timing.sum_in_order(_min_time(opts, disp))
                if t_min > total * (1.0 + BOUND_RTOL):
                    raise _too_short(total, t_min)
        elif opts.max_input is None:
            durations = _timing.energy_split(disp, total, order)
        else:
            choice, disp, durations = _energy_with_bounds(opts, p0, pf, choice, total)
    return _phases(disp, durations, t0, opts)[0], choice


def _energy_with_bounds(
    opts: SwitchingOptions,
    p0: Sequence[float],
    pf: Sequence[float],
    choice: LevelChoice,
    total: float,
) -> tuple[LevelChoice, list[float], tuple[float, ...]]:
    """Energy-optimal split with ``T_i >= T_min_i``; levels: energy-optimal or time-optimal."""
    assert opts.max_input is not None
    e = -1.0 / opts.order
    w_time = (opts.max_input[0] ** e, opts.max_input[1] ** e)
    options = [choice]
    if not opts.fixed_levels and w_time != (1.0, 1.0):
        # equal weights (U1 = U2 = 1) give the same levels again: no second search
        options.append(_levels(opts, p0, pf, w_time))
    best: tuple[float, LevelChoice, list[float], tuple[float, ...]] | None = None
    t_min_best = math.inf
    for ch in options:
        disp = _negligible_to_zero(ch.displacements, p0, pf)
        lower = _min_time(opts, disp)
        t_min_best = min(t_min_best, _timing.sum_in_order(lower))
        durations = _timing.energy_split_bounded(disp, total, lower, opts.order)
        if durations is None:
            continue
        phases, _ = _phases(disp, durations, 0.0, opts)
        energy = sum(seg.energy() for seg in phases)
        if best is None or energy < best[0]:
            best = (energy, ch, disp, durations)
    if best is None:
        raise _too_short(total, t_min_best)
    return best[1], best[2], best[3]


def _plan_figure(opts: SwitchingOptions, segments: list[Segment]) -> float:
    """The objective value of a list of segments (energy, or the largest normalised peak)."""
    if opts.objective == "energy":
        return float(sum(seg.energy() for seg in segments))
    scale = np.ones(2) if opts.max_input is None else np.array(opts.max_input)
    peak = np.zeros(2)
    for seg in segments:
        peak = np.maximum(peak, seg.peak_inputs())
    return float(np.max(peak / scale))


def _brake_spec(opts: SwitchingOptions, duration: float | None) -> BrakeSpec:
    return BrakeSpec(
        duration, opts.max_input, opts.max_abs_xi2, opts.profile, opts.peak_coefficient
    )


def plan_segments(
    opts: SwitchingOptions,
    z0: FloatArray,
    pf: Sequence[float],
    *,
    moving: bool,
    positions: Sequence[float] | None = None,
) -> PlannedSegments:
    """Segments from the state ``z0`` to rest at positions ``pf`` (moving: order 2 only).

    ``moving`` says whether ``z0`` has non-zero derivatives; ``positions`` are its first
    three components as Python floats, where the caller has them.

    Raises
    ------
    InfeasibleError
        When the bounds cannot be met.
    """
    if not moving:
        p0 = z0[:3].tolist() if positions is None else positions
        phases, levels = rest_part(opts, p0, pf, 0.0, opts.total_duration)
        return PlannedSegments(phases, levels, p0, phases)
    assert opts.order == 2, "moving starts are braked on the second-order chain only"
    if opts.objective in (None, "time"):
        segs, states = brake(z0, _brake_spec(opts, opts.phase_duration))
        p0 = states[-1][:3].tolist()
        phases, levels = rest_part(opts, p0, pf, segs[-1].end if segs else 0.0, None)
        return PlannedSegments((*segs, *phases), levels, p0, phases, tuple(states))
    return _search_brake(opts, z0, pf)


def _search_brake(opts: SwitchingOptions, z0: FloatArray, pf: Sequence[float]) -> PlannedSegments:
    """Energy or peak over ``total_duration``: choose the brake piece duration ``tau``."""
    total = opts.total_duration
    assert total is not None
    n_pieces = max(1, brake_piece_count(z0, opts.max_abs_xi2))
    cache: dict[float, tuple[float, PlannedSegments | None]] = {}
    first_error: list[InfeasibleError] = []

    def evaluate(tau: float) -> float:
        if tau in cache:
            return cache[tau][0]
        try:
            segs, states = brake(z0, _brake_spec(opts, tau))
            t_brake = segs[-1].end if segs else 0.0
            left = total - t_brake
            if left <= 0.0:
                raise InfeasibleError("no time left after the brake")
            p0 = states[-1][:3].tolist()
            phases, levels = rest_part(opts, p0, pf, t_brake, left)
        except InfeasibleError as exc:
            first_error.append(exc)
            cache[tau] = (math.inf, None)
            return math.inf
        allsegs = [*segs, *phases]
        value = _plan_figure(opts, allsegs)
        planned = PlannedSegments(tuple(allsegs), levels, p0, phases, tuple(states))
        cache[tau] = (value, planned)
        return value

    hi = total / n_pieces
    grid = hi * BRAKE_GRID
    values = [evaluate(float(t)) for t in grid]
    k = int(np.argmin(values))
    if not math.isfinite(values[k]):
        t_min = _time_optimal_duration(opts, z0, pf)
        if t_min is not None:
            raise _too_short(total, t_min)
        raise first_error[-1] if first_error else InfeasibleError("no feasible plan found")
    a = float(grid[max(k - 1, 0)])
    c = float(grid[min(k + 1, len(grid) - 1)])
    tau, _ = brent_minimise(evaluate, a, c, float(grid[k]), values[k])
    value, planned = cache[tau]
    assert planned is not None and math.isfinite(value)
    return planned


def _time_optimal_duration(
    opts: SwitchingOptions, z0: FloatArray, pf: Sequence[float]
) -> float | None:
    if opts.max_input is None:
        return None
    fast = replace(opts, objective="time", total_duration=None, phase_duration=None)
    try:
        planned = plan_segments(fast, z0, pf, moving=True)
    except InfeasibleError:
        return None
    return float(planned.segments[-1].end) if planned.segments else 0.0
