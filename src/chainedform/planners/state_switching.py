"""The paper's state-switching planner (Ito, "State-Switching Control of the
Second-Order Chained Form System", basic maneuver of five steps).

With switching value ``c != 0`` (the paper takes ``c = 1``), from rest at
``(xi1_0, xi2_0, xi3_0)`` to rest at ``(xi1_f, xi2_f, xi3_f)``:

==== ===== ================================== =====================================
step input displacement                       effect
==== ===== ================================== =====================================
1    u2    ``c - xi2_0``                      ``xi2 -> c``
2    u1    ``(xi3_f - xi3_0) / c``            ``xi3`` reaches its goal, ``xi1`` moves along
3    u2    ``-c``                             ``xi2 -> 0``
4    u1    ``xi1_f - xi1_0 - (xi3_f - xi3_0) / c`` ``xi1`` reaches its goal, ``xi3`` frozen
5    u2    ``xi2_f``                          ``xi2`` reaches its goal
==== ===== ================================== =====================================

While ``u2 = 0`` at ``xi2 = c`` from rest, ``xi3 - c xi1`` is constant, which
is why step 2 moves ``xi3`` by ``c`` times ``xi1``'s displacement; at ``xi2 = 0``
step 4 leaves ``xi3`` alone. Steps whose displacement is exactly zero are
dropped (the paper's example has four).

Beyond the paper (``docs/state_switching.md``): ``sequence=`` selects the
two-level family (free levels, fewer phases), ``objective=`` with
``total_duration=`` or ``max_input=`` chooses the levels and the time split
(energy, peak input, minimum time), ``max_abs_xi2=`` bounds ``abs(xi2)``, and the
non-paper sequences plan from any start state (velocities allowed) by braking
first with exact segments.
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from .._validation import nonzero_float, positive_float
from ..batch import BatchPlan
from ..errors import InfeasibleError, NotAtRestError
from ..model import ChainedForm
from ..plans import Plan
from ..polynomial import PolynomialSegment
from ..problem import Problem
from ..profiles import Profile, get_profile
from ..segments import Phase
from ._capabilities import PAPER_MODEL, Capabilities
from ._registry import plan, register_planner
from ._switching_options import OBJECTIVES, SEQUENCES, SwitchingOptions, resolve_options
from ._two_level import BOUND_RTOL, optimised_plan

__all__ = [
    "OBJECTIVES",
    "SEQUENCES",
    "STEP_INPUTS",
    "solve_state_switching",
    "state_switching",
    "state_switching_batch",
    "step_displacements",
]

#: Moving input of each of the five steps.
STEP_INPUTS = (2, 1, 2, 1, 2)


def step_displacements(start: ArrayLike, goal: ArrayLike, switch_value: float) -> np.ndarray:
    """Displacements of the five steps.

    Parameters
    ----------
    start, goal : array_like, shape (..., 3)
        Positions of the start and goal equilibria.
    switch_value : float
        Level ``c != 0`` that ``xi2`` is switched to.

    Returns
    -------
    ndarray, shape (..., 5)
    """
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    c = float(switch_value)
    lead = np.broadcast_shapes(start.shape[:-1], goal.shape[:-1])
    # Step-major storage: each step's displacements are contiguous (fast to fill and read).
    out = np.empty((5, *lead))
    np.subtract(goal[..., 2], start[..., 2], out=out[1])
    out[1] /= c
    np.subtract(c, start[..., 1], out=out[0])
    out[2] = -c
    np.subtract(goal[..., 0], start[..., 0], out=out[3])
    out[3] -= out[1]
    out[4] = goal[..., 1]
    return np.moveaxis(out, 0, -1)


def _options(
    switch_value: Any, phase_duration: Any, profile: Profile | str
) -> tuple[float, float, Profile]:
    return (
        nonzero_float(switch_value, "switch_value"),
        positive_float(phase_duration, "phase_duration"),
        get_profile(profile),
    )


def _paper_plan(
    p0: np.ndarray, pf: np.ndarray, c: float, dur: float, prof: Profile
) -> tuple[Phase, ...]:
    x1, x2, x3 = float(p0[0]), float(p0[1]), float(p0[2])
    g1, g2, g3 = float(pf[0]), float(pf[1]), float(pf[2])
    d3 = (g3 - x3) / c
    displacements = (c - x2, d3, -c, g1 - x1 - d3, g2)
    if not all(map(math.isfinite, displacements)):
        raise ValueError(
            f"the step displacements overflow ({displacements!r}); rescale the problem or use "
            "a larger switch_value"
        )
    segments = []
    t = 0.0
    for moving, disp in zip(STEP_INPUTS, displacements, strict=True):
        if disp != 0.0:
            # Values checked above and by the option parsing: skip re-validation (hot path).
            segments.append(Phase._trusted(moving, t, dur, disp, prof))
            t += dur
    return tuple(segments)


def _start_state(problem: Problem, sequence: str) -> np.ndarray:
    """The start as a private copy; moving starts only for the non-paper sequences."""
    if sequence == "paper" and not problem.start_at_rest:
        vel = problem.start[problem.model.length :]
        raise NotAtRestError(
            f"start must be at rest (velocities zero) for the paper's sequence, got velocities "
            f"{vel.tolist()}; give the 3 positions only: the paper's sequence plans between "
            "equilibria, sequence='two_level' (or 'four_phase', 'three_phase') plans from "
            "moving states"
        )
    return np.array(problem.start, dtype=np.float64)


def state_switching(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    model: ChainedForm | None = None,
    **options: Any,
) -> Plan | BatchPlan:
    """State-switching plan: ``plan(start, goal, model=model, method="state_switching", ...)``.

    See :func:`solve_state_switching` for the options.
    """
    return cast(
        "Plan | BatchPlan",
        plan(start, goal, model=model, method="state_switching", **options),
    )


def solve_state_switching(
    problem: Problem,
    *,
    switch_value: float | str | None = None,
    phase_duration: float | None = None,
    profile: Profile | str = "sinusoid",
    sequence: str = "paper",
    objective: str | None = None,
) -> Plan | BatchPlan:
    """State-switching plan: the paper's five steps, or an optimised member of its family.

    With the defaults this is exactly the paper's basic maneuver (five steps,
    ``xi2`` switched to ``c = 1`` then 0, every step 1 s, sinusoidal profile).

    Parameters
    ----------
    problem : Problem
        The validated problem. On the paper's system the start may move for the
        non-paper sequences (they brake first); the goal is at rest. Its bounds:
        ``total_duration`` (s, energy and peak objectives), ``max_input``
        ``(U1, U2)`` (every plan returned respects them) and ``max_abs_xi2`` (a bound
        on ``abs(xi2)`` along the whole plan; ``tan`` of the largest allowed angle
        for the vehicles).
    switch_value : float or "optimal", default 1.0
        Paper sequence only: level ``c != 0`` of ``xi2`` during step 2; ``"optimal"``
        chooses it for the objective.
    phase_duration : float, optional
        Equal duration (s) of every phase (default 1 s when no objective is set).
        Excludes ``total_duration``.
    profile : Profile or str, default "sinusoid"
        Rest-to-rest profile of every phase (``"sinusoid"``, ``"min_energy"``,
        ``"bang_bang"`` or a registered one).
    sequence : {"paper", "two_level", "four_phase", "three_phase"}
        ``"paper"``: levels ``(c, 0)``; ``"two_level"``: both levels free (the best
        member of the family); ``"four_phase"``: one level at ``xi2_0`` or ``xi2_f``,
        one free; ``"three_phase"``: levels ``xi2_0`` and ``xi2_f`` (they must differ).
    objective : {"energy", "peak", "time"}, optional
        ``"energy"``/``"peak"`` over ``total_duration``: least ``integral (u1**2 + u2**2)``
        / least ``max(abs(u1)/U1, abs(u2)/U2)`` (``U = max_input`` or ``(1, 1)``);
        ``"time"``: the shortest plan under ``max_input``. Defaults to ``"energy"``
        when ``total_duration`` is given, ``"time"`` when only ``max_input`` is given,
        otherwise equal phases.

    Returns
    -------
    Plan or BatchPlan
        Segments starting at t = 0: :class:`~chainedform.segments.Phase` (and, for a
        moving start, constant-input :class:`~chainedform.PolynomialSegment` pieces).
        ``meta`` holds the method, the options, the levels and the goal. A batch
        problem gives a :class:`~chainedform.BatchPlan`.

    Raises
    ------
    NotAtRestError
        If the start moves with the paper's sequence.
    InfeasibleError
        If the bounds cannot be met; the message gives the smallest bound or
        duration that works.
    ValueError, TypeError
        For bad option values or combinations.
    """
    if problem.is_batch:
        return _batch(
            problem,
            switch_value=switch_value,
            phase_duration=phase_duration,
            profile=profile,
            sequence=sequence,
            objective=objective,
        )
    opts = resolve_options(
        sequence=sequence,
        objective=objective,
        profile=profile,
        switch_value=switch_value,
        phase_duration=phase_duration,
        total_duration=problem.total_duration,
        max_input=problem.max_input,
        max_abs_xi2=problem.max_abs_xi2,
    )
    z0 = _start_state(problem, opts.sequence)
    pf = problem.goal_positions
    goal_state = [float(pf[0]), float(pf[1]), float(pf[2]), 0.0, 0.0, 0.0]
    if opts.is_paper_default:
        assert isinstance(opts.switch_value, float) and opts.phase_duration is not None
        if opts.max_abs_xi2 is not None:
            need = max(abs(opts.switch_value), abs(float(z0[1])), abs(float(pf[1])))
            if need > opts.max_abs_xi2:
                raise InfeasibleError(
                    f"max_abs_xi2={opts.max_abs_xi2!r} is too small for the paper's sequence "
                    f"with switch_value={opts.switch_value!r}: xi2 reaches {need!r}; the "
                    f"smallest bound that works is max_abs_xi2={need!r}"
                )
        segments = _paper_plan(z0[:3], pf, opts.switch_value, opts.phase_duration, opts.profile)
        meta: dict[str, Any] = {
            "method": "state_switching",
            "switch_value": opts.switch_value,
            "phase_duration": opts.phase_duration,
            "goal": goal_state,
        }
        if opts.profile.name != "sinusoid":
            meta["profile"] = opts.profile.name
        if opts.max_abs_xi2 is not None:
            meta["max_abs_xi2"] = opts.max_abs_xi2
        return Plan._trusted(z0, segments, meta)
    segs, levels = optimised_plan(opts, z0, pf)
    meta = {"method": "state_switching", **opts.meta(), "goal": goal_state}
    meta["levels"] = [levels.s1, levels.s2]
    if opts.sequence == "paper":
        meta["switch_value"] = levels.s1
    # z0 is a private finite copy and the segments are contiguous from t = 0 (rest_part
    # and brake chain them): skip the re-validation
    result = Plan._trusted(z0, tuple(segs), meta)
    _check_bounds(result, opts)
    return result


def _check_bounds(plan: Plan, opts: SwitchingOptions) -> None:
    """Defensive: the exact peaks respect ``max_input`` (rounding slack only)."""
    if opts.max_input is not None:
        u1, u2 = opts.max_input
        peak1 = peak2 = 0.0
        others = False
        for seg in plan.segments:
            if type(seg) is Phase:
                value = seg.profile.peak_coefficient * abs(seg.displacement) / seg.duration**2
                if seg.input == 1:
                    peak1 = max(peak1, value)
                else:
                    peak2 = max(peak2, value)
            elif type(seg) is PolynomialSegment and seg.u1.size == 1 and seg.u2.size == 1:
                # constant inputs (the brake pieces): the peaks are the inputs themselves
                peak1 = max(peak1, abs(float(seg.u1[0])))
                peak2 = max(peak2, abs(float(seg.u2[0])))
            else:
                others = True
        if others:
            peaks = plan.peak_inputs()
            peak1, peak2 = max(peak1, float(peaks[0])), max(peak2, float(peaks[1]))
        if peak1 > u1 * (1.0 + BOUND_RTOL) or peak2 > u2 * (1.0 + BOUND_RTOL):  # pragma: no cover
            raise AssertionError(f"internal error: peaks {[peak1, peak2]} exceed {opts.max_input}")


def _batch(
    problem: Problem,
    *,
    switch_value: float | str | None,
    phase_duration: float | None,
    profile: Profile | str,
    sequence: str,
    objective: str | None,
) -> BatchPlan:
    """Vectorised plans of the paper's sequence with equal phases for ``N`` problems.

    ``batch[i]`` equals the plan of problem ``i``. The optimised options differ in
    structure between problems, so they are planned one problem at a time.
    """
    extra = {
        "sequence": sequence != "paper",
        "objective": objective is not None,
        "total_duration": problem.total_duration is not None,
        "max_input": problem.max_input is not None,
        "max_abs_xi2": problem.max_abs_xi2 is not None,
        "switch_value='optimal'": switch_value == "optimal",
    }
    given = [k for k, v in extra.items() if v]
    if given:
        raise ValueError(
            f"batch planning covers the paper's sequence with equal phases; the option(s) "
            f"{', '.join(given)} need one call per problem (plan(start[i], goal[i], ...))"
        )
    if not problem.start_at_rest:
        raise NotAtRestError(
            "start must be at rest (velocities zero) for batch planning; give the 3 "
            "positions per problem"
        )
    c, dur, prof = _options(
        1.0 if switch_value is None else switch_value,
        1.0 if phase_duration is None else phase_duration,
        profile,
    )
    p0, pf = problem.start_positions, problem.goal_positions
    disp = step_displacements(p0, pf, c)
    meta = {"method": "state_switching", "switch_value": c, "phase_duration": dur}
    # Shared step durations: BatchPlan drops the steps whose displacement is exactly 0,
    # as the scalar planner does.
    return BatchPlan(p0, STEP_INPUTS, (prof,) * 5, disp, np.full(5, dur), meta=meta)


def state_switching_batch(
    start: ArrayLike, goal: ArrayLike, *, model: ChainedForm | None = None, **options: Any
) -> BatchPlan:
    """Vectorised state switching for ``N`` problems (``(N, 3)`` or ``(N, 6)`` arrays).

    ``batch[i]`` equals ``state_switching(start[i], goal[i], ...)``.
    """
    result = plan(np.atleast_2d(start), goal, model=model, method="state_switching", **options)
    assert isinstance(result, BatchPlan)
    return result


register_planner(
    "state_switching",
    solve_state_switching,
    options={"switch_value", "phase_duration", "profile", "sequence", "objective"},
    capabilities=Capabilities(
        models=PAPER_MODEL,
        moving_start=PAPER_MODEL,
        batch=PAPER_MODEL,
        bounds=frozenset({"total_duration", "max_input", "max_abs_xi2"}),
    ),
    summary="state switching: the paper's five steps, or levels/time split optimised "
    "(sequence=, objective=, max_input=, max_abs_xi2=; any start)",
)
