"""Deterministic starting points of the KKT multi-start (see :mod:`._bilinear`).

Three families, all independent of any randomness:

1. multiplier starts on a polar grid, each with ``y = -H(lam)^-1 f(lam)``;
2. boundary starts: at equally spaced angles, ``lam`` where ``H(lam)`` first turns
   singular and ``y`` along its null vector;
3. the same at the *dual angles*, where the boundary normal is antiparallel to
   ``kappa`` (exact KKT points, certified global, when ``f = 0``); :func:`dual_starts`
   gives these alone (the planner's first stage).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._bilinear import ReducedProblem, stationary_point
from ._legendre import EndConditionMaps

__all__ = [
    "DEFAULT_STARTS",
    "FALLBACK_STARTS",
    "boundary_starts",
    "dual_starts",
    "start_points",
]


def _polar_starts(radii: tuple[float, ...], n_angles: int) -> FloatArray:
    angles = np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)
    pts = [[0.0, 0.0]] + [[r * np.cos(t), r * np.sin(t)] for r in radii for t in angles]
    out = np.array(pts)
    out.setflags(write=False)
    return out


#: Multiplier starts: the origin and a polar grid (5 radii x 16 angles). The multipliers
#: are dimensionless in the scaled coefficients; optima of the benchmark problems lie at
#: radii of about 5 to 600.
DEFAULT_STARTS = _polar_starts((15.0, 40.0, 100.0, 250.0, 600.0), 16)

#: A denser and wider grid, tried (with more iterations) only when no default start converges.
FALLBACK_STARTS = _polar_starts((3.0, 10.0, 30.0, 90.0, 270.0, 810.0, 2400.0), 24)


def _boundary_at(
    maps: EndConditionMaps, angles: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Boundary multipliers, unit null vectors and curvatures at ``angles`` (shape (A,)).

    For ``lam = rho (cos t, sin t)`` the lower-left block of ``H`` is ``rho G_t`` with
    ``G_t = (cos t N + sin t M)[2:, 2:] / 2``; ``H`` first turns singular at
    ``rho = 1 / sigma_1(G_t)``, with null vector ``(v_1, -u_1) / sqrt(2)`` from the
    leading singular pair. The curvature is ``q_i = null^T Q_i null``; it is normal
    to the boundary of the region where ``H`` is positive definite.

    Returns
    -------
    lam : ndarray, shape (A, 2)
    null : ndarray, shape (A, n)
    curvature : ndarray, shape (A, 2)
    """
    blocks = (0.5 * maps.N[2:, 2:], 0.5 * maps.M[2:, 2:])
    cos, sin = np.cos(angles), np.sin(angles)
    G = cos[:, None, None] * blocks[0] + sin[:, None, None] * blocks[1]
    U, sigma, Vt = np.linalg.svd(G)
    lam = np.stack([cos, sin], axis=1) / sigma[:, :1]
    null = np.concatenate([Vt[:, 0, :], -U[:, :, 0]], axis=1) / np.sqrt(2.0)
    m = blocks[0].shape[0]
    # y^T Q_i y = y_b^T (2 blocks_i) y_a
    null_a, null_b = null[:, :m], null[:, m:]
    curvature = np.stack([2.0 * ((null_b @ b) * null_a).sum(axis=1) for b in blocks], axis=1)
    return lam, null, curvature


@lru_cache(maxsize=64)
def _boundary_grid(
    maps: EndConditionMaps, n_angles: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Angles and :func:`_boundary_at` on a uniform grid of angles (cached per basis)."""
    angles = np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)
    out = (angles, *_boundary_at(maps, angles))
    for arr in out:
        arr.setflags(write=False)
    return out


#: Angles of the grid on which the dual angles are bracketed.
_DUAL_GRID = 1440

#: Dual-angle starts on the boundary and 2 % inside and outside it: when ``f`` is small but
#: not zero the optimum sits just off the boundary, where Newton from the boundary itself
#: (``H`` singular) can go astray.
_DUAL_RADII = (1.0, 0.98, 1.02)


@lru_cache(maxsize=64)
def _dual_grid(maps: EndConditionMaps) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Angles, curvatures ``q`` and the curvatures at the next angle on the dual grid."""
    angles, _, _, q = _boundary_grid(maps, _DUAL_GRID)
    q_next = np.roll(q, -1, axis=0)
    q_next.setflags(write=False)
    return angles, q, q_next


def _dual_angles(maps: EndConditionMaps, kappa: FloatArray) -> FloatArray:
    """Angles where the boundary normal ``q`` points along ``-kappa`` (the dual optimum).

    Sign changes of ``q x kappa`` on a fine cached grid, located by linear
    interpolation (Newton on the KKT system does the rest).
    """
    angles, q, q_next = _dual_grid(maps)
    across = np.array([kappa[1], -kappa[0]])
    cross, cross_next = q @ across, q_next @ across
    hit = (np.sign(cross) != np.sign(cross_next)) & (q @ kappa < 0) & (q_next @ kappa < 0)
    f_lo, f_hi = cross[hit], cross_next[hit]
    frac = np.divide(f_lo, f_lo - f_hi, out=np.full(f_lo.shape, 0.5), where=f_lo != f_hi)
    return np.asarray(angles[hit] + np.clip(frac, 0.0, 1.0) * (2.0 * np.pi / angles.size))


def _along_null(null: FloatArray, q: FloatArray, kappa: FloatArray) -> FloatArray:
    """``t null`` with ``t = sqrt(max(0, -kappa . q) / |q|**2)`` (row-wise)."""
    t = np.sqrt(np.maximum(0.0, -(q @ kappa)) / np.maximum(np.sum(q * q, axis=1), 1e-300))
    return np.asarray(null * t[:, None])


def dual_starts(problem: ReducedProblem, maps: EndConditionMaps) -> tuple[FloatArray, FloatArray]:
    """The dual-angle starts of :func:`boundary_starts` alone (possibly none).

    Multipliers ``r lam_d`` for ``r`` in ``_DUAL_RADII`` at every dual angle, then
    the same again, with ``y = +t null`` and ``-t null``.

    Returns
    -------
    lam : ndarray, shape (S, 2)
    y : ndarray, shape (S, n)
    """
    dual = _dual_angles(maps, problem.kappa)
    if not dual.size:
        return np.zeros((0, 2)), np.zeros((0, problem.n_free))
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
    ``t = +-sqrt(max(0, -kappa . q) / |q|**2)`` at ``n_angles`` equally spaced
    angles and at the angles where ``q`` is antiparallel to ``kappa`` (there also
    at 0.98 and 1.02 times the boundary multiplier); for
    ``f = 0`` the latter are KKT points (up to the interpolation of the angle),
    and the dual bound certifies the best of them as the global minimum.
    ``dual`` passes the result of :func:`dual_starts` when it is already at hand.

    Returns
    -------
    lam : ndarray, shape (S, 2)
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
    lam: ArrayLike = DEFAULT_STARTS,
    boundary: tuple[FloatArray, FloatArray] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The deterministic starts: ``lam`` with their stationary points, then the boundary starts.

    ``boundary`` passes the result of :func:`boundary_starts` when it is already at hand.

    Returns
    -------
    lam : ndarray, shape (S, 2)
    y : ndarray, shape (S, n)
    """
    lam = np.asarray(lam, dtype=np.float64)
    lam_b, y_b = boundary_starts(problem, maps) if boundary is None else boundary
    return np.concatenate([lam, lam_b]), np.concatenate([stationary_point(problem, lam), y_b])
