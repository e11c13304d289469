"""Private: Newton's method on the KKT systems of many reduced problems and starts at once.

The reduced problem of a chain of length 3 (:mod:`._reduced`) is
``minimise |y|**2 + offset`` subject to ``c_i(y) = y^T Q_i y + 2 f_i^T y + kappa_i = 0``;
``Q`` is shared by every problem of one basis, ``f`` and ``kappa`` belong to the problem.
A *row* is one start of one problem: ``(pid, lam, y)``. :func:`newton_rows` iterates every
row at once (stacked linear solves), drops the converged and failed rows from the working
set after every step, and, with ``certify``, stops a whole problem as soon as one of its
rows converges to a point with ``H(lam) >= 0`` (a certified global minimum: no other start
can do better). The scalar planner is the case of one problem.

Each step solves ``[[H, W], [W^T, 0]] (dy, dlam) = -(H y + f(lam), c / 2)`` (``W`` has
columns ``Q_i y + f_i``) through the structure ``H = [[I, B^T], [B, I]]``: one
``(K - k)``-square solve with ``k + 1`` right-hand sides and a ``k x k`` Schur complement.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray

__all__ = [
    "CERTIFICATE_TOL",
    "RowOutcome",
    "best_rows",
    "certifiable",
    "derived",
    "margins",
    "newton_rows",
    "polish_rows",
]

#: Tolerance of the global certificate: ``H(lam) >= -CERTIFICATE_TOL I``. For any feasible
#: ``y``, ``|y|**2 >= |y*|**2 - CERTIFICATE_TOL |y - y*|**2``, and the candidates that
#: matter have ``|y - y*|**2 <= 4 |y*|**2``: a relative loss of at most ``4e-10``.
CERTIFICATE_TOL = 1e-10

#: From this step on, a row whose KKT residual has not fallen below ``STALL_RATIO`` times its
#: value three steps before is dropped (``FAILED``): Newton's method converges
#: quadratically near a root, and such rows, wandering far from one, did not reach the
#: chosen point of any benchmark problem.
STALL_AFTER = 4
STALL_RATIO = 0.5

#: Row status after :func:`newton_rows`.
CONVERGED, EXHAUSTED, FAILED, STOPPED = 0, 1, 2, 3

#: Matrices derived from ``Q``, keyed by ``id(Q)`` (the cached ``Q`` of
#: ``_reduced._quadratic_part`` is shared by every problem of one basis size).
_DERIVED: dict[int, tuple[FloatArray, tuple[FloatArray, FloatArray]]] = {}
_PRODUCTS: dict[int, tuple[FloatArray, FloatArray]] = {}

#: Signs of the adjugate of a 2 x 2 matrix ``[[a, b], [c, d]] -> [[d, -b], [-c, a]]``.
_ADJUGATE_SIGNS = np.array([[1.0, -1.0], [-1.0, 1.0]])


def derived(Q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``[Q_0 | Q_1 | ...]`` (n, k n) and the blocks ``B_i = Q_i[m:, :m]`` flattened (k, m*m).

    ``B = sum lam_i B_i`` (one product ``lam @ B_flat``) is the lower-left block of ``H(lam)``.
    """
    hit = _DERIVED.get(id(Q))
    if hit is not None and hit[0] is Q:
        return hit[1]
    m = Q.shape[1] // 2
    out = (np.concatenate(list(Q), axis=1), np.stack([Qi[m:, :m].ravel() for Qi in Q]))
    if len(_DERIVED) >= 32:
        _DERIVED.clear()
    _DERIVED[id(Q)] = (Q, out)
    return out


def _products(Q: FloatArray) -> FloatArray:
    """The products ``B_i^T B_j`` flattened (k*k, m*m): ``B^T B = (lam_i lam_j) @ products``."""
    hit = _PRODUCTS.get(id(Q))
    if hit is not None and hit[0] is Q:
        return hit[1]
    m = Q.shape[1] // 2
    blocks = [Qi[m:, :m] for Qi in Q]
    out = np.stack([(bi.T @ bj).ravel() for bi in blocks for bj in blocks])
    if len(_PRODUCTS) >= 32:
        _PRODUCTS.clear()
    _PRODUCTS[id(Q)] = (Q, out)
    return out


def solve_stacked(A: FloatArray, rhs: FloatArray) -> FloatArray:
    """Stacked ``A x = rhs`` (``rhs`` of shape ``(S, k, r)``); singular rows give NaN."""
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


def _schur_solve(G: FloatArray, rhs: FloatArray) -> FloatArray:
    """Stacked ``G x = rhs`` for small ``G`` (S, k, k): division, the 2 x 2 adjugate, or LU."""
    k = G.shape[1]
    if k == 1:
        return np.asarray(rhs / G[:, :, 0], dtype=np.float64)
    if k == 2:
        det = G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] * G[:, 1, 0]
        adj = G[:, ::-1, ::-1] * _ADJUGATE_SIGNS
        return np.asarray((adj @ rhs[:, :, None])[:, :, 0] / det[:, None], dtype=np.float64)
    return solve_stacked(G, rhs[:, :, None])[:, :, 0]


def margins(Q: FloatArray, lam: FloatArray) -> FloatArray:
    """Least eigenvalues ``1 - sigma_max(B(lam))`` of ``H(lam)`` for multipliers (S, k): (S,)."""
    m = Q.shape[1] // 2
    B = (np.asarray(lam, dtype=np.float64) @ derived(Q)[1]).reshape(-1, m, m)
    top = np.linalg.eigvalsh(B.transpose(0, 2, 1) @ B)[:, -1]
    return np.asarray(1.0 - np.sqrt(np.maximum(top, 0.0)), dtype=np.float64)


def certifiable(Q: FloatArray, lam: FloatArray) -> np.ndarray:
    """Whether ``H(lam) >= -CERTIFICATE_TOL I`` for multipliers (S, k): (S,) bool, as
    ``margins(Q, lam) >= -CERTIFICATE_TOL``.

    ``sigma_max(B)**2`` lies between the largest squared column norm of ``B`` and its squared
    Frobenius norm; only the rows these do not decide (by a margin far above rounding) need
    the eigenvalues.
    """
    m = Q.shape[1] // 2
    B = (np.asarray(lam, dtype=np.float64) @ derived(Q)[1]).reshape(-1, m, m)
    col2 = np.square(B).sum(axis=1)  # (S, m) squared column norms
    limit = (1.0 + CERTIFICATE_TOL) ** 2
    out = col2.sum(axis=1) <= limit * (1.0 - 1e-9)
    open_ = ~out & (col2.max(axis=1) <= limit * (1.0 + 1e-9))
    if open_.any():
        out[open_] = margins(Q, lam[open_]) >= -CERTIFICATE_TOL
    return out


@dataclass(frozen=True, eq=False)
class RowOutcome:
    """Rows after :func:`newton_rows`.

    Attributes
    ----------
    y : ndarray, shape (R, n)
    lam : ndarray, shape (R, k)
    status : ndarray of int, shape (R,)
        ``CONVERGED``, ``EXHAUSTED`` (budget spent, still iterating: may be continued),
        ``FAILED`` (non-finite or exploding step) or ``STOPPED`` (its problem was certified
        by another row).
    certified : ndarray of bool, shape (R,)
        Converged rows with ``H(lam) >= -CERTIFICATE_TOL``.
    stopped : ndarray of bool, shape (n_problems,)
        Problems that have a certified row.
    """

    y: FloatArray
    lam: FloatArray
    status: np.ndarray
    certified: np.ndarray
    stopped: np.ndarray


def newton_rows(
    Q: FloatArray,
    f: FloatArray,
    kappa: FloatArray,
    pid: np.ndarray,
    lam: FloatArray,
    y: FloatArray,
    *,
    max_iter: int,
    rtol: float,
    certify: bool,
    n_problems: int,
    budget: np.ndarray | None = None,
) -> RowOutcome:
    """Newton's method from every row at once (module docstring).

    Parameters
    ----------
    Q : ndarray, shape (k, n, n)
    f : ndarray, shape (N, k, n), and kappa : ndarray, shape (N, k)
        The problems' linear and constant terms.
    pid : ndarray of int, shape (R,)
        Problem of each row.
    lam, y : ndarray, shape (R, k) and (R, n)
        Starts.
    max_iter : int
        Newton steps per row.
    rtol : float
        A row has converged when every KKT residual is below
        ``rtol * (1 + max abs(kappa) + |y|**2)``.
    certify : bool
        Stop a problem at its first converged row with ``H(lam) >= 0``.
    n_problems : int
        ``N``.
    budget : ndarray of int, shape (R,), optional
        Newton steps of each row (at most ``max_iter``); default ``max_iter`` for all.
    """
    R = pid.shape[0]
    n = Q.shape[1]
    m, n_con = n // 2, Q.shape[0]
    Qcat, Bflat = derived(Q)
    BTBflat = _products(Q)
    eye = np.eye(m).ravel()
    out_y = np.array(y, dtype=np.float64)
    out_lam = np.array(lam, dtype=np.float64)
    status = np.full(R, EXHAUSTED)
    certified = np.zeros(R, dtype=bool)
    stopped = np.zeros(n_problems, dtype=bool)
    scale_p = 1.0 + np.abs(kappa).max(axis=1)
    # Working set, compacted once per step: rows, problems and budgets; y, lam; f, kappa / 2.
    rows, pw = np.arange(R), pid
    bw = np.full(R, max_iter + 1) if budget is None else np.asarray(budget)
    yw, lw, fw, khw, scw = out_y.copy(), out_lam.copy(), f[pid], 0.5 * kappa[pid], scale_p[pid]
    hist = np.full((R, 3), np.inf)  # ring buffer of the last three residuals
    bad = None  # rows whose last step was not finite
    with np.errstate(all="ignore"):
        for it in range(max_iter + 1):
            S = rows.shape[0]
            # WR = [Q_0 y + f_0, .., Q_{k-1} y + f_{k-1}, y + sum lam_i (Q_i y + f_i)]
            WR = np.empty((S, n_con + 1, n))
            W = WR[:, :n_con]
            np.add((yw @ Qcat).reshape(S, n_con, n), fw, out=W)
            r = WR[:, n_con]
            np.add(yw, (lw[:, None, :] @ W)[:, 0], out=r)
            # c_i / 2, so that the KKT matrix is symmetric.
            c = 0.5 * ((W + fw) @ yw[:, :, None])[:, :, 0] + khw
            err = np.maximum(np.abs(r).max(axis=1), np.abs(c).max(axis=1))
            done = err <= rtol * (scw + np.square(yw).sum(axis=1))
            drop = bw <= it  # budget spent: stays EXHAUSTED
            if bad is not None:
                status[rows[bad]] = FAILED
                drop |= bad
            done &= ~drop
            if it >= STALL_AFTER:
                # Not converging: the residual has not halved in the last three steps.
                stall = ~done & ~drop & (err > STALL_RATIO * hist[:, it % 3])
                status[rows[stall]] = FAILED
                drop |= stall
            hist[:, it % 3] = err
            if done.any():
                hit = rows[done]
                status[hit] = CONVERGED
                if certify:
                    ok = certifiable(Q, lw[done])
                    certified[hit] = ok
                    stopped[pw[done][ok]] = True
                drop |= done | stopped[pw]
            last = it == max_iter
            if last:
                drop[:] = True
            if drop.any():
                out_y[rows[drop]], out_lam[rows[drop]] = yw[drop], lw[drop]
                keep = ~drop
                rows, pw, bw, hist = rows[keep], pw[keep], bw[keep], hist[keep]
                yw, lw, fw, khw, scw = yw[keep], lw[keep], fw[keep], khw[keep], scw[keep]
                WR, c = WR[keep], c[keep]
                S = rows.shape[0]
            if last or S == 0:
                break
            W = WR[:, :n_con]
            B = (lw @ Bflat).reshape(S, m, m)
            A = (eye - (lw[:, :, None] * lw[:, None, :]).reshape(S, -1) @ BTBflat).reshape(S, m, m)
            Rhs = WR.transpose(0, 2, 1)  # (S, n, k + 1)
            u, v = Rhs[:, :m], Rhs[:, m:]
            X = np.empty((S, n, n_con + 1))  # H^-1 [w_0, .., w_{k-1}, r]
            p = X[:, :m] = solve_stacked(A, u - B.transpose(0, 2, 1) @ v)
            np.subtract(v, B @ p, out=X[:, m:])
            G = W @ X  # (S, k, k + 1): W^T H^-1 [W, r]
            d = _schur_solve(G[:, :, :n_con], c - G[:, :, n_con])
            yw = yw - X[:, :, n_con] - (X[:, :, :n_con] @ d[:, :, None])[:, :, 0]
            lw = lw + d
            bad = ~(np.isfinite(d.sum(axis=1)) & (np.square(yw).sum(axis=1) <= 1e12 * scw))
            if not bad.any():
                bad = None
    status[(status != CONVERGED) & stopped[pid]] = STOPPED
    return RowOutcome(out_y, out_lam, status, certified, stopped)


def best_rows(
    pid: np.ndarray, objective: FloatArray, valid: np.ndarray, n_problems: int
) -> np.ndarray:
    """Index of the valid row of least objective of each problem (``-1`` where none)."""
    out = np.full(n_problems, -1)
    idx = np.flatnonzero(valid)
    if idx.size:
        order = idx[np.lexsort((objective[idx], pid[idx]))]
        first = np.ones(order.size, dtype=bool)
        first[1:] = pid[order[1:]] != pid[order[:-1]]
        out[pid[order[first]]] = order[first]
    return out


def kkt_residuals(
    Q: FloatArray, f: FloatArray, kappa: FloatArray, y: FloatArray, lam: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``W`` (S, k, n), the residuals ``(y + lam W, c / 2)`` (S, n + k), and the metric
    ``max(abs stationarity, abs c)`` (S,), for one row per problem."""
    S, n = y.shape
    Qcat = derived(Q)[0]
    W = (y @ Qcat).reshape(S, Q.shape[0], n) + f
    F = np.concatenate(
        [y + (lam[:, None, :] @ W)[:, 0], 0.5 * (((W + f) @ y[:, :, None])[:, :, 0] + kappa)],
        axis=1,
    )
    metric = np.maximum(np.abs(F[:, :n]).max(axis=1), 2.0 * np.abs(F[:, n:]).max(axis=1))
    return W, F, metric


def polish_rows(
    Q: FloatArray,
    f: FloatArray,
    kappa: FloatArray,
    y: FloatArray,
    lam: FloatArray,
    *,
    n_steps: int = 3,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Up to ``n_steps`` full Newton steps on one KKT point per problem, each kept while it
    lowers the residual metric; stops where the residual is at rounding level (``1e-15``
    relative to ``1 + max abs(kappa) + |y|**2``).

    Returns
    -------
    y, lam, residual : ndarray, shapes (S, n), (S, k), (S,)
    """
    y, lam = np.array(y, dtype=np.float64), np.array(lam, dtype=np.float64)
    n = y.shape[1]
    n_con = Q.shape[0]
    W, F, best = kkt_residuals(Q, f, kappa, y, lam)
    floor = 1e-15 * (1.0 + np.abs(kappa).max(axis=1) + np.square(y).sum(axis=1))
    active = best > floor
    with np.errstate(all="ignore"):
        for _ in range(n_steps):
            idx = np.flatnonzero(active)
            if idx.size == 0:
                break
            J = np.zeros((idx.size, n + n_con, n + n_con))
            J[:, :n, :n] = np.eye(n) + (lam[idx] @ Q.reshape(n_con, n * n)).reshape(-1, n, n)
            J[:, :n, n:] = W[idx].transpose(0, 2, 1)
            J[:, n:, :n] = W[idx]
            step = solve_stacked(J, -F[idx][:, :, None])[:, :, 0]
            y_new, lam_new = y[idx] + step[:, :n], lam[idx] + step[:, n:]
            W_new, F_new, res = kkt_residuals(Q, f[idx], kappa[idx], y_new, lam_new)
            better = res < best[idx]
            sel = idx[better]
            y[sel], lam[sel], W[sel], F[sel], best[sel] = (
                y_new[better],
                lam_new[better],
                W_new[better],
                F_new[better],
                res[better],
            )
            active[idx[~better]] = False
            active &= best > floor
    return y, lam, best
