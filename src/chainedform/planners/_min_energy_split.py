"""Private: a tighter lower bound for chains of length 3, by splitting one direction's range.

Where the chosen KKT point ``(y*, lam*)`` has ``H(lam*)`` indefinite the Lagrangian dual
(:mod:`._min_energy_bound`) leaves a gap: the Lagrangian is concave along the eigenvector
``e`` of the least eigenvalue of ``H(lam*)``. Every feasible point that could beat the plan
has ``|y| < |y*| = R``, so ``t = e . y`` lies in ``[-R, R]``. Split that range into pieces
``[l, u]``; on a piece the product ``(t - l)(t - u)`` is at most 0 and ``|y|**2 - R**2``
is negative, so for ``mu, nu >= 0``

    L_piece(y) = |y|**2 + offset + sum_i lam_i c_i(y) + mu (t - l)(t - u) + nu (|y|**2 - R**2)

is at most the energy of every feasible point of the piece, and its minimum over ``y``,
``d(lam, mu, nu)``, bounds the piece from below (``mu e e^T`` convexifies ``H`` along
``e``: the smaller the piece, the tighter the bound). The bound of the problem is the least
piece bound (or the plan's own energy, if every piece bounds above it).

The piece duals are maximised as the semidefinite programme ``max s`` subject to
``M(z) = [[H, g], [g^T, c - s]] >= 0`` (``z = (lam, mu, nu, s)``; ``H``, ``g``, ``c`` affine
in ``z``; ``M >= 0`` is ``s <= d``) by a barrier method: damped Newton steps on
``-s / tau - log det M - log mu - log nu - log(s_max - s) - log(Z**2 - |lam, mu, nu|**2)``
(a self-concordant function, so damped steps keep every iterate strictly feasible) for a
fixed schedule of ``tau`` and step counts, every piece of every problem at once (the same
arithmetic for a problem alone and in a batch). The caps ``s_max`` and ``Z`` keep pieces
without feasible points (whose dual is unbounded) finite. The bound reported for a piece is
``d`` at the final multipliers, computed from the eigenvalues of ``H`` and lowered by a
rounding allowance proportional to its condition number: it is a valid bound however far
the iteration got; the schedule only decides how tight it is.
"""

from __future__ import annotations

import numpy as np

from .._validation import FloatArray

__all__ = ["SPLIT_PIECES", "split_bound"]

#: Equal pieces of the range of ``t = e . y`` in the first round.
SPLIT_PIECES = 16
#: Refinement rounds; each splits the ``REFINE_WORST`` pieces of least bound in
#: ``REFINE_SPLIT``.
REFINE_ROUNDS = 3
REFINE_WORST = 4
REFINE_SPLIT = 4

#: Barrier weights ``tau`` (in units of ``R**2``) and the Newton steps taken at each.
_SCHEDULE = ((1.0, 8), (1e-2, 6), (1e-4, 6), (1e-6, 5), (1e-8, 5))
#: Cap of ``s`` (units of ``R**2``): a piece bound above 1 prunes the piece anyway.
_S_MAX = 1.0 + 1e-6
#: Radius of the ball that holds the multipliers ``(lam, mu, nu)``.
_Z_RADIUS = 1e5
#: Problems per chunk (each row holds ``(k + 3) (n + 1)**2`` numbers per piece).
_CHUNK = 32


def split_bound(
    Q: FloatArray,
    f: FloatArray,
    kappa: FloatArray,
    offset: FloatArray,
    y: FloatArray,
    lam: FloatArray,
    *,
    pieces: int = SPLIT_PIECES,
    rounds: int = REFINE_ROUNDS,
) -> FloatArray:
    """Lower bound on ``|y|**2 + offset`` over the feasible set, per problem (module docstring).

    Parameters
    ----------
    Q : ndarray, shape (k, n, n)
        The quadratic parts of the constraints (shared).
    f : ndarray, shape (N, k, n), kappa : ndarray, shape (N, k), offset : ndarray, shape (N,)
        The problems' linear and constant terms.
    y, lam : ndarray, shape (N, n) and (N, k)
        The chosen feasible point of each problem and its KKT multipliers.
    pieces : int
        Equal pieces of the range of ``t`` in the first round.
    rounds : int
        Refinements: each splits the ``REFINE_WORST`` pieces of least bound into
        ``REFINE_SPLIT`` equal parts.

    Returns
    -------
    ndarray, shape (N,)
        At most ``|y|**2 + offset``; ``-inf`` where a piece gave no finite bound.
    """
    N = y.shape[0]
    out = np.empty(N)
    for lo in range(0, N, _CHUNK):
        j = slice(lo, lo + _CHUNK)
        out[j] = _chunk(Q, f[j], kappa[j], offset[j], y[j], lam[j], pieces, rounds)
    return out


def _chunk(
    Q: FloatArray,
    f: FloatArray,
    kappa: FloatArray,
    offset: FloatArray,
    y: FloatArray,
    lam: FloatArray,
    pieces: int,
    rounds: int,
) -> FloatArray:
    n = Q.shape[1]
    N = y.shape[0]
    yy = np.square(y).sum(axis=1)
    r2 = yy * (1.0 + 1e-12)  # R**2, rounded up
    objective = yy + offset
    safe = np.where(r2 > 0.0, r2, 1.0)
    # In units of R: y = R yh, so |yh| <= 1, and the constraints divided by R**2.
    fn = f / np.sqrt(safe)[:, None, None]
    kn = kappa / safe[:, None]
    # the direction of least curvature of the Lagrangian at the chosen point, signed so
    # that e . y >= 0: eigenvectors come with either sign, and rounding must not mirror the
    # pieces (a problem alone and in a batch refine the same ones)
    e = np.linalg.eigh(np.eye(n) + np.tensordot(lam, Q, axes=1))[1][:, :, 0]  # (N, n)
    e *= np.where(np.einsum("pa,pa->p", e, y) < 0.0, -1.0, 1.0)[:, None]
    edges = np.linspace(-1.0, 1.0, pieces + 1)
    lo_t = np.tile(edges[:-1], (N, 1))
    hi_t = np.tile(edges[1:], (N, 1))
    bound = _piece_bounds(Q, fn, kn, e, lo_t, hi_t)
    parts = np.arange(REFINE_SPLIT) / REFINE_SPLIT
    for _ in range(rounds):
        # the pieces of least bound, compared to 1e-7 (of R**2) only: bounds that differ by
        # rounding (a problem alone or in a batch) refine the same pieces
        worst = np.argsort(np.round(bound, 7), axis=1, kind="stable")[:, :REFINE_WORST]
        a = np.take_along_axis(lo_t, worst, axis=1)
        w = (np.take_along_axis(hi_t, worst, axis=1) - a) / REFINE_SPLIT
        sub_lo = (a[:, :, None] + w[:, :, None] * parts).reshape(N, -1)
        sub_hi = (a[:, :, None] + w[:, :, None] * (parts + 1.0)).reshape(N, -1)
        # a part's bound is at least its piece's (where its own iteration failed, say)
        parent = np.repeat(np.take_along_axis(bound, worst, axis=1), REFINE_SPLIT, axis=1)
        sub = np.maximum(_piece_bounds(Q, fn, kn, e, sub_lo, sub_hi), parent)
        keep = np.ones(bound.shape, dtype=bool)
        np.put_along_axis(keep, worst, False, axis=1)
        kept = keep.sum(axis=1)[0]
        lo_t = np.concatenate([lo_t[keep].reshape(N, kept), sub_lo], axis=1)
        hi_t = np.concatenate([hi_t[keep].reshape(N, kept), sub_hi], axis=1)
        bound = np.concatenate([bound[keep].reshape(N, kept), sub], axis=1)
    least = bound.min(axis=1)
    # back to energy units; pieces that bound above the plan's own energy prune nothing
    return np.asarray(
        np.where(r2 > 0.0, np.minimum(least * r2 + offset, objective), objective), dtype=np.float64
    )


def _piece_bounds(
    Q: FloatArray,
    fn: FloatArray,
    kn: FloatArray,
    e: FloatArray,
    lo_t: FloatArray,
    hi_t: FloatArray,
) -> FloatArray:
    """Bounds (units of ``R**2``, without the offset) of the pieces ``[lo_t, hi_t]`` (N, P)
    of ``t = e . yh`` of every problem; ``-inf`` where the final ``H`` is not definite.

    The iteration starts at ``lam = 0``, ``mu = nu = 1`` (``H = 2 I + mu e e^T / h**2``)."""
    k = Q.shape[0]
    N, P = lo_t.shape
    Ms = _piece_matrices(Q, fn, kn, e, lo_t.ravel(), hi_t.ravel())
    z = np.zeros((N * P, k + 3))
    z[:, k] = z[:, k + 1] = 1.0
    z[:, k + 2] = _dual_values(Ms, z)[0] - 1.0
    with np.errstate(all="ignore"):
        _barrier(Ms, z, k)
        bound, ok = _dual_values(Ms, z)
    return np.where(ok, bound, -np.inf).reshape(N, P)


def _piece_matrices(
    Q: FloatArray, fn: FloatArray, kn: FloatArray, e: FloatArray, lo_t: FloatArray, hi_t: FloatArray
) -> FloatArray:
    """``M_0`` and the ``M_i`` of ``M(z) = M_0 + sum z_i M_i`` for every piece (rows of
    ``lo_t``, ``hi_t``, shape (N P,), problem-major): shape (N P, k + 4, n + 1, n + 1)."""
    k, n, _ = Q.shape
    rows = lo_t.size
    pid = np.repeat(np.arange(fn.shape[0]), rows // fn.shape[0])
    Ms = np.zeros((rows, k + 4, n + 1, n + 1))
    Ms[:, 0, :n, :n] = np.eye(n)  # |yh|**2
    con = Ms[:, 1 : k + 1]  # lam_i: the constraints
    con[:, :, :n, :n] = Q
    con[:, :, :n, n] = con[:, :, n, :n] = fn[pid]
    con[:, :, n, n] = kn[pid]
    # mu: the cut (t - l)(t - u) / h**2 (h the half-width), in [-1, 0] on the piece, so that
    # its multiplier keeps the scale of the others however narrow the piece
    inv_h2 = 4.0 / np.square(hi_t - lo_t)
    er = e[pid]
    cut = Ms[:, k + 1]
    cut[:, :n, :n] = (er * inv_h2[:, None])[:, :, None] * er[:, None, :]
    cut[:, :n, n] = cut[:, n, :n] = (-0.5 * (lo_t + hi_t) * inv_h2)[:, None] * er
    cut[:, n, n] = lo_t * hi_t * inv_h2
    ball = Ms[:, k + 2]  # nu: |yh|**2 - 1
    ball[:, :n, :n] = np.eye(n)
    ball[:, n, n] = -1.0
    Ms[:, k + 3, n, n] = -1.0  # s
    return Ms


def _barrier(Ms: FloatArray, z: FloatArray, k: int) -> None:
    """Damped Newton steps on the barrier function of the module docstring, in place on the
    multipliers ``z = (lam, mu, nu, s)`` (rows, k + 3), for every ``tau`` of the schedule."""
    rows, nz = z.shape
    m1 = Ms.shape[-1]
    base = Ms[:, 0].reshape(rows, m1 * m1)
    parts = Ms[:, 1:]
    flat = parts.reshape(rows, nz, m1 * m1)
    mult = slice(0, k + 2)  # (lam, mu, nu)
    eye = np.eye(k + 2)
    for tau, steps in _SCHEDULE:
        for _ in range(steps):
            M = (base + (z[:, None, :] @ flat)[:, 0]).reshape(rows, m1, m1)
            X = np.linalg.inv(M)[:, None] @ parts  # M^-1 M_i
            grad = -np.trace(X, axis1=2, axis2=3)  # of -log det M
            XT = X.transpose(0, 1, 3, 2).reshape(rows, nz, -1)
            hess = X.reshape(rows, nz, -1) @ XT.transpose(0, 2, 1)
            for i in (k, k + 1):  # - log mu - log nu
                grad[:, i] -= 1.0 / z[:, i]
                hess[:, i, i] += 1.0 / np.square(z[:, i])
            cap = _S_MAX - z[:, k + 2]  # - log(s_max - s) - s / tau
            grad[:, k + 2] += 1.0 / cap - 1.0 / tau
            hess[:, k + 2, k + 2] += 1.0 / np.square(cap)
            th = z[:, mult]  # - log(Z**2 - |th|**2)
            room = (_Z_RADIUS**2 - np.square(th).sum(axis=1))[:, None]
            grad[:, mult] += 2.0 * th / room
            hess[:, mult, mult] += (
                2.0 * eye + 4.0 * th[:, :, None] * th[:, None, :] / room[:, :, None]
            ) / room[:, :, None]
            step = -np.linalg.solve(hess, grad[:, :, None])[:, :, 0]
            dec = np.sqrt(np.maximum(-np.einsum("ri,ri->r", grad, step), 0.0))
            z += np.where(dec > 0.25, 1.0 / (1.0 + dec), 1.0)[:, None] * step


def _dual_values(Ms: FloatArray, z: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """``d = c - g^T H^-1 g`` of every row at the multipliers ``z`` (their ``s`` ignored),
    less a rounding allowance, and whether ``H`` is positive definite there.

    ``g^T H^-1 g`` comes from the eigenvalues of ``H``; the allowance is ``64 eps cond(H)``
    times it (the eigenvalue problem's backward error) plus ``8 eps sum abs(z_i c_i)`` (the
    sum that forms ``c``).
    """
    rows, nz = z.shape
    m1 = Ms.shape[-1]
    n = m1 - 1
    zf = z.copy()
    zf[:, -1] = 0.0
    flat = Ms[:, 1:].reshape(rows, nz, m1 * m1)
    M = (Ms[:, 0].reshape(rows, -1) + (zf[:, None, :] @ flat)[:, 0]).reshape(rows, m1, m1)
    H, g, c = M[:, :n, :n], M[:, :n, n], M[:, n, n]
    w, V = np.linalg.eigh(H)
    ok = np.isfinite(w).all(axis=1) & (w[:, 0] > 0.0)
    w = np.where(ok[:, None], w, 1.0)
    ghg = (np.square(np.einsum("rab,ra->rb", V, g)) / w).sum(axis=1)
    eps = np.finfo(np.float64).eps
    allowance = 64.0 * eps * (w[:, -1] / w[:, 0]) * ghg
    allowance += 8.0 * eps * np.abs(zf * flat[:, :, -1]).sum(axis=1)
    return c - ghg - allowance, ok & np.isfinite(ghg)
