"""Private: optimised state-switching plans (levels, time split, bounds, any start).

:func:`rest_part` plans rest to rest with the two-level form of
:mod:`._levels` and the durations of :mod:`._timing`; :func:`optimised_plan`
adds the brake prefix of :mod:`._any_start` for moving starts and, for the
energy and peak objectives, chooses the brake duration by a bounded scalar
search (grid, then Brent) of the whole plan's objective.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray
from ..errors import InfeasibleError
from ..plans import Plan
from ..polynomial import PolynomialSegment
from ..segments import Phase, Segment
from . import _timing
from ._any_start import BrakeSpec, brake, brake_piece_count
from ._level_costs import INPUTS, LevelChoice, _scalar_choice
from ._levels import best_levels
from ._line_search import _golden
from ._switching_options import SwitchingOptions

__all__ = ["RestPart", "optimised_plan", "rest_part"]

#: Relative slack when checking a plan against the bounds it was given (rounding only).
BOUND_RTOL = 1e-9
#: Displacements below this fraction of the problem's size are dropped (effect below rounding).
NEGLIGIBLE = 1e-14


@dataclass(frozen=True)
class RestPart:
    """Rest-to-rest phases and their figures."""

    phases: tuple[Phase, ...]
    levels: LevelChoice
    duration: float


def _weights(opts: SwitchingOptions) -> tuple[float, float]:
    if opts.max_input is not None and opts.objective in ("time", "peak"):
        return 1.0 / math.sqrt(opts.max_input[0]), 1.0 / math.sqrt(opts.max_input[1])
    return 1.0, 1.0


def _levels(
    opts: SwitchingOptions, p0: FloatArray, pf: FloatArray, w: tuple[float, float]
) -> LevelChoice:
    a1, x2, a3 = p0.tolist()  # Python floats: the same values, cheaper arithmetic
    f1, g2, f3 = pf.tolist()
    d1, d3 = f1 - a1, f3 - a3
    b = opts.max_abs_xi2
    if b is not None and (abs(x2) > b or abs(g2) > b):
        need = max(abs(x2), abs(g2))
        raise InfeasibleError(
            f"max_abs_xi2={b!r} is too small: xi2 is {x2!r} at the start (of the rest-to-rest "
            f"part) and {g2!r} at the goal; the smallest bound that works is max_abs_xi2={need!r}"
        )
    if opts.sequence == "paper" and isinstance(opts.switch_value, float):
        return _scalar_choice(opts.switch_value, 0.0, x2, g2, d1, d3, *w)
    if opts.sequence == "three_phase" and x2 == g2:
        raise ValueError(
            "sequence='three_phase' needs xi2 to differ between start and goal (it uses them as "
            "the two levels); use sequence='four_phase' or 'two_level'"
        )
    return best_levels(x2, g2, d1, d3, w1=w[0], w2=w[1], bound=b, family=opts.sequence)


def rest_part(
    opts: SwitchingOptions, p0: FloatArray, pf: FloatArray, t0: float, total: float | None
) -> RestPart:
    """Phases from rest at positions ``p0`` to rest at ``pf`` starting at ``t0``.

    ``total`` is the duration for the energy and peak objectives.

    Raises
    ------
    InfeasibleError
        When the bounds cannot be met; the message gives the smallest bound or
        duration that works.
    """
    prof = opts.profile
    w = _weights(opts)
    choice = _levels(opts, p0, pf, w)
    fast = _fast_rest_part(opts, p0, pf, t0, total, choice)
    if fast is not None:
        return fast
    disp = _negligible_to_zero(np.array(choice.displacements), p0, pf)
    if opts.objective is None:
        assert opts.phase_duration is not None
        durations = _timing.equal_split(disp, opts.phase_duration)
        if opts.max_input is not None:
            peaks = _timing.phase_peaks(disp, durations, INPUTS, prof.peak_coefficient)
            if np.any(peaks > np.array(opts.max_input) * (1.0 + BOUND_RTOL)):
                need = float(
                    np.max(
                        _timing.min_time_split(disp, INPUTS, opts.max_input, prof.peak_coefficient)
                    )
                )
                raise InfeasibleError(
                    f"phase_duration={opts.phase_duration!r} s is too short for "
                    f"max_input={opts.max_input!r} (peaks {peaks.tolist()}); the smallest "
                    f"phase_duration that works is {need!r} s (or use objective='time')"
                )
    elif opts.objective == "time":
        assert opts.max_input is not None
        durations = _timing.min_time_split(disp, INPUTS, opts.max_input, prof.peak_coefficient)
    else:
        assert total is not None
        if opts.objective == "peak":
            durations = _timing.peak_split(disp, total, INPUTS, opts.max_input)
            if opts.max_input is not None:
                t_min = float(
                    _timing.min_time_split(
                        disp, INPUTS, opts.max_input, prof.peak_coefficient
                    ).sum()
                )
                if t_min > total * (1.0 + BOUND_RTOL):
                    raise _too_short(total, t_min)
        elif opts.max_input is None:
            durations = _timing.energy_split(disp, total)
        else:
            choice, durations = _energy_with_bounds(opts, p0, pf, choice, total)
            disp = _negligible_to_zero(np.array(choice.displacements), p0, pf)
    phases = []
    t = t0
    for moving, d, dur in zip(INPUTS, disp, durations, strict=True):
        if d != 0.0 and dur > 0.0:
            phases.append(Phase(moving, t, float(dur), float(d), prof))
            t += float(dur)
    return RestPart(tuple(phases), choice, t - t0)


def _fast_rest_part(
    opts: SwitchingOptions,
    p0: FloatArray,
    pf: FloatArray,
    t0: float,
    total: float | None,
    choice: LevelChoice,
) -> RestPart | None:
    """:func:`rest_part` in plain floats for the common objectives (the same arithmetic).

    Covers equal phases without bounds, energy without bounds, peak, and time; returns
    ``None`` for the other cases (equal phases under bounds, energy under bounds), which
    take the array path. Five numbers per plan: Python floats beat numpy's call overhead.
    """
    objective = opts.objective
    bounds = opts.max_input
    if (objective is None and bounds is not None) or (objective == "energy" and bounds is not None):
        return None
    raw = choice.displacements
    # _negligible_to_zero, on floats
    size = 1.0 + max(max(map(abs, p0.tolist())), max(map(abs, pf.tolist())), max(map(abs, raw)))
    small = NEGLIGIBLE * size
    disp = [0.0 if abs(d) <= small else d for d in raw]
    sq = math.sqrt
    if objective is None:
        assert opts.phase_duration is not None
        dur = opts.phase_duration
        durations = [dur if d != 0.0 else 0.0 for d in disp]
    elif objective == "time":
        assert bounds is not None
        c = opts.profile.peak_coefficient
        # slots move inputs (2, 1, 2, 1, 2)
        u1, u2 = bounds
        d0, d1, d2, d3, d4 = disp
        durations = [
            sq(c * abs(d0) / u2),
            sq(c * abs(d1) / u1),
            sq(c * abs(d2) / u2),
            sq(c * abs(d3) / u1),
            sq(c * abs(d4) / u2),
        ]
    else:
        assert total is not None
        d0, d1, d2, d3, d4 = disp
        if objective == "peak":
            u1, u2 = (1.0, 1.0) if bounds is None else bounds
            a = [sq(abs(d0) / u2), sq(abs(d1) / u1), sq(abs(d2) / u2), sq(abs(d3) / u1)]
            a.append(sq(abs(d4) / u2))
        else:
            a = [sq(abs(d0)), sq(abs(d1)), sq(abs(d2)), sq(abs(d3)), sq(abs(d4))]
        s = 0.0 + a[0] + a[1] + a[2] + a[3] + a[4]  # numpy's order for five numbers
        durations = [total * v / s for v in a] if s > 0.0 else [0.0] * 5
        if objective == "peak" and bounds is not None:
            c = opts.profile.peak_coefficient
            t_min = 0.0
            for d, i in zip(disp, INPUTS, strict=True):
                t_min += sq(c * abs(d) / bounds[i - 1])
            if t_min > total * (1.0 + BOUND_RTOL):
                raise _too_short(total, t_min)
    phases = []
    t = t0
    prof = opts.profile
    trusted = Phase._trusted
    for moving, d, dur in zip(INPUTS, disp, durations, strict=True):
        if d != 0.0 and dur > 0.0:
            # finite by construction (displacements <= MAX_DISPLACEMENT, positive totals);
            # anything else goes through the validating constructor (which raises)
            if dur < math.inf and -math.inf < t < math.inf:
                phases.append(trusted(moving, t, float(dur), float(d), prof))
            else:  # pragma: no cover - defensive
                phases.append(Phase(moving, t, dur, d, prof))
            t += dur
    return RestPart(tuple(phases), choice, t - t0)


def _negligible_to_zero(disp: FloatArray, p0: FloatArray, pf: FloatArray) -> FloatArray:
    """Zero the displacements below rounding of the problem's size (``NEGLIGIBLE`` relative).

    Such a phase would last ``sqrt`` of nothing, below the resolution of absolute time.
    """
    size = 1.0 + float(max(np.max(np.abs(p0)), np.max(np.abs(pf)), np.max(np.abs(disp))))
    return np.where(np.abs(disp) <= NEGLIGIBLE * size, 0.0, disp)


def _too_short(total: float, t_min: float) -> InfeasibleError:
    return InfeasibleError(
        f"total_duration={total!r} s is too short for the input bounds: the shortest plan of this "
        f"sequence lasts {t_min!r} s (objective='time'); give total_duration >= {t_min!r}"
    )


def _energy_with_bounds(
    opts: SwitchingOptions, p0: FloatArray, pf: FloatArray, choice: LevelChoice, total: float
) -> tuple[LevelChoice, FloatArray]:
    """Energy-optimal split with ``T_i >= T_min_i``; levels: energy-optimal or time-optimal."""
    assert opts.max_input is not None
    prof = opts.profile
    w_time = (1.0 / math.sqrt(opts.max_input[0]), 1.0 / math.sqrt(opts.max_input[1]))
    options = [choice]
    if not (opts.sequence == "paper" and isinstance(opts.switch_value, float)):
        # equal weights (U1 = U2 = 1) give the same levels again: no second search
        options.append(choice if w_time == (1.0, 1.0) else _levels(opts, p0, pf, w_time))
    best: tuple[float, LevelChoice, FloatArray] | None = None
    t_min_best = math.inf
    for ch in options:
        disp = _negligible_to_zero(np.array(ch.displacements), p0, pf)
        lower = _timing.min_time_split(disp, INPUTS, opts.max_input, prof.peak_coefficient)
        t_min_best = min(t_min_best, float(lower.sum()))
        durations = _timing.energy_split_bounded(disp, total, lower)
        if durations is None:
            continue
        e = _timing.phase_energy(disp, durations, prof.energy_coefficient)
        if best is None or e < best[0]:
            best = (e, ch, durations)
    if best is None:
        raise _too_short(total, t_min_best)
    return best[1], best[2]


def _plan_figure(opts: SwitchingOptions, segments: list[Segment]) -> float:
    """The objective value of a list of segments (energy, or the largest normalised peak)."""
    if opts.objective == "energy":
        return float(sum(_segment_energy(seg) for seg in segments))
    scale = np.ones(2) if opts.max_input is None else np.array(opts.max_input)
    peak = np.zeros(2)
    for seg in segments:
        peak = np.maximum(peak, seg.peak_inputs())
    return float(np.max(peak / scale))


def _segment_energy(seg: Segment) -> float:
    """``seg.energy()``, with the constant-input brake pieces in closed form (same value).

    For constant inputs ``PolynomialSegment.energy`` reduces to ``T (u1**2 + u2**2)``
    exactly (its polynomial products and integrals of degree 0 round identically).
    """
    if type(seg) is PolynomialSegment and seg.u1.size == 1 and seg.u2.size == 1:
        u1, u2 = float(seg.u1[0]), float(seg.u2[0])
        return seg.duration * (0.0 + u1 * u1 + u2 * u2)
    return seg.energy()


def optimised_plan(
    opts: SwitchingOptions, z0: FloatArray, pf: FloatArray
) -> tuple[list[Segment], LevelChoice]:
    """Segments from any state ``z0`` (shape ``(6,)``) to rest at positions ``pf``.

    Raises
    ------
    InfeasibleError
        When the bounds cannot be met.
    """
    v1, v2, v3 = z0[3:].tolist()
    moving = v1 != 0.0 or v2 != 0.0 or v3 != 0.0
    if not moving:
        part = rest_part(opts, z0[:3], pf, 0.0, opts.total_duration)
        return list(part.phases), part.levels
    if opts.objective in (None, "time"):
        spec = BrakeSpec(opts.phase_duration, opts.max_input, opts.max_abs_xi2, opts.profile)
        segs, z_rest = brake(z0, spec)
        part = rest_part(opts, z_rest[:3], pf, segs[-1].end, None)
        return [*segs, *part.phases], part.levels
    return _search_brake(opts, z0, pf)


def _search_brake(
    opts: SwitchingOptions, z0: FloatArray, pf: FloatArray
) -> tuple[list[Segment], LevelChoice]:
    """Energy or peak over ``total_duration``: choose the brake piece duration ``tau``."""
    total = opts.total_duration
    assert total is not None
    n_pieces = max(1, brake_piece_count(z0, opts.max_abs_xi2))
    cache: dict[float, tuple[float, list[Segment], LevelChoice | None]] = {}
    first_error: list[InfeasibleError] = []

    def evaluate(tau: float) -> float:
        if tau in cache:
            return cache[tau][0]
        spec = BrakeSpec(tau, opts.max_input, opts.max_abs_xi2, opts.profile)
        try:
            segs, z_rest = brake(z0, spec)
            left = total - segs[-1].end
            if left <= 0.0:
                raise InfeasibleError("no time left after the brake")
            part = rest_part(opts, z_rest[:3], pf, segs[-1].end, left)
        except InfeasibleError as exc:
            first_error.append(exc)
            cache[tau] = (math.inf, [], None)
            return math.inf
        allsegs = [*segs, *part.phases]
        value = _plan_figure(opts, allsegs)
        cache[tau] = (value, allsegs, part.levels)
        return value

    hi = total / n_pieces
    grid = hi * np.geomspace(1e-3, 0.999, 11)
    values = [evaluate(float(t)) for t in grid]
    k = int(np.argmin(values))
    if not math.isfinite(values[k]):
        t_min = _time_optimal_duration(opts, z0, pf)
        if t_min is not None:
            raise _too_short(total, t_min)
        raise first_error[-1] if first_error else InfeasibleError("no feasible plan found")
    a = float(grid[max(k - 1, 0)])
    c = float(grid[min(k + 1, len(grid) - 1)])
    tau, _ = _golden(evaluate, a, c, float(grid[k]), values[k])
    value, segs, levels = cache[tau]
    assert levels is not None and math.isfinite(value)
    return segs, levels


def _time_optimal_duration(opts: SwitchingOptions, z0: FloatArray, pf: FloatArray) -> float | None:
    if opts.max_input is None:
        return None
    from dataclasses import replace

    fast = replace(opts, objective="time", total_duration=None, phase_duration=None)
    try:
        segs, _ = optimised_plan(fast, z0, pf)
    except InfeasibleError:
        return None
    return float(segs[-1].end) if segs else 0.0


def assemble(start: FloatArray, segments: list[Segment], meta: dict[str, object]) -> Plan:
    """The plan of ``segments`` from ``start``."""
    return Plan(np.asarray(start, dtype=np.float64), tuple(segments), meta=dict(meta))
