"""Private: the Lagrangian dual lower bound of the reduced problem of chains of length 3.

For multipliers ``lam`` with ``H(lam) = I + sum lam_i Q_i`` positive definite,

    d(lam) = min_y L(y, lam) = offset + kappa . lam - f(lam)^T H(lam)^-1 f(lam)

bounds the optimum from below (weak duality: ``L(y, lam) = |y|**2 + offset`` at every
feasible ``y``). At a KKT point with ``H(lam) >= 0`` the bound is attained
(:func:`dual_bound` then takes ``L(y, lam)`` there, less the allowance of the certificate
tolerance). Elsewhere the bound is maximised over rays ``lam = rho e`` of fixed unit
directions ``e``: with the singular value decomposition ``G_e = sum e_i B_i = U S V^T``
(``B_i`` the lower-left blocks of ``Q_i``), ``H(rho e)`` splits into ``2 x 2`` blocks
``[[1, s_j], [s_j, 1]]``, ``s_j = rho S_j``, and along the ray

    d(rho e) = offset + rho kappa . e
               - rho**2 sum_j ((p_j - q_j)**2 + 2 (1 - s_j) p_j q_j) / ((1 - s_j)(1 + s_j))

with ``p = V^T f_a(e)``, ``q = U^T f_b(e)``, for ``0 <= rho < 1 / S_1``. The bound is the
largest value on a grid of directions and of ``rho`` (dense towards the boundary
``rho S_1 = 1``, where a duality gap puts the maximum), refined twice around the best
point (order 2: in angle and radius; other orders: in radius). Every evaluated point lies
inside the region, so the result is a valid bound whatever the grid; the grid only
decides how tight it is.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .._validation import FloatArray
from ._kkt_starts import _directions
from ._legendre import EndConditionMaps
from ._min_energy_newton import CERTIFICATE_TOL
from ._min_energy_split import split_bound
from ._reduced import ReducedBatch, constraint_blocks

__all__ = ["GAP_TOL", "dual_bound", "relative_gap"]

#: A plan is reported ``certified`` when its relative gap to the dual lower bound is below this.
GAP_TOL = 1e-9

#: Directions of the coarse grid (order 2: equal angles; orders >= 3: fixed pseudo-random
#: directions in +- pairs; order 1: the two of the line).
N_DIRECTIONS = 48

#: ``rho S_1 = 1 - 10**-e`` on this grid of ``e`` (and ``rho S_1`` from 0.02 to 0.9).
_E_GRID = np.linspace(1.0, 9.0, 24)
_T_LOW = np.linspace(0.05, 0.9, 12)

#: Problems per chunk (the grid holds ``N_DIRECTIONS x 64 x n`` numbers per problem).
_CHUNK = 64


@lru_cache(maxsize=32)
def _ray_grid(maps: EndConditionMaps) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Directions (D, k) and the SVD ``U`` (D, m, m), ``S`` (D, m), ``V`` (D, m, m) of ``G_e``."""
    directions = np.asarray(_directions(maps.order, N_DIRECTIONS), dtype=np.float64)
    return (directions, *_svd(maps, directions))


#: Order 2: the refinements step by a quarter of the previous angle step, so every angle
#: they try lies on this finer grid (16 times the coarse one), whose SVDs are cached.
_REFINE = 4


@lru_cache(maxsize=32)
def _fine_grid(maps: EndConditionMaps) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Order 2: :func:`_ray_grid` on ``N_DIRECTIONS * _REFINE**2`` equal angles."""
    directions = np.asarray(_directions(2, N_DIRECTIONS * _REFINE**2), dtype=np.float64)
    out = (directions, *_svd(maps, directions))
    for arr in out:
        arr.setflags(write=False)
    return out


def _svd(
    maps: EndConditionMaps, directions: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    blocks = constraint_blocks(maps)
    k, m, _ = blocks.shape
    G = (directions.reshape(-1, k) @ blocks.reshape(k, m * m)).reshape(*directions.shape[:-1], m, m)
    U, S, Vt = np.linalg.svd(G)
    return U, S, np.swapaxes(Vt, -1, -2)


def _ray_weights(S: FloatArray, eps1: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``rho`` (..., T) and the weights ``A1``, ``A2`` (..., m, T) of ``d(rho e)`` at
    ``rho S_1 = 1 - eps1``, for singular values ``S`` (..., m) and ``eps1`` (..., T):

        d(rho e) = offset + rho kappa . e - rho**2 sum_j ((p_j - q_j)**2 A1_j + p_j q_j A2_j)

    with ``A1_j = 1 / ((1 - s_j)(1 + s_j))``, ``A2_j = 2 / (1 + s_j)``, ``s_j = rho S_j``
    (``1 - s_1`` is ``eps1`` itself, which rounding would lose)."""
    rho = (1.0 - eps1) / np.maximum(S[..., :1], 1e-300)  # (..., T)
    s = S[..., :, None] * rho[..., None, :]  # (..., m, T)
    one_minus = 1.0 - s
    one_minus[..., 0, :] = eps1
    plus = 1.0 + s
    return rho, 1.0 / (one_minus * plus), 2.0 / plus


def _ray_combine(
    pa: FloatArray,
    qb: FloatArray,
    ke: FloatArray,
    offset: FloatArray,
    rho: FloatArray,
    A1: FloatArray,
    A2: FloatArray,
    shared: bool,
) -> FloatArray:
    """``d(rho e)`` (P, D, T) from ``p = V^T f_a(e)``, ``q = U^T f_b(e)`` (P, D, m),
    ``kappa . e`` (P, D) and :func:`_ray_weights` for every problem (``(P, D, ...)``) or, if
    ``shared``, for all of them (``(D, ...)``)."""
    diff2, prod = np.square(pa - qb), pa * qb
    if shared:  # one product per direction: (D, P, m) @ (D, m, T)
        quad = (diff2.transpose(1, 0, 2) @ A1 + prod.transpose(1, 0, 2) @ A2).transpose(1, 0, 2)
    else:
        quad = (diff2[:, :, None, :] @ A1)[:, :, 0] + (prod[:, :, None, :] @ A2)[:, :, 0]
    return np.asarray(offset[:, None, None] + rho * ke[:, :, None] - np.square(rho) * quad)


def _ray_values(
    f: FloatArray,
    kappa: FloatArray,
    offset: FloatArray,
    e: FloatArray,
    U: FloatArray,
    S: FloatArray,
    V: FloatArray,
    eps1: FloatArray,
) -> FloatArray:
    """``d(rho e)`` at ``rho S_1 = 1 - eps1`` on directions of each problem.

    ``f`` (P, k, n), ``kappa`` (P, k), ``offset`` (P,); directions ``e`` (P, D, k) with their
    SVD ``U``, ``V`` (P, D, m, m), ``S`` (P, D, m); ``eps1`` (P, D, T). Returns (P, D, T).
    """
    m = U.shape[-1]
    fe = np.einsum("pdk,pkn->pdn", e, f)
    pa = (fe[:, :, None, :m] @ V)[:, :, 0]
    qb = (fe[:, :, None, m:] @ U)[:, :, 0]
    ke = np.einsum("pdk,pk->pd", e, kappa)
    return _ray_combine(pa, qb, ke, offset, *_ray_weights(S, eps1), shared=False)


@lru_cache(maxsize=32)
def _coarse_grid(maps: EndConditionMaps) -> tuple[FloatArray, ...]:
    """The coarse grid's factors shared by every problem: the maps ``f_a -> p`` and
    ``f_b -> q`` (k m, D m), and :func:`_ray_weights` on :func:`_eps_grid`."""
    dirs, U, S, V = _ray_grid(maps)
    D, k = dirs.shape
    m = U.shape[-1]
    # p[d, j] = sum_i e[d, i] (f_a[i] @ V[d])[j]: one product for every problem and direction
    to_p = np.einsum("di,dmj->imdj", dirs, V).reshape(k * m, D * m)
    to_q = np.einsum("di,dmj->imdj", dirs, U).reshape(k * m, D * m)
    eps = np.broadcast_to(_eps_grid(), (D, _eps_grid().size))
    out = (dirs, to_p, to_q, *_ray_weights(S, np.ascontiguousarray(eps)))
    for arr in out:
        arr.setflags(write=False)
    return out


def _coarse_values(
    maps: EndConditionMaps, f: FloatArray, kappa: FloatArray, offset: FloatArray
) -> FloatArray:
    """``d(rho e)`` on the coarse grid (every direction of :func:`_ray_grid`, every
    ``eps1`` of :func:`_eps_grid`) for P problems: (P, D, T)."""
    dirs, to_p, to_q, rho, A1, A2 = _coarse_grid(maps)
    P, k, n = f.shape
    m, D = n // 2, dirs.shape[0]
    pa = (f[:, :, :m].reshape(P, k * m) @ to_p).reshape(P, D, m)
    qb = (f[:, :, m:].reshape(P, k * m) @ to_q).reshape(P, D, m)
    return _ray_combine(pa, qb, kappa @ dirs.T, offset, rho, A1, A2, shared=True)


def _eps_grid() -> FloatArray:
    return np.concatenate([1.0 - _T_LOW, 10.0**-_E_GRID])


def _ray_bound(
    maps: EndConditionMaps, f: FloatArray, kappa: FloatArray, offset: FloatArray
) -> FloatArray:
    """The refined grid maximum of the module docstring for P problems: (P,)."""
    P = kappa.shape[0]
    dirs = _ray_grid(maps)[0]
    eps = _eps_grid()
    with np.errstate(all="ignore"):
        vals = _coarse_values(maps, f, kappa, offset)
        vals = np.where(np.isfinite(vals), vals, -np.inf)
        flat = vals.reshape(P, -1).argmax(axis=1)
        best = vals.reshape(P, -1)[np.arange(P), flat]
        di, ti = np.divmod(flat, eps.size)
        log_eps = -np.log10(eps[ti])
        width_e = 1.0
        if maps.order == 2:
            fine = _fine_grid(maps)
            n_fine = fine[0].shape[0]
            angle = di * _REFINE**2  # index on the fine grid
            width_a = _REFINE
        for _ in range(2):
            offs_e = np.linspace(-width_e, width_e, 9)
            le = np.clip(log_eps[:, None] + offs_e, 1e-3, 15.0)
            if maps.order == 2:
                a = (angle[:, None] + np.arange(-4, 5) * width_a) % n_fine  # (P, 9)
                e_loc, Ul, Sl, Vl = (x[a] for x in fine)
            else:
                e_loc = np.broadcast_to(dirs[di][:, None, :], (P, 1, maps.order))
                Ul, Sl, Vl = _svd(maps, e_loc)
            eps_loc = np.broadcast_to(10.0 ** -le[:, None, :], (P, e_loc.shape[1], le.shape[1]))
            v = _ray_values(f, kappa, offset, e_loc, Ul, Sl, Vl, np.ascontiguousarray(eps_loc))
            v = np.where(np.isfinite(v), v, -np.inf)
            fl = v.reshape(P, -1).argmax(axis=1)
            cand = v.reshape(P, -1)[np.arange(P), fl]
            dj, tj = np.divmod(fl, le.shape[1])
            better = cand > best
            best = np.where(better, cand, best)
            log_eps = np.where(better, le[np.arange(P), tj], log_eps)
            if maps.order == 2:
                angle = np.where(better, a[np.arange(P), dj], angle)
                width_a //= _REFINE
            width_e /= 4.0
    return np.maximum(best, offset)  # lam = 0 gives offset itself


def dual_bound(
    maps: EndConditionMaps,
    reduced: ReducedBatch,
    y: FloatArray,
    lam: FloatArray,
    margin: FloatArray,
    ok: np.ndarray,
    *,
    split: bool = False,
) -> FloatArray:
    """Lower bound on ``|y|**2 + offset`` over the feasible set, per problem: (N,).

    Where the chosen KKT point ``(y, lam)`` has ``H(lam) >= -CERTIFICATE_TOL``:
    ``L(y, lam) - 4 max(0, -margin) |y|**2`` (the attained dual bound, less the
    certificate's allowance); elsewhere the ray maximum of the module docstring, and with
    ``split`` the larger of it and :func:`._min_energy_split.split_bound` where ``ok``.
    """
    N = len(reduced)
    out = np.empty(N)
    cert = ok & (margin >= -CERTIFICATE_TOL)
    if cert.any():
        i = np.flatnonzero(cert)
        yi, li = y[i], lam[i]
        Qy = np.einsum("kab,pb->pka", reduced.Q, yi)
        c = np.einsum("pka,pa->pk", Qy + 2.0 * reduced.f[i], yi) + reduced.kappa[i]
        yy = np.square(yi).sum(axis=1)
        out[i] = yy + reduced.offset[i] + np.sum(li * c, axis=1)
        out[i] -= 4.0 * np.maximum(0.0, -margin[i]) * yy
    rest = np.flatnonzero(~cert)
    for lo in range(0, rest.size, _CHUNK):
        j = rest[lo : lo + _CHUNK]
        out[j] = _ray_bound(maps, reduced.f[j], reduced.kappa[j], reduced.offset[j])
    if split:
        j = rest[ok[rest]]
        if j.size:
            tight = split_bound(
                reduced.Q, reduced.f[j], reduced.kappa[j], reduced.offset[j], y[j], lam[j]
            )
            out[j] = np.maximum(out[j], tight)
    return out


def relative_gap(objective: FloatArray, lower: FloatArray) -> FloatArray:
    """``max(0, (E - bound) / E)`` (0 where ``E = 0``)."""
    with np.errstate(all="ignore"):
        gap = np.where(objective > 0.0, (objective - lower) / objective, 0.0)
    return np.asarray(np.maximum(gap, 0.0), dtype=np.float64)
