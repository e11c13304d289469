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
  solved by Newton's method on its KKT system, all starts of all problems stacked
  (:mod:`._min_energy_newton`, :mod:`._min_energy_length3`): first the few
  *dual-direction* starts, a problem stopping at its first KKT point with
  ``H(lam) >= 0`` (zero duality gap: a certified global minimum); then, for order 2, starts
  bracketed on a grid of multipliers (:mod:`._min_energy_grid`), for other orders about
  110 fixed starts (:mod:`._kkt_starts`), with the denser sets as fallbacks.
* ``n >= 4``: ``xi_j`` is of degree ``j - 2`` in ``u1``'s coefficients, linear in
  ``u2``'s; the constraints are polynomial (:mod:`._min_energy_chain`, exact
  derivatives) and a trust-region SQP with the exact Hessian (:mod:`._min_energy_sqp`;
  Newton steps on the KKT system near a minimum) runs from deterministic starts: points of
  the constraint set found by Levenberg-Marquardt from wide starts about the certified
  optimum of the chain's first three coordinates, then fixed starts about it and the
  origin (:mod:`._min_energy_long`). The result is the best KKT point found, reported
  with ``certified: False``.

Without ``n_coefficients`` the basis of chains of length 3 adapts: where one Newton step
in a basis of two more functions per input, from the optimum padded with zeros (the same
inputs), predicts a relative energy gain above ``BASIS_GAIN_RTOL`` (2e-4), Newton's method
goes on in that basis from there, up to :func:`._min_energy_basis.grown_limit` (10 on the
chains planned on two pieces, :data:`MAX_COEFFICIENTS` on the others); ``meta["n_coefficients"]``
is the basis used, and the bound and certificate below are those of that basis.

Every plan reports in ``meta`` the Lagrangian dual lower bound ``lower_bound`` on the
energy over the polynomial class (:mod:`._min_energy_bound`; for longer chains the bound
of their first three coordinates, a relaxation), the relative ``gap`` to it and
``certified`` (``gap < 1e-9``); ``bound_method="split"`` tightens the bound of chains of
length 3 by splitting (:mod:`._min_energy_split`). Chains of length 3 are planned in
batches: ``(N, 3 k)`` arrays give a :class:`~chainedform.PolynomialBatchPlan` whose
``batch[i]`` equals the scalar plan.

Derivation: ``docs/min_energy.md``. The result is the same polynomial on 2 (length 3,
orders 1 and 2) or 8 equal :class:`~chainedform.PolynomialSegment` pieces, whose local power
series stay well conditioned,
whose exact flow lands on the goal; from any start state to any goal state.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ..errors import SolverError
from ..model import ChainedForm
from ..plans import Plan
from ..polynomial import PolynomialSegment
from ..polynomial_batch import PolynomialBatchPlan
from ..problem import Problem
from ._capabilities import Capabilities, ModelSet
from ._legendre import end_condition_maps
from ._min_energy_assembly import (
    batch_plan_of,
    check_end,
    checked,
    empty_meta,
    lands,
    length3_coefficients,
    row_plan_of,
)
from ._min_energy_basis import (
    MAX_COEFFICIENTS,
    basis_size,
    default_coefficients,
    min_coefficients,
    refinements,
)
from ._min_energy_bound import GAP_TOL
from ._min_energy_length3 import solve_length3, with_bound
from ._min_energy_long import solve_long_chain
from ._registry import plan as _plan
from ._registry import register_planner
from ._verify import GOAL_RTOL, chain_weights

__all__ = [
    "DEFAULT_DURATION",
    "GAP_TOL",
    "MAX_COEFFICIENTS",
    "default_coefficients",
    "min_coefficients",
    "min_energy",
]

#: Duration ``T`` (s) when the caller gives none: the duration of the paper's example.
DEFAULT_DURATION = 4.0

#: How the lower bound is computed (``bound_method``): the Lagrangian dual, or the dual
#: tightened by splitting the range of one direction (chains of length 3).
BOUND_METHODS = ("dual", "split")

#: The models ``min_energy`` plans for: every order up to 6 with length 3 (the certified
#: quadratic program), and the longer chains on which the local search of
#: :mod:`._min_energy_long` reached the goal on every one of 20 random problems (positions in
#: ``[-3, 3]``, at rest and, for orders 2 and 3, moving): orders 1 to 3 with lengths 4 and
#: 5, order 1 with length 6. Elsewhere polynomials of degree at most 11 served fewer
#: problems: order 2 with length 6 on 14 of 20 (19 with 12 functions per input), order 3
#: with length 6 on 5, order 7 with length 3 (5 free coefficients per input for 7
#: conditions) on 16 (the others raise ``SolverError``); plan those with ``ocp``.
SUPPORTED_MODELS = (
    ModelSet.of((1, 2, 3, 4, 5, 6), (3,)) | ModelSet.of((1, 2, 3), (4, 5)) | ModelSet.of((1,), (6,))
)

#: Models planned in batches (``(N, n_states)`` arrays in one vectorised call): length 3.
BATCH_MODELS = ModelSet.of((1, 2, 3, 4, 5), (3,))


#: Problems whose scale (:attr:`~chainedform.Problem.scale`) lies outside
#: ``[1 / SCALE_RANGE, SCALE_RANGE]`` are solved through the chain's dilation at size 1.
SCALE_RANGE = 1e3


def _fail_message(model: ChainedForm, z0: FloatArray, zf: FloatArray, T: float, K: int) -> str:
    return (
        f"min_energy: Newton's method on the KKT system converged from no start on {model} "
        f"(start={z0.tolist()}, goal={zf.tolist()}, T={T}, K={K}); try another "
        f"n_coefficients or total_duration"
    )


def solve(
    problem: Problem, *, n_coefficients: Any = None, bound_method: Any = "dual"
) -> Plan | PolynomialBatchPlan:
    """Plan ``problem`` (validated by :func:`chainedform.plan`); see :func:`min_energy`."""
    K = basis_size(n_coefficients, problem.model)
    split = _split_requested(bound_method, problem.model)
    return _solve(problem, K, n_coefficients is None, split)


def _split_requested(bound_method: Any, model: ChainedForm) -> bool:
    """Whether ``bound_method`` asks for the split bound (validated against ``model``)."""
    if not isinstance(bound_method, str) or bound_method not in BOUND_METHODS:
        raise ValueError(
            f"bound_method must be one of {', '.join(map(repr, BOUND_METHODS))}, got "
            f"{bound_method!r}"
        )
    if bound_method == "split" and model.length != 3:
        raise ValueError(
            f"bound_method='split' tightens the bound of chains of length 3; {model} is "
            "bounded through the relaxation to its first three coordinates, which splitting "
            "cannot lift above that relaxation's optimum: use bound_method='dual'"
        )
    return bound_method == "split"


def _solve(
    problem: Problem, K: int, adaptive: bool, split: bool = False
) -> Plan | PolynomialBatchPlan:
    """:func:`solve` in the basis of ``K`` functions per input, grown on chains of length 3
    where it costs energy if ``adaptive`` (the default basis); ``split``: the split bound."""
    model = problem.model
    T = DEFAULT_DURATION if problem.total_duration is None else problem.total_duration
    if problem.is_batch:
        return _solve_batch(problem, K, T, adaptive, split)
    z0, zf = problem.start, problem.goal
    if problem.is_trivial:
        meta0 = empty_meta(zf, T, K, split)
        return Plan._trusted(np.array(z0, dtype=np.float64), (), meta0, model)
    rho = problem.scale
    if not 1.0 / SCALE_RANGE <= rho <= SCALE_RANGE:
        return _rescaled(problem, rho, K, adaptive, split)
    k = model.order
    maps = end_condition_maps(K, k)
    meta: dict[str, Any] = {"method": "min_energy", "goal": zf.tolist(), "total_duration": T,
                            "n_coefficients": K}  # fmt: skip
    if split:
        meta["bound_method"] = "split"
    if model.length != 3:
        a, b = solve_long_chain(maps, model, z0, zf, T, K, meta)
        return checked(row_plan_of(problem, a, b, K, T, meta))
    sol = solve_length3(maps, z0[None], zf[None], T, bound=not adaptive, split=split)
    if not sol.ok[0]:
        raise SolverError(_fail_message(model, z0, zf, T, K))
    grown = refinements(sol, z0[None], zf[None], T, K, model, split=split) if adaptive else []
    # The largest basis first. Its power series are larger, so where its plan rounds off the
    # goal (its own check, or the planner contract's GOAL_RTOL of the problem's scale) the
    # next smaller basis is planned instead, down to the default one.
    for K_g, _, sol_g in reversed(grown):
        a_g, b_g = length3_coefficients(sol_g, T, k, meta, K_g)
        plan, excess = row_plan_of(problem, a_g, b_g, K_g, T, meta)
        if excess <= 0.0 and lands(plan, problem):
            return plan
    if adaptive:
        sol = with_bound(maps, sol, split=split)
    a, b = length3_coefficients(sol, T, k, meta, K)
    return checked(row_plan_of(problem, a, b, K, T, meta))


def _rescaled(problem: Problem, rho: float, K: int, adaptive: bool, split: bool) -> Plan:
    """Plan a problem far from unit size through the chain's dilation.

    ``xi1, xi2 -> xi1 / rho, xi2 / rho`` and ``xi_j -> xi_j / rho**(j - 1)`` (every
    derivative alike) maps the problem to one of size 1 and minimum-energy plans to
    minimum-energy plans (both inputs scale by ``1 / rho``, the energy by ``1 / rho**2``), so
    the problem is solved at size 1, where the Newton iteration's tolerances are meant, and
    its inputs are scaled back.
    """
    w = chain_weights(problem.model)
    scaled = Problem.build(
        problem.start / rho**w,
        problem.goal / rho**w,
        model=problem.model,
        total_duration=problem.total_duration,
    )
    unit = _solve(scaled, K, adaptive, split)
    assert isinstance(unit, Plan)
    segments = tuple(
        PolynomialSegment(seg.start, seg.duration, seg.u1 * rho, seg.u2 * rho)  # type: ignore[attr-defined]
        for seg in unit.segments
    )
    meta = dict(unit.meta or {})
    meta["goal"] = problem.goal.tolist()
    meta["dilation"] = rho
    for key in ("energy", "lower_bound"):
        if isinstance(meta.get(key), float):
            meta[key] *= rho * rho
    for key in ("legendre_u1", "legendre_u2"):
        if key in meta:
            meta[key] = (np.asarray(meta[key]) * rho).tolist()
    return Plan._trusted(np.array(problem.start, dtype=np.float64), segments, meta, problem.model)


def _solve_batch(
    problem: Problem, K: int, T: float, adaptive: bool, split: bool
) -> PolynomialBatchPlan:
    """``N`` problems of a chain of length 3 at once; ``batch[i]`` equals the scalar plan
    (where the default basis grew for some problems, the others' inputs carry zero
    coefficients up to the batch's largest basis)."""
    model = problem.model
    k = model.order
    z0, zf = np.asarray(problem.start), np.asarray(problem.goal)
    N = z0.shape[0]
    empty = np.all(z0 == zf, axis=1)
    maps = end_condition_maps(K, k)
    run = np.flatnonzero(~empty)
    sol = solve_length3(maps, z0[run], zf[run], T, bound=not adaptive, split=split)
    if not sol.ok.all():
        bad = run[~sol.ok]
        raise SolverError(
            f"min_energy: Newton's method on the KKT system converged from no start for "
            f"{bad.size} of {N} problems (indices {bad[:10].tolist()}"
            f"{', ...' if bad.size > 10 else ''}); plan them with another n_coefficients or "
            f"total_duration"
        )
    grown = refinements(sol, z0[run], zf[run], T, K, model, split=split) if adaptive else []
    # active[r][i]: problem grown[r][1][i] uses rung r (or a larger one); a grown problem
    # whose plan rounds off the goal is demoted a rung and the batch assembled again, as
    # the scalar planner does (the larger bases have the larger power series).
    active = [np.ones(index.size, dtype=bool) for _, index, _ in grown]
    bounded = np.zeros(run.size, dtype=bool)
    while True:
        top = np.full(run.size, -1)
        for r, (_, index, _) in enumerate(grown):
            top[index[active[r]]] = r
        if adaptive and not np.all(bounded[top < 0]):
            # the bounds of the problems on the default basis (the others have theirs)
            rows = np.flatnonzero((top < 0) & ~bounded)
            sol = with_bound(maps, sol, rows, split=split)
            bounded[rows] = True
        batch, a, b = batch_plan_of(problem, sol, grown, active, run, K, T, split)
        excess = check_end(batch.final_state, zf, z0, a, b)
        lands = excess <= 0.0
        if grown:
            error = np.max(np.abs(batch.final_state - zf), axis=1)
            lands &= error <= GOAL_RTOL * problem.row_scales()
        demote = np.flatnonzero(~lands[run] & (top >= 0))
        if not demote.size:
            break
        for j in demote:
            r = top[j]
            active[r][np.flatnonzero(grown[r][1] == j)] = False
    if not np.all(excess[run] <= 0.0):
        bad = run[~(excess[run] <= 0.0)]
        raise SolverError(
            f"min_energy: {bad.size} of {N} plans miss their goal by more than the tolerance "
            f"(indices {bad[:10].tolist()}); try a smaller n_coefficients"
        )
    return batch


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
        paper's chain), grown by two at a time on chains of length 3 while that lowers the
        energy by more than 2e-4 relative (``meta["n_coefficients"]`` is the basis used).
        Larger ``K`` can only lower the optimal energy.
    bound_method : {"dual", "split"}, default "dual"
        How ``meta["lower_bound"]`` is computed: the Lagrangian dual bound, or (chains of
        length 3) the dual tightened by splitting the range of the Lagrangian's direction of
        negative curvature into pieces (:mod:`._min_energy_split`; about 20 ms more per
        problem with a duality gap, which it narrows to a few millionths on most problems of
        order 2). The plan is the same.

    Returns
    -------
    Plan
        :class:`~chainedform.PolynomialSegment` segments on ``[0, T]``: the same
        polynomials on 2 equal pieces (chains of length 3, orders 1 and 2) or 8; empty
        when the start is the goal. ``meta`` holds ``method``, ``goal``, the options,
        ``energy``, the orthonormal Legendre coefficients ``legendre_u1`` /
        ``legendre_u2`` (input units: ``u(t) = sum c_k sqrt(2k+1) P_k(2t/T - 1)``), the
        KKT multipliers, the numbers of starts and converged starts, ``lower_bound`` (a
        lower bound on the energy of every polynomial plan of this degree: the Lagrangian
        dual bound; for chains longer than 3 that of the first three coordinates),
        ``gap`` ``= (energy - lower_bound) / energy`` and ``certified`` (``gap < 1e-9``:
        a global minimum over the polynomial class). Chains of length 3 add
        ``search_stage`` (1: certified from the dual-direction starts, 2: the main
        search, 3: a fallback start set); longer chains ``local_minimum`` (whether the
        second-order condition holds).

    PolynomialBatchPlan
        For ``(N, n_states)`` arrays of a chain of length 3: all ``N`` plans, planned in
        one vectorised call; ``batch[i]`` is the plan of problem ``i`` (its inputs carry
        zero coefficients up to the largest basis of the batch).

    Raises
    ------
    SolverError
        If no start reaches a KKT point or the plan misses the goal (for a batch: naming
        the problems concerned).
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
    options={"n_coefficients", "bound_method"},
    capabilities=Capabilities(
        models=SUPPORTED_MODELS,
        moving_start=SUPPORTED_MODELS,
        moving_goal=SUPPORTED_MODELS,
        batch=BATCH_MODELS,
        bounds=frozenset({"total_duration"}),
    ),
    summary="minimum energy with both inputs polynomial over the whole duration (Legendre, "
    "KKT; certified global on chains of length 3)",
)
