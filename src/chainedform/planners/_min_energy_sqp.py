"""Private: the minimum-energy solver of chains of length >= 4 (a local optimum, no certificate).

The problem (:mod:`._min_energy_chain`) is ``minimise |y|**2 + offset`` subject to
``c(y) = 0`` with ``c`` polynomial of degree up to ``n - 1`` in the free coefficients
``y``. KKT points solve ``y + J(y)^T lam = 0``, ``c(y) = 0`` (multipliers of
``|y|**2 / 2``). :func:`solve_chain` runs a trust-region SQP with the exact Hessian of the
Lagrangian (the composite step of Byrd and Omojokun: a normal step towards the linearised
constraints, a tangential step on the quadratic model in their null space, both solved
exactly through SVD and eigendecompositions, since the dimensions are small), vectorised
over deterministic starts (:func:`chain_starts`). Near a local minimum the steps are
Newton steps on the KKT system (quadratic convergence); each converged point is checked
for the second-order condition (the Hessian of the Lagrangian positive semidefinite on the
null space of ``J``: a local minimum).

The least energy among the converged points is returned; nothing certifies that it is
the global minimum. Newton's method alone (or an SQP with a line search) fails from
most starts here: near small inputs the linearised constraints demand steps far larger
than the region where they hold, which the trust region bounds. On chains of length 5
and 6 the optimum lies at coefficients ~100 times those of the first three coordinates'
optimum, and from small starts even the trust-region SQP stalls at a stationary point of
``|c|``; :func:`feasible_points` (Levenberg-Marquardt on ``|c|**2`` from wide starts)
finds points of the constraint set first, and the SQP starts from those.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._min_energy_chain import ChainProblem
from ._min_energy_newton import solve_stacked

__all__ = ["ChainResult", "chain_starts", "feasible_points", "solve_chain"]

#: Iterations of the SQP.
SQP_ITERATIONS = 120

#: Iterations of the Levenberg-Marquardt search for feasible points (:func:`feasible_points`).
FEASIBLE_ITERATIONS = 150

#: A point is feasible for :func:`feasible_points` when ``|c|`` is below this times
#: ``1 + max abs c(0)``; the SQP then polishes it to :data:`KKT_RTOL`.
FEASIBLE_RTOL = 1e-8

#: Iterations after which a point of :func:`feasible_points` must have lowered ``|c|**2`` by
#: a fifth to go on.
FEASIBLE_WINDOW = 10


#: A point has converged when ``|c|`` and the projected gradient are below this times
#: ``1 + max abs c(0) + |y|**2``.
KKT_RTOL = 1e-12

#: A converged point also has ``|c|`` below this times ``1 + max abs c(0)`` (the problem's
#: size in the scaled units: a tenth of the end tolerance every plan is checked against).
END_CONDITION_RTOL = 1e-10

#: Tolerance of the second-order check (relative to the identity part of the Hessian).
SECOND_ORDER_TOL = 1e-8


@dataclass(frozen=True, eq=False)
class ChainResult:
    """Outcome of :func:`solve_chain`.

    Attributes
    ----------
    y : ndarray, shape (n,)
        Free coefficients of the best KKT point found.
    multipliers : ndarray, shape (m,)
        Its multipliers (of ``|y|**2 / 2``).
    objective : float
        ``|y|**2 + offset`` (energy times ``T**(2k - 1)``).
    n_starts, n_converged : int
        Starts tried and starts that reached a KKT point.
    residual : float
        Largest KKT residual at ``y``.
    local_minimum : bool
        The reduced Hessian is positive semidefinite (second-order necessary condition).
    """

    y: FloatArray
    multipliers: FloatArray
    objective: float
    n_starts: int
    n_converged: int
    residual: float
    local_minimum: bool


def _solve(A: FloatArray, b: FloatArray) -> FloatArray:
    """Batched ``A x = b`` (``b`` of shape (S, k)); singular rows give NaN."""
    return solve_stacked(A, b[:, :, None])[:, :, 0]


def chain_starts(problem: ChainProblem, base: ArrayLike | None, count: int = 16) -> FloatArray:
    """Deterministic starts: the origin, ``base`` (if given), then fixed pseudo-random points
    (``count`` in all).

    The points (seed 0) lie at radii ``r0 (0.5, 1, 2)`` around the origin and around
    ``base``; ``r0`` is the size of ``base`` or, without it, of the coefficients that the
    constraint residuals at ``y = 0`` call for (``|c_j(0)|**(1 / (j - 1))`` for ``xi_j``).

    Returns
    -------
    ndarray, shape (S, n)
    """
    n = problem.n_free
    k = problem.model.order
    c0 = np.abs(problem.evaluate(np.zeros((1, n))).c[0]).reshape(-1, k).max(axis=1)
    sizes = [c0[i] ** (1.0 / (i + 2)) for i in range(c0.size)]
    r0 = max(max(sizes), 1e-8 * (1.0 + np.sqrt(problem.offset)))
    pts = [np.zeros(n)]
    if base is not None:
        base = np.asarray(base, dtype=np.float64)
        pts.append(base)
        r0 = max(r0, float(np.linalg.norm(base)))
    rest = count - len(pts)
    rng = np.random.default_rng(0)
    dirs = rng.normal(size=(rest, n))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    radii = r0 * np.array([0.5, 1.0, 2.0])[np.arange(rest) % 3]
    around = np.zeros(n) if base is None else base
    for i in range(rest):
        centre = around if i % 2 == 0 else np.zeros(n)
        pts.append(centre + radii[i] * dirs[i])
    return np.array(pts)


def feasible_points(
    problem: ChainProblem, starts: ArrayLike, *, iterations: int = FEASIBLE_ITERATIONS
) -> FloatArray:
    """Points with ``c(y) = 0`` reached by Levenberg-Marquardt from every start at once.

    Least-norm damped Gauss-Newton steps ``d = -J^T (J J^T + mu I)^-1 c`` on ``|c|**2``
    (``mu`` relative to the trace of ``J J^T``; divided by 3 after a decrease, multiplied by
    4 after a refusal). Feasibility alone is the easy half of the problem: from starts of the
    size the end conditions call for, it reaches the constraint set where the SQP, started
    at the origin or at small coefficients, stalls at a stationary point of ``|c|`` (near
    small inputs the chain's coordinates respond only at high order in the coefficients).

    Returns
    -------
    ndarray, shape (F, n)
        The feasible points (``|c|`` below :data:`FEASIBLE_RTOL` times ``1 + max abs c(0)``),
        by increasing ``|y|``; possibly none.
    """
    y = np.array(starts, dtype=np.float64)
    S, n = y.shape
    tol = FEASIBLE_RTOL * (1.0 + float(np.max(np.abs(problem.evaluate(np.zeros((1, n))).c))))
    mu = np.ones(S)
    vals = problem.evaluate(y, 1)
    c, J = vals.c, vals.J
    assert J is not None
    m = c.shape[1]
    f = np.sum(c * c, axis=1)
    eye = np.eye(m)
    live = np.ones(S, dtype=bool)
    earlier = f.copy()
    with np.errstate(all="ignore"):
        for it in range(iterations):
            if it % FEASIBLE_WINDOW == FEASIBLE_WINDOW - 1:
                # A point whose |c|**2 fell by less than a fifth in the window has stalled (at
                # a stationary point of |c|**2 away from the constraint set).
                live &= f < 0.8 * earlier
                earlier = f.copy()
            run = np.flatnonzero(live & np.isfinite(f) & (f > tol * tol))
            if run.size == 0:
                break
            Jr, cr = J[run], c[run]
            Jt = np.swapaxes(Jr, 1, 2)
            JJ = Jr @ Jt
            damp = mu[run] * np.trace(JJ, axis1=1, axis2=2) / m
            d = -(Jt @ _solve(JJ + damp[:, None, None] * eye, cr)[:, :, None])[:, :, 0]
            trial = y[run] + d
            # The Jacobian at every trial point at once: most steps are taken.
            vals = problem.evaluate(trial, 1)
            assert vals.J is not None
            ft = np.sum(vals.c**2, axis=1)
            good = np.isfinite(ft) & (ft < f[run])
            y[run[good]] = trial[good]
            mu[run] = np.clip(np.where(good, mu[run] / 3.0, mu[run] * 4.0), 1e-12, 1e6)
            moved = run[good]
            c[moved], J[moved], f[moved] = vals.c[good], vals.J[good], ft[good]
    ok = np.isfinite(f) & (f <= tol * tol)
    out = y[ok]
    return np.asarray(out[np.argsort(np.sum(out * out, axis=1))], dtype=np.float64)


def _radius_root(weights: FloatArray, shifts: FloatArray, radius: FloatArray) -> FloatArray:
    """``mu >= 0`` per row with ``sum_i (weights_i / (shifts_i + mu))**2 = radius**2``.

    ``weights`` and ``shifts`` have shape (S, r) with ``shifts > 0`` (the function
    decreases in ``mu``); rows already inside the radius at ``mu = 0`` get 0. Bisection in
    ``log(mu)`` (60 halvings: far below any tolerance that matters here).
    """

    def norm2(mu: FloatArray) -> FloatArray:
        return np.asarray(np.sum((weights / (shifts + mu[:, None])) ** 2, axis=1))

    S = weights.shape[0]
    out = np.zeros(S)
    outside = norm2(np.zeros(S)) > radius**2
    if not outside.any():
        return out
    w, sh, r = weights[outside], shifts[outside], radius[outside]
    lo = np.full(w.shape[0], -60.0)
    hi = np.log(np.maximum(np.abs(w).sum(axis=1) / np.maximum(r, 1e-300), 1e-300)) + 1.0
    hi = np.maximum(hi, lo + 1.0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        big = np.sum((w / (sh + np.exp(mid)[:, None])) ** 2, axis=1) > r**2
        lo = np.where(big, mid, lo)
        hi = np.where(big, hi, mid)
    out[outside] = np.exp(hi)
    return out


def _steps(
    grad: FloatArray, c: FloatArray, J: FloatArray, W: FloatArray, radius: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Composite trust-region steps (Byrd-Omojokun), solved exactly, per point.

    Normal step: least ``|c + J v|`` with ``|v| <= 0.8 radius`` (Levenberg-Marquardt on the
    singular values of ``J``). Tangential step: the exact minimiser of the quadratic model
    ``grad . d + d^T W d / 2`` over ``d = v + Z w`` (``Z`` spans the null space of ``J``) with
    ``|d| <= radius`` (eigenvalues of ``Z^T W Z`` and a root of the radius equation).

    Returns
    -------
    d : ndarray, shape (S, n)
    margin : ndarray, shape (S,)
        Least eigenvalue of ``W`` on the null space of ``J`` (``inf`` if it is trivial).
    projected : ndarray, shape (S,)
        ``max abs Z^T grad``: the projected gradient of the objective (zero at a KKT point).
    """
    S, m, _n = J.shape
    U, sv, Vt = np.linalg.svd(J)  # U (S, m, m), sv (S, m), Vt (S, n, n)
    ct = (np.swapaxes(U, 1, 2) @ c[:, :, None])[:, :, 0]  # U^T c
    tiny = 1e-300
    mu = _radius_root(np.abs(ct) * sv, sv * sv + tiny, 0.8 * radius)
    coef = -sv * ct / (sv * sv + mu[:, None] + tiny)
    v = (np.swapaxes(Vt[:, :m, :], 1, 2) @ coef[:, :, None])[:, :, 0]
    Z = np.swapaxes(Vt[:, m:, :], 1, 2)  # (S, n, n - m)
    if Z.shape[2] == 0:
        return v, np.full(S, np.inf), np.zeros(S)
    Zt = np.swapaxes(Z, 1, 2)
    g = (Zt @ (grad + (W @ v[:, :, None])[:, :, 0])[:, :, None])[:, :, 0]
    B = Zt @ W @ Z
    lam, Q = np.linalg.eigh(B)
    gq = (np.swapaxes(Q, 1, 2) @ g[:, :, None])[:, :, 0]
    floor = np.maximum(0.0, -lam[:, 0]) + 1e-12 * (1.0 + np.abs(lam).max(axis=1))
    rest = np.sqrt(np.maximum(radius**2 - np.sum(v * v, axis=1), 0.0))
    # Interior Newton step where B > 0 and it fits; otherwise the boundary solution.
    shift = np.where(lam[:, 0] > 0.0, 0.0, floor)
    nu = _radius_root(np.abs(gq), lam + shift[:, None], rest) + shift
    wq = -gq / (lam + nu[:, None])
    w = (Q @ wq[:, :, None])[:, :, 0]
    d = v + (Z @ w[:, :, None])[:, :, 0]
    projected = np.abs((Zt @ grad[:, :, None])[:, :, 0]).max(axis=1)
    return d, lam[:, 0], projected


def solve_chain(
    problem: ChainProblem,
    starts: ArrayLike,
    *,
    iterations: int = SQP_ITERATIONS,
) -> ChainResult | None:
    """Trust-region SQP with the exact Hessian from every start at once (module docstring).

    Each iteration evaluates ``c``, ``J`` and the Hessians of the constraints; forms, with
    the least-squares multipliers ``lam = -(J J^T)^-1 J y``, the Hessian
    ``W = I + sum lam_i H(c_i)`` of the Lagrangian; takes the composite step of
    :func:`_steps`; and accepts it by the ratio of actual to predicted reduction of the
    merit ``|y|**2 / 2 + rho |c|``, with a second-order correction (a least-norm
    restoration step) of every refused step; ``rho`` is ``2 |lam| + 1`` (exact for the
    ``l2`` merit). Near a local minimum the
    steps are Newton steps on the KKT system: quadratic convergence. A point has
    converged when ``|c|`` and the projected gradient are below :data:`KKT_RTOL` times
    ``1 + max abs c(0) + |y|**2``, or stalled below ``1e4`` times that (rounding), and
    ``|c|`` is below :data:`END_CONDITION_RTOL` times ``1 + max abs c(0)``.

    Returns
    -------
    ChainResult or None
        The converged point of least energy; ``None`` if no start converged.
    """
    y = np.array(starts, dtype=np.float64)
    S, n = y.shape
    scale0 = 1.0 + float(np.max(np.abs(problem.evaluate(np.zeros((1, n))).c)))
    radius = np.maximum(1.0, np.sqrt(np.sum(y * y, axis=1)))
    best_res = np.full(S, np.inf)
    active = np.ones(S, dtype=bool)
    found: list[tuple[float, FloatArray, FloatArray, float, bool]] = []
    eye = np.eye(n)
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            idx = np.flatnonzero(active)
            if idx.size == 0:
                break
            yi = y[idx]
            vals = problem.evaluate(yi, 2)
            c, J = vals.c, vals.J
            assert J is not None
            Jt = np.swapaxes(J, 1, 2)
            li = -_solve(J @ Jt, (J @ yi[:, :, None])[:, :, 0])
            li = np.where(np.isfinite(li), li, 0.0)
            W = eye + vals.lagrangian_hessian(li)
            d, margin, projected = _steps(yi, c, J, W, radius[idx])
            yy = np.sum(yi * yi, axis=1)
            res = np.maximum(projected, np.abs(c).max(axis=1))
            tol = KKT_RTOL * (scale0 + yy)
            stalled = (res <= 1e4 * tol) & (res >= 0.5 * best_res[idx])
            best_res[idx] = np.minimum(best_res[idx], res)
            # The end conditions themselves must hold to the planner's end tolerance (the
            # gradient part of ``tol`` grows with ``|y|**2``, which alone let a stalled point
            # with a visible end error through on large coefficients).
            feasible = np.abs(c).max(axis=1) <= END_CONDITION_RTOL * scale0
            done = ((res <= tol) | stalled) & feasible
            for pos in np.flatnonzero(done):
                found.append(
                    (
                        float(yy[pos]),
                        yi[pos].copy(),
                        li[pos].copy(),
                        float(res[pos]),
                        bool(margin[pos] >= -SECOND_ORDER_TOL),
                    )
                )
            go = ~done & np.all(np.isfinite(d), axis=1)
            active[idx[~go]] = False
            if not go.any():
                continue
            idx, yi, c, J, W, d = idx[go], yi[go], c[go], J[go], W[go], d[go]
            cn = np.sqrt(np.sum(c * c, axis=1))
            lin = np.sqrt(np.sum((c + (J @ d[:, :, None])[:, :, 0]) ** 2, axis=1))
            quad = np.sum(yi * d, axis=1) + 0.5 * np.sum(d * (W @ d[:, :, None])[:, :, 0], 1)
            drop = cn - lin
            # The l2 merit is exact for rho > |lam|: the penalty follows the multipliers. The
            # usual monotone rule (rho >= quad / (drop / 2)) let rho grow ~1e4 times past
            # |lam| on long chains, after which every tangential step of useful length was
            # refused for the constraints' curvature and the trust region collapsed.
            r = 2.0 * np.sqrt(np.sum(li[go] * li[go], axis=1)) + 1.0
            pred = -quad + r * drop
            trial = yi + d
            ct = problem.evaluate(trial, 0).c
            phi0 = 0.5 * np.sum(yi * yi, axis=1) + r * cn
            phi = 0.5 * np.sum(trial * trial, axis=1) + r * np.sqrt(np.sum(ct * ct, axis=1))
            ratio = (phi0 - phi) / np.maximum(pred, 1e-300)
            good = np.isfinite(ratio) & (ratio >= 0.1)
            # Second-order correction of every refused step (the Maratos effect).
            soc = ~good
            if soc.any():
                Js = J[soc]
                Jts = np.swapaxes(Js, 1, 2)
                corr = -(Jts @ _solve(Js @ Jts, ct[soc])[:, :, None])[:, :, 0]
                t2 = trial[soc] + corr
                c2 = problem.evaluate(t2, 0).c
                phi2 = 0.5 * np.sum(t2 * t2, axis=1) + r[soc] * np.sqrt(np.sum(c2 * c2, axis=1))
                ratio2 = (phi0[soc] - phi2) / np.maximum(pred[soc], 1e-300)
                ok2 = np.isfinite(ratio2) & (ratio2 >= 0.1)
                pos = np.flatnonzero(soc)[ok2]
                trial[pos] = t2[ok2]
                ratio[pos] = ratio2[ok2]
                good[pos] = True
            y[idx[good]] = trial[good]
            step = np.sqrt(np.sum(d * d, axis=1))
            grow = good & (ratio > 0.75) & (step >= 0.8 * radius[idx])
            radius[idx] = np.where(
                ~good,
                0.25 * np.minimum(radius[idx], step),
                np.where(grow, 2.0 * radius[idx], radius[idx]),
            )
            active[idx[radius[idx] < 1e-14 * (1.0 + np.sqrt(yy[go]))]] = False
    if not found:
        return None
    obj, yb, lb, res_b, local = min(found, key=lambda item: item[0])
    return ChainResult(yb, lb, obj + problem.offset, S, len(found), res_b, local)
