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
_PRODUCTS: dict[int, tuple[FloatArray, tuple[FloatArray, FloatArray]]] = {}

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


def _products(Q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The transposed blocks ``B_i^T`` flattened (k, m*m) and the products ``B_i^T B_j``
    flattened (k*k, m*m): ``B^T = lam @ first``, ``B^T B = (lam_i lam_j) @ second``."""
    hit = _PRODUCTS.get(id(Q))
    if hit is not None and hit[0] is Q:
        return hit[1]
    m = Q.shape[1] // 2
    blocks = [Qi[m:, :m] for Qi in Q]
    out = (
        np.stack([b.T.ravel() for b in blocks]),
        np.stack([(bi.T @ bj).ravel() for bi in blocks for bj in blocks]),
    )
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
    BTflat, BTBflat = _products(Q)
    eye = np.eye(m).ravel()
    out_y = np.array(y, dtype=np.float64)
    out_lam = np.array(lam, dtype=np.float64)
    status = np.full(R, EXHAUSTED)
    certified = np.zeros(R, dtype=bool)
    stopped = np.zeros(n_problems, dtype=bool)
    scale_p = 1.0 + np.abs(kappa).max(axis=1)
    rows = np.arange(R)
    yw, lw, fw = out_y.copy(), out_lam.copy(), f[pid]
    khw, scw, pw = 0.5 * kappa[pid], scale_p[pid], pid
    bw = None if budget is None else np.asarray(budget)
    hist = np.full((R, 3), np.inf)
    with np.errstate(all="ignore"):
        for it in range(max_iter + 1):
            if bw is not None and it and (bw <= it).any():
                spent = bw <= it
                out_y[rows[spent]], out_lam[rows[spent]] = yw[spent], lw[spent]
                keep = ~spent
                rows, pw, bw, hist = rows[keep], pw[keep], bw[keep], hist[keep]
                yw, lw, fw, khw, scw = yw[keep], lw[keep], fw[keep], khw[keep], scw[keep]
            S = rows.shape[0]
            if S == 0:
                break
            W = (yw @ Qcat).reshape(S, n_con, n) + fw  # rows Q_i y + f_i
            r = yw + (lw[:, None, :] @ W)[:, 0]
            # c_i / 2, so that the KKT matrix is symmetric.
            c = 0.5 * ((W + fw) @ yw[:, :, None])[:, :, 0] + khw
            yy = np.square(yw).sum(axis=1)
            err = np.abs(np.concatenate([r, c], axis=1)).max(axis=1)
            done = err <= rtol * (scw + yy)
            if it >= STALL_AFTER:
                # Not converging: the residual has not halved in the last three steps.
                stall = ~done & (err > STALL_RATIO * hist[:, 0])
                if stall.any():
                    status[rows[stall]] = FAILED
                    out_y[rows[stall]], out_lam[rows[stall]] = yw[stall], lw[stall]
            else:
                stall = None
            hist = np.concatenate([hist[:, 1:], err[:, None]], axis=1)
            if stall is not None and stall.any():
                go = ~stall
                rows, yw, lw, fw, khw, scw, pw = (a[go] for a in (rows, yw, lw, fw, khw, scw, pw))
                hist, W, r, c, done, yy = hist[go], W[go], r[go], c[go], done[go], yy[go]
                if bw is not None:
                    bw = bw[go]
                S = rows.shape[0]
                if S == 0:
                    break
            if done.any():
                hit = rows[done]
                status[hit] = CONVERGED
                out_y[hit], out_lam[hit] = yw[done], lw[done]
                if certify:
                    ok = margins(Q, lw[done]) >= -CERTIFICATE_TOL
                    certified[hit] = ok
                    stopped[pw[done][ok]] = True
                keep = ~done & ~stopped[pw]
                rows, yw, lw, fw, khw, scw, pw = (a[keep] for a in (rows, yw, lw, fw, khw, scw, pw))
                hist = hist[keep]
                W, r, c = W[keep], r[keep], c[keep]
                if bw is not None:
                    bw = bw[keep]
                S = rows.shape[0]
                if S == 0:
                    break
            if it == max_iter:
                break
            B = (lw @ Bflat).reshape(S, m, m)
            Bt = (lw @ BTflat).reshape(S, m, m)
            A = (eye - (lw[:, :, None] * lw[:, None, :]).reshape(S, -1) @ BTBflat).reshape(S, m, m)
            Rhs = np.concatenate([W, r[:, None, :]], axis=1).transpose(0, 2, 1)  # (S, n, k+1)
            u, v = Rhs[:, :m], Rhs[:, m:]
            X = np.empty((S, n, n_con + 1))  # H^-1 [w_0, .., w_{k-1}, r]
            p = X[:, :m] = solve_stacked(A, u - Bt @ v)
            np.subtract(v, B @ p, out=X[:, m:])
            G = W @ X  # (S, k, k + 1): W^T H^-1 [W, r]
            d = _schur_solve(G[:, :, :n_con], c - G[:, :, n_con])
            yw = yw - X[:, :, n_con] - (X[:, :, :n_con] @ d[:, :, None])[:, :, 0]
            lw = lw + d
            ok = np.isfinite(d.sum(axis=1)) & (np.square(yw).sum(axis=1) <= 1e12 * scw)
            if not ok.all():
                status[rows[~ok]] = FAILED
                rows, yw, lw, fw, khw, scw, pw = (a[ok] for a in (rows, yw, lw, fw, khw, scw, pw))
                hist = hist[ok]
                if bw is not None:
                    bw = bw[ok]
    if rows.shape[0]:
        out_y[rows], out_lam[rows] = yw, lw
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
