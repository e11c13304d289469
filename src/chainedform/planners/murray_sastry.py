"""Sinusoidal steering of first-order chained forms (Murray and Sastry, IEEE TAC 1993).

For ``xi1' = u1``, ``xi2' = u2``, ``xi_j' = xi_{j-1} u1`` of any length ``n``:
stage 1 takes ``xi1`` and ``xi2`` to their goals with constant inputs; stage
``j = 3..n`` uses ``u1 = a sin(w tau)``, ``u2 = b cos((j - 2) w tau)`` over one
period, which brings ``xi1..xi_{j-1}`` back and moves ``xi_j`` by
``2 pi b (a / 2)**(j-2) / ((j-2)! w**(j-1))`` (and the later coordinates by
amounts known in closed form, which the later stages absorb). The classical
anchor planner for the kinematic unicycle (``n = 3``), car (``n = 4``) and
trailer systems. Every stage is a :class:`~chainedform.FourierSegment` with an
exact trajectory.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from .._validation import duration_float, finite_float
from ..fourier import FourierSegment
from ..model import ChainedForm
from ..plans import Plan
from ..problem import Problem
from ._capabilities import Capabilities, ModelSet
from ._murray_sastry_math import stage_amplitudes
from ._registry import plan, register_planner
from ._verify import verify_plan

__all__ = ["CONVENTIONS", "murray_sastry", "solve_murray_sastry"]

#: Amplitude conventions: ``a`` fixed, or ``abs(a) = abs(b)`` in every sinusoidal stage.
CONVENTIONS = ("balanced", "fixed_u1")

#: Relative end-state tolerance (of the problem's scale) every returned plan meets.
GOAL_RTOL = 1e-9


def murray_sastry(
    start: ArrayLike, goal: ArrayLike, *, model: ChainedForm | None = None, **options: Any
) -> Plan:
    """Murray-Sastry plan: ``plan(start, goal, model=model, method="murray_sastry", ...)``."""
    return cast(Plan, plan(start, goal, model=model, method="murray_sastry", **options))


def solve_murray_sastry(
    problem: Problem,
    *,
    stage_duration: float = 1.0,
    convention: str = "balanced",
    u1_amplitude: float = 1.0,
) -> Plan:
    """Sinusoidal steering, one stage per chained coordinate.

    Parameters
    ----------
    problem : Problem
        A first-order chain of any length (every state is a pose, at rest).
    stage_duration : float, default 1.0
        Duration in s of stage 1 and period of every sinusoidal stage.
    convention : {"balanced", "fixed_u1"}
        ``"balanced"``: ``abs(a) = abs(b)`` in every sinusoidal stage (the smaller
        peaks); ``"fixed_u1"``: ``a = u1_amplitude`` and ``b`` solved.
    u1_amplitude : float, default 1.0
        ``a`` of every sinusoidal stage with ``convention="fixed_u1"`` (non-zero).

    Returns
    -------
    Plan
        :class:`~chainedform.FourierSegment` stages from t = 0 (stages with nothing to
        do are dropped; a start equal to the goal gives an empty plan). ``meta`` holds
        the method, the options and the goal.

    Raises
    ------
    ValueError, TypeError
        For bad option values.
    SolverError
        If rounding keeps the exact end state from the goal (extreme amplitudes).
    """
    period = duration_float(stage_duration, "stage_duration")
    if convention not in CONVENTIONS:
        raise ValueError(
            f"unknown convention {convention!r}; choose one of {', '.join(CONVENTIONS)}"
        )
    amplitude = finite_float(u1_amplitude, "u1_amplitude")
    if convention == "fixed_u1" and amplitude == 0.0:
        raise ValueError("u1_amplitude must be non-zero with convention='fixed_u1'")
    model = problem.model
    start = np.array(problem.start)
    goal = problem.goal
    stages = stage_amplitudes(
        problem.start_positions,
        problem.goal_positions,
        duration=period,
        u1_amplitude=amplitude if convention == "fixed_u1" else 1.0,
        convention=convention,  # type: ignore[arg-type]
    )
    segments = []
    t = 0.0
    for st in stages:
        segments.append(FourierSegment(t, st.duration, st.u1_cos, st.u1_sin, st.u2_cos, st.u2_sin))
        t += st.duration
    meta: dict[str, Any] = {
        "method": "murray_sastry",
        "stage_duration": period,
        "convention": convention,
        "goal": goal.tolist(),
    }
    if convention == "fixed_u1":
        meta["u1_amplitude"] = amplitude
    result = Plan._trusted(start, tuple(segments), meta, model)
    return verify_plan(
        result,
        problem,
        "murray_sastry",
        hint="rounding in extreme amplitudes; use convention='balanced' or a longer stage_duration",
    )


register_planner(
    "murray_sastry",
    solve_murray_sastry,
    options={"stage_duration", "convention", "u1_amplitude"},
    capabilities=Capabilities(models=ModelSet.of((1,), None)),
    summary="Murray-Sastry sinusoidal steering of first-order chains (one stage per coordinate)",
)
