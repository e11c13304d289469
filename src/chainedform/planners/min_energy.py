"""Minimum-energy planning with polynomial inputs (``method="min_energy"``).

Both inputs are polynomials of degree ``K - 1`` over the whole duration ``T``,
written in the orthonormal shifted Legendre basis. The end state is linear in
``u1``'s coefficients for ``(xi1, xi1')``, linear in ``u2``'s for ``(xi2, xi2')``
and bilinear (plus linear terms in ``u1``'s through ``xi2(0)``, ``xi2'(0)``)
for ``(xi3, xi3')``; the energy is the squared norm of the coefficients. The
linear conditions fix two coefficients per input in closed form; the remaining
problem (a nonconvex quadratic program with two quadratic equality constraints
in ``2 (K - 2)`` unknowns) is solved by Newton's method on its KKT system,
vectorised over deterministic starts, in two stages: first from the few
*dual-angle* starts only, stopped as soon as the best KKT point found has
``H(lam) >= 0`` (zero duality gap: a certified global minimum, about two
thirds of typical problems); otherwise from about 110 starts (81 multiplier
starts on a polar grid and boundary starts; a denser grid if none converges),
keeping the feasible point of least energy. Derivation: ``docs/min_energy.md``.

The result is one :class:`~chainedform.PolynomialSegment` whose exact flow
lands on the goal; from any start state to any goal state (velocities allowed
at both ends).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, positive_float
from ..errors import SolverError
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
from ._capabilities import PAPER_MODEL, Capabilities
from ._kkt_starts import (
    DEFAULT_STARTS,
    FALLBACK_STARTS,
    boundary_starts,
    dual_starts,
    start_points,
)
from ._legendre import end_condition_maps, end_state, to_power_series
from ._registry import register_planner

__all__ = ["MAX_COEFFICIENTS", "min_energy"]

#: Largest basis size: the power series in ``s`` of ``phi_k`` has integer coefficients
#: ``C(k, j) C(k + j, j)`` times ``sqrt(2k + 1)``, up to 6e7 for ``K = 12`` (2e9 for
#: ``K = 14``), and rounding in the power-series sums grows with them: at ``K = 12`` inputs
#: are exact to ~1e-10 relative and the segment energy to ~1e-9.
MAX_COEFFICIENTS = 12

#: Largest accepted end error of the returned plan, relative to the problem's position scale
#: ``1 + max abs`` of the start, goal and scaled coefficients. The closed form lands to
#: ~1e-15; the power series of the segment costs up to ~1e-10 relative at K = 8.
END_RTOL = 1e-9


#: Newton iterations of stage 1 (origin and dual-angle starts, stopped at a certified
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


def _is_certified_kkt_point(problem: ReducedProblem, result: KKTResult) -> bool:
    """Polished KKT residual within ``1e-12 (1 + max abs(kappa) + |y|**2)``, ``H(lam) >= 0``."""
    tol = 1e-12 * (1.0 + float(np.max(np.abs(problem.kappa))) + float(result.y @ result.y))
    return (
        result.residual <= tol
        and certificate_margin(problem, result.multipliers) >= -CERTIFICATE_TOL
    )


def _segment_end(segment: PolynomialSegment, z0: FloatArray) -> FloatArray:
    """``segment.flow(z0, [T])[0]``, bit for bit, without the numpy.polynomial overhead.

    The same operations in the same order as ``PolynomialSegment.state_polynomials``
    (antiderivatives ``c_j / (j + 1)`` vanishing at 0, sums and products of coefficient
    arrays) and ``polyval`` at ``s = 1`` (Horner: the coefficients summed from the highest
    degree down); trailing zeros, which ``numpy.polynomial`` trims, add nothing.
    """
    T = segment.duration
    TT = T * T
    out = [0.0] * 6
    polys: list[FloatArray] = []
    for pos, vel, u in ((0, 3, segment.u1), (1, 4, segment.u2)):
        iu = _antiderivative(u)
        out[vel] = _at_one(_padd([z0[vel]], T * iu))
        poly = _padd([z0[pos], z0[vel] * T], TT * _antiderivative(iu))
        out[pos] = _at_one(poly)
        polys.append(poly)
    ip = _antiderivative(np.convolve(polys[1], segment.u1))
    out[5] = _at_one(_padd([z0[5]], T * ip))
    out[2] = _at_one(_padd([z0[2], z0[5] * T], TT * _antiderivative(ip)))
    return np.array(out)


def _antiderivative(c: FloatArray) -> FloatArray:
    """``numpy.polynomial.polynomial.polyint(c)``: ``(0, c_0 / 1, c_1 / 2, ...)``."""
    out = np.empty(c.size + 1)
    out[0] = 0.0
    out[1:] = c / np.arange(1, c.size + 1)
    return out


def _padd(low: list[float], c: FloatArray) -> FloatArray:
    """``polyadd(low, c)`` for ``len(low) <= c.size``."""
    out = c.copy()
    out[: len(low)] += low
    return out


def _at_one(c: FloatArray) -> float:
    """``polyval(1.0, c)`` by Horner's scheme: ``((c_n + c_{n-1}) + ...) + c_0``."""
    return float(sum(reversed(c.tolist())))


def _state(value: ArrayLike, name: str) -> FloatArray:
    """A full state from 3 positions (at rest) or 6 numbers, shape ``(6,)``."""
    arr = as_float_array(value, name)
    if arr.shape == (3,):
        return np.concatenate([arr, np.zeros(3)])
    if arr.shape != (6,):
        raise ValueError(
            f"{name} must have shape (3,) (positions at rest) or (6,) (a full state "
            f"xi1, xi2, xi3, xi1', xi2', xi3'), got shape {arr.shape}; plan batches one "
            f"problem at a time with this method"
        )
    return arr


def _n_coefficients(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"n_coefficients must be an integer, got {type(value).__name__} {value!r}")
    k = int(value)
    if not 4 <= k <= MAX_COEFFICIENTS:
        raise ValueError(
            f"n_coefficients must be between 4 and {MAX_COEFFICIENTS} (polynomial degree "
            f"3 to {MAX_COEFFICIENTS - 1} per input), got {k}; 8 reaches the optimal-control "
            f"energy to about 1e-5 on the paper's example"
        )
    return k


def min_energy(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    total_duration: float = 4.0,
    n_coefficients: int = 8,
) -> Plan:
    """Minimum-energy plan with both inputs polynomial over the whole duration.

    Minimises ``integral_0^T (u1**2 + u2**2) dt`` over inputs that are
    polynomials of degree ``n_coefficients - 1`` in ``t``, subject to the exact
    end conditions ``z(T) = goal``.

    Parameters
    ----------
    start, goal : array_like, shape (3,) or (6,)
        Positions ``(xi1, xi2, xi3)`` of an equilibrium, or full states
        ``(xi1, xi2, xi3, xi1', xi2', xi3')``; velocities may be non-zero at
        either end.
    total_duration : float, default 4.0
        Duration ``T`` in s (4 s is the duration of the paper's example).
    n_coefficients : int, default 8
        Basis size ``K`` per input (degree ``K - 1``), 4 to 12. Larger ``K``
        can only lower the energy.

    Returns
    -------
    Plan
        One :class:`~chainedform.PolynomialSegment` on ``[0, T]``. ``meta``
        holds ``method``, ``goal``, the options, ``energy``, the orthonormal
        Legendre coefficients ``legendre_u1`` / ``legendre_u2`` (input units:
        ``u(t) = sum c_k sqrt(2k+1) P_k(2t/T - 1)``), the KKT multipliers, and
        the numbers of starts and converged starts, ``certified`` (the
        multipliers make ``H(lam)`` positive semidefinite: a global minimum)
        and ``search_stage`` (1: certified from the dual-angle starts, 2: the
        full start set, 3: the denser fallback grid).

    Raises
    ------
    SolverError
        If no start reaches a KKT point or the plan misses the goal.
    ValueError, TypeError
        For malformed states or options.

    Notes
    -----
    Input bounds (``max_input``) are not offered: they would turn the equality
    constrained problem into one with infinitely many constraints (one per
    time), which this dedicated solver does not handle; use ``method="ocp"``.
    """
    z0 = _state(start, "start")
    zf = _state(goal, "goal")
    T = positive_float(total_duration, "total_duration")
    K = _n_coefficients(n_coefficients)
    maps = end_condition_maps(K)
    problem = reduce_problem(maps, z0, zf, T)
    # Stage 1: the origin and the dual-angle starts, stopped at the first certified global
    # minimum (H(lam) >= 0: zero duality gap). Stage 2 (no certificate): the full start set.
    dual = dual_starts(problem, maps)
    lam1 = np.concatenate([np.zeros((1, 2)), dual[0]])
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
        lam0, y0 = start_points(problem, maps, DEFAULT_STARTS, boundary)
        n_tried, stage = n_tried + lam0.shape[0], 2
        result = solve_kkt(problem, lam0, y0, max_iter=SEARCH_ITERATIONS)
        if result is None:
            lam0, y0 = start_points(problem, maps, FALLBACK_STARTS, boundary)
            n_tried, stage = n_tried + lam0.shape[0], 3
            result = solve_kkt(problem, lam0, y0, max_iter=60)
        if result is None:
            raise SolverError(
                f"min_energy: Newton's method on the KKT system converged from none of "
                f"{n_tried} starts (start={z0.tolist()}, goal={zf.tolist()}, "
                f"T={T}, K={K}); try another n_coefficients or total_duration"
            )
        result = polish(problem, result)
    certified = stage == 1 or certificate_margin(problem, result.multipliers) >= -CERTIFICATE_TOL
    a, b = problem.coefficients(result.y)
    # Position scale of the motion: the states and the scaled coefficients (excursions).
    scale = 1.0 + float(np.max(np.abs(np.concatenate([z0, zf, a, b]))))
    predicted = end_state(maps, z0, a, b, T)
    segment = PolynomialSegment(0.0, T, to_power_series(maps, a, T), to_power_series(maps, b, T))
    reached = _segment_end(segment, z0)
    error = float(np.max(np.abs(reached - zf)))
    if not error <= END_RTOL * scale or not np.max(np.abs(predicted - zf)) <= END_RTOL * scale:
        raise SolverError(
            f"min_energy: the plan misses the goal by {error:.3g} (tolerance "
            f"{END_RTOL * scale:.3g}); try a smaller n_coefficients"
        )
    meta: dict[str, Any] = {
        "method": "min_energy",
        "goal": zf.tolist(),
        "total_duration": T,
        "n_coefficients": K,
        "energy": result.objective / T**3,
        "legendre_u1": (a / T**2).tolist(),
        "legendre_u2": (b / T**2).tolist(),
        "multipliers": result.multipliers.tolist(),
        "n_starts": n_tried,
        "n_converged": result.n_converged,
        "certified": certified,
        "search_stage": stage,
    }
    return Plan(z0, (segment,), meta=meta)


def _solve(problem: Problem, **options: Any) -> Plan:
    return min_energy(problem.start, problem.goal, **problem.given(), **options)


register_planner(
    "min_energy",
    _solve,
    options={"n_coefficients"},
    capabilities=Capabilities(
        models=PAPER_MODEL,
        moving_start=PAPER_MODEL,
        moving_goal=PAPER_MODEL,
        bounds=frozenset({"total_duration"}),
    ),
    summary="minimum energy with both inputs polynomial over the whole duration (Legendre, KKT)",
)
