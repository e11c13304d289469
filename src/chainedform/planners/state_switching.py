"""The paper's state-switching planner (Ito, "State-Switching Control of the
Second-Order Chained Form System", basic maneuver of five steps), on chained
forms of length 3 and any order ``k``.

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

While ``u2 = 0`` at ``xi2 = c`` from rest, ``(xi3 - c xi1)^(k) = 0``, so
``xi3 - c xi1`` stays constant on a chain of any order: step 2 moves ``xi3`` by
``c`` times ``xi1``'s displacement; at ``xi2 = 0`` step 4 leaves ``xi3`` alone.
Every phase is a rest-to-rest :class:`~chainedform.segments.Phase` of the chain's
order. Steps whose displacement is exactly zero are dropped (the paper's example
has four); a start equal to the goal gives the empty plan.

Beyond the paper (``docs/state_switching.md``): ``sequence=`` selects the
two-level family (free levels, fewer phases), ``objective=`` with
``total_duration=`` or ``max_input=`` chooses the levels and the time split
(energy, peak input, minimum time), ``max_abs_xi2=`` bounds ``abs(xi2)``, and on
the paper's system the non-paper sequences plan from any start state (velocities
allowed) by braking first with exact segments.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from ..batch import BatchPlan
from ..errors import InfeasibleError, NotAtRestError, SolverError
from ..model import ChainedForm
from ..plans import Plan
from ..problem import Problem
from ..profiles import Profile
from ._capabilities import Capabilities, ModelSet
from ._level_costs import STEP_INPUTS
from ._long_chains import LONG_CHAINS, plan_long_chain
from ._registry import methods_supporting, plan, register_planner
from ._switching_batch import plan_batch as _batch
from ._switching_batch import step_displacements
from ._switching_check import check_input_bounds, check_landing, level_conditioning
from ._switching_options import (
    SWITCHING_OBJECTIVES,
    SWITCHING_SEQUENCES,
    SwitchingOptions,
    resolve_options,
)
from ._two_level import BOUND_RTOL, PlannedSegments, plan_segments
from ._verify import status

__all__ = [
    "STATE_SWITCHING_CAPABILITIES",
    "STEP_INPUTS",
    "SWITCHING_OBJECTIVES",
    "SWITCHING_SEQUENCES",
    "solve_state_switching",
    "state_switching",
    "state_switching_batch",
    "step_displacements",
]

#: Chains the planner supports: length 3, any order (the profile must support the order),
#: and the long chains that have a level sequence.
SWITCHING_MODELS = ModelSet.of(None, (3,)) | LONG_CHAINS
#: What :func:`solve_state_switching` supports, declared to the registry. Moving starts
#: are braked on the paper's second-order chain (order 1 has no velocities).
STATE_SWITCHING_CAPABILITIES = Capabilities(
    models=SWITCHING_MODELS,
    moving_start=ModelSet.of((2,), (3,)),
    batch=ModelSet.of(None, (3,)),
    bounds=frozenset({"total_duration", "max_input", "max_abs_xi2"}),
)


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
    ``xi2`` switched to ``c = 1`` then 0, every step 1 s, sinusoidal profile), on
    the problem's chain of length 3 and any order ``k``.

    Parameters
    ----------
    problem : Problem
        The validated problem, on a chain of length 3. On the paper's system the
        start may move for the non-paper sequences (they brake first); the goal is
        at rest. Its bounds: ``total_duration`` (s, energy and peak objectives),
        ``max_input`` ``(U1, U2)`` (every plan returned respects them) and
        ``max_abs_xi2`` (a bound on ``abs(xi2)`` along the whole plan; ``tan`` of
        the largest allowed angle for the vehicles).
    switch_value : float or "optimal", default 1.0
        Paper sequence only: level ``c != 0`` of ``xi2`` during step 2; ``"optimal"``
        chooses it, like the other sequences choose their levels (see ``objective``).
    phase_duration : float, optional
        Equal duration (s) of every phase (default 1 s when no objective is set).
        Excludes ``total_duration``.
    profile : Profile or str, default "sinusoid"
        Rest-to-rest profile of every phase (``"sinusoid"``, ``"min_energy"``,
        ``"bang_bang"`` or a registered one); it must support the chain's order
        (``"min_energy"`` supports every order, the others 1 to 3).
    sequence : {"paper", "two_level", "four_phase", "three_phase"}
        ``"paper"``: levels ``(c, 0)``; ``"two_level"``: both levels free (the best
        member of the family); ``"four_phase"``: one level at ``xi2_0`` or ``xi2_f``,
        one free; ``"three_phase"``: levels ``xi2_0`` and ``xi2_f`` (they must differ).
    objective : {"energy", "peak", "time"}, optional
        ``"energy"``/``"peak"`` over ``total_duration``: least ``integral (u1**2 + u2**2)``
        / least ``max(abs(u1)/U1, abs(u2)/U2)`` (``U = max_input`` or ``(1, 1)``);
        ``"time"``: the shortest plan under ``max_input``. Defaults to ``"energy"``
        when ``total_duration`` is given, ``"time"`` when only ``max_input`` is given,
        otherwise equal phases, whose free levels give the plan its least energy
        (``max_input`` is then checked).

    Returns
    -------
    Plan or BatchPlan
        Segments starting at t = 0: :class:`~chainedform.segments.Phase` (and, for a
        moving start, constant-input :class:`~chainedform.PolynomialSegment` pieces);
        no segment when the start is the goal. ``meta`` holds the method, the
        options, the levels and the goal. A batch problem gives a
        :class:`~chainedform.BatchPlan`.

    Raises
    ------
    NotAtRestError
        If the start moves with the paper's sequence.
    InfeasibleError
        If the bounds cannot be met; the message gives the smallest bound or
        duration that works.
    SolverError
        If rounding would keep the plan off the goal (levels too close).
    ValueError, TypeError
        For bad option values or combinations, and for chains longer than 3.
    """
    if problem.model.length != 3:
        return _solve_long_chain(
            problem,
            switch_value=switch_value,
            phase_duration=phase_duration,
            profile=profile,
            sequence=sequence,
            objective=objective,
        )
    opts = resolve_options(
        problem,
        sequence=sequence,
        objective=objective,
        profile=profile,
        switch_value=switch_value,
        phase_duration=phase_duration,
    )
    values = problem._values  # None for a batch (Problem.is_batch)
    if values is None:
        return _batch(problem, opts, sequence=sequence, objective=objective)
    z0 = problem.start  # read-only, so the plan may share it
    start, goal = values
    if start == goal:
        _check_xi2(opts, abs(start[1]))
        empty = Plan._trusted(z0, (), _meta(opts, goal), problem.model)
        empty._record_status(status(0.0, 0.0))
        return empty
    scale = problem.scale
    at_rest = problem._rest[0]  # Problem.start_at_rest
    if opts.sequence == "paper" and not at_rest:
        raise NotAtRestError(
            f"start must be at rest (velocities zero) for the paper's sequence, got derivatives "
            f"{list(start[3:])}; give the 3 positions only: the paper's sequence plans between "
            "equilibria, sequence='two_level' (or 'four_phase', 'three_phase') plans from "
            "moving states"
        )
    x2, g2 = start[1], goal[1]
    try:
        first, cond = _planned(problem, opts, start, goal, scale, at_rest)
        if not cond > ACCURATE_RTOL:
            return first
        reason = (
            f"the levels are far below the problem's xi2: rounding may cost {cond:.3g} of "
            f"xi3's scale, more than {ACCURATE_RTOL:g}"
        )
    except SolverError as exc:
        first, cond, reason = None, math.inf, str(exc)
    # The members of the family whose levels are the start's and the goal's xi2 avoid the
    # cancellation (a level far from the problem's xi2 is lost to rounding): the most
    # accurate plan is returned.
    best, best_cond = first, cond
    for other in _better_conditioned(opts, x2, g2, scale, switch_value):
        try:
            candidate, cond = _planned(problem, other, start, goal, scale, at_rest)
        except (SolverError, InfeasibleError):
            continue
        if cond < best_cond:
            assert candidate.meta is not None
            candidate.meta["fallback"] = {"from": opts.meta(), "reason": reason}
            best, best_cond = candidate, cond
    if best is None:
        raise SolverError(reason)
    return best


def _planned(
    problem: Problem,
    opts: SwitchingOptions,
    start: Sequence[float],
    goal: Sequence[float],
    scale: float,
    at_rest: bool,
) -> tuple[Plan, float]:
    """Plan with ``opts``, checked: the exact end is the goal and every bound holds.

    ``at_rest`` is ``problem.start_at_rest``. Returns the plan and its
    :func:`._switching_check.level_conditioning`.
    """
    z0 = problem.start
    pf = goal[:3]
    planned = plan_segments(opts, z0, pf, moving=not at_rest, positions=start[:3])
    meta = _meta(opts, goal)
    if not opts.is_paper_default:
        meta["levels"] = [planned.levels.s1, planned.levels.s2]
        if opts.sequence == "paper":
            meta["switch_value"] = planned.levels.s1
    result = Plan._trusted(z0, planned.segments, meta, problem.model)
    verified, moved = _check(result, planned, opts, pf, scale)
    result._record_status(verified)
    return result, level_conditioning(moved, start[1], goal[1], scale)


def _better_conditioned(
    opts: SwitchingOptions, x2: float, g2: float, rho: float, switch_value: Any
) -> list[SwitchingOptions]:
    """Members of the family to try when ``opts`` misses the goal by rounding: levels at the
    start's and the goal's ``xi2``, or at the problem's scale ``rho``."""
    if opts.sequence == "paper":
        if switch_value is not None:  # the caller chose the level: keep it, report the miss
            return []
        levels = dict.fromkeys((x2, g2, rho))
        return [replace(opts, switch_value=c) for c in levels if c != 0.0]
    out: list[SwitchingOptions] = []
    if x2 != g2 and opts.sequence != "three_phase":
        out.append(replace(opts, sequence="three_phase"))
    if opts.sequence == "two_level":
        out.append(replace(opts, sequence="four_phase"))
    return out


def _meta(opts: SwitchingOptions, goal: Sequence[float]) -> dict[str, Any]:
    if opts.is_paper_default:
        meta: dict[str, Any] = {
            "method": "state_switching",
            "switch_value": opts.switch_value,
            "phase_duration": opts.phase_duration,
            "goal": list(goal),
        }
        if opts.profile.name != "sinusoid":
            meta["profile"] = opts.profile.name
        if opts.max_abs_xi2 is not None:
            meta["max_abs_xi2"] = opts.max_abs_xi2
        return meta
    return {"method": "state_switching", **opts.meta(), "goal": list(goal)}


def _check_xi2(opts: SwitchingOptions, largest: float) -> None:
    b = opts.max_abs_xi2
    if b is not None and largest > b:
        raise InfeasibleError(
            f"max_abs_xi2={b!r} is too small: xi2 is {largest!r} at the start; the smallest "
            f"bound that works is max_abs_xi2={largest!r}"
        )


def _check(
    result: Plan,
    planned: PlannedSegments,
    opts: SwitchingOptions,
    pf: Sequence[float],
    scale: float,
) -> tuple[dict[str, Any], float]:
    """The plan reaches the goal positions ``pf`` and keeps every bound (rounding slack
    only), or raises.

    Returns the plan's status (:func:`._verify.status`) and how far its ``u1`` phases move
    ``xi1`` (:func:`._switching_check.rest_to_rest_end`).
    """
    error, relative, top, moved = check_landing(planned.rest_start, planned.rest_phases, pf, scale)
    if opts.max_abs_xi2 is None and opts.max_input is None:
        return status(error, relative), moved
    margins: dict[str, Any] = {}
    if opts.max_abs_xi2 is not None:
        top = max(
            [top, abs(float(result.start[1]))] + [abs(float(z[1])) for z in planned.brake_states]
        )
        if top > opts.max_abs_xi2 * (1.0 + BOUND_RTOL):  # pragma: no cover - levels are in the box
            raise SolverError(f"internal error: |xi2| reaches {top!r} > {opts.max_abs_xi2!r}")
        margins["max_abs_xi2"] = opts.max_abs_xi2 - top
    if opts.max_input is not None:
        peaks = result.peak_inputs()
        check_input_bounds(peaks, opts.max_input, BOUND_RTOL)
        margins["max_input"] = [
            opts.max_input[0] - float(peaks[0]),
            opts.max_input[1] - float(peaks[1]),
        ]
    return status(error, relative, margins), moved


def _solve_long_chain(problem: Problem, **options: Any) -> Plan:
    """Chains of length 4 and more: the level sequences of :mod:`._long_chains`."""
    if problem.model not in LONG_CHAINS:
        others = [m for m in methods_supporting(problem.model) if m != "state_switching"]
        raise ValueError(
            f"state_switching has no level sequence for {problem.model} (it plans length 3 "
            f"with any order, order 1 with any length, and length 4 with order 2 or 3); "
            f"methods for it: {', '.join(others) or 'none'}"
        )
    if problem.is_batch:
        raise ValueError(
            f"state_switching plans {problem.model} one problem at a time; call it per problem"
        )
    start, goal = problem.values
    if start == goal:  # problem.is_trivial, on the Python floats at hand
        meta = {"method": "state_switching", "goal": list(goal)}
        empty = Plan._trusted(np.array(problem.start), (), meta, problem.model)
        empty._record_status(status(0.0, 0.0))
        return empty
    return plan_long_chain(problem, **options)


#: A plan whose end error (from the exact algebra of its phases, in floating point) exceeds
#: this fraction of the problem's scale is compared with the better-conditioned members of
#: the family, so that a problem and the same problem scaled keep their relative accuracy.
ACCURATE_RTOL = 1e-12


def state_switching_batch(
    start: ArrayLike, goal: ArrayLike, *, model: ChainedForm | None = None, **options: Any
) -> BatchPlan:
    """Vectorised state switching for ``N`` problems (``(N, 3)`` or ``(N, 3 k)`` arrays).

    ``batch[i]`` equals ``state_switching(start[i], goal[i], ...)``.
    """
    result = plan(np.atleast_2d(start), goal, model=model, method="state_switching", **options)
    assert isinstance(result, BatchPlan)
    return result


register_planner(
    "state_switching",
    solve_state_switching,
    options={"switch_value", "phase_duration", "profile", "sequence", "objective"},
    capabilities=STATE_SWITCHING_CAPABILITIES,
    summary="state switching: the paper's five steps, or levels/time split optimised "
    "(sequence=, objective=, max_input=, max_abs_xi2=); chains of length 3, any order; "
    "level sequences for order 1 of any length and orders 2-3 of length 4; "
    "moving starts on the paper's system",
)
