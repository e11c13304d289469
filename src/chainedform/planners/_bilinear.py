"""The minimum-energy problem in Legendre coefficients, and its KKT multi-start solver.

With the maps of :mod:`._legendre`, the end conditions on ``xi1, xi1', xi2, xi2'``
fix the first two coefficients of each input (``alpha`` and ``e_0`` only touch
indices 0 and 1). What remains is, in the free coefficients
``y = (a_2.., b_2..)`` of dimension ``n = 2 (K - 2)``::

    minimise   |y|**2 + offset
    subject to c_i(y) = y^T Q_i y + 2 f_i^T y + kappa_i = 0,   i = 1, 2  (xi3, xi3')

with ``Q_i`` symmetric and indefinite (only the ``a``-``b`` blocks are non-zero).
KKT points solve ``H(lam) y + f(lam) = 0`` and ``c(y) = 0`` with
``H(lam) = I + sum lam_i Q_i`` and ``f(lam) = sum lam_i f_i``: ``n + 2``
equations in ``(y, lam)``. The Lagrangian dual (``max_lam min_y``) has a gap
on typical problems (e.g. the paper's example: bound 3.605, optimum 3.869),
so the solver runs Newton's method on the KKT system from a fixed,
deterministic set of multiplier starts (each with ``y = -H(lam)^-1 f(lam)``)
and boundary starts (:mod:`._kkt_starts`), vectorised over starts, and keeps
the feasible point of least energy (every feasible point's energy bounds the
optimum from above, so no second-order test is needed to pick among them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._legendre import EndConditionMaps

__all__ = [
    "KKTResult",
    "ReducedProblem",
    "kkt_residual",
    "polish",
    "reduce_problem",
    "solve_kkt",
    "stationary_point",
]


@dataclass(frozen=True, eq=False)
class ReducedProblem:
    """The reduced problem of the module docstring.

    Attributes
    ----------
    Q : ndarray, shape (2, n, n)
    f : ndarray, shape (2, n)
    kappa : ndarray, shape (2,)
    offset : float
        ``|a_01|**2 + |b_01|**2``, energy of the fixed coefficients (times ``T**3``).
    a01, b01 : ndarray, shape (2,)
        Coefficients 0 and 1 of ``a`` and ``b``, fixed by the linear end conditions.
    """

    Q: FloatArray
    f: FloatArray
    kappa: FloatArray
    offset: float
    a01: FloatArray
    b01: FloatArray

    @property
    def n_free(self) -> int:
        """Number ``n`` of free coefficients."""
        return int(self.f.shape[1])

    def coefficients(self, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Full scaled coefficient vectors ``(a, b)``, each shape ``(K,)``, from ``y``."""
        y = np.asarray(y, dtype=np.float64)
        m = self.n_free // 2
        return np.concatenate([self.a01, y[:m]]), np.concatenate([self.b01, y[m:]])

    def residuals(self, y: ArrayLike) -> FloatArray:
        """``(c_1(y), c_2(y))``: errors of ``xi3`` and ``T xi3'`` at the end, shape ``(2,)``."""
        y = np.asarray(y, dtype=np.float64)
        return np.einsum("ijk,j,k->i", self.Q, y, y) + 2.0 * self.f @ y + self.kappa


def reduce_problem(
    maps: EndConditionMaps, z0: ArrayLike, goal: ArrayLike, duration: float
) -> ReducedProblem:
    """Eliminate the linear end conditions from ``z0`` to ``goal`` in time ``duration``.

    Parameters
    ----------
    maps : EndConditionMaps
        Maps for ``K >= 3`` coefficients.
    z0, goal : array_like, shape (6,)
    duration : float
        ``T`` in s.
    """
    x1, x2, x3, v1, v2, v3 = np.asarray(z0, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    T = float(duration)
    alpha, K = maps.alpha, maps.n_coefficients
    m = K - 2
    # alpha = (1/2, -sqrt(3)/6, 0, ...): a_0 from xi1', then a_1 from xi1.
    a0 = T * (g[3] - v1)
    a01 = np.array([a0, (g[0] - x1 - v1 * T - alpha[0] * a0) / alpha[1]])
    b0 = T * (g[4] - v2)
    b01 = np.array([b0, (g[1] - x2 - v2 * T - alpha[0] * b0) / alpha[1]])
    e0 = np.zeros(K)
    e0[0] = 1.0
    rows = (
        (maps.N, x2 * alpha + v2 * T * maps.nu, g[2] - x3 - v3 * T),
        (maps.M, x2 * e0 + v2 * T * maps.mu, T * (g[5] - v3)),
    )
    Q = np.zeros((2, 2 * m, 2 * m))
    f = np.zeros((2, 2 * m))
    kappa = np.zeros(2)
    for i, (B, p, r) in enumerate(rows):
        # c = b^T B a + p . a - r with a = (a01, ya), b = (b01, yb).
        Q[i, :m, m:] = 0.5 * B[2:, 2:].T
        Q[i, m:, :m] = 0.5 * B[2:, 2:]
        f[i, :m] = 0.5 * (B[:2, 2:].T @ b01 + p[2:])
        f[i, m:] = 0.5 * (B[2:, :2] @ a01)
        kappa[i] = b01 @ B[:2, :2] @ a01 + p[:2] @ a01 - r
    return ReducedProblem(Q, f, kappa, float(a01 @ a01 + b01 @ b01), a01, b01)


@dataclass(frozen=True, eq=False)
class KKTResult:
    """Outcome of :func:`solve_kkt`.

    Attributes
    ----------
    y : ndarray, shape (n,)
        Free coefficients of the best feasible KKT point.
    multipliers : ndarray, shape (2,)
    objective : float
        ``|y|**2 + offset`` (energy times ``T**3``).
    n_starts, n_converged : int
        Starts tried and starts that reached a KKT point.
    iterations : int
        Newton iterations of the batch (the slowest start).
    """

    y: FloatArray
    multipliers: FloatArray
    objective: float
    n_starts: int
    n_converged: int
    iterations: int


def _solve_batch(A: FloatArray, rhs: FloatArray) -> FloatArray:
    """Batched ``A x = rhs`` (``rhs`` of shape ``(S, k, r)``); singular rows give NaN."""
    try:
        return np.asarray(np.linalg.solve(A, rhs), dtype=np.float64)
    except np.linalg.LinAlgError:
        out = np.full(rhs.shape, np.nan)
        for i in range(A.shape[0]):
            try:
                out[i] = np.linalg.solve(A[i], rhs[i])
            except np.linalg.LinAlgError:
                pass
        return out


def _solve_h(B: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solve ``[[I, B^T], [B, I]] x = rhs`` for a batch of ``B`` (S, m, m) and ``rhs`` (S, 2m, r).

    With ``x = (p, q)``: ``(I - B^T B) p = u - B^T v`` and ``q = v - B p``.
    """
    m = B.shape[1]
    u, v = rhs[:, :m], rhs[:, m:]
    Bt = B.transpose(0, 2, 1)
    p = _solve_batch(np.eye(m) - Bt @ B, u - Bt @ v)
    return np.concatenate([p, v - B @ p], axis=1)


def stationary_point(problem: ReducedProblem, lam: ArrayLike) -> FloatArray:
    """``y = -H(lam)^-1 f(lam)`` for multipliers ``lam`` (S, 2); zero where ``H`` is singular."""
    lam = np.asarray(lam, dtype=np.float64)
    m = problem.n_free // 2
    B = lam[:, 0, None, None] * problem.Q[0, m:, :m] + lam[:, 1, None, None] * problem.Q[1, m:, :m]
    with np.errstate(all="ignore"):
        y = -_solve_h(B, (lam @ problem.f)[..., None])[..., 0]
    y[~np.all(np.isfinite(y), axis=1)] = 0.0
    return y


def solve_kkt(
    problem: ReducedProblem,
    starts: ArrayLike,
    y_starts: ArrayLike | None = None,
    *,
    max_iter: int = 25,
    rtol: float = 1e-12,
) -> KKTResult | None:
    """Newton's method on the KKT system from every multiplier start at once.

    Each step solves ``[[H, W], [W^T, 0]] (dy, dlam) = -(H y + f, c / 2)``
    (``W`` has columns ``Q_i y + f_i``) through the block structure of
    ``H = [[I, B^T], [B, I]]``: one ``(K - 2)``-square solve with three
    right-hand sides and a 2 x 2 Schur complement.

    Parameters
    ----------
    problem : ReducedProblem
    starts : array_like, shape (S, 2)
        Initial multipliers.
    y_starts : array_like, shape (S, n), optional
        Initial free coefficients; default ``-H(lam)^-1 f(lam)``.
    max_iter : int
        Newton iterations per start.
    rtol : float
        A start has converged when every KKT residual is below
        ``rtol * (1 + max abs(kappa) + |y|**2)``.

    Returns
    -------
    KKTResult or None
        ``None`` if no start converged.
    """
    Q0, Q1 = problem.Q
    f0, f1 = problem.f
    m = problem.n_free // 2
    B0, B1 = Q0[m:, :m], Q1[m:, :m]
    lam = np.array(starts, dtype=np.float64)
    S = lam.shape[0]
    y = stationary_point(problem, lam) if y_starts is None else np.array(y_starts, dtype=float)
    scale0 = 1.0 + float(np.max(np.abs(problem.kappa)))
    active = np.ones(S, dtype=bool)
    converged = np.zeros(S, dtype=bool)
    iterations = 0
    for iterations in range(1, max_iter + 1):  # noqa: B007  (reported below)
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        ya, la = y[idx], lam[idx]
        w0 = ya @ Q0 + f0
        w1 = ya @ Q1 + f1
        l0, l1 = la[:, 0, None], la[:, 1, None]
        r = ya + l0 * w0 + l1 * w1
        # c_i / 2 = (y.(Q_i y + 2 f_i) + kappa_i) / 2; halved so that the KKT matrix is symmetric.
        c0 = 0.5 * (np.einsum("sj,sj->s", ya, w0 + f0) + problem.kappa[0])
        c1 = 0.5 * (np.einsum("sj,sj->s", ya, w1 + f1) + problem.kappa[1])
        tol = rtol * (scale0 + np.einsum("sj,sj->s", ya, ya))
        err = np.maximum(np.max(np.abs(r), axis=1), np.maximum(np.abs(c0), np.abs(c1)))
        done = err <= tol
        if np.any(done):
            converged[idx[done]] = True
            active[idx[done]] = False
            keep = ~done
            if not np.any(keep):
                break
            idx, ya, la, r = idx[keep], ya[keep], la[keep], r[keep]
            w0, w1, c0, c1 = w0[keep], w1[keep], c0[keep], c1[keep]
        B = la[:, 0, None, None] * B0 + la[:, 1, None, None] * B1
        with np.errstate(all="ignore"):
            X = _solve_h(B, np.stack([w0, w1, r], axis=-1))  # H^-1 [w0, w1, r]
        # Schur complement S2 = W^T H^-1 W (2 x 2), inverted explicitly.
        s00 = np.einsum("sj,sj->s", w0, X[:, :, 0])
        s01 = np.einsum("sj,sj->s", w0, X[:, :, 1])
        s11 = np.einsum("sj,sj->s", w1, X[:, :, 1])
        g0 = c0 - np.einsum("sj,sj->s", w0, X[:, :, 2])
        g1 = c1 - np.einsum("sj,sj->s", w1, X[:, :, 2])
        det = s00 * s11 - s01 * s01
        with np.errstate(all="ignore"):
            d0 = (s11 * g0 - s01 * g1) / det
            d1 = (s00 * g1 - s01 * g0) / det
            dy = -X[:, :, 2] - X[:, :, 0] * d0[:, None] - X[:, :, 1] * d1[:, None]
            y_new = ya + dy
            bad = ~(np.all(np.isfinite(dy), axis=1) & np.isfinite(d0) & np.isfinite(d1))
            bad |= ~(np.einsum("sj,sj->s", y_new, y_new) <= 1e12 * scale0)
        y[idx] = np.where(bad[:, None], ya, y_new)
        lam[idx] = np.where(bad[:, None], la, la + np.stack([d0, d1], axis=1))
        active[idx[bad]] = False
    if not np.any(converged):
        return None
    objective = np.einsum("sj,sj->s", y, y) + problem.offset
    objective[~converged] = np.inf
    best = int(np.argmin(objective))
    return KKTResult(
        y[best].copy(),
        lam[best].copy(),
        float(objective[best]),
        S,
        int(np.count_nonzero(converged)),
        iterations,
    )


def kkt_residual(problem: ReducedProblem, y: ArrayLike, lam: ArrayLike) -> float:
    """``max abs`` of the KKT residuals ``(H(lam) y + f(lam), c(y))`` at one point."""
    y = np.asarray(y, dtype=np.float64)
    lam = np.asarray(lam, dtype=np.float64)
    W = np.einsum("ijk,k->ij", problem.Q, y) + problem.f  # (2, n)
    stationarity = y + lam @ W
    return float(max(np.max(np.abs(stationarity)), np.max(np.abs(problem.residuals(y)))))


def polish(problem: ReducedProblem, result: KKTResult, *, n_steps: int = 3) -> KKTResult:
    """Up to ``n_steps`` more full Newton steps on the chosen KKT point, kept while they help."""
    y, lam = result.y.copy(), result.multipliers.copy()
    n = y.size
    best = kkt_residual(problem, y, lam)
    for _ in range(n_steps):
        if best == 0.0:
            break
        W = (np.einsum("ijk,k->ij", problem.Q, y) + problem.f).T  # (n, 2)
        J = np.zeros((n + 2, n + 2))
        J[:n, :n] = np.eye(n) + np.tensordot(lam, problem.Q, axes=1)
        J[:n, n:] = W
        J[n:, :n] = W.T
        F = np.concatenate([y + W @ lam, 0.5 * problem.residuals(y)])
        try:
            step = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            break
        y_new, lam_new = y + step[:n], lam + step[n:]
        res = kkt_residual(problem, y_new, lam_new)
        if not res < best:
            break
        y, lam, best = y_new, lam_new, res
    return KKTResult(
        y,
        lam,
        float(y @ y + problem.offset),
        result.n_starts,
        result.n_converged,
        result.iterations,
    )
