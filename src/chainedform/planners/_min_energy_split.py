"""Private: a tighter lower bound for chains of length 3, by splitting the range of directions.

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

Two passes. The first splits along ``e`` alone: 16 equal pieces, then rounds that split
the pieces of least bound further. Where a gap remains, the problem restricted to a piece
is itself nonconvex in another direction; the second pass splits the square of ``t`` along
the eigenvectors of the two least eigenvalues into cells (one cut per direction), refined
the same way, and the larger of the two bounds is kept.

The piece duals are maximised as the semidefinite programme ``max s`` subject to
``M(z) = [[H, g], [g^T, c - s]] >= 0`` (``z = (lam, mu, nu, s)``; ``H``, ``g``, ``c`` affine
in ``z``; ``M >= 0`` is ``s <= d``) by a barrier method: damped Newton steps on
``-s / tau - log det M - sum log mu - log nu - log(s_max - s) - log(Z**2 - |lam, mu, nu|**2)``
(a self-concordant function, so damped steps keep every iterate strictly feasible) for a
fixed schedule of ``tau`` and step counts, every piece of every problem at once (the same
arithmetic for a problem alone and in a batch). The caps ``s_max`` and ``Z`` keep pieces
without feasible points (whose dual is unbounded) finite. The bound reported for a piece is
``d`` at the final multipliers, computed from the eigenvalues of ``H`` and lowered by a
rounding allowance proportional to its condition number: it is a valid bound however far
the iteration got; the schedule only decides how tight it is.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._validation import FloatArray

__all__ = ["FIRST_PASS", "SECOND_PASS", "SplitPass", "split_bound"]


class SplitPass(NamedTuple):
    """One pass: ``grid`` equal parts of ``[-1, 1]`` (units of ``R``) along each of ``cuts``
    directions, then ``rounds`` that split the ``worst`` cells of least bound in ``parts``
    along each direction."""

    cuts: int
    grid: int
    rounds: int
    worst: int
    parts: int


#: Along the least-curvature direction: 16 pieces, refined to 1/1024 of the range near the
#: pieces of least bound (64 piece duals).
FIRST_PASS = SplitPass(cuts=1, grid=16, rounds=3, worst=4, parts=4)
#: Along the two directions of least curvature, for the problems the first pass leaves with
#: a gap: 8 x 8 cells, refined to 1/256 of the range along each (144 cell duals).
SECOND_PASS = SplitPass(cuts=2, grid=8, rounds=5, worst=4, parts=2)
#: Relative gap above which the second pass runs (the first leaves most problems near 1e-6).
SECOND_PASS_GAP = 1e-5

#: Barrier weights ``tau`` (in units of ``R**2``) and the Newton steps taken at each.
_SCHEDULE = ((1.0, 8), (1e-2, 6), (1e-4, 6), (1e-6, 5), (1e-8, 5))
#: Cap of ``s`` (units of ``R**2``): a piece bound above 1 prunes the piece anyway.
_S_MAX = 1.0 + 1e-6
#: Radius of the ball that holds the multipliers ``(lam, mu, nu)``.
_Z_RADIUS = 1e5
#: Problems per chunk.
_CHUNK = 32


def split_bound(
    Q: FloatArray,
    f: FloatArray,
    kappa: FloatArray,
    offset: FloatArray,
    y: FloatArray,
    lam: FloatArray,
    *,
    passes: tuple[SplitPass, ...] = (FIRST_PASS, SECOND_PASS),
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
    passes : tuple of SplitPass
        Each pass after the first runs on the problems whose relative gap is still above
        ``SECOND_PASS_GAP``; the largest bound is kept.

    Returns
    -------
    ndarray, shape (N,)
        At most ``|y|**2 + offset``.
    """
    n = y.shape[1]
    yy = np.square(y).sum(axis=1)
    objective = yy + offset
    r2 = yy * (1.0 + 1e-12)  # R**2, rounded up
    safe = np.where(r2 > 0.0, r2, 1.0)
    # In units of R: y = R yh, so |yh| <= 1, and the constraints divided by R**2.
    fn = f / np.sqrt(safe)[:, None, None]
    kn = kappa / safe[:, None]
    # The directions of least curvature of the Lagrangian at the chosen point, signed so
    # that e . y >= 0: eigenvectors come with either sign, and rounding must not mirror the
    # pieces (a problem alone and in a batch refine the same ones).
    cuts = max(p.cuts for p in passes)
    V = np.linalg.eigh(np.eye(n) + np.tensordot(lam, Q, axes=1))[1][:, :, :cuts]
    e = V.transpose(0, 2, 1) * np.where(np.einsum("pnc,pn->pc", V, y) < 0.0, -1.0, 1.0)[..., None]
    out = objective.copy()
    todo = np.flatnonzero(r2 > 0.0)
    for i, spec in enumerate(passes):
        if i:
            todo = todo[out[todo] - objective[todo] < -SECOND_PASS_GAP * objective[todo]]
        for lo in range(0, todo.size, _CHUNK):
            j = todo[lo : lo + _CHUNK]
            least = _pass(Q, fn[j], kn[j], e[j, : spec.cuts], spec)[2].min(axis=1)
            bound = np.minimum(least * r2[j] + offset[j], objective[j])
            out[j] = bound if not i else np.maximum(out[j], bound)
    return out


def _pass(
    Q: FloatArray, fn: FloatArray, kn: FloatArray, e: FloatArray, spec: SplitPass
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One pass for N problems with directions ``e`` (N, C, n): the final cells ``lo_t``,
    ``hi_t`` (N, P, C), which tile ``[-1, 1]**C``, and their bounds (N, P) (units of
    ``R**2``, without the offset)."""
    N, C, _ = e.shape
    edges = np.linspace(-1.0, 1.0, spec.grid + 1)
    index = np.stack(np.meshgrid(*[np.arange(spec.grid)] * C, indexing="ij"), -1).reshape(-1, C)
    lo_t = np.broadcast_to(edges[index], (N, *index.shape)).copy()  # (N, cells, C)
    hi_t = np.broadcast_to(edges[index + 1], (N, *index.shape)).copy()
    bound = _cell_bounds(Q, fn, kn, e, lo_t, hi_t)
    # every way to pick one of ``parts`` along each direction
    sub = np.stack(np.meshgrid(*[np.arange(spec.parts)] * C, indexing="ij"), -1).reshape(-1, C)
    n_sub = sub.shape[0]
    for _ in range(spec.rounds):
        # the cells of least bound, compared to 1e-7 (of R**2) only: bounds that differ by
        # rounding (a problem alone or in a batch) refine the same cells
        worst = np.argsort(np.round(bound, 7), axis=1, kind="stable")[:, : spec.worst]
        a = np.take_along_axis(lo_t, worst[:, :, None], axis=1)  # (N, W, C)
        w = (np.take_along_axis(hi_t, worst[:, :, None], axis=1) - a) / spec.parts
        sub_lo = (a[:, :, None] + w[:, :, None] * sub).reshape(N, -1, C)
        sub_hi = (a[:, :, None] + w[:, :, None] * (sub + 1.0)).reshape(N, -1, C)
        # a part's bound is at least its cell's (where its own iteration failed, say)
        parent = np.repeat(np.take_along_axis(bound, worst, axis=1), n_sub, axis=1)
        sub_bound = np.maximum(_cell_bounds(Q, fn, kn, e, sub_lo, sub_hi), parent)
        keep = np.ones(bound.shape, dtype=bool)
        np.put_along_axis(keep, worst, False, axis=1)
        kept = bound.shape[1] - spec.worst
        lo_t = np.concatenate([lo_t[keep].reshape(N, kept, C), sub_lo], axis=1)
        hi_t = np.concatenate([hi_t[keep].reshape(N, kept, C), sub_hi], axis=1)
        bound = np.concatenate([bound[keep].reshape(N, kept), sub_bound], axis=1)
    return lo_t, hi_t, bound


def _cell_bounds(
    Q: FloatArray,
    fn: FloatArray,
    kn: FloatArray,
    e: FloatArray,
    lo_t: FloatArray,
    hi_t: FloatArray,
) -> FloatArray:
    """Bounds (units of ``R**2``, without the offset) of the cells ``lo_t <= e . yh <= hi_t``
    (N, P, C) of every problem: (N, P); ``-inf`` where the final ``H`` is not definite.

    The iteration starts at ``lam = 0``, every ``mu = 1`` and ``nu = 1``."""
    k = Q.shape[0]
    N, P, C = lo_t.shape
    Ms = _cell_matrices(Q, fn, kn, e, lo_t.reshape(N * P, C), hi_t.reshape(N * P, C))
    z = np.zeros((N * P, k + C + 2))
    z[:, k : k + C + 1] = 1.0
    z[:, -1] = _dual_values(Ms, z)[0] - 1.0
    with np.errstate(all="ignore"):
        _barrier(Ms, z, k, C)
        bound, ok = _dual_values(Ms, z)
    return np.where(ok, bound, -np.inf).reshape(N, P)


def _cell_matrices(
    Q: FloatArray, fn: FloatArray, kn: FloatArray, e: FloatArray, lo_t: FloatArray, hi_t: FloatArray
) -> FloatArray:
    """``M_0`` and the ``M_i`` of ``M(z) = M_0 + sum z_i M_i`` for every cell (rows of
    ``lo_t``, ``hi_t``, shape (N P, C), problem-major): shape (N P, k + C + 3, n + 1, n + 1),
    in the order ``|yh|**2``, the constraints, the cuts, the ball, ``s``."""
    k, n, _ = Q.shape
    rows, C = lo_t.shape
    pid = np.repeat(np.arange(fn.shape[0]), rows // fn.shape[0])
    Ms = np.zeros((rows, k + C + 3, n + 1, n + 1))
    Ms[:, 0, :n, :n] = np.eye(n)
    con = Ms[:, 1 : k + 1]
    con[:, :, :n, :n] = Q
    con[:, :, :n, n] = con[:, :, n, :n] = fn[pid]
    con[:, :, n, n] = kn[pid]
    for c in range(C):
        # the cut (t - l)(t - u) / h**2 (h the half-width), in [-1, 0] on the cell, so that
        # its multiplier keeps the scale of the others however narrow the cell
        lo, hi = lo_t[:, c], hi_t[:, c]
        inv_h2 = 4.0 / np.square(hi - lo)
        er = e[pid, c]
        cut = Ms[:, k + 1 + c]
        cut[:, :n, :n] = (er * inv_h2[:, None])[:, :, None] * er[:, None, :]
        cut[:, :n, n] = cut[:, n, :n] = (-0.5 * (lo + hi) * inv_h2)[:, None] * er
        cut[:, n, n] = lo * hi * inv_h2
    ball = Ms[:, k + C + 1]  # |yh|**2 - 1
    ball[:, :n, :n] = np.eye(n)
    ball[:, n, n] = -1.0
    Ms[:, k + C + 2, n, n] = -1.0  # s
    return Ms


def _barrier(Ms: FloatArray, z: FloatArray, k: int, C: int) -> None:
    """Damped Newton steps on the barrier function of the module docstring, in place on the
    multipliers ``z = (lam, mu, nu, s)`` (rows, k + C + 2), for every ``tau`` of the
    schedule."""
    rows, nz = z.shape
    m1 = Ms.shape[-1]
    base = Ms[:, 0].reshape(rows, m1 * m1)
    parts = Ms[:, 1:]
    flat = parts.reshape(rows, nz, m1 * m1)
    mult = slice(0, k + C + 1)  # (lam, mu, nu)
    eye = np.eye(k + C + 1)
    for tau, steps in _SCHEDULE:
        for _ in range(steps):
            M = (base + (z[:, None, :] @ flat)[:, 0]).reshape(rows, m1, m1)
            X = np.linalg.inv(M)[:, None] @ parts  # M^-1 M_i
            grad = -np.trace(X, axis1=2, axis2=3)  # of -log det M
            XT = X.transpose(0, 1, 3, 2).reshape(rows, nz, -1)
            hess = X.reshape(rows, nz, -1) @ XT.transpose(0, 2, 1)
            for i in range(k, k + C + 1):  # - log mu - log nu
                grad[:, i] -= 1.0 / z[:, i]
                hess[:, i, i] += 1.0 / np.square(z[:, i])
            cap = _S_MAX - z[:, -1]  # - log(s_max - s) - s / tau
            grad[:, -1] += 1.0 / cap - 1.0 / tau
            hess[:, -1, -1] += 1.0 / np.square(cap)
            th = z[:, mult]  # - log(Z**2 - |th|**2)
            room = (_Z_RADIUS**2 - np.square(th).sum(axis=1))[:, None]
            grad[:, mult] += 2.0 * th / room
            outer = th[:, :, None] * th[:, None, :]
            hess[:, mult, mult] += (2.0 * eye + 4.0 * outer / room[:, :, None]) / room[:, :, None]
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
