"""Private: the check every planner makes before it returns a plan, and the status it records.

A plan is returned only when its exact end state is the goal to ``GOAL_RTOL`` of the
problem's own scale (the largest magnitude of its start and goal, with no absolute
floor), and every bound the caller gave holds by exact peak computation. The result
is recorded as ``plan.status`` (see :data:`STATUS_KEYS`), which
:func:`chainedform.plan` requires of every planner.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import _quasipoly as qp
from .._flow import chain_coefficients
from ..errors import InfeasibleError, SolverError
from ..plans import Plan
from ..problem import Problem

__all__ = [
    "BOUND_RTOL",
    "GOAL_RTOL",
    "STATUS_KEYS",
    "TINY_SCALE",
    "problem_scale",
    "status",
    "verify_plan",
    "xi2_peak",
]

#: Largest end error accepted, relative to the problem's scale: rounding only.
GOAL_RTOL = 1e-9
#: Relative slack on the bounds (rounding only).
BOUND_RTOL = 1e-9
#: Scale of a problem whose start and goal are all zero (only its empty plan exists).
TINY_SCALE = 1e-300
#: Keys of ``plan.status``: ``verified`` (bool), ``end_error`` (largest absolute
#: difference of the exact end state and the goal), ``tolerance`` (the largest accepted),
#: ``margins`` (bound minus exact peak, per bound given: ``max_input`` as ``[m1, m2]``,
#: ``max_abs_xi2``), and ``solver`` where a numerical solver ran (its own status).
STATUS_KEYS = ("verified", "end_error", "tolerance", "margins", "solver")


def problem_scale(problem: Problem) -> float:
    """The largest magnitude of the start and goal states (``TINY_SCALE`` if all are 0)."""
    if not problem.is_batch:
        return max(
            max(map(abs, problem.start.tolist())), max(map(abs, problem.goal.tolist())), TINY_SCALE
        )
    return float(max(np.abs(problem.start).max(), np.abs(problem.goal).max(), TINY_SCALE))


def status(
    end_error: float,
    tolerance: float,
    margins: dict[str, Any] | None = None,
    solver: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A verified plan's ``status``."""
    out: dict[str, Any] = {
        "verified": True,
        "end_error": end_error,
        "tolerance": tolerance,
        "margins": margins or {},
    }
    if solver is not None:
        out["solver"] = solver
    return out


def xi2_peak(plan: Plan) -> float:
    """Exact ``max abs(xi2)`` along the plan (critical points of every piece's ``xi2``)."""
    top = abs(float(plan.start[1]))
    model = plan.model
    for z, seg in zip(plan.boundary_states[:-1], plan.segments, strict=True):
        for piece in seg.input_pieces():
            coeffs = chain_coefficients(model, z, piece.u1, piece.u2, piece.duration, piece.w)
            top = max(top, qp.abs_max(coeffs[1], piece.w))
            z = qp.at_one(coeffs, piece.w)
    return top


def verify_plan(
    plan: Plan,
    problem: Problem,
    method: str,
    *,
    hint: str,
    end: np.ndarray | None = None,
    peak_xi2: float | None = None,
    solver: dict[str, Any] | None = None,
) -> Plan:
    """Check ``plan`` against ``problem`` and record its status; raise on any miss.

    Parameters
    ----------
    plan : Plan
    problem : Problem
    method : str
        The planner's name, for messages.
    hint : str
        What the caller can change when the plan misses the goal.
    end : ndarray, shape (n_states,), optional
        The plan's exact end state when the planner has it already (default
        ``plan.final_state``).
    peak_xi2 : float, optional
        The exact ``max abs(xi2)`` when the planner knows it (default :func:`xi2_peak`).
    solver : dict, optional
        The solver's own status, recorded as ``status["solver"]``.

    Raises
    ------
    SolverError
        If the exact end state misses the goal beyond ``GOAL_RTOL`` of the problem's scale,
        or a bound is broken beyond rounding.
    ValueError
        If the plan's inputs or duration leave the floating-point range.
    """
    z_end = plan.final_state if end is None else end
    tolerance = GOAL_RTOL * problem_scale(problem)
    error = float(np.max(np.abs(z_end - problem.goal)))
    if not error <= tolerance:
        raise SolverError(
            f"{method}: the exact end state misses the goal by {error!r} (tolerance "
            f"{tolerance:.3g}, {GOAL_RTOL:g} of the problem's scale); {hint}"
        )
    if not math.isfinite(plan.duration):
        raise ValueError(f"{method}: the plan's duration overflows; {hint}")
    margins: dict[str, Any] = {}
    if problem.max_input is not None:
        peaks = plan.peak_inputs()
        u = problem.max_input
        if not np.all(np.isfinite(peaks)):
            raise ValueError(f"{method}: the plan's inputs overflow; {hint}")
        if peaks[0] > u[0] * (1.0 + BOUND_RTOL) or peaks[1] > u[1] * (1.0 + BOUND_RTOL):
            raise SolverError(
                f"{method}: the plan's peak inputs {peaks.tolist()} exceed max_input={list(u)}"
            )
        margins["max_input"] = [u[0] - float(peaks[0]), u[1] - float(peaks[1])]
    if problem.max_abs_xi2 is not None:
        top = xi2_peak(plan) if peak_xi2 is None else peak_xi2
        if top > problem.max_abs_xi2 * (1.0 + BOUND_RTOL):
            raise InfeasibleError(
                f"{method}: abs(xi2) reaches {top!r} > max_abs_xi2={problem.max_abs_xi2!r}; "
                f"the smallest bound this plan keeps is max_abs_xi2={top!r}"
            )
        margins["max_abs_xi2"] = problem.max_abs_xi2 - top
    plan._record_status(status(error, tolerance, margins, solver))
    return plan
