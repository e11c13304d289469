"""Minimum-energy planning with polynomial inputs (``method="min_energy"``), on every chain.

Both inputs are polynomials of degree ``K - 1`` over the whole duration ``T``,
written in the orthonormal shifted Legendre basis (:mod:`._legendre`). For a chain of
order ``k`` the end values of ``xi1`` and its derivatives are linear in ``u1``'s
coefficients and fix the first ``k`` of them in closed form; likewise ``xi2`` and
``u2``. The energy is the squared norm of the coefficients. What remains depends on
the length ``n``:

* ``n = 3``: the ``k`` end conditions on ``xi3`` are bilinear (plus terms linear in
  ``u1``'s coefficients through ``xi2``'s start values): a nonconvex quadratic program
  with ``k`` quadratic equality constraints in ``2 (K - k)`` unknowns (:mod:`._reduced`),
  solved by Newton's method on its KKT system, vectorised over deterministic starts, in
  two stages: first from the few *dual-direction* starts only, stopped as soon as the
  best KKT point found has ``H(lam) >= 0`` (zero duality gap: a certified global
  minimum); otherwise from about 110 starts (multiplier starts on a grid and boundary
  starts; a denser grid if none converges), keeping the feasible point of least energy
  (:mod:`._bilinear`, :mod:`._kkt_starts`).
* ``n >= 4``: ``xi_j`` is of degree ``j - 2`` in ``u1``'s coefficients, linear in
  ``u2``'s; the constraints are polynomial (:mod:`._min_energy_chain`, exact
  derivatives) and a trust-region SQP with the exact Hessian (:mod:`._min_energy_sqp`;
  Newton steps on the KKT system near a minimum) runs from deterministic starts, among
  them the certified optimum of the chain's first three coordinates. The result is the
  best KKT point found, reported with ``certified: False``.

Derivation: ``docs/min_energy.md``. The result is one
:class:`~chainedform.PolynomialSegment` (length 3, orders 1 and 2) or a few (otherwise:
the same polynomial on equal pieces, whose local power series stay well conditioned),
whose exact flow lands on the goal; from any start state to any goal state.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ..errors import SolverError
from ..model import ChainedForm
from ..plans import Plan
from ..polynomial import PolynomialSegment
from ..problem import Problem
from ._bilinear import (
    CERTIFICATE_TOL,
    KKTResult,
    ReducedProblem,
    certificate_margin,
    polish,
    reduce_problem,
    solve_kkt,
)
from ._capabilities import Capabilities, ModelSet
from ._kkt_starts import boundary_starts, dual_starts, multiplier_starts, start_points
from ._legendre import EndConditionMaps, end_condition_maps, piece_maps
from ._min_energy_chain import chain_problem
from ._min_energy_sqp import chain_starts, solve_chain
from ._registry import plan as _plan
from ._registry import register_planner

__all__ = [
    "DEFAULT_DURATION",
    "MAX_COEFFICIENTS",
    "default_coefficients",
    "min_coefficients",
    "min_energy",
]

#: Duration ``T`` (s) when the caller gives none: the duration of the paper's example.
DEFAULT_DURATION = 4.0

#: Largest basis size: the power series in ``s`` of ``phi_k`` has integer coefficients
#: ``C(k, j) C(k + j, j)`` times ``sqrt(2k + 1)``, up to 6e7 for ``K = 12`` (2e9 for
#: ``K = 14``), and rounding in the power-series sums grows with them: at ``K = 12`` inputs
#: are exact to ~1e-10 relative and the segment energy to ~1e-9.
MAX_COEFFICIENTS = 12

#: Largest accepted end error of the returned plan, relative to the problem's position scale
#: ``1 + max abs`` of the start, goal and scaled coefficients. The closed form lands to
#: ~1e-15; the power series of the segment costs up to ~1e-10 relative at K = 8.
END_RTOL = 1e-9


#: Newton iterations of stage 1 (origin and dual-direction starts, stopped at a certified
#: minimum). On the benchmark problems 651 of the 659 certificates that 15 iterations
#: find come within 10; the few later ones go to stage 2, which costs time, not accuracy.
CERTIFY_ITERATIONS = 10

#: Newton iterations of stage 2 (the full start set). The best point of every benchmark
#: problem converged within 9 iterations (seed 0) and, on 3,000 further problems (seeds
#: 1-3), 12 iterations found the same minimum as 25; 15 keeps a margin.
SEARCH_ITERATIONS = 15


#: Stage 1 stops at a certified point converged to this relative KKT residual; the
#: polish (full Newton steps) then takes it to the stage-2 tolerance ``1e-12``, checked.
CERTIFY_RTOL = 1e-9

#: Pieces of the plan on chains of length >= 4: the power series of a degree-11 polynomial
#: on an eighth of the interval keeps the flow of a chain of length 6 exact to ~1e-12 even
#: for coefficients of ~100 (on a quarter, rounding reaches ~1e-7 there).
LONG_CHAIN_PIECES = 8

#: Deterministic starts of the local search on chains of length >= 4 (the origin, the
#: optimum of the first three coordinates, pseudo-random points), and how many of them the
#: first stage tries.
LONG_CHAIN_STARTS = 32
LONG_CHAIN_FIRST = 6


def min_coefficients(model: ChainedForm) -> int:
    """Least basis size for ``model``: ``k + ceil(((n - 2) k + 1) / 2)``.

    The ``2 (K - k)`` free coefficients must exceed the ``(n - 2) k`` polynomial end
    conditions (4 for the paper's chain).
    """
    k, n = model.order, model.length
    return k + math.ceil(((n - 2) * k + 1) / 2)


def default_coefficients(model: ChainedForm) -> int:
    """Default basis size: ``max(8, min_coefficients + 2, 2 k + 4)``, at most
    :data:`MAX_COEFFICIENTS` (8 for the paper's chain; 10 for order 3: with 8, the first three
    coefficients of each input are fixed and the energy stays ~0.3 % above the optimum)."""
    k = model.order
    return min(MAX_COEFFICIENTS, max(8, min_coefficients(model) + 2, 2 * k + 4))


#: The models ``min_energy`` plans for: every order up to 5 with length 3 (the certified
#: quadratic program), and the longer chains on which the local search of
#: :mod:`._min_energy_sqp` reached the goal on (nearly) every one of 20 random problems:
#: orders 1 and 2 with length 4 and order 1 with length 5 on all, order 3 with length 4 on
#: 19 (the others raise ``SolverError``). Elsewhere polynomials of degree at most 11 served
#: fewer problems (lengths 5 and 6 of orders 2 and 3, length 6 of order 1; orders 6 and 7
#: with length 3: 7 of 8); plan those with ``ocp``.
SUPPORTED_MODELS = (
    ModelSet.of((1, 2, 3, 4, 5), (3,)) | ModelSet.of((1, 2, 3), (4,)) | ModelSet.of((1,), (5,))
)


def _is_certified_kkt_point(problem: ReducedProblem, result: KKTResult) -> bool:
    """Polished KKT residual within ``1e-12 (1 + max abs(kappa) + |y|**2)``, ``H(lam) >= 0``."""
    tol = 1e-12 * (1.0 + float(np.max(np.abs(problem.kappa))) + float(result.y @ result.y))
    return (
        result.residual <= tol
        and certificate_margin(problem, result.multipliers) >= -CERTIFICATE_TOL
    )


def _n_coefficients(value: Any, model: ChainedForm) -> int:
    if value is None:
        return default_coefficients(model)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"n_coefficients must be an integer, got {type(value).__name__} {value!r}")
    K = int(value)
    low = min_coefficients(model)
    if not low <= K <= MAX_COEFFICIENTS:
        raise ValueError(
            f"n_coefficients must be between {low} and {MAX_COEFFICIENTS} for {model} "
            f"(polynomial degree {low - 1} to {MAX_COEFFICIENTS - 1} per input), got {K}; "
            f"the default is {default_coefficients(model)} (8 reaches the optimal-control "
            f"energy to about 1e-5 on the paper's example)"
        )
    return K


def _solve_length3(
    maps: EndConditionMaps, z0: FloatArray, zf: FloatArray, T: float
) -> tuple[ReducedProblem, KKTResult, int, int, bool]:
    """The two-stage KKT search of a chain of length 3.

    Returns
    -------
    problem, result, n_tried, stage, certified
    """
    problem = reduce_problem(maps, z0, zf, T)
    # Stage 1: the origin and the dual-direction starts, stopped at the first certified
    # global minimum (H(lam) >= 0: zero duality gap). Stage 2 (no certificate): the full
    # start set.
    k = maps.order
    dual = dual_starts(problem, maps)
    lam1 = np.concatenate([np.zeros((1, k)), dual[0]])
    y1 = np.concatenate([np.zeros((1, problem.n_free)), dual[1]])
    first = solve_kkt(
        problem, lam1, y1, max_iter=CERTIFY_ITERATIONS, rtol=CERTIFY_RTOL, certify=True
    )
    result = None
    if first is not None and first.certified:
        result = polish(problem, first)
        if not _is_certified_kkt_point(problem, result):
            result = None
    n_tried, stage = lam1.shape[0], 1
    if result is None:
        boundary = boundary_starts(problem, maps, dual=dual)
        lam0, y0 = start_points(problem, maps, multiplier_starts(maps), boundary)
        n_tried, stage = n_tried + lam0.shape[0], 2
        result = solve_kkt(problem, lam0, y0, max_iter=SEARCH_ITERATIONS)
        if result is None:
            lam0, y0 = start_points(problem, maps, multiplier_starts(maps, True), boundary)
            n_tried, stage = n_tried + lam0.shape[0], 3
            result = solve_kkt(problem, lam0, y0, max_iter=60)
        if result is None:
            raise SolverError(
                f"min_energy: Newton's method on the KKT system converged from none of "
                f"{n_tried} starts (start={z0.tolist()}, goal={zf.tolist()}, "
                f"T={T}, K={maps.n_coefficients}); try another n_coefficients or "
                f"total_duration"
            )
        result = polish(problem, result)
    certified = stage == 1 or certificate_margin(problem, result.multipliers) >= -CERTIFICATE_TOL
    return problem, result, n_tried, stage, certified


def _empty_plan(problem: Problem, T: float, K: int) -> Plan:
    start = np.array(problem.start, dtype=np.float64)
    meta = {
        "method": "min_energy",
        "goal": problem.goal.tolist(),
        "total_duration": T,
        "n_coefficients": K,
        "energy": 0.0,
        "certified": True,
    }
    return Plan._trusted(start, (), meta, problem.model)


def solve(problem: Problem, *, n_coefficients: Any = None) -> Plan:
    """Plan ``problem`` (validated by :func:`chainedform.plan`); see :func:`min_energy`."""
    model = problem.model
    K = _n_coefficients(n_coefficients, model)
    T = DEFAULT_DURATION if problem.total_duration is None else problem.total_duration
    if problem.is_trivial:
        return _empty_plan(problem, T, K)
    k, n = model.order, model.length
    z0, zf = problem.start, problem.goal
    maps = end_condition_maps(K, k)
    meta: dict[str, Any] = {
        "method": "min_energy",
        "goal": zf.tolist(),
        "total_duration": T,
        "n_coefficients": K,
    }
    if n == 3:
        reduced, result, n_tried, stage, certified = _solve_length3(maps, z0, zf, T)
        a, b = reduced.coefficients(result.y)
        objective, multipliers = result.objective, result.multipliers
        n_pieces, n_converged = (1 if k <= 2 else LONG_CHAIN_PIECES), result.n_converged
        extra: dict[str, Any] = {"search_stage": stage}
    else:
        n_pieces = LONG_CHAIN_PIECES
        chain = chain_problem(model, z0, zf, T, K, n_pieces)
        base = _length3_start(maps, model, z0, zf, T)
        starts = chain_starts(chain, None if base is None else base[0], LONG_CHAIN_STARTS)
        # Stage 1: the first few starts; stage 2, only if none converged: all of them.
        found = solve_chain(chain, starts[:LONG_CHAIN_FIRST])
        if found is None:
            found = solve_chain(chain, starts[LONG_CHAIN_FIRST:])
        if found is None:
            raise SolverError(
                f"min_energy: no start reached a KKT point of the end conditions on {model} "
                f"(start={z0.tolist()}, goal={zf.tolist()}, T={T}, K={K}); try another "
                f"n_coefficients or total_duration"
            )
        a, b = chain.coefficients(found.y)
        objective, multipliers = found.objective, found.multipliers
        n_tried, n_converged, certified = found.n_starts, found.n_converged, False
        extra = {"local_minimum": found.local_minimum}
    scale_T = T**k
    local = piece_maps(K, n_pieces)
    h = T / n_pieces
    segments = tuple(
        PolynomialSegment(q * h, h, local[q] @ a / scale_T, local[q] @ b / scale_T)
        for q in range(n_pieces)
    )
    meta.update(
        {
            "energy": objective / T ** (2 * k - 1),
            "legendre_u1": (a / scale_T).tolist(),
            "legendre_u2": (b / scale_T).tolist(),
            "multipliers": np.asarray(multipliers).tolist(),
            "n_starts": n_tried,
            "n_converged": n_converged,
            "certified": bool(certified),
            **extra,
        }
    )
    plan = Plan._trusted(np.array(z0, dtype=np.float64), segments, meta, model)
    # Position scale of the motion: the states and the scaled coefficients (excursions).
    scale = 1.0 + float(np.max(np.abs(np.concatenate([z0, zf, a, b]))))
    error = float(np.max(np.abs(plan.final_state - zf)))
    if not error <= END_RTOL * scale:
        raise SolverError(
            f"min_energy: the plan misses the goal by {error:.3g} (tolerance "
            f"{END_RTOL * scale:.3g}); try a smaller n_coefficients"
        )
    return plan


def _length3_start(
    maps: EndConditionMaps, model: ChainedForm, z0: FloatArray, zf: FloatArray, T: float
) -> tuple[FloatArray, FloatArray] | None:
    """The optimum ``(y, lam)`` of the first three coordinates (the same free coefficients;
    multipliers of ``|y|**2``), a start for longer chains; ``None`` if that search fails."""
    pick = (np.arange(model.order)[:, None] * model.length + np.arange(3)).reshape(-1)
    try:
        _, result, _, _, _ = _solve_length3(maps, z0[pick], zf[pick], T)
    except SolverError:
        return None
    return result.y, result.multipliers


def min_energy(
    start: ArrayLike, goal: ArrayLike, *, model: ChainedForm | None = None, **options: Any
) -> Plan:
    """Minimum-energy plan with both inputs polynomial over the whole duration.

    Minimises ``integral_0^T (u1**2 + u2**2) dt`` over inputs that are
    polynomials of degree ``n_coefficients - 1`` in ``t``, subject to the exact
    end conditions ``z(T) = goal``. The same as
    ``chainedform.plan(start, goal, model=model, method="min_energy", **options)``.

    Parameters
    ----------
    start, goal : array_like, shape (n,) or (n k,)
        ``n`` positions of an equilibrium, or full states
        ``(xi1..xin, xi1'..xin', ...)``; derivatives may be non-zero at either end.
    model : ChainedForm, optional
        The chained form; default the paper's ``ChainedForm(order=2, length=3)``.
    total_duration : float, default 4.0
        Duration ``T`` in s (4 s is the duration of the paper's example).
    n_coefficients : int, optional
        Basis size ``K`` per input (degree ``K - 1``), from :func:`min_coefficients` (4
        for the paper's chain) to 12; default :func:`default_coefficients` (8 for the
        paper's chain). Larger ``K`` can only lower the optimal energy.

    Returns
    -------
    Plan
        :class:`~chainedform.PolynomialSegment` segments on ``[0, T]`` (one for chains
        of length 3 and orders 1, 2; otherwise the same polynomials on 8 equal pieces); empty
        when the start is the goal. ``meta`` holds ``method``, ``goal``, the options,
        ``energy``, the orthonormal Legendre coefficients ``legendre_u1`` /
        ``legendre_u2`` (input units: ``u(t) = sum c_k sqrt(2k+1) P_k(2t/T - 1)``), the
        KKT multipliers, the numbers of starts and converged starts, and ``certified``:
        for chains of length 3, whether the multipliers make ``H(lam)`` positive
        semidefinite (a global minimum), with ``search_stage`` (1: certified from the
        dual-direction starts, 2: the full start set, 3: the denser fallback grid); for
        longer chains always ``False`` (a local minimum, ``local_minimum`` says whether
        the second-order condition holds).

    Raises
    ------
    SolverError
        If no start reaches a KKT point or the plan misses the goal.
    ValueError, TypeError
        For malformed states or options, or a model the basis cannot serve.

    Notes
    -----
    Input bounds (``max_input``) are not offered: they would turn the equality
    constrained problem into one with infinitely many constraints (one per
    time), which this dedicated solver does not handle; use ``method="ocp"``.
    """
    result: Plan = _plan(start, goal, model=model, method="min_energy", **options)
    return result


register_planner(
    "min_energy",
    solve,
    options={"n_coefficients"},
    capabilities=Capabilities(
        models=SUPPORTED_MODELS,
        moving_start=SUPPORTED_MODELS,
        moving_goal=SUPPORTED_MODELS,
        bounds=frozenset({"total_duration"}),
    ),
    summary="minimum energy with both inputs polynomial over the whole duration (Legendre, "
    "KKT; certified global on chains of length 3)",
)
