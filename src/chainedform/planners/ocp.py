"""Optimal-control baseline: direct multiple shooting with CasADi and IPOPT.

The inputs are piecewise constant on ``N`` equal intervals of ``[0, T]``; the
states at the ``N + 1`` grid times are decision variables linked by one
classical RK4 step per interval. For constant inputs RK4 is *exact* on this
system (the right-hand side is affine with a nilpotent matrix of index 5, so
the flow is the degree-4 Taylor polynomial that RK4 reproduces; ``xi3`` is
quartic in time), hence the returned plan of
:meth:`~chainedform.PolynomialSegment.constant` segments meets the end
conditions to IPOPT's constraint tolerance and its energy
``h sum |U_k|^2`` is the exact energy of the plan.

Objectives:

* ``"energy"``: minimise ``integral (u1^2 + u2^2) dt`` over a fixed
  ``total_duration``, optionally with ``abs(u_i) <= max_input[i]``;
* ``"time"``: minimise the duration under ``abs(u_i) <= max_input[i]``.

Both are nonconvex: IPOPT finds a local optimum that depends on the initial
guess (a cold start uses zero inputs and states on the straight line from
start to goal, retried once with ``xi2`` lifted by a sine bump when IPOPT fails
from that degenerate point; ``warm_start=`` takes any plan). CasADi is imported lazily
(``pip install 'chainedform[ocp]'``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, positive_float
from ..errors import SolverError
from ..plans import Plan
from ..polynomial import PolynomialSegment
from ..problem import Problem
from ._capabilities import PAPER_MODEL, Capabilities
from ._ocp_transcription import import_casadi, solve_nlp
from ._registry import register_planner

__all__ = ["DEFAULT_IPOPT_OPTIONS", "OBJECTIVES", "ocp"]

#: Objectives accepted by :func:`ocp`.
OBJECTIVES = ("energy", "time")

#: IPOPT options used unless overridden by ``solver_options=``.
DEFAULT_IPOPT_OPTIONS: dict[str, Any] = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-10,
    "constr_viol_tol": 1e-12,
    "max_iter": 3000,
}


def _state(value: ArrayLike, name: str) -> FloatArray:
    """A full state from 3 positions (at rest) or 6 numbers."""
    arr = as_float_array(value, name)
    if arr.shape == (3,):
        return np.concatenate([arr, np.zeros(3)])
    if arr.shape == (6,):
        return arr.copy()
    raise ValueError(
        f"{name} must have shape (3,) (positions at rest) or (6,) (a full state), "
        f"got shape {arr.shape}; method 'ocp' plans one problem at a time"
    )


def _bounds(max_input: Any) -> tuple[float, float]:
    if max_input is None:
        return (math.inf, math.inf)
    try:
        arr = None if isinstance(max_input, str) else np.asarray(max_input, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape not in ((), (2,)):
        raise ValueError(
            f"max_input must be a positive number or a pair (U1, U2), got {max_input!r}"
        )
    pair = np.broadcast_to(arr, (2,))
    return (
        positive_float(float(pair[0]), "max_input[0]"),
        positive_float(float(pair[1]), "max_input[1]"),
    )


def _bang_bang_time(start: FloatArray, goal: FloatArray, bounds: tuple[float, float]) -> float:
    """Rough minimum-time guess: the five state-switching steps (c = 1), each bang-bang."""
    c = 1.0
    d3 = (goal[2] - start[2]) / c
    steps = ((c - start[1], 1), (d3, 0), (-c, 1), (goal[0] - start[0] - d3, 0), (goal[1], 1))
    return float(sum(2.0 * math.sqrt(abs(d) / bounds[i]) for d, i in steps)) or 1.0


def _guess_from_plan(warm: Plan, n: int, duration: float) -> tuple[FloatArray, FloatArray]:
    """States on the grid and inputs at interval midpoints of ``warm`` time-scaled to ``duration``.

    Time scaling is exact for the chained form: if ``z(t)`` follows ``u(t)``, then
    ``z(alpha t)`` with velocities times ``alpha`` follows ``alpha**2 u(alpha t)``.
    """
    alpha = warm.duration / duration
    s = np.linspace(0.0, 1.0, n + 1)
    states = np.array(warm.states(warm.t0 + s * warm.duration))
    states[:, 3:] *= alpha
    mid = warm.t0 + 0.5 * (s[:-1] + s[1:]) * warm.duration
    inputs = alpha**2 * np.array(warm.inputs(mid))
    return states, inputs


def ocp(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    total_duration: float | None = None,
    objective: str = "energy",
    max_input: float | tuple[float, float] | None = None,
    n_intervals: int = 100,
    warm_start: Plan | None = None,
    solver_options: Mapping[str, Any] | None = None,
    goal_tolerance: float = 1e-8,
) -> Plan:
    """Plan by direct multiple shooting (RK4, piecewise-constant inputs) and IPOPT.

    Parameters
    ----------
    start, goal : array_like, shape (3,) or (6,)
        Positions of an equilibrium, or full states (any velocities).
    total_duration : float, optional
        Duration ``T`` in s. Required for ``objective="energy"``; for ``"time"``
        it is the initial guess of the duration (default: the warm start's
        duration, else a bang-bang estimate of state switching).
    objective : {"energy", "time"}
        Minimise the input energy over a fixed ``T``, or the duration under
        ``max_input``.
    max_input : float or (float, float), optional
        Bounds ``abs(u1) <= U1``, ``abs(u2) <= U2`` (input units). Required for
        ``"time"``; optional for ``"energy"``.
    n_intervals : int, default 100
        Number ``N`` of equal intervals with constant inputs.
    warm_start : Plan, optional
        Any plan; its states and inputs, time-scaled to the duration, are the
        initial guess. Default: zero inputs, states on the straight line.
    solver_options : mapping, optional
        IPOPT options overriding :data:`DEFAULT_IPOPT_OPTIONS` (e.g.
        ``{"max_iter": 500, "tol": 1e-8}``).
    goal_tolerance : float, default 1e-8
        Largest accepted ``max abs(final_state - goal)`` of the exact plan.

    Returns
    -------
    Plan
        ``N`` :class:`~chainedform.PolynomialSegment` segments of constant inputs
        from ``t = 0``; ``meta`` holds the method, goal, options and IPOPT's
        status and iteration count.

    Raises
    ------
    SolverError
        If IPOPT does not converge or the plan misses the goal by more than
        ``goal_tolerance``.
    ImportError
        If CasADi is not installed (``pip install 'chainedform[ocp]'``).
    ValueError, TypeError
        For bad arguments.
    """
    z0 = _state(start, "start")
    zf = _state(goal, "goal")
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if isinstance(n_intervals, bool) or not isinstance(n_intervals, (int, np.integer)):
        raise TypeError(f"n_intervals must be an integer >= 1, got {n_intervals!r}")
    if n_intervals < 1:
        raise ValueError(f"n_intervals must be an integer >= 1, got {n_intervals!r}")
    n = int(n_intervals)
    bounds = _bounds(max_input)
    if warm_start is not None and not isinstance(warm_start, Plan):
        raise TypeError(f"warm_start must be a Plan, got {type(warm_start).__name__}")
    if warm_start is not None and warm_start.duration <= 0:
        raise ValueError("warm_start must be a plan of positive duration")
    goal_tol = positive_float(goal_tolerance, "goal_tolerance")
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise TypeError(
            f"solver_options must be a mapping of IPOPT options, got {solver_options!r}"
        )
    ipopt = {**DEFAULT_IPOPT_OPTIONS, **dict(solver_options or {})}

    if objective == "energy":
        if total_duration is None:
            raise ValueError(
                "objective 'energy' needs total_duration=T (s), the fixed duration of the plan"
            )
        T = positive_float(total_duration, "total_duration")
    else:
        if max_input is None:
            raise ValueError("objective 'time' needs max_input=(U1, U2), the input bounds")
        if total_duration is not None:
            T = positive_float(total_duration, "total_duration")
        elif warm_start is not None:
            T = float(warm_start.duration)
        else:
            T = _bang_bang_time(z0, zf, bounds)

    if warm_start is not None:
        guess_x, guess_u = _guess_from_plan(warm_start, n, T)
    else:
        s = np.linspace(0.0, 1.0, n + 1)[:, None]
        guess_x = z0 + (zf - z0) * s
        guess_u = np.zeros((n, 2))
    guess_u = np.clip(guess_u, [-bounds[0], -bounds[1]], [bounds[0], bounds[1]])

    import_casadi()

    def solve(gx: FloatArray, gu: FloatArray) -> Any:
        return solve_nlp(
            start=z0,
            goal=zf,
            n_intervals=n,
            objective=objective,
            duration=T,
            input_bounds=bounds,
            duration_bounds=(1e-6 * T, math.inf),
            guess_states=gx,
            guess_inputs=gu,
            ipopt_options=ipopt,
        )

    sol = solve(guess_x, guess_u)
    retried = False
    if not sol.success and warm_start is None:
        # With xi2 = 0 and zero inputs along the whole guess, xi3 is insensitive to every
        # variable to first order (xi3'' = xi2 u1 is bilinear), so IPOPT may declare a
        # pure xi3 move infeasible. Retry once with xi2 lifted by a sine bump of height 1.
        bumped = guess_x.copy()
        bumped[:, 1] += np.sin(np.pi * np.linspace(0.0, 1.0, n + 1))
        sol = solve(bumped, guess_u)
        retried = True
    if not sol.success or not np.all(np.isfinite(sol.inputs)) or not sol.duration > 0:
        raise SolverError(
            f"IPOPT did not converge ({sol.status} after {sol.iterations} iterations); "
            "try warm_start= another plan, a different n_intervals, or "
            "solver_options={'max_iter': ...}"
        )
    h = sol.duration / n
    segments = tuple(PolynomialSegment.constant(k * h, h, sol.inputs[k]) for k in range(n))
    meta: dict[str, Any] = {
        "method": "ocp",
        "goal": [float(v) for v in zf],
        "objective": objective,
        "total_duration": sol.duration,
        "n_intervals": n,
        "max_input": None if max_input is None else [bounds[0], bounds[1]],
        "warm_start": warm_start is not None,
        "cold_start_retry": retried,
        "ipopt_status": sol.status,
        "ipopt_iterations": sol.iterations,
    }
    result = Plan(z0, segments, meta=meta)
    miss = float(np.max(np.abs(result.final_state - zf)))
    if miss > goal_tol:
        raise SolverError(
            f"IPOPT reported {sol.status} but the plan misses the goal by {miss:.3e} "
            f"> goal_tolerance={goal_tol:g}; tighten solver_options 'tol'/'constr_viol_tol'"
        )
    return result


def _solve(problem: Problem, **options: Any) -> Plan:
    return ocp(problem.start, problem.goal, **problem.given(), **options)


register_planner(
    "ocp",
    _solve,
    options={"objective", "n_intervals", "warm_start", "solver_options", "goal_tolerance"},
    capabilities=Capabilities(
        models=PAPER_MODEL,
        moving_start=PAPER_MODEL,
        moving_goal=PAPER_MODEL,
        bounds=frozenset({"total_duration", "max_input"}),
    ),
    summary="optimal-control baseline: RK4 multiple shooting, piecewise-constant inputs, "
    "IPOPT (needs chainedform[ocp])",
)
