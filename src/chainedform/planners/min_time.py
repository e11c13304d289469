"""Shortest motion under input bounds (``method="min_time"``), for the paper's chain.

Minimises the duration ``T`` of a motion from ``start`` to ``goal`` (any states: either end
may move) under ``abs(u1) <= U1``, ``abs(u2) <= U2`` and optionally ``abs(xi2) <= X``.
The inputs are bang-bang: each is ``+-U_i`` on a few arcs, which is what the optimal
control has (Pontryagin's principle: the Hamiltonian is linear in the inputs) and what the
optimal-control transcription of the same problem converges to. The plan is exact: one
:class:`~chainedform.PolynomialSegment` of constant inputs between consecutive switching
times, whose flow is a polynomial; the bounds hold exactly (the inputs *are* ``+-U_i``).

The search (:mod:`._min_time_search`) works in unit-bound coordinates
(``xi1 / U1``, ``xi2 / U2``, ``xi3 / (U1 U2)``: the switching times do not change),
translated and stretched in time to a problem of size about 1 (:func:`_normalise`), and
optimises the switching times of fixed arc-value patterns by SLSQP on the exact end state
and its exact derivatives (:mod:`._min_time_sto`). Rest-to-rest problems form a
two-parameter family up to symmetries and time scaling; a precomputed table of that family
(:mod:`._min_time_table`) gives starting points that are already nearly optimal, so one to
four local solves suffice. With ``max_abs_xi2`` the bound is added as exact constraints on
the peaks of ``xi2`` (:mod:`._min_time_xi2`).

Derivation and measurements: ``docs/min_time.md``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _quasipoly as qp
from .._flow import chain_coefficients
from .._validation import FloatArray
from ..errors import InfeasibleError, SolverError
from ..model import ChainedForm
from ..plans import Plan
from ..polynomial import PolynomialSegment
from ..problem import Problem
from ._capabilities import PAPER_MODEL, Capabilities
from ._min_time_flow import pieces
from ._min_time_search import Found, lower_bound, search
from ._min_time_xi2 import least_bound
from ._registry import plan as _plan
from ._registry import register_planner

__all__ = ["END_RTOL", "min_time", "xi2_peak"]

#: Largest accepted end error of the returned plan, relative to the largest magnitude of
#: its boundary states: the polished switching times land to rounding level (~1e-15).
END_RTOL = 1e-9


def _unit_scale(model: ChainedForm, bounds: tuple[float, float]) -> FloatArray:
    """Per state, the factor of the unit-bound coordinates: ``xi1 / U1``, ``xi2 / U2``,
    ``xi_j / (U2 U1**(j - 2))``; the same for every derivative."""
    u1, u2 = bounds
    per = [u1, u2] + [u2 * u1 ** (j - 1) for j in range(2, model.length)]
    return np.tile(np.array(per), model.order)


def xi2_peak(plan: Plan) -> float:
    """Exact ``max abs(xi2(t))`` over ``plan`` (the peaks of its polynomial pieces)."""
    top = float(abs(plan.start[1]))
    for seg, z in zip(plan.segments, plan.boundary_states[:-1], strict=True):
        for piece in seg.input_pieces():
            coeffs = chain_coefficients(plan.model, z, piece.u1, piece.u2, piece.duration, piece.w)
            top = max(top, qp.abs_max(coeffs[1], piece.w))
            z = qp.at_one(coeffs, piece.w)
    return top


def _check_xi2(problem: Problem, bounds: tuple[float, float]) -> None:
    bound = problem.max_abs_xi2
    if bound is None:
        return
    need = least_bound(problem.model, problem.start, problem.goal, bounds[1])
    if need > bound:
        n = problem.model.length
        raise InfeasibleError(
            f"max_abs_xi2={bound!r} is infeasible: with xi2 = {float(problem.start[1])!r}, "
            f"xi2' = {float(problem.start[n + 1])!r} at the start and xi2 = "
            f"{float(problem.goal[1])!r}, xi2' = {float(problem.goal[n + 1])!r} at the goal, "
            f"abs(xi2) reaches at least {need!r} under abs(u2) <= {bounds[1]!r}; use "
            f"max_abs_xi2 >= {need!r}"
        )


def _build(
    problem: Problem, found: Found, bounds: tuple[float, float], meta: dict[str, Any]
) -> Plan:
    u1, u2 = bounds
    segments = tuple(
        PolynomialSegment.constant(t0, h, (v1 * u1, v2 * u2))
        for t0, h, v1, v2 in pieces(found.switching, found.theta)
    )
    m1, _ = found.switching.n_switches
    meta.update(
        {
            "duration": float(found.theta[-1]),
            "switch_times_u1": [float(t) for t in found.theta[:m1]],
            "switch_times_u2": [float(t) for t in found.theta[m1:-1]],
            "arcs_u1": [v * u1 for v in found.switching.values1],
            "arcs_u2": [v * u2 for v in found.switching.values2],
            "n_starts": found.n_starts,
            "n_landed": found.n_landed,
            "search_tier": found.tier,
        }
    )
    return Plan._trusted(np.array(problem.start, dtype=np.float64), segments, meta, problem.model)


def _verify(problem: Problem, plan: Plan, bounds: tuple[float, float]) -> None:
    states = plan.boundary_states
    scale = max(float(np.max(np.abs(states))), float(np.max(np.abs(problem.goal))), 1e-300)
    error = float(np.max(np.abs(plan.final_state - problem.goal)))
    if not error <= END_RTOL * scale:
        raise SolverError(
            f"min_time: the plan misses the goal by {error:.3g} (tolerance "
            f"{END_RTOL * scale:.3g}); the switching times are ill-conditioned for this problem"
        )
    peaks = plan.peak_inputs()
    if peaks[0] > bounds[0] or peaks[1] > bounds[1]:
        raise SolverError(f"min_time: the plan's peak inputs {peaks.tolist()} exceed {bounds}")
    if problem.max_abs_xi2 is not None:
        top = xi2_peak(plan)
        if top > problem.max_abs_xi2:
            raise SolverError(
                f"min_time: the plan reaches abs(xi2) = {top!r} > max_abs_xi2="
                f"{problem.max_abs_xi2!r}"
            )


def solve(problem: Problem) -> Plan:
    """Plan ``problem`` (validated by :func:`chainedform.plan`); see :func:`min_time`."""
    if problem.max_input is None:
        raise ValueError(
            "method 'min_time' needs max_input=(U1, U2), the input bounds abs(u1) <= U1, "
            "abs(u2) <= U2 (or one positive number for both)"
        )
    bounds = problem.max_input
    _check_xi2(problem, bounds)
    model = problem.model
    meta: dict[str, Any] = {
        "method": "min_time",
        "goal": [float(v) for v in problem.goal],
        **problem.given(),
    }
    if problem.is_trivial:
        meta.update({"duration": 0.0, "lower_bound": 0.0})
        return Plan._trusted(np.array(problem.start, dtype=np.float64), (), meta, model)
    scale = _unit_scale(model, bounds)
    start = np.asarray(problem.start) / scale
    goal = np.asarray(problem.goal) / scale
    a, b, stretch = _normalise(start, goal, shift_xi2=problem.max_abs_xi2 is None)
    size = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))))
    xi2 = _unit_xi2(problem, bounds)
    found = search(model, a, b, size, max_abs_xi2=None if xi2 is None else xi2 / stretch**2)
    if found is None and problem.max_abs_xi2 is not None:
        raise SolverError(
            f"min_time: no switching structure found that keeps abs(xi2) <= "
            f"max_abs_xi2={problem.max_abs_xi2!r}; a larger max_abs_xi2 leaves the search "
            "more room (without it the problem is solved)"
        )
    if found is None:
        raise SolverError(
            "min_time: no start of the switching-time search landed on the goal; the "
            "problem may be badly scaled (positions far above or below the input bounds "
            "times the squared duration)"
        )
    found = dataclasses.replace(found, theta=found.theta * stretch)
    bound = lower_bound(model, start, goal)
    T = float(found.theta[-1])
    meta["lower_bound"] = bound
    meta["gap"] = max(0.0, (T - bound) / T)
    result = _build(problem, found, bounds, meta)
    _verify(problem, result, bounds)
    return result


#: Powers of the time stretch in the states ``(xi1, xi2, xi3, xi1', xi2', xi3')``: with
#: ``t = c s``, ``xi_j(t) / c**e_j`` follows unit-bound inputs in ``s`` when ``xi_j`` does in
#: ``t`` (``e = 2, 2, 4`` for the positions, one less for the velocities).
_STRETCH_POWERS = np.array([2.0, 2.0, 4.0, 1.0, 1.0, 3.0])


def _normalise(
    start: FloatArray, goal: FloatArray, *, shift_xi2: bool
) -> tuple[FloatArray, FloatArray, float]:
    """The same problem with ``xi1``, ``xi3`` translated to start at 0, ``xi2`` shifted to
    levels symmetric about 0 (``xi3 -> xi3 - c xi1``, ``xi3' -> xi3' - c xi1'``; only when
    ``shift_xi2``: the shift would move a bound on ``abs(xi2)``) and time stretched by ``c``
    so that the largest state is about 1. Switching times scale by ``c``; returns the new
    start, goal and ``c``."""
    a, b = np.array(start, dtype=np.float64), np.array(goal, dtype=np.float64)
    level = 0.5 * (a[1] + b[1]) if shift_xi2 else 0.0
    origin = (a[0], a[2] - level * a[0])
    for z in (a, b):
        z[2] -= level * z[0] + origin[1]
        z[5] -= level * z[3]
        z[1] -= level
        z[0] -= origin[0]
    stretch = float(np.max(np.abs(np.concatenate([a, b]).reshape(2, 6)) ** (1.0 / _STRETCH_POWERS)))
    if not (stretch > 0.0 and math.isfinite(stretch)):
        stretch = 1.0
    powers = stretch**_STRETCH_POWERS
    return a / powers, b / powers, stretch


def _unit_xi2(problem: Problem, bounds: tuple[float, float]) -> float | None:
    return None if problem.max_abs_xi2 is None else problem.max_abs_xi2 / bounds[1]


def min_time(
    start: ArrayLike, goal: ArrayLike, *, model: ChainedForm | None = None, **options: Any
) -> Plan:
    """Shortest bang-bang motion under input bounds.

    The same as ``chainedform.plan(start, goal, model=model, method="min_time",
    **options)``.

    Parameters
    ----------
    start, goal : array_like, shape (3,) or (6,)
        Positions ``(xi1, xi2, xi3)`` of an equilibrium, or full states
        ``(xi1, xi2, xi3, xi1', xi2', xi3')``; either end may move.
    model : ChainedForm, optional
        The paper's ``ChainedForm(order=2, length=3)`` (the default; the only one).
    max_input : float or (float, float)
        Bounds ``abs(u1) <= U1``, ``abs(u2) <= U2`` (input units); required.
    max_abs_xi2 : float, optional
        Bound on ``abs(xi2)`` along the motion (``xi2 = tan(theta)`` on the vehicles).

    Returns
    -------
    Plan
        :class:`~chainedform.PolynomialSegment` segments of constant inputs ``+-U_i``,
        one between consecutive switching times (none when the start is the goal).
        ``meta`` holds ``method``, ``goal``, the bounds, ``duration``, the switching times
        and arc values of each input, ``lower_bound`` (the longer of the times ``xi1``
        and ``xi2`` alone need, s) and ``gap = (T - lower_bound) / T``, the numbers of
        starts tried and landed and the ``search_tier`` that found the plan.

    Raises
    ------
    ValueError, TypeError
        If ``max_input`` is missing, not positive or not finite, if ``total_duration`` is
        given, or for malformed states.
    InfeasibleError
        If ``max_abs_xi2`` is below what the start or goal already needs.
    SolverError
        If no local solve lands on the goal within the bounds.
    """
    result: Plan = _plan(start, goal, model=model, method="min_time", **options)
    return result


register_planner(
    "min_time",
    solve,
    options=set(),
    capabilities=Capabilities(
        models=PAPER_MODEL,
        moving_start=PAPER_MODEL,
        moving_goal=PAPER_MODEL,
        bounds=frozenset({"max_input", "max_abs_xi2"}),
    ),
    summary="shortest motion under input bounds: bang-bang inputs, switching times by SLSQP "
    "on the exact flow, started from a table of the rest-to-rest family",
)
