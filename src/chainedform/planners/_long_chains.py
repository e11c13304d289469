"""Private: state switching on chains longer than three coordinates.

The level sequences of :mod:`._chain_sequences` (order 1 with any length;
orders 2 and 3 with length 4) become rest-to-rest phases of equal duration.
Every ``u1`` phase holds ``xi2`` at a level bounded by the switching value
``c``; the plan is checked exactly against the goal before it is returned.
"""

from __future__ import annotations

import math
from itertools import repeat
from typing import Any

import numpy as np

from .._validation import duration_float, magnitude_float, positive_float
from ..errors import SolverError
from ..plans import Plan
from ..problem import Problem
from ..profiles import Profile, get_profile
from ..segments import Phase
from ._capabilities import ModelSet
from ._chain_end import _check_profile, end_state
from ._chain_sequences import first_order_steps, four_coordinate_steps
from ._verify import verify_plan

__all__ = ["GOAL_RTOL", "LONG_CHAINS", "plan_long_chain"]

#: Models with length >= 4 that have a state-switching sequence.
LONG_CHAINS = ModelSet.of((1,), None) | ModelSet.of((2, 3), (4,))

#: Relative end-state tolerance (of the problem's scale) every returned plan meets.
GOAL_RTOL = 1e-9


def _refuse(name: str, value: Any, hint: str) -> None:
    if value is not None:
        raise ValueError(
            f"{name}={value!r} is not available on chains longer than 3 coordinates: {hint}"
        )


def plan_long_chain(
    problem: Problem,
    *,
    switch_value: float | str | None,
    phase_duration: float | None,
    profile: Profile | str,
    sequence: str,
    objective: str | None,
) -> Plan:
    """Equal-phase state-switching plan for a chain with ``length >= 4``.

    Parameters
    ----------
    problem : Problem
        Rest to rest (``model in LONG_CHAINS``).
    switch_value : float, optional
        Level scale ``c > 0``: ``abs(xi2) <= c`` in every ``u1`` phase (default 1).
    phase_duration : float, optional
        Duration (s) of every phase (default 1 s, or the shortest that keeps
        ``max_input`` with ``objective="time"``).
    profile : Profile or str
        Rest-to-rest profile of every phase, at the model's order.
    sequence : {"paper"}
        The level sequence for long chains (the only one).
    objective : {None, "time"}
        ``"time"``: the shortest equal phases under ``problem.max_input``.

    Returns
    -------
    Plan

    Raises
    ------
    InfeasibleError
        If ``max_abs_xi2`` is below what the sequence needs (the message gives the
        smallest bound that works).
    SolverError
        If rounding keeps the exact end state from the goal.
    """
    model = problem.model
    _refuse("sequence", None if sequence == "paper" else sequence, "drop sequence")
    _refuse(
        "objective",
        None if objective in (None, "time") else objective,
        "use phase_duration (equal phases) or objective='time' with max_input",
    )
    _refuse(
        "total_duration",
        problem.total_duration,
        "the phases are of equal duration; give phase_duration, or max_input for the shortest",
    )
    if switch_value == "optimal":
        raise ValueError(
            "switch_value='optimal' is not available on chains longer than 3 coordinates; give "
            "a level c > 0 (abs(xi2) stays below it during every u1 phase)"
        )
    if switch_value is not None:
        level = abs(magnitude_float(switch_value, "switch_value"))
    else:
        level = 1.0 if problem.max_abs_xi2 is None else problem.max_abs_xi2
    prof = get_profile(profile)
    if not prof.supports(model.order):
        raise ValueError(
            f"profile {prof.name!r} is not defined for order {model.order}; use "
            "profile='min_energy'"
        )
    if objective == "time" and problem.max_input is None:
        raise ValueError("objective='time' needs max_input=(U1, U2)")
    if objective == "time" and phase_duration is not None:
        raise ValueError("objective='time' chooses the phase duration itself; drop phase_duration")
    if objective is None and problem.max_input is not None and phase_duration is None:
        objective = "time"
    k, n = model.order, model.length
    _check_profile(k, prof.name)
    level = positive_float(level, "level")
    v0, vf = problem.values  # at rest: the positions, as Python floats
    start, goal = list(v0[:n]), list(vf[:n])
    if k == 1:
        steps = first_order_steps(start, goal, level)
    else:  # length 4, order 2 or 3 (LONG_CHAINS)
        steps = four_coordinate_steps(k, start, goal, level, prof.name, 1.0)
    inputs, moves = zip(*steps, strict=True) if steps else ((), ())
    if 0.0 in moves:  # an underflowed step: nothing to do
        steps = tuple((i, d) for i, d in steps if d != 0.0)
        inputs, moves = zip(*steps, strict=True) if steps else ((), ())
    if objective == "time":
        assert problem.max_input is not None
        peak = prof.peak_coefficient_at(k)
        duration = (
            max((peak * abs(d) / problem.max_input[i - 1]) ** (1.0 / k) for i, d in steps)
            if steps
            else 1.0
        )
    else:
        duration = (
            1.0 if phase_duration is None else duration_float(phase_duration, "phase_duration")
        )
    if not (0.0 < duration < math.inf and all(map(math.isfinite, moves))):
        raise SolverError(
            f"state_switching: the phases of this problem overflow (duration {duration!r}); "
            "rescale the problem or choose a switch_value nearer its size"
        )
    starts = [j * duration for j in range(len(moves))]
    segments = tuple(
        map(Phase._trusted, inputs, starts, repeat(duration), moves, repeat(prof), repeat(k))
    )
    meta: dict[str, Any] = {
        "method": "state_switching",
        "sequence": "paper",
        "objective": objective,
        "switch_value": level,
        "phase_duration": duration,
        "profile": prof.name,
        "goal": list(vf),
    }
    if problem.max_input is not None:
        meta["max_input"] = list(problem.max_input)
    result = Plan._trusted(problem.start, segments, meta, model)  # start: read-only
    end = end_state(k, start, steps, prof.name, duration, 1.0)
    _verify(result, problem, end, steps)
    return result


def _verify(
    result: Plan, problem: Problem, end: np.ndarray, steps: tuple[tuple[int, float], ...]
) -> None:
    """The end state (from the sequence's closed-form end map) is the goal and every bound
    holds (exact peaks); the status goes into the plan's metadata."""
    top = None  # only a bound on xi2 needs its peak
    if problem.max_abs_xi2 is not None:
        # The rest-to-rest profiles move monotonically, so xi2's extremes are at the switches.
        x2 = problem.values[0][1]
        top, moved = abs(x2), 0.0
        for i, d in steps:
            if i == 2:
                moved += d
                top = max(top, abs(x2 + moved))
    verify_plan(
        result,
        problem,
        "state_switching",
        hint="rounding with extreme levels or displacements; use a switch_value nearer the "
        "problem's size",
        end=end,
        peak_xi2=top,
    )
