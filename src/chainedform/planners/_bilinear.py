"""The KKT multi-start solver of the reduced minimum-energy problem (:mod:`._reduced`).

For a chain of order ``k`` and length 3 the end conditions on ``xi1``, ``xi2`` and
their derivatives fix the first ``k`` coefficients of each input. What remains is,
in the free coefficients ``y = (a_k.., b_k..)`` of dimension ``n = 2 (K - k)``::

    minimise   |y|**2 + offset
    subject to c_i(y) = y^T Q_i y + 2 f_i^T y + kappa_i = 0,   i = 0..k-1  (T**i xi3^(i))

with ``Q_i`` symmetric and indefinite (only the ``a``-``b`` blocks are non-zero).
KKT points solve ``H(lam) y + f(lam) = 0`` and ``c(y) = 0`` with
``H(lam) = I + sum lam_i Q_i`` and ``f(lam) = sum lam_i f_i``: ``n + k``
equations in ``(y, lam)``. The Lagrangian dual (``max_lam min_y``) has a gap
on many problems (e.g. the paper's example: bound 3.605, optimum 3.869),
so the solver runs Newton's method on the KKT system from a fixed,
deterministic set of multiplier starts (each with ``y = -H(lam)^-1 f(lam)``)
and boundary starts (:mod:`._kkt_starts`), vectorised over starts, and keeps
the feasible point of least energy (every feasible point's energy bounds the
optimum from above, so no second-order test is needed to pick among them).
A KKT point with ``H(lam) >= 0`` is a certified global minimum (zero gap,
:func:`certificate_margin`); :func:`solve_kkt` can stop at the first one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._reduced import ReducedProblem, reduce_problem

__all__ = [
    "CERTIFICATE_TOL",
    "KKTResult",
    "ReducedProblem",
    "certificate_margin",
    "kkt_residual",
    "polish",
    "reduce_problem",
    "solve_kkt",
    "stationary_point",
]


#: Matrices derived from ``Q`` for :func:`solve_kkt`, keyed by ``id(Q)`` (the cached ``Q``
#: of ``_reduced._quadratic_part`` is shared by every problem of one basis size).
_DERIVED: dict[int, tuple[FloatArray, tuple[FloatArray, FloatArray]]] = {}

#: Signs of the adjugate of a 2 x 2 matrix ``[[a, b], [c, d]] -> [[d, -b], [-c, a]]``.
_ADJUGATE_SIGNS = np.array([[1.0, -1.0], [-1.0, 1.0]])


def _derived(Q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``[Q_0 | Q_1 | ...]`` (n, k n) and the blocks ``B_i`` flattened (k, m*m).

    ``B = sum lam_i B_i`` (one product ``lam @ B_flat``) is the lower-left
    block of ``H(lam)``.
    """
    hit = _DERIVED.get(id(Q))
    if hit is not None and hit[0] is Q:
        return hit[1]
    m = Q.shape[1] // 2
    out = (
        np.concatenate(list(Q), axis=1),
        np.stack([Qi[m:, :m].ravel() for Qi in Q]),
    )
    if len(_DERIVED) >= 32:
        _DERIVED.clear()
    _DERIVED[id(Q)] = (Q, out)
    return out


@dataclass(frozen=True, eq=False)
class KKTResult:
    """Outcome of :func:`solve_kkt`.

    Attributes
    ----------
    y : ndarray, shape (n,)
        Free coefficients of the best feasible KKT point.
    multipliers : ndarray, shape (k,)
    objective : float
        ``|y|**2 + offset`` (energy times ``T**(2k - 1)``).
    n_starts, n_converged : int
        Starts tried and starts that reached a KKT point.
    iterations : int
        Newton iterations of the batch (the slowest start).
    certified : bool
        ``H(multipliers) >= 0`` (to :data:`CERTIFICATE_TOL`): a certified global minimum.
    residual : float
        :func:`kkt_residual` at ``(y, multipliers)`` when known (after :func:`polish`).
    """

    y: FloatArray
    multipliers: FloatArray
    objective: float
    n_starts: int
    n_converged: int
    iterations: int
    certified: bool = False
    residual: float = float("nan")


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


def _schur_solve(G: FloatArray, rhs: FloatArray) -> FloatArray:
    """Batched ``G x = rhs`` for small ``G`` (S, k, k): division, the 2 x 2 adjugate, or LU.

    Singular systems give non-finite rows (dropped by the caller).
    """
    k = G.shape[1]
    if k == 1:
        return np.asarray(rhs / G[:, :, 0], dtype=np.float64)
    if k == 2:
        det = G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] * G[:, 1, 0]
        adj = G[:, ::-1, ::-1] * _ADJUGATE_SIGNS
        return np.asarray((adj @ rhs[:, :, None])[:, :, 0] / det[:, None], dtype=np.float64)
    return _solve_batch(G, rhs[:, :, None])[:, :, 0]


def stationary_point(problem: ReducedProblem, lam: ArrayLike) -> FloatArray:
    """``y = -H(lam)^-1 f(lam)`` for multipliers ``lam`` (S, k); zero where ``H`` is singular."""
    lam = np.asarray(lam, dtype=np.float64)
    m = problem.n_free // 2
    B = (lam @ _derived(problem.Q)[1]).reshape(-1, m, m)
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
    certify: bool = False,
) -> KKTResult | None:
    """Newton's method on the KKT system from every multiplier start at once.

    Each step solves ``[[H, W], [W^T, 0]] (dy, dlam) = -(H y + f, c / 2)``
    (``W`` has columns ``Q_i y + f_i``) through the block structure of
    ``H = [[I, B^T], [B, I]]``: one ``(K - k)``-square solve with ``k + 1``
    right-hand sides and a ``k x k`` Schur complement. Converged starts leave the
    working set.

    Parameters
    ----------
    problem : ReducedProblem
    starts : array_like, shape (S, k)
        Initial multipliers.
    y_starts : array_like, shape (S, n), optional
        Initial free coefficients; default ``-H(lam)^-1 f(lam)``.
    max_iter : int
        Newton iterations per start.
    rtol : float
        A start has converged when every KKT residual is below
        ``rtol * (1 + max abs(kappa) + |y|**2)``.
    certify : bool
        Stop as soon as the best converged point carries the global certificate
        ``H(lam) >= 0`` (:func:`certificate_margin` above ``-CERTIFICATE_TOL``).

    Returns
    -------
    KKTResult or None
        ``None`` if no start converged.
    """
    n = problem.n_free
    m = n // 2
    Q, f = problem.Q, problem.f
    n_con = problem.n_constraints
    # One (n, k n) product gives every Q_i y, one (k, m*m) product the blocks B.
    Qcat, Bflat = _derived(Q)
    eye = np.eye(m)
    kappa_half = 0.5 * problem.kappa
    lam = np.array(starts, dtype=np.float64)
    n_starts = lam.shape[0]
    y = stationary_point(problem, lam) if y_starts is None else np.array(y_starts, dtype=float)
    scale0 = 1.0 + float(np.max(np.abs(problem.kappa)))
    bound = 1e12 * scale0
    # The working set holds the active starts only: a converged start is recorded (if it
    # is the best so far) and dropped, a failed step (non-finite or exploding) drops it.
    n_converged, best_obj, certified = 0, np.inf, False
    best_y, best_lam = y[:0], lam[:0]
    iterations = 0
    with np.errstate(all="ignore"):
        for iterations in range(1, max_iter + 1):  # noqa: B007  (reported below)
            S = lam.shape[0]
            if S == 0:
                break
            W = (y @ Qcat).reshape(S, n_con, n) + f  # rows Q_i y + f_i
            r = y + (lam[:, None, :] @ W)[:, 0]
            # c_i / 2 = (y.(Q_i y + 2 f_i) + kappa_i) / 2, halved: the KKT matrix is symmetric.
            c = 0.5 * ((W + f) @ y[:, :, None])[:, :, 0] + kappa_half
            yy = np.square(y).sum(axis=1)
            err = np.abs(np.concatenate([r, c], axis=1)).max(axis=1)
            done = err <= rtol * (scale0 + yy)
            if done.any():
                n_converged += int(np.count_nonzero(done))
                obj = np.where(done, yy, np.inf)
                k = int(np.argmin(obj))
                if obj[k] < best_obj:
                    best_obj, best_y, best_lam = float(obj[k]), y[k].copy(), lam[k].copy()
                    if certify and certificate_margin(problem, best_lam) >= -CERTIFICATE_TOL:
                        certified = True
                        break
                keep = ~done
                if not keep.any():
                    break
                y, lam, W, r, c = y[keep], lam[keep], W[keep], r[keep], c[keep]
                S = lam.shape[0]
            B = (lam @ Bflat).reshape(S, m, m)
            Bt = B.transpose(0, 2, 1)
            A = eye - Bt @ B
            R = np.concatenate([W, r[:, None, :]], axis=1).transpose(0, 2, 1)  # (S, n, k + 1)
            u, v = R[:, :m], R[:, m:]
            p = _solve_batch(A, u - Bt @ v)
            X = np.concatenate([p, v - B @ p], axis=1)  # H^-1 [w_0, .., w_{k-1}, r]
            G = W @ X  # (S, k, k + 1): W^T H^-1 [W, r]
            # dlam = S^-1 (c/2 - W^T H^-1 r) with the Schur complement S = G[:, :, :k].
            d = _schur_solve(G[:, :, :n_con], c - G[:, :, n_con])
            y = y - X[:, :, n_con] - (X[:, :, :n_con] @ d[:, :, None])[:, :, 0]
            lam = lam + d
            ok = np.isfinite(d.sum(axis=1)) & (np.square(y).sum(axis=1) <= bound)
            if not ok.all():
                y, lam = y[ok], lam[ok]
    if n_converged == 0:
        return None
    return KKTResult(
        best_y,
        best_lam,
        best_obj + problem.offset,
        n_starts,
        n_converged,
        iterations,
        certified,
    )


#: Tolerance of the global certificate: ``H(lam) >= -CERTIFICATE_TOL I``. For any feasible
#: ``y``, ``|y|**2 >= |y*|**2 - CERTIFICATE_TOL |y - y*|**2``, and the candidates that
#: matter have ``|y - y*|**2 <= 4 |y*|**2``: a relative loss of at most ``4e-10``.
CERTIFICATE_TOL = 1e-10


def certificate_margin(problem: ReducedProblem, lam: ArrayLike) -> float:
    """Least eigenvalue of ``H(lam) = [[I, B^T], [B, I]]``, i.e. ``1 - sigma_max(B)``.

    A KKT point ``(y, lam)`` with ``H(lam) >= 0`` is a global minimum: ``y``
    minimises the convex Lagrangian ``L(., lam)``, whose value there equals the
    objective, and ``L(y', lam) = |y'|**2 + offset`` for every feasible ``y'``
    (zero duality gap: the Lagrangian dual bound is attained).
    """
    lam = np.asarray(lam, dtype=np.float64)
    m = problem.n_free // 2
    B = (lam @ _derived(problem.Q)[1]).reshape(m, m)
    return 1.0 - float(np.sqrt(max(0.0, float(np.linalg.eigvalsh(B.T @ B)[-1]))))


def kkt_residual(problem: ReducedProblem, y: ArrayLike, lam: ArrayLike) -> float:
    """``max abs`` of the KKT residuals ``(H(lam) y + f(lam), c(y))`` at one point."""
    y = np.asarray(y, dtype=np.float64)
    lam = np.asarray(lam, dtype=np.float64)
    W = np.einsum("ijk,k->ij", problem.Q, y) + problem.f  # (k, n)
    stationarity = y + lam @ W
    return float(max(np.max(np.abs(stationarity)), np.max(np.abs(problem.residuals(y)))))


def polish(problem: ReducedProblem, result: KKTResult, *, n_steps: int = 3) -> KKTResult:
    """Up to ``n_steps`` more full Newton steps on the chosen KKT point, kept while they help.

    Stops early once the residual is at rounding level (``1e-15`` relative to
    ``1 + max abs(kappa) + |y|**2``), where a further step cannot help.
    """
    y, lam = result.y.copy(), result.multipliers.copy()
    n = y.size
    Q, f, kappa = problem.Q, problem.f, problem.kappa
    Qcat = _derived(Q)[0]
    n_con = problem.n_constraints
    J = np.zeros((n + n_con, n + n_con))

    def residual(y: FloatArray, lam: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        W = (y @ Qcat).reshape(n_con, n) + f
        F = np.concatenate([y + lam @ W, 0.5 * ((W + f) @ y + kappa)])
        # The metric of kkt_residual: c itself, not c / 2.
        return W, F, max(float(np.abs(F[:n]).max()), 2.0 * float(np.abs(F[n:]).max()))

    W, F, best = residual(y, lam)
    floor = 1e-15 * (1.0 + float(np.max(np.abs(kappa))) + float(y @ y))
    for _ in range(n_steps):
        if best <= floor:
            break
        J[:n, :n] = np.eye(n) + (lam @ Q.reshape(n_con, n * n)).reshape(n, n)
        J[:n, n:] = W.T
        J[n:, :n] = W
        try:
            step = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            break
        y_new, lam_new = y + step[:n], lam + step[n:]
        W_new, F_new, res = residual(y_new, lam_new)
        if not res < best:
            break
        y, lam, W, F, best = y_new, lam_new, W_new, F_new, res
    return KKTResult(
        y,
        lam,
        float(y @ y + problem.offset),
        result.n_starts,
        result.n_converged,
        result.iterations,
        result.certified,
        best,
    )
