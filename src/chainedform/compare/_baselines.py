"""Baselines of the campaign from other libraries (not planners of :func:`chainedform.plan`).

``control_ocp`` is python-control's optimal-control solver
(``control.optimal.solve_ocp``) on the chained model of
:func:`chainedform.interop.to_control`, as a python-control user would call it: quadratic
input cost ``integral (u1^2 + u2^2) dt``, the goal as a terminal equality constraint, ``n_points``
equally spaced time points, python-control's default transcription (collocation for
continuous-time systems) and optimiser (scipy's SLSQP), and its default initial guess
(zero inputs) unless ``warm_start`` gives a plan. Its inputs are the values at the time points,
linearly interpolated (as python-control simulates them); the result becomes a
:class:`~chainedform.Plan` of :class:`~chainedform.PolynomialSegment` pieces with linear
inputs, so its energy and end state are exact for those inputs and the campaign checks it
like any other plan.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..errors import SolverError
from ..model import SECOND_ORDER
from ..plans import Plan
from ..polynomial import PolynomialSegment

__all__ = ["BASELINES", "Baseline", "get_baseline"]

#: Transcriptions accepted by ``control.optimal.solve_ocp`` (``None``: its default).
TRAJECTORY_METHODS = (None, "collocation", "shooting")


@dataclass(frozen=True)
class Baseline:
    """A planner from another library, run by the campaign like a registered method.

    Parameters
    ----------
    name : str
        Name in ``--methods`` (``"control_ocp"``).
    solve : callable
        ``solve(start, goal, *, total_duration, **options) -> Plan``; raises
        :class:`~chainedform.SolverError` when the library reports failure.
    options : frozenset of str
        Keyword options (besides ``total_duration``).
    check : callable
        ``check(options)`` raises ``ValueError``/``TypeError`` for a bad option value, and
        ``ImportError`` when the library is missing; called before a campaign starts.
    summary : str
        One line for the report's table of methods.
    """

    name: str
    solve: Callable[..., Plan]
    options: frozenset[str]
    check: Callable[[dict[str, Any]], None]
    summary: str


@lru_cache(maxsize=1)
def _control_problem() -> tuple[Any, Any]:
    """python-control's module and the chained system (built once per process)."""
    from ..interop import to_control
    from ..interop._extras import require

    ct = require("control", library="python-control", extra="control", needed_by="control_ocp")
    return ct, to_control(SECOND_ORDER)


def _check_control_ocp(options: dict[str, Any]) -> None:
    n = options.get("n_points", 21)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 3:
        raise ValueError(f"control_ocp: n_points must be an integer >= 3, got {n!r}")
    method = options.get("trajectory_method")
    if method not in TRAJECTORY_METHODS:
        raise ValueError(
            f"control_ocp: trajectory_method must be 'collocation' or 'shooting', got {method!r}"
        )
    minimize = options.get("minimize_method")
    if minimize is not None and not isinstance(minimize, str):
        raise TypeError(
            f"control_ocp: minimize_method must be a scipy method name, got {minimize!r}"
        )
    warm = options.get("warm_start")
    if warm is not None and not isinstance(warm, (str, Plan)):
        raise TypeError(
            f"control_ocp: warm_start must be a method name or a Plan, got {type(warm).__name__}"
        )
    _control_problem()  # ImportError naming the extra, before anything runs


def _guess(warm: Plan, times: FloatArray, trajectory_method: str | None) -> Any:
    """Inputs (and, for collocation, states) of ``warm`` at ``times``, time-scaled to them."""
    s = (times - times[0]) / (times[-1] - times[0])
    t = warm.t0 + s * warm.duration
    scale = warm.duration / (times[-1] - times[0]) if warm.duration > 0 else 1.0
    inputs = warm.inputs(t).T * scale**2  # time scaling by c multiplies inputs by c^2 (order 2)
    if trajectory_method == "shooting":
        return inputs
    states = warm.states(t).T.copy()
    states[3:] *= scale  # velocities scale with c
    return states, inputs


def control_ocp(
    start: Any,
    goal: Any,
    *,
    total_duration: float,
    n_points: int = 21,
    warm_start: Plan | None = None,
    trajectory_method: str | None = None,
    minimize_method: str | None = None,
) -> Plan:
    """Minimum-energy plan by ``control.optimal.solve_ocp`` (see the module docstring).

    Parameters
    ----------
    start, goal : array_like, shape (6,)
        Start state and goal state of the paper's system.
    total_duration : float
        Duration ``T`` in s.
    n_points : int, default 21
        Time points ``linspace(0, T, n_points)`` (python-control's ``timepts``).
    warm_start : Plan, optional
        Initial guess sampled from this plan (time-scaled to ``T``); default python-control's
        own guess (zero inputs).
    trajectory_method : {None, "collocation", "shooting"}
        python-control's transcription (``None``: its default, collocation).
    minimize_method : str, optional
        scipy method (``None``: scipy's choice for constrained problems, SLSQP).

    Returns
    -------
    Plan
        ``n_points - 1`` polynomial segments with linear inputs; ``meta`` records the method,
        the goal and python-control's message.

    Raises
    ------
    SolverError
        When python-control reports failure (``result.success`` is false).
    """
    ct, system = _control_problem()
    T = float(total_duration)
    x0 = np.asarray(start, dtype=np.float64)
    xf = np.asarray(goal, dtype=np.float64)
    times = np.linspace(0.0, T, int(n_points))
    cost = ct.optimal.quadratic_cost(system, np.zeros((6, 6)), np.eye(2))
    terminal = [ct.optimal.state_range_constraint(system, xf, xf)]
    kwargs: dict[str, Any] = {"print_summary": False}
    if trajectory_method is not None:
        kwargs["trajectory_method"] = trajectory_method
    if minimize_method is not None:
        kwargs["minimize_method"] = minimize_method
    if warm_start is not None:
        kwargs["initial_guess"] = _guess(warm_start, times, trajectory_method)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy's and python-control's convergence chatter
        result = ct.optimal.solve_ocp(
            system, times, x0, cost, terminal_constraints=terminal, **kwargs
        )
    message = " ".join(str(result.message).split())
    if not result.success:
        raise SolverError(f"solve_ocp did not converge: {message}")
    u = np.asarray(result.inputs, dtype=np.float64)
    if u.shape != (2, times.size) or not np.all(np.isfinite(u)):
        raise SolverError(f"solve_ocp returned inputs of shape {u.shape} or non-finite values")
    dt = np.diff(times)
    slopes = np.diff(u, axis=1)
    segments = tuple(
        PolynomialSegment(
            times[i], dt[i], np.array([u[0, i], slopes[0, i]]), np.array([u[1, i], slopes[1, i]])
        )
        for i in range(times.size - 1)
    )
    meta = {
        "method": "control_ocp",
        "goal": [float(v) for v in xf],
        "n_points": int(n_points),
        "solver_message": message,
        "solver_cost": float(result.cost) if math.isfinite(result.cost) else None,
    }
    return Plan(x0, segments, meta=meta)


BASELINES: dict[str, Baseline] = {
    "control_ocp": Baseline(
        "control_ocp",
        control_ocp,
        frozenset({"n_points", "warm_start", "trajectory_method", "minimize_method"}),
        _check_control_ocp,
        "python-control solve_ocp: collocation on 21 points, linear inputs, SLSQP, zero "
        "initial guess unless warm_start (needs chainedform[control])",
    ),
}


def get_baseline(name: str) -> Baseline | None:
    """The baseline called ``name``, or ``None`` when it is not one."""
    return BASELINES.get(name)
