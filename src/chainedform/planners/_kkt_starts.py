"""Deterministic starting points of the KKT multi-start (see :mod:`._bilinear`).

The multipliers ``lam`` live in ``R^k`` (one per end condition on ``xi3`` and its
derivatives, ``k`` the chain's order). Three families, all deterministic:

1. multiplier starts on a polar grid (``k = 2``: 5 radii x 16 angles; other orders:
   the same radii relative to the boundary below, along fixed directions), each with
   ``y = -H(lam)^-1 f(lam)``;
2. boundary starts: along fixed directions, ``lam`` where ``H(lam)`` first turns
   singular and ``y`` along its null vector;
3. the same at the *dual directions*, where the boundary normal is antiparallel to
   ``kappa``, i.e. the point of the convex region ``H(lam) >= 0`` that maximises
   ``kappa . lam`` (exact KKT points, certified global, when ``f = 0``);
   :func:`dual_starts` gives these alone (the planner's first stage).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._bilinear import ReducedProblem, stationary_point
from ._legendre import EndConditionMaps
from ._reduced import constraint_blocks

__all__ = [
    "DEFAULT_STARTS",
    "FALLBACK_STARTS",
    "boundary_starts",
    "dual_starts",
    "multiplier_starts",
    "start_points",
]

_DEFAULT_RADII = (15.0, 40.0, 100.0, 250.0, 600.0)
_FALLBACK_RADII = (3.0, 10.0, 30.0, 90.0, 270.0, 810.0, 2400.0)

#: Least boundary radius of order 2 (``1 / max sigma_1``, about 70.4 for every basis size):
#: the radii above are relative to it for the other orders.
_ORDER2_BOUNDARY = 70.4


def _polar_starts(radii: tuple[float, ...], n_angles: int) -> FloatArray:
    angles = np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)
    pts = [[0.0, 0.0]] + [[r * np.cos(t), r * np.sin(t)] for r in radii for t in angles]
    out = np.array(pts)
    out.setflags(write=False)
    return out


#: Multiplier starts of order 2: the origin and a polar grid (5 radii x 16 angles). The
#: multipliers are dimensionless in the scaled coefficients; optima of the benchmark
#: problems lie at radii of about 5 to 600.
DEFAULT_STARTS = _polar_starts(_DEFAULT_RADII, 16)

#: A denser and wider grid, tried (with more iterations) only when no default start converges.
FALLBACK_STARTS = _polar_starts(_FALLBACK_RADII, 24)


@lru_cache(maxsize=16)
def _directions(k: int, count: int) -> FloatArray:
    """Unit directions in ``R^k``: ``+-1`` (k = 1), ``count`` equal angles (k = 2), or
    ``count`` fixed pseudo-random directions in ``+-`` pairs (k >= 3, seed 0)."""
    if k == 1:
        out = np.array([[1.0], [-1.0]])
    elif k == 2:
        t = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
        out = np.stack([np.cos(t), np.sin(t)], axis=1)
    else:
        d = np.random.default_rng(0).normal(size=(max(count // 2, 1), k))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        out = np.concatenate([d, -d])
    out.setflags(write=False)
    return out


def _boundary_at(
    maps: EndConditionMaps, directions: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Boundary multipliers, unit null vectors and curvatures along ``directions`` (A, k).

    For ``lam = rho d`` the lower-left block of ``H`` is ``rho G_d`` with
    ``G_d = sum_i d_i B_i`` (``B_i = Q_i[m:, :m]``); ``H`` first turns singular at
    ``rho = 1 / sigma_1(G_d)``, with null vector ``(v_1, -u_1) / sqrt(2)`` from the
    leading singular pair. The curvature is ``q_i = null^T Q_i null``; it is normal
    to the boundary of the region where ``H`` is positive definite.

    Returns
    -------
    lam : ndarray, shape (A, k)
    null : ndarray, shape (A, n)
    curvature : ndarray, shape (A, k)
    """
    blocks = constraint_blocks(maps)
    k, m, _ = blocks.shape
    G = (directions @ blocks.reshape(k, m * m)).reshape(-1, m, m)
    U, sigma, Vt = np.linalg.svd(G)
    lam = directions / sigma[:, :1]
    null = np.concatenate([Vt[:, 0, :], -U[:, :, 0]], axis=1) / np.sqrt(2.0)
    # y^T Q_i y = 2 y_b^T B_i y_a
    null_a, null_b = null[:, :m], null[:, m:]
    curvature = np.stack([2.0 * ((null_b @ B) * null_a).sum(axis=1) for B in blocks], axis=1)
    return lam, null, curvature


@lru_cache(maxsize=64)
def _boundary_grid(
    maps: EndConditionMaps, n_angles: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Directions and :func:`_boundary_at` on a fixed set of directions (cached per basis)."""
    directions = _directions(maps.order, n_angles)
    out = (directions, *_boundary_at(maps, directions))
    for arr in out:
        arr.setflags(write=False)
    return out


@lru_cache(maxsize=16)
def multiplier_starts(maps: EndConditionMaps, fallback: bool = False) -> FloatArray:
    """The multiplier starts of family 1 (:data:`DEFAULT_STARTS` for order 2), shape (S, k).

    For other orders: the origin and, along 2 (k = 1) or 16 fixed directions, the radii of
    order 2 relative to the boundary ``1 / sigma_1`` in that direction (scaled by 70.4, the
    least boundary radius of order 2).
    """
    if maps.order == 2:
        return FALLBACK_STARTS if fallback else DEFAULT_STARTS
    radii = _FALLBACK_RADII if fallback else _DEFAULT_RADII
    _, lam_b, _, _ = _boundary_grid(maps, 24 if fallback else 16)
    pts = [np.zeros((1, maps.order))] + [lam_b * (r / _ORDER2_BOUNDARY) for r in radii]
    out = np.concatenate(pts)
    out.setflags(write=False)
    return out


#: Angles of the grid on which the dual angles are bracketed (order 2), and the number of
#: directions searched for the dual direction of the other orders.
_DUAL_GRID = 1440

#: Dual-angle starts on the boundary and 2 % inside and outside it: when ``f`` is small but
#: not zero the optimum sits just off the boundary, where Newton from the boundary itself
#: (``H`` singular) can go astray.
_DUAL_RADII = (1.0, 0.98, 1.02)


@lru_cache(maxsize=64)
def _dual_grid(maps: EndConditionMaps) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Angles, curvatures ``q`` and the curvatures at the next angle on the dual grid."""
    _, _, _, q = _boundary_grid(maps, _DUAL_GRID)
    angles = np.linspace(0.0, 2.0 * np.pi, _DUAL_GRID, endpoint=False)
    q_next = np.roll(q, -1, axis=0)
    for arr in (angles, q_next):
        arr.setflags(write=False)
    return angles, q, q_next


#: Buckets of the angle of ``-kappa`` for :func:`dual_crossings`.
_DUAL_BUCKETS = 2048


@lru_cache(maxsize=64)
def _dual_buckets(maps: EndConditionMaps) -> tuple[np.ndarray, np.ndarray]:
    """Per bucket of the angle of ``-kappa``: the dual-grid arcs ``[q_j, q_{j+1}]`` that can
    hold it (padded with ``-1``), shape (buckets, M), and their validity.

    A dual angle at arc ``j`` needs ``q_j`` and ``q_{j+1}`` in the open half-plane
    ``kappa . x < 0`` with ``q x kappa`` changing sign between them, i.e. ``-kappa`` on the
    short arc from ``q_j`` to ``q_{j+1}``; each arc is listed in the buckets it covers and
    one more on each side (rounding).
    """
    _, q, q_next = _dual_grid(maps)
    width = 2.0 * np.pi / _DUAL_BUCKETS
    start = np.arctan2(q[:, 1], q[:, 0])
    turn = np.angle(np.exp(1j * (np.arctan2(q_next[:, 1], q_next[:, 0]) - start)))
    lo = np.floor((start + np.minimum(turn, 0.0)) / width).astype(int) - 1
    hi = np.floor((start + np.maximum(turn, 0.0)) / width).astype(int) + 1
    usable = (np.abs(turn) < np.pi) & (np.hypot(*q.T) > 0) & (np.hypot(*q_next.T) > 0)
    lists: list[list[int]] = [[] for _ in range(_DUAL_BUCKETS)]
    for j in np.flatnonzero(usable):
        for b in range(lo[j], hi[j] + 1):
            lists[b % _DUAL_BUCKETS].append(int(j))
    M = max(1, max(len(x) for x in lists))
    cand = np.full((_DUAL_BUCKETS, M), -1)
    for b, x in enumerate(lists):
        cand[b, : len(x)] = sorted(x)
    valid = cand >= 0
    for arr in (cand, valid):
        arr.setflags(write=False)
    return cand, valid


def dual_crossings(
    maps: EndConditionMaps, kappa: FloatArray
) -> tuple[np.ndarray, np.ndarray, FloatArray]:
    """Order 2, for problems ``kappa`` (N, 2): every dual-grid arc ``j`` where the boundary
    normal ``q`` turns through ``-kappa`` (sign change of ``q x kappa`` with
    ``q . kappa < 0`` at both ends), as problem index, arc index (grouped by problem, arcs
    ascending) and the interpolated angle. Only the arcs cached for the bucket of
    ``-kappa``'s angle are tested, with the test of the whole grid."""
    angles, q, q_next = _dual_grid(maps)
    cand, valid = _dual_buckets(maps)
    width = 2.0 * np.pi / _DUAL_BUCKETS
    psi = np.arctan2(-kappa[:, 1], -kappa[:, 0])
    bucket = np.floor(psi / width).astype(np.intp) % _DUAL_BUCKETS
    arcs = cand[bucket]  # (N, M)
    qa, qb = q[arcs], q_next[arcs]  # (N, M, 2)
    k0, k1 = kappa[:, None, 0], kappa[:, None, 1]
    cross, cross_next = qa[..., 0] * k1 - qa[..., 1] * k0, qb[..., 0] * k1 - qb[..., 1] * k0
    dot, dot_next = qa[..., 0] * k0 + qa[..., 1] * k1, qb[..., 0] * k0 + qb[..., 1] * k1
    hit = valid[bucket] & (np.sign(cross) != np.sign(cross_next)) & (dot < 0) & (dot_next < 0)
    pid, col = np.nonzero(hit)
    gi = arcs[pid, col]
    f_lo, f_hi = cross[pid, col], cross_next[pid, col]
    frac = np.divide(f_lo, f_lo - f_hi, out=np.full(f_lo.shape, 0.5), where=f_lo != f_hi)
    t = angles[gi] + np.clip(frac, 0.0, 1.0) * (2.0 * np.pi / angles.size)
    return pid, gi, t


def _dual_angles(maps: EndConditionMaps, kappa: FloatArray) -> FloatArray:
    """Order 2: unit directions where the boundary normal ``q`` points along ``-kappa``.

    Sign changes of ``q x kappa`` on a fine cached grid, located by linear
    interpolation (Newton on the KKT system does the rest).
    """
    angles, q, q_next = _dual_grid(maps)
    across = np.array([kappa[1], -kappa[0]])
    cross, cross_next = q @ across, q_next @ across
    hit = (np.sign(cross) != np.sign(cross_next)) & (q @ kappa < 0) & (q_next @ kappa < 0)
    f_lo, f_hi = cross[hit], cross_next[hit]
    frac = np.divide(f_lo, f_lo - f_hi, out=np.full(f_lo.shape, 0.5), where=f_lo != f_hi)
    t = angles[hit] + np.clip(frac, 0.0, 1.0) * (2.0 * np.pi / angles.size)
    return np.stack([np.cos(t), np.sin(t)], axis=1)


def _tangent_basis(d: FloatArray) -> FloatArray:
    """An orthonormal basis (k - 1, k) of the plane orthogonal to the unit vector ``d``."""
    k = d.size
    q, _ = np.linalg.qr(np.concatenate([d[:, None], np.eye(k)], axis=1))
    return np.asarray(q[:, 1:k].T, dtype=np.float64)


def _support_direction(maps: EndConditionMaps, kappa: FloatArray) -> FloatArray:
    """Orders other than 2: the direction of the boundary point maximising ``kappa . lam``.

    The region ``H(lam) >= 0`` is convex, so this support point is where the boundary
    normal is antiparallel to ``kappa``. Order 1: the sign of ``kappa``. Higher orders:
    the best of a fixed set of directions, refined on three shrinking local grids.
    """
    k = maps.order
    if k == 1:
        return np.array([[1.0 if kappa[0] >= 0 else -1.0]])
    directions, lam, _, _ = _boundary_grid(maps, 2 * _DUAL_GRID)
    best = directions[int(np.argmax(lam @ kappa))]
    step = 2.0 / _DUAL_GRID ** (1.0 / (k - 1))
    offsets = np.linspace(-1.0, 1.0, 5)
    local = np.stack(np.meshgrid(*([offsets] * (k - 1)), indexing="ij"), axis=-1).reshape(-1, k - 1)
    for _ in range(3):
        trial = best + step * (local @ _tangent_basis(best))
        trial /= np.linalg.norm(trial, axis=1, keepdims=True)
        values = _boundary_at(maps, trial)[0] @ kappa
        best = trial[int(np.argmax(values))]
        step *= 0.4
    return best[None, :]


def _along_null(null: FloatArray, q: FloatArray, kappa: FloatArray) -> FloatArray:
    """``t null`` with ``t = sqrt(max(0, -kappa . q) / |q|**2)`` (row-wise)."""
    t = np.sqrt(np.maximum(0.0, -(q @ kappa)) / np.maximum(np.sum(q * q, axis=1), 1e-300))
    return np.asarray(null * t[:, None])


def dual_starts(problem: ReducedProblem, maps: EndConditionMaps) -> tuple[FloatArray, FloatArray]:
    """The dual-direction starts of :func:`boundary_starts` alone (possibly none).

    Multipliers ``r lam_d`` for ``r`` in ``_DUAL_RADII`` at every dual direction, then
    the same again, with ``y = +t null`` and ``-t null``.

    Returns
    -------
    lam : ndarray, shape (S, k)
    y : ndarray, shape (S, n)
    """
    if maps.order == 2:
        dual = _dual_angles(maps, problem.kappa)
    else:
        dual = _support_direction(maps, problem.kappa)
    if not dual.size:
        return np.zeros((0, maps.order)), np.zeros((0, problem.n_free))
    lam_d, null_d, q_d = _boundary_at(maps, dual)
    lam = np.concatenate([lam_d * r for r in _DUAL_RADII])
    y = np.tile(_along_null(null_d, q_d, problem.kappa), (len(_DUAL_RADII), 1))
    return np.concatenate([lam, lam]), np.concatenate([y, -y])


def boundary_starts(
    problem: ReducedProblem,
    maps: EndConditionMaps,
    n_angles: int = 12,
    dual: tuple[FloatArray, FloatArray] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Starts on the boundary of the region where ``H(lam)`` is positive definite.

    When the linear end conditions leave little for ``y`` to do (``f`` small; ``f = 0``
    for a pure ``xi3`` displacement between equilibria), ``y = -H^-1 f`` is nearly
    zero for every multiplier and Newton cannot leave it; the optimum then lies
    along a null vector of a singular ``H``. These starts put ``y = t null`` with
    ``t = +-sqrt(max(0, -kappa . q) / |q|**2)`` along ``n_angles`` fixed directions
    (order 1: the two of the line) and at the dual directions (there also at 0.98 and
    1.02 times the boundary multiplier); for ``f = 0`` the latter are KKT points (up to
    the interpolation of the direction), and the dual bound certifies the best of them
    as the global minimum. ``dual`` passes the result of :func:`dual_starts` when it is
    already at hand.

    Returns
    -------
    lam : ndarray, shape (S, k)
    y : ndarray, shape (S, n)
    """
    _, lam_g, null_g, q_g = _boundary_grid(maps, n_angles)
    lam_d, y_d = dual_starts(problem, maps) if dual is None else dual
    h = lam_d.shape[0] // 2
    y_g = _along_null(null_g, q_g, problem.kappa)
    lam = np.concatenate([lam_g, lam_d[:h]])
    y = np.concatenate([y_g, y_d[:h]])
    return np.concatenate([lam, lam]), np.concatenate([y, -y])


def start_points(
    problem: ReducedProblem,
    maps: EndConditionMaps,
    lam: ArrayLike | None = None,
    boundary: tuple[FloatArray, FloatArray] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The deterministic starts: ``lam`` with their stationary points, then the boundary starts.

    ``lam`` defaults to :func:`multiplier_starts`; ``boundary`` passes the result of
    :func:`boundary_starts` when it is already at hand.

    Returns
    -------
    lam : ndarray, shape (S, k)
    y : ndarray, shape (S, n)
    """
    lam = multiplier_starts(maps) if lam is None else np.asarray(lam, dtype=np.float64)
    lam_b, y_b = boundary_starts(problem, maps) if boundary is None else boundary
    return np.concatenate([lam, lam_b]), np.concatenate([stationary_point(problem, lam), y_b])
