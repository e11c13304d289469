"""Private: a ``min_energy`` solution's coefficients made into plan pieces and checked.

The optimal coefficients (scaled Legendre coefficients of both inputs over ``[0, T]``)
become the local power series of equal :class:`~chainedform.PolynomialSegment` pieces
(:func:`piece_coefficients`), whose exact flow must land on the goal (:func:`check_end`);
:func:`length3_columns` and :func:`empty_meta` give the plans' metadata, and
:func:`batch_plan_of` assembles the plans of a batch in their bases.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import FloatArray
from ..errors import SolverError
from ..model import ChainedForm
from ..plans import Plan
from ..polynomial_batch import PolynomialBatchPlan, row_plan
from ..problem import Problem
from ._legendre import piece_maps
from ._min_energy_bound import GAP_TOL, relative_gap
from ._min_energy_length3 import Length3Solution
from ._min_energy_long import LONG_CHAIN_PIECES
from ._verify import GOAL_RTOL, end_error

__all__ = [
    "END_RTOL",
    "SHORT_CHAIN_PIECES",
    "batch_plan_of",
    "check_end",
    "checked",
    "empty_meta",
    "lands",
    "legendre_rows",
    "length3_coefficients",
    "length3_columns",
    "n_pieces",
    "piece_coefficients",
    "row_plan_of",
]

#: Largest accepted end error of the returned plan, relative to the problem's position scale
#: ``1 + max abs`` of the start, goal and scaled coefficients. The closed form lands to
#: ~1e-15; the power series of the segment costs up to ~1e-10 relative at K = 8.
END_RTOL = 1e-9


def empty_meta(goal: FloatArray, T: float, K: int, split: bool = False) -> dict[str, Any]:
    """The metadata of the empty plan of a problem whose start is its goal."""
    out: dict[str, Any] = {
        "method": "min_energy",
        "goal": goal.tolist(),
        "total_duration": T,
        "n_coefficients": K,
        "energy": 0.0,
        "lower_bound": 0.0,
        "gap": 0.0,
        "certified": True,
    }
    if split:
        out["bound_method"] = "split"
    return out


#: Pieces of the plan on chains of length 3 of orders 1 and 2: the same polynomial on two
#: halves. On one piece the power series of a degree-7 polynomial (coefficients up to 6e4
#: times the Legendre ones) leaves end errors up to 1e-9 of the problem's scale; on halves
#: the local series are 2**7 times smaller and the flow is exact to ~2e-12.
SHORT_CHAIN_PIECES = 2


def n_pieces(model: ChainedForm) -> int:
    """Pieces of the plan: 2 for chains of length 3 and orders 1, 2; else 8."""
    return SHORT_CHAIN_PIECES if model.length == 3 and model.order <= 2 else LONG_CHAIN_PIECES


def piece_coefficients(
    a: FloatArray, b: FloatArray, T: float, K: int, P: int, k: int
) -> tuple[FloatArray, FloatArray]:
    """Power series of the inputs on each of ``P`` pieces, (N, P, K), from the scaled
    Legendre coefficients ``a``, ``b`` (N, K)."""
    local = piece_maps(K, P)
    scale_T = T**k
    u1 = np.einsum("qmk,nk->nqm", local, a) / scale_T
    u2 = np.einsum("qmk,nk->nqm", local, b) / scale_T
    return u1, u2


def check_end(
    final: FloatArray, zf: FloatArray, z0: FloatArray, a: FloatArray, b: FloatArray
) -> FloatArray:
    """Per problem: the end error and its tolerance ``END_RTOL (1 + max abs)`` of the states
    and scaled coefficients (the position scale of the motion). Returns ``error - tol``."""
    scale = 1.0 + np.max(np.abs(np.concatenate([z0, zf, a, b], axis=1)), axis=1)
    error = np.max(np.abs(final - zf), axis=1)
    return np.asarray(np.where(np.isfinite(error), error - END_RTOL * scale, np.inf))


def length3_columns(sol: Length3Solution, T: float, k: int) -> dict[str, np.ndarray]:
    """Per-problem metadata of the length-3 solutions (input units)."""
    a, b = sol.reduced.coefficients(sol.y)
    unit = T ** (2 * k - 1)
    gap = relative_gap(sol.objective, sol.lower_bound)
    return {
        "energy": sol.objective / unit,
        "lower_bound": sol.lower_bound / unit,
        "gap": gap,
        "certified": gap < GAP_TOL,
        "legendre_u1": a / T**k,
        "legendre_u2": b / T**k,
        "multipliers": sol.lam,
        "n_starts": sol.n_starts,
        "n_converged": sol.n_converged,
        "search_stage": sol.stage,
    }


def legendre_rows(values: np.ndarray) -> np.ndarray:
    """The rows of ``values`` (S, K) as an array of ``S`` lists (rows of different lengths)."""
    out = np.empty(values.shape[0], dtype=object)
    for i, row in enumerate(values):
        out[i] = row.tolist()
    return out


def length3_coefficients(
    sol: Length3Solution, T: float, k: int, meta: dict[str, Any], K: int
) -> tuple[FloatArray, FloatArray]:
    """The coefficients ``(a, b)`` (1, K) of a one-problem solution; its columns into ``meta``."""
    meta["n_coefficients"] = K
    for key, value in length3_columns(sol, T, k).items():
        meta[key] = np.asarray(value[0]).tolist()
    return sol.reduced.coefficients(sol.y)


def row_plan_of(
    problem: Problem, a: FloatArray, b: FloatArray, K: int, T: float, meta: dict[str, Any]
) -> tuple[Plan, float]:
    """The plan of coefficients ``a``, ``b`` (1, K) and its end excess (:func:`check_end`)."""
    model = problem.model
    P = n_pieces(model)
    u1, u2 = piece_coefficients(a, b, T, K, P, model.order)
    plan = row_plan(problem.start, u1[0], u2[0], T / P, dict(meta), model)
    excess = check_end(plan.final_state[None], problem.goal[None], problem.start[None], a, b)
    return plan, float(excess[0])


def lands(plan: Plan, problem: Problem) -> bool:
    """Whether the plan's exact end is the goal to ``GOAL_RTOL`` of the problem's scale."""
    error = end_error(plan.final_state.tolist(), problem.values[1])
    return error <= GOAL_RTOL * problem.scale


def checked(planned: tuple[Plan, float]) -> Plan:
    plan, excess = planned
    if not excess <= 0.0:
        raise SolverError(
            f"min_energy: the plan misses the goal by more than its tolerance "
            f"({excess:.3g} over); try a smaller n_coefficients"
        )
    return plan


def batch_plan_of(
    problem: Problem,
    sol: Length3Solution,
    grown: list[tuple[int, np.ndarray, Length3Solution]],
    active: list[np.ndarray],
    run: np.ndarray,
    K: int,
    T: float,
    split: bool,
) -> tuple[PolynomialBatchPlan, FloatArray, FloatArray]:
    """The batch plan of problems ``run`` of ``problem`` (the others empty) in their bases:
    the default one, or rung ``r`` of ``grown`` where ``active[r]`` says so (``split``: the
    bounds are split bounds); with its coefficients ``(a, b)`` (N, K_top)."""
    model = problem.model
    k = model.order
    z0, zf = np.asarray(problem.start), np.asarray(problem.goal)
    N = z0.shape[0]
    empty = np.all(z0 == zf, axis=1)
    cols_run = length3_columns(sol, T, k)
    a_run, b_run = sol.reduced.coefficients(sol.y)
    meta: dict[str, Any] = {"method": "min_energy", "total_duration": T, "n_coefficients": K}
    if split:
        meta["bound_method"] = "split"
    K_top = max([K] + [K_g for (K_g, _, _), on in zip(grown, active, strict=True) if on.any()])
    a_run = np.pad(a_run, ((0, 0), (0, K_top - K)))
    b_run = np.pad(b_run, ((0, 0), (0, K_top - K)))
    if K_top > K:
        # Per problem: the basis used, and the Legendre coefficients in it.
        n_coef = np.full(run.size, K)
        for key in ("legendre_u1", "legendre_u2"):
            cols_run[key] = legendre_rows(cols_run[key])
        for (K_g, index, sol_g), on in zip(grown, active, strict=True):
            if not on.any():
                continue
            rows = index[on]
            n_coef[rows] = K_g
            for key, value in length3_columns(sol_g, T, k).items():
                value = value[on]
                cols_run[key][rows] = legendre_rows(value) if key.startswith("legendre") else value
            a_g, b_g = sol_g.reduced.coefficients(sol_g.y)
            a_run[rows, :K_g], b_run[rows, :K_g] = a_g[on], b_g[on]
            a_run[rows, K_g:], b_run[rows, K_g:] = 0.0, 0.0
        cols_run["n_coefficients"] = n_coef
        del meta["n_coefficients"]
    cols: dict[str, np.ndarray] = {}
    for key, value in cols_run.items():
        full = np.zeros((N, *value.shape[1:]), dtype=value.dtype)
        full[run] = value
        cols[key] = full
    cols["goal"] = zf
    a = np.zeros((N, K_top))
    b = np.zeros((N, K_top))
    a[run], b[run] = a_run, b_run
    P = n_pieces(model)
    u1, u2 = piece_coefficients(a, b, T, K_top, P, k)
    blank = empty_meta(zf[0], T, K, split)
    del blank["goal"]
    batch = PolynomialBatchPlan(
        z0, T, u1, u2, model=model, meta=meta, problem_meta=cols, empty=empty,
        empty_meta=blank,
    )  # fmt: skip
    return batch, a, b
