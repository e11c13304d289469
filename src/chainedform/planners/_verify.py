"""Private: the check every planner makes before it returns a plan, and the status it records.

A plan is returned only when its exact end state is the goal to ``GOAL_RTOL`` of the
problem's own scale (:attr:`~chainedform.Problem.scale`, with no absolute
floor), and every bound the caller gave holds by exact peak computation. The result
is recorded as ``plan.status`` (see :data:`STATUS_KEYS`), which
:func:`chainedform.plan` requires of every planner.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from .. import _quasipoly as qp
from .._flow import chain_coefficients
from .._validation import FloatArray
from ..errors import InfeasibleError, SolverError
from ..model import ChainedForm
from ..plans import Plan
from ..problem import SCALE_FLOOR, Problem

__all__ = [
    "BOUND_RTOL",
    "GOAL_RTOL",
    "STATUS_KEYS",
    "TINY_SCALE",
    "chain_weights",
    "end_error",
    "relative_error",
    "status",
    "verify_plan",
    "verify_result",
    "xi2_peak",
]

#: Largest end error accepted, relative to the problem's scale: rounding only.
GOAL_RTOL = 1e-9
#: Relative slack on the bounds (rounding only).
BOUND_RTOL = 1e-9
#: Smallest problem scale (squares and powers of smaller scales leave floating point).
TINY_SCALE = SCALE_FLOOR
#: Keys of ``plan.status``: ``verified`` (bool), ``end_error`` (largest absolute
#: difference of the exact end state and the goal), ``relative_error`` (the same,
#: relative to the problem's scale, see :attr:`~chainedform.Problem.scale`), ``tolerance`` (the
#: largest relative error accepted),
#: ``margins`` (bound minus exact peak, per bound given: ``max_input`` as ``[m1, m2]``,
#: ``max_abs_xi2``), and ``solver`` where a numerical solver ran (its own report).
STATUS_KEYS = ("verified", "end_error", "relative_error", "tolerance", "margins", "solver")


@lru_cache(maxsize=64)
def chain_weights(model: ChainedForm) -> FloatArray:
    """Dilation weight of every state: ``xi1``, ``xi2`` weigh 1, ``xi_j`` weighs ``j - 1``.

    ``xi1 -> lam xi1``, ``xi2 -> lam xi2``, ``xi_j -> lam**(j - 1) xi_j`` (every
    derivative alike) maps solutions of the chained form to solutions.
    """
    n = model.length
    weights = np.array([1.0, 1.0, *range(2, n)])
    out = np.tile(weights, model.order)
    out.flags.writeable = False
    return out


def relative_error(end: np.ndarray, goal: np.ndarray, scale: float) -> float:
    """``max_i abs(end_i - goal_i) / scale``."""
    return float(np.max(np.abs(end - goal))) / scale


def end_error(end: Sequence[float], goal: Sequence[float]) -> float:
    """``max_i abs(end_i - goal_i)`` of two states as Python floats (NaN if one is NaN)."""
    error = 0.0
    for a, b in zip(end, goal, strict=True):
        d = abs(a - b)
        if not d <= error:  # larger, or NaN
            error = d
            if d != d:
                break
    return error


def status(
    end_error: float,
    relative: float,
    margins: dict[str, Any] | None = None,
    solver: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A verified plan's ``status``."""
    out: dict[str, Any] = {
        "verified": True,
        "end_error": end_error,
        "relative_error": relative,
        "tolerance": GOAL_RTOL,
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
    error = end_error(z_end.tolist(), problem.values[1])
    relative = error / problem.scale
    if not relative <= GOAL_RTOL:
        raise SolverError(
            f"{method}: the exact end state misses the goal by {error!r} (relative "
            f"{relative:.3g} > {GOAL_RTOL:g} of the problem's scale); {hint}"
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
    plan._record_status(status(error, relative, margins, solver))
    return plan


def verify_result(result: Any, problem: Problem, method: str) -> Any:
    """Verify a planner's result that carries no status: a :class:`~chainedform.Plan`, or a
    batch with ``final_state`` of shape ``(N, n_states)`` (each problem checked; the
    message names the problems that miss)."""
    hint = "the planner's result misses; report it with the problem"
    if isinstance(result, Plan):
        return verify_plan(result, problem, method, hint=hint)
    end = np.asarray(result.final_state)
    goal = np.broadcast_to(problem.goal, end.shape)
    error = np.abs(end - goal).max(axis=1)
    relative = error / problem.row_scales()
    missed = np.flatnonzero(~(relative <= GOAL_RTOL))
    if missed.size:
        raise SolverError(
            f"{method}: the plans of {missed.size} problem(s) miss their goals (problems "
            f"{missed[:10].tolist()}{'...' if missed.size > 10 else ''}); plan them one at a time"
        )
    if problem.max_input is not None:
        peaks = np.asarray(result.peak_inputs())
        u = np.array(problem.max_input)
        if np.any(peaks > u * (1.0 + BOUND_RTOL)):
            raise SolverError(f"{method}: some plans' peak inputs exceed max_input={list(u)}")
    object.__setattr__(
        result, "status", status(float(error.max(initial=0.0)), float(relative.max(initial=0.0)))
    )
    return result
