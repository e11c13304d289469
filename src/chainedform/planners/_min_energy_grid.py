"""Private: starts of the order-2 search bracketed on a grid of multipliers.

KKT points of the reduced problem with ``H(lam)`` nonsingular are the roots of
``F(lam) = c(y(lam))``, ``y(lam) = -H(lam)^-1 f(lam)``: two equations in the two
multipliers of order 2. A global minimum has ``H(lam)`` with at most one negative
eigenvalue (Peng and Yuan, SIAM J. Optim. 7, 1997, for two quadratic constraints), i.e.
``sigma_2(B(lam)) < 1``; on the benchmark problems its multipliers lie within
``sigma_1(B(lam)) <= 1.92``. The grid covers that region: 48 directions times radii
``0.3 .. 2.3`` relative to the boundary ``sigma_1 = 1`` in each direction. ``H(lam)^-1`` on
the grid depends on the basis only and is cached, so ``F`` on the grid costs two
matrix products per problem. A cell whose four corners show a sign change of both
components of ``F`` may hold a root; Newton starts from its corner of least ``max abs F``.
Cells that straddle the boundary ``sigma_1 = 1`` (where ``y(lam)`` has poles) or reach
``sigma_2 >= 1`` are skipped; the dual-direction and boundary starts cover the boundary.

On 1,800 benchmark problems with a duality gap these starts (with the unfinished
dual-direction rows; ``meta["n_starts"]`` counts them, the benchmark reports the median)
found the minimum of the former 105-start search on all but one, where no start converged
and the full start set runs instead.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .._validation import FloatArray
from ._legendre import EndConditionMaps
from ._min_energy_newton import derived
from ._reduced import ReducedBatch, _quadratic_part, constraint_blocks

__all__ = ["grid_rows"]

#: Directions of the grid and radii relative to the boundary ``1 / sigma_1`` along each.
N_ANGLES = 48
RADII = (0.3, 0.6, 0.85, 0.95, 1.02, 1.06, 1.12, 1.2, 1.3, 1.45, 1.6, 1.8, 2.0, 2.3)

#: Problems per chunk (the grid holds ``48 x 14 x n`` numbers per problem).
_CHUNK = 256


@lru_cache(maxsize=16)
def _grid(maps: EndConditionMaps) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """Multipliers (A, L, 2), the map ``M`` (2 n, A L n) with ``y(lam_g) = -[f_0 | f_1] M``
    (``M[a n + j, g n + i] = lam_{g,a} H(lam_g)^-1[i, j]``) and the usable cells (A, L - 1)."""
    blocks = constraint_blocks(maps)
    Q = _quadratic_part(maps)
    n = Q.shape[1]
    th = np.linspace(0.0, 2.0 * np.pi, N_ANGLES, endpoint=False)
    d = np.stack([np.cos(th), np.sin(th)], axis=1)
    s1 = np.linalg.svd(np.einsum("ak,kij->aij", d, blocks), compute_uv=False)[:, 0]
    lam = (d / s1[:, None])[:, None, :] * np.asarray(RADII)[None, :, None]
    flat = lam.reshape(-1, 2)
    inv = np.linalg.inv(np.eye(n) + np.einsum("gk,kij->gij", flat, Q))
    m = n // 2
    sv = np.linalg.svd((flat @ derived(Q)[1]).reshape(-1, m, m), compute_uv=False)
    sv = sv.reshape(N_ANGLES, len(RADII), -1)

    def cells(x: np.ndarray) -> np.ndarray:
        return np.stack([x[:, :-1], np.roll(x, -1, 0)[:, :-1], x[:, 1:], np.roll(x, -1, 0)[:, 1:]])

    outside = cells(sv[..., 0] > 1.0)
    usable = (outside.all(0) | (~outside).all(0)) & (cells(sv[..., 1]).max(0) < 1.0)
    G = flat.shape[0]
    M = np.concatenate(
        [(flat[:, a, None, None] * inv).transpose(2, 0, 1).reshape(n, G * n) for a in range(2)]
    )
    for arr in (lam, M, usable):
        arr.setflags(write=False)
    return lam, M, usable


def _chunk_rows(
    maps: EndConditionMaps, reduced: ReducedBatch, pids: np.ndarray
) -> tuple[np.ndarray, FloatArray, FloatArray]:
    lam, M, usable = _grid(maps)
    A, L, _ = lam.shape
    flat = lam.reshape(-1, 2)
    n = reduced.n_free
    m = n // 2
    f = reduced.f[pids]  # (P, 2, n)
    P = pids.size
    # y(lam) on the grid for every problem, (P, G, n): one product with the cached map.
    Y = -(f.reshape(P, 2 * n) @ M).reshape(P, A * L, n)
    # c_i = 2 y_b^T B_i y_a + 2 f_i . y + kappa_i.
    blocks = constraint_blocks(maps)
    By = (Y[..., :m].reshape(-1, m) @ np.concatenate([b.T for b in blocks], axis=1)).reshape(
        P, A * L, 2, m
    )
    c = 2.0 * np.sum(By * Y[..., None, m:], axis=-1) + 2.0 * (Y @ f.transpose(0, 2, 1))
    c = (c + reduced.kappa[pids][:, None, :]).reshape(P, A, L, 2)
    corners = np.stack(
        [c[:, :, :-1], np.roll(c, -1, 1)[:, :, :-1], c[:, :, 1:], np.roll(c, -1, 1)[:, :, 1:]]
    )
    change = ((corners.min(0) < 0.0) & (corners.max(0) > 0.0)).all(-1)
    fin = np.isfinite(c).all(axis=-1)  # (P, A, L): the four corners of a cell must be finite
    fin_next = np.roll(fin, -1, 1)
    finite = fin[:, :, :-1] & fin_next[:, :, :-1] & fin[:, :, 1:] & fin_next[:, :, 1:]
    cand = change & finite & usable[None]
    p, a, l_ = np.nonzero(cand)
    size = np.abs(corners[:, p, a, l_]).max(-1)  # (4, R)
    best = size.argmin(0)
    aa = np.where(best % 2 == 1, (a + 1) % A, a)
    ll = np.where(best >= 2, l_ + 1, l_)
    gi = aa * L + ll
    # Neighbouring cells often share their best corner: start from each corner once.
    first = np.sort(np.unique(p * (A * L) + gi, return_index=True)[1])
    p, gi = p[first], gi[first]
    return pids[p], flat[gi], Y[p, gi]


def grid_rows(
    maps: EndConditionMaps, reduced: ReducedBatch, pids: np.ndarray
) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """Bracketed starts ``(pid, lam, y)`` of the problems ``pids`` (order 2), grouped by
    problem in the order of ``pids``."""
    parts = [
        _chunk_rows(maps, reduced, pids[lo : lo + _CHUNK]) for lo in range(0, pids.size, _CHUNK)
    ]
    if not parts:
        return np.zeros(0, dtype=np.intp), np.zeros((0, 2)), np.zeros((0, reduced.n_free))
    return (
        np.concatenate([x[0] for x in parts]),
        np.concatenate([x[1] for x in parts]),
        np.concatenate([x[2] for x in parts]),
    )
