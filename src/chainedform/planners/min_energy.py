"""Minimum-energy planning with polynomial inputs (``method="min_energy"``).

Both inputs are polynomials of degree ``K - 1`` over the whole duration ``T``,
written in the orthonormal shifted Legendre basis. The end state is linear in
``u1``'s coefficients for ``(xi1, xi1')``, linear in ``u2``'s for ``(xi2, xi2')``
and bilinear (plus linear terms in ``u1``'s through ``xi2(0)``, ``xi2'(0)``)
for ``(xi3, xi3')``; the energy is the squared norm of the coefficients. The
linear conditions fix two coefficients per input in closed form; the remaining
problem (a nonconvex quadratic program with two quadratic equality constraints
in ``2 (K - 2)`` unknowns) is solved by Newton's method on its KKT system from
a deterministic set of about 110 starts (81 multiplier starts on a polar grid
and boundary starts; a denser grid if none converges), vectorised over
starts, keeping
the feasible point of least energy. Derivation: ``docs/min_energy.md``.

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
from ._bilinear import polish, reduce_problem, solve_kkt
from ._kkt_starts import DEFAULT_STARTS, FALLBACK_STARTS, start_points
from ._legendre import end_condition_maps, end_state, to_power_series
from ._registry import register_method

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
        the numbers of starts and converged starts.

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
    lam0, y0 = start_points(problem, maps, DEFAULT_STARTS)
    n_tried = lam0.shape[0]
    result = solve_kkt(problem, lam0, y0)
    if result is None:
        lam0, y0 = start_points(problem, maps, FALLBACK_STARTS)
        n_tried += lam0.shape[0]
        result = solve_kkt(problem, lam0, y0, max_iter=60)
    if result is None:
        raise SolverError(
            f"min_energy: Newton's method on the KKT system converged from none of "
            f"{n_tried} starts (start={z0.tolist()}, goal={zf.tolist()}, "
            f"T={T}, K={K}); try another n_coefficients or total_duration"
        )
    result = polish(problem, result)
    a, b = problem.coefficients(result.y)
    # Position scale of the motion: the states and the scaled coefficients (excursions).
    scale = 1.0 + float(np.max(np.abs(np.concatenate([z0, zf, a, b]))))
    predicted = end_state(maps, z0, a, b, T)
    segment = PolynomialSegment(0.0, T, to_power_series(maps, a, T), to_power_series(maps, b, T))
    reached = segment.flow(z0, np.array([T]))[0]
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
        "n_starts": result.n_starts,
        "n_converged": result.n_converged,
    }
    return Plan(z0, (segment,), meta=meta)


register_method(
    "min_energy",
    min_energy,
    options={"total_duration", "n_coefficients"},
    summary="minimum energy with both inputs polynomial over the whole duration (Legendre, KKT)",
)
