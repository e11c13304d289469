"""Optimal-control baseline: direct multiple shooting with CasADi and IPOPT, on every chain.

The inputs are piecewise constant on ``N`` equal intervals of ``[0, T]``; the
states at the ``N + 1`` grid times are decision variables linked by the exact
flow of the chained form under constant inputs (a polynomial in the step of
degree ``(n - 1) k``, :mod:`._ocp_flow`; on the paper's system it is what one
classical RK4 step computes). The transcription therefore has no discretisation
error on any model: the returned plan of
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
from that degenerate point; ``warm_start=`` takes any plan of the same model).
CasADi is imported lazily (``pip install 'chainedform[ocp]'``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, positive_float
from ..errors import SolverError
from ..model import ChainedForm
from ..plans import Plan
from ..polynomial import PolynomialSegment
from ..problem import Problem
from ..profiles import min_duration
from ._capabilities import ANY_MODEL, Capabilities
from ._ocp_transcription import import_casadi, solve_nlp
from ._registry import plan as _plan
from ._registry import register_planner
from ._verify import verify_plan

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


def _time_guess(problem: Problem, bounds: tuple[float, float]) -> float:
    """Rough minimum-time guess: the paper's five state-switching steps (``c = 1``) and one
    move per further coordinate, each the shortest rest-to-rest phase of its order."""
    k, n = problem.model.order, problem.model.length
    z0, zf = problem.start_positions, problem.goal_positions
    d3 = float(zf[2] - z0[2])
    steps = [
        (1.0 - float(z0[1]), 1),
        (d3, 0),
        (-1.0, 1),
        (float(zf[0] - z0[0]) - d3, 0),
        (float(zf[1]), 1),
    ]
    steps += [(float(zf[j] - z0[j]), 0) for j in range(3, n)]
    total = sum(
        min_duration("min_energy", abs(d), bounds[i], order=k) for d, i in steps if d != 0.0
    )
    return float(total) or 1.0


def _guess_from_plan(
    warm: Plan, model: ChainedForm, n: int, duration: float
) -> tuple[FloatArray, FloatArray]:
    """States on the grid and inputs at interval midpoints of ``warm`` time-scaled to ``duration``.

    Time scaling is exact for the chained form of order ``k``: if ``z(t)`` follows ``u(t)``,
    then ``z(alpha t)`` with ``d``-th derivatives times ``alpha**d`` follows
    ``alpha**k u(alpha t)``.
    """
    alpha = warm.duration / duration
    s = np.linspace(0.0, 1.0, n + 1)
    states = np.array(warm.states(warm.t0 + s * warm.duration))
    length = model.length
    for d in range(1, model.order):
        states[:, d * length : (d + 1) * length] *= alpha**d
    mid = warm.t0 + 0.5 * (s[:-1] + s[1:]) * warm.duration
    inputs = alpha**model.order * np.array(warm.inputs(mid))
    return states, inputs


def solve(
    problem: Problem,
    *,
    objective: str = "energy",
    n_intervals: int = 100,
    warm_start: Plan | None = None,
    solver_options: Mapping[str, Any] | None = None,
    goal_tolerance: float = 1e-8,
) -> Plan:
    """Plan ``problem`` (validated by :func:`chainedform.plan`); see :func:`ocp`."""
    model = problem.model
    z0, zf = problem.start, problem.goal
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if isinstance(n_intervals, bool) or not isinstance(n_intervals, (int, np.integer)):
        raise TypeError(f"n_intervals must be an integer >= 1, got {n_intervals!r}")
    if n_intervals < 1:
        raise ValueError(f"n_intervals must be an integer >= 1, got {n_intervals!r}")
    n = int(n_intervals)
    max_input = problem.max_input
    bounds = (math.inf, math.inf) if max_input is None else max_input
    if warm_start is not None and not isinstance(warm_start, Plan):
        raise TypeError(f"warm_start must be a Plan, got {type(warm_start).__name__}")
    if warm_start is not None and warm_start.model != model:
        raise ValueError(f"warm_start must be a plan of {model}, got a plan of {warm_start.model}")
    if warm_start is not None and warm_start.duration <= 0:
        raise ValueError("warm_start must be a plan of positive duration")
    goal_tol = positive_float(goal_tolerance, "goal_tolerance")
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise TypeError(
            f"solver_options must be a mapping of IPOPT options, got {solver_options!r}"
        )
    ipopt = {**DEFAULT_IPOPT_OPTIONS, **_checked_ipopt_options(solver_options or {})}

    if objective == "energy":
        if problem.total_duration is None:
            raise ValueError(
                "objective 'energy' needs total_duration=T (s), the fixed duration of the plan"
            )
        T = problem.total_duration
    else:
        if max_input is None:
            raise ValueError("objective 'time' needs max_input=(U1, U2), the input bounds")
        if problem.total_duration is not None:
            T = problem.total_duration
        elif warm_start is not None:
            T = float(warm_start.duration)
        else:
            T = _time_guess(problem, bounds)
    meta: dict[str, Any] = {
        "method": "ocp",
        "goal": [float(v) for v in zf],
        "objective": objective,
        "total_duration": T,
        "n_intervals": n,
        "max_input": None if max_input is None else [bounds[0], bounds[1]],
        "warm_start": warm_start is not None,
    }
    if problem.is_trivial:
        return verify_plan(
            Plan._trusted(np.array(z0, dtype=np.float64), (), meta, model), problem, "ocp", hint=""
        )

    if warm_start is not None:
        guess_x, guess_u = _guess_from_plan(warm_start, model, n, T)
    else:
        s = np.linspace(0.0, 1.0, n + 1)[:, None]
        guess_x = z0 + (zf - z0) * s
        guess_u = np.zeros((n, 2))
    guess_u = np.clip(guess_u, [-bounds[0], -bounds[1]], [bounds[0], bounds[1]])

    import_casadi()

    def run(gx: FloatArray, gu: FloatArray) -> Any:
        return solve_nlp(
            model=model,
            start=np.asarray(z0, dtype=np.float64),
            goal=np.asarray(zf, dtype=np.float64),
            n_intervals=n,
            objective=objective,
            duration=T,
            input_bounds=bounds,
            duration_bounds=(1e-6 * T, math.inf),
            guess_states=gx,
            guess_inputs=gu,
            ipopt_options=ipopt,
        )

    try:
        sol = run(guess_x, guess_u)
    except RuntimeError as exc:  # IPOPT refuses an option only when the solver is built
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(
            f"solver_options were refused by IPOPT ({first}); check the option names and "
            "values against the IPOPT documentation"
        ) from None
    retried = False
    if not sol.success and warm_start is None:
        # With xi2 = 0 and zero inputs along the whole guess, xi3 is insensitive to every
        # variable to first order (xi3^(k) = xi2 u1 is bilinear), so IPOPT may declare a
        # pure xi3 move infeasible. Retry once with xi2 lifted by a sine bump of height 1.
        bumped = guess_x.copy()
        bumped[:, 1] += np.sin(np.pi * np.linspace(0.0, 1.0, n + 1))
        sol = run(bumped, guess_u)
        retried = True
    if not sol.success or not np.all(np.isfinite(sol.inputs)) or not sol.duration > 0:
        raise SolverError(
            f"IPOPT did not converge ({sol.status} after {sol.iterations} iterations); "
            "try warm_start= another plan, a different n_intervals, or "
            "solver_options={'max_iter': ...}"
        )
    h = sol.duration / n
    segments = tuple(PolynomialSegment.constant(k * h, h, sol.inputs[k]) for k in range(n))
    meta.update(
        {
            "total_duration": sol.duration,
            "cold_start_retry": retried,
            "ipopt_status": sol.status,
            "ipopt_iterations": sol.iterations,
        }
    )
    result = Plan._trusted(np.array(z0, dtype=np.float64), segments, meta, model)
    miss = float(np.max(np.abs(result.final_state - zf)))
    if miss > goal_tol:
        raise SolverError(
            f"IPOPT reported {sol.status} but the plan misses the goal by {miss:.3e} "
            f"> goal_tolerance={goal_tol:g}; tighten solver_options 'tol'/'constr_viol_tol'"
        )
    return verify_plan(
        result,
        problem,
        "ocp",
        hint="tighten solver_options 'tol'/'constr_viol_tol' or rescale the problem",
        solver={"name": "ipopt", "status": sol.status, "iterations": sol.iterations},
    )


#: IPOPT options checked here (the commonest; others go to IPOPT as given): positive
#: tolerances and times, non-negative integer counts.
_POSITIVE_IPOPT_OPTIONS = frozenset(
    {"tol", "constr_viol_tol", "acceptable_tol", "dual_inf_tol", "compl_inf_tol", "max_cpu_time"}
)
_COUNT_IPOPT_OPTIONS = frozenset({"max_iter", "print_level", "acceptable_iter"})


def _checked_ipopt_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """``solver_options`` with names and values checked (``ValueError``/``TypeError``)."""
    out: dict[str, Any] = {}
    for key, value in options.items():
        if not isinstance(key, str) or not key:
            raise TypeError(f"solver_options keys must be IPOPT option names, got {key!r}")
        label = f"solver_options[{key!r}]"
        if key in _POSITIVE_IPOPT_OPTIONS:
            value = positive_float(value, label)
        elif key in _COUNT_IPOPT_OPTIONS:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError(f"{label} must be a non-negative integer, got {value!r}")
            value = int(value)
        elif isinstance(value, bool) or not isinstance(value, (str, int, float, np.number)):
            raise TypeError(f"{label} must be a number or a string, got {value!r}")
        elif isinstance(value, (float, np.floating)) and not math.isfinite(value):
            raise ValueError(f"{label} must be finite, got {value!r}")
        out[key] = value
    return out


def ocp(
    start: ArrayLike, goal: ArrayLike, *, model: ChainedForm | None = None, **options: Any
) -> Plan:
    """Plan by direct multiple shooting (exact flow, piecewise-constant inputs) and IPOPT.

    The same as ``chainedform.plan(start, goal, model=model, method="ocp", **options)``.

    Parameters
    ----------
    start, goal : array_like, shape (n,) or (n k,)
        ``n`` positions of an equilibrium, or full states (any derivatives).
    model : ChainedForm, optional
        The chained form; default the paper's ``ChainedForm(order=2, length=3)``.
    total_duration : float, optional
        Duration ``T`` in s. Required for ``objective="energy"``; for ``"time"``
        it is the initial guess of the duration (default: the warm start's
        duration, else an estimate from state switching).
    objective : {"energy", "time"}
        Minimise the input energy over a fixed ``T``, or the duration under
        ``max_input``.
    max_input : float or (float, float), optional
        Bounds ``abs(u1) <= U1``, ``abs(u2) <= U2`` (input units). Required for
        ``"time"``; optional for ``"energy"``.
    n_intervals : int, default 100
        Number ``N`` of equal intervals with constant inputs.
    warm_start : Plan, optional
        Any plan of the same model; its states and inputs, time-scaled to the
        duration, are the initial guess. Default: zero inputs, states on the
        straight line.
    solver_options : mapping, optional
        IPOPT options overriding :data:`DEFAULT_IPOPT_OPTIONS` (e.g.
        ``{"max_iter": 500, "tol": 1e-8}``).
    goal_tolerance : float, default 1e-8
        Largest accepted ``max abs(final_state - goal)`` of the exact plan.

    Returns
    -------
    Plan
        ``N`` :class:`~chainedform.PolynomialSegment` segments of constant inputs
        from ``t = 0`` (none when the start is the goal); ``meta`` holds the method,
        goal, options and IPOPT's status and iteration count.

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
    result: Plan = _plan(start, goal, model=model, method="ocp", **options)
    return result


register_planner(
    "ocp",
    solve,
    options={"objective", "n_intervals", "warm_start", "solver_options", "goal_tolerance"},
    capabilities=Capabilities(
        models=ANY_MODEL,
        moving_start=ANY_MODEL,
        moving_goal=ANY_MODEL,
        bounds=frozenset({"total_duration", "max_input"}),
    ),
    summary="optimal-control baseline: exact multiple shooting, piecewise-constant inputs, "
    "IPOPT (needs chainedform[ocp])",
)
