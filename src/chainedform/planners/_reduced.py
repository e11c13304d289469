"""The reduced minimum-energy problem: fixed and free Legendre coefficients, constraints.

The ``k`` linear end conditions on ``xi1`` (and on ``xi2``) fix the first ``k``
coefficients of ``u1`` (and ``u2``) by a triangular solve (:func:`fixed_coefficients`,
every chain length). For chains of length 3 what is left is
``minimise |y|**2 + offset`` subject to ``k`` quadratic equality constraints
(:class:`ReducedProblem`, solved by :mod:`._bilinear`); longer chains add polynomial
constraints (:mod:`._min_energy_chain`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._legendre import EndConditionMaps

__all__ = [
    "ReducedBatch",
    "ReducedProblem",
    "constraint_blocks",
    "fixed_coefficients",
    "reduce_batch",
    "reduce_problem",
]


def scaled_state(z: ArrayLike, order: int, length: int, duration: ArrayLike) -> FloatArray:
    """``w[..., d, j] = T**d xi_j^(d)``: states in the scaled time ``s = t / T``, shape
    ``(..., k, n)`` (``duration`` a number or one per state)."""
    z = np.asarray(z, dtype=np.float64)
    w = z.reshape(*z.shape[:-1], order, length)
    if order == 1:
        return w.copy()
    T = np.asarray(duration, dtype=np.float64)[..., None, None]
    return np.asarray(w * T ** np.arange(order)[:, None], dtype=np.float64)


@lru_cache(maxsize=16)
def _taylor_matrix(order: int) -> FloatArray:
    """``M[d, e] = 1 / (e - d)!`` for ``e >= d`` (else 0), shape ``(k, k)``."""
    out = np.zeros((order, order))
    for d in range(order):
        for e in range(d, order):
            out[d, e] = 1.0 / math.factorial(e - d)
    out.setflags(write=False)
    return out


def free_motion(w: FloatArray) -> FloatArray:
    """Row ``d``: ``sum_{e=d}^{k-1} w[e] / (e - d)!``, the ``d``-th derivative at ``s = 1`` of
    the free motion (zero ``k``-th derivative) from the scaled states ``w`` (``(..., k, n)``)."""
    return np.asarray(_taylor_matrix(w.shape[-2]) @ w, dtype=np.float64)


def fixed_coefficients(
    maps: EndConditionMaps, w0: FloatArray, goal: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The first ``k`` scaled coefficients of ``u1`` and ``u2``, fixed by ``xi1``, ``xi2``.

    Parameters
    ----------
    maps : EndConditionMaps
    w0, goal : ndarray, shape (..., k, n)
        Scaled start and goal states (:func:`scaled_state`).

    Returns
    -------
    a_fixed, b_fixed : ndarray, shape (..., k)
    """
    k = maps.order
    rest = goal[..., :2] - free_motion(w0[..., :2])  # rows d
    out = np.zeros((*rest.shape[:-2], 2, k))
    for p in range(k):
        row = maps.moments[p, 0]
        out[..., p] = (rest[..., k - 1 - p, :] - out[..., :p] @ row[:p]) / row[p]
    return out[..., 0, :], out[..., 1, :]


@dataclass(frozen=True, eq=False)
class ReducedProblem:
    """The reduced problem of a chain of length 3 (module docstring).

    Constraint ``i`` is the end condition on ``d^i xi3 / ds^i`` (``T**i xi3^(i)``),
    ``i = 0..k-1``.

    Attributes
    ----------
    Q : ndarray, shape (k, n, n)
    f : ndarray, shape (k, n)
    kappa : ndarray, shape (k,)
    offset : float
        ``|a_fixed|**2 + |b_fixed|**2``, energy of the fixed coefficients (times ``T**(2k-1)``).
    a_fixed, b_fixed : ndarray, shape (k,)
        Coefficients ``0..k-1`` of ``a`` and ``b``, fixed by the linear end conditions.
    """

    Q: FloatArray
    f: FloatArray
    kappa: FloatArray
    offset: float
    a_fixed: FloatArray
    b_fixed: FloatArray

    @property
    def n_free(self) -> int:
        """Number ``n`` of free coefficients."""
        return int(self.f.shape[1])

    @property
    def n_constraints(self) -> int:
        """Number of quadratic constraints (the order ``k``)."""
        return int(self.kappa.shape[0])

    def coefficients(self, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Full scaled coefficient vectors ``(a, b)``, each shape ``(K,)``, from ``y``."""
        y = np.asarray(y, dtype=np.float64)
        m = self.n_free // 2
        return np.concatenate([self.a_fixed, y[:m]]), np.concatenate([self.b_fixed, y[m:]])

    def residuals(self, y: ArrayLike) -> FloatArray:
        """``c_i(y)``: errors of ``T**i xi3^(i)`` at the end, shape ``(k,)``."""
        y = np.asarray(y, dtype=np.float64)
        return np.einsum("ijk,j,k->i", self.Q, y, y) + 2.0 * self.f @ y + self.kappa


@dataclass(frozen=True, eq=False)
class ReducedBatch:
    """The reduced problems of ``N`` chains of length 3 sharing one basis (module docstring).

    Attributes
    ----------
    Q : ndarray, shape (k, n, n)
        Shared by every problem (depends on ``K`` and ``k`` only).
    f : ndarray, shape (N, k, n)
    kappa : ndarray, shape (N, k)
    offset : ndarray, shape (N,)
    a_fixed, b_fixed : ndarray, shape (N, k)
    """

    Q: FloatArray
    f: FloatArray
    kappa: FloatArray
    offset: FloatArray
    a_fixed: FloatArray
    b_fixed: FloatArray

    def __len__(self) -> int:
        return int(self.kappa.shape[0])

    @property
    def n_free(self) -> int:
        """Number ``n`` of free coefficients."""
        return int(self.Q.shape[1])

    def problem(self, i: int) -> ReducedProblem:
        """Problem ``i`` alone."""
        return ReducedProblem(
            self.Q,
            self.f[i],
            self.kappa[i],
            float(self.offset[i]),
            self.a_fixed[i],
            self.b_fixed[i],
        )

    def coefficients(self, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Full scaled coefficients ``(a, b)``, each ``(N, K)``, from ``y`` (N, n)."""
        y = np.asarray(y, dtype=np.float64)
        m = self.n_free // 2
        return (
            np.concatenate([self.a_fixed, y[:, :m]], axis=1),
            np.concatenate([self.b_fixed, y[:, m:]], axis=1),
        )


def reduce_batch(
    maps: EndConditionMaps, z0: ArrayLike, goal: ArrayLike, duration: ArrayLike
) -> ReducedBatch:
    """Eliminate the linear end conditions of ``N`` problems at once.

    Parameters
    ----------
    maps : EndConditionMaps
        Maps of the chain's order ``k`` for ``K > k`` coefficients.
    z0, goal : array_like, shape (N, 3 k)
    duration : float or array_like, shape (N,)
        ``T`` in s.
    """
    k = maps.order
    z0 = np.atleast_2d(np.asarray(z0, dtype=np.float64))
    w0 = scaled_state(z0, k, 3, duration)
    g = scaled_state(np.atleast_2d(np.asarray(goal, dtype=np.float64)), k, 3, duration)
    a_f, b_f = fixed_coefficients(maps, w0, g)
    K = maps.n_coefficients
    m = K - k
    N = w0.shape[0]
    B_ab, B_ba, B_aa, moments = _constraint_parts(maps)
    # c_i = b^T B a + q . a - r with q = sum_e w0[e, xi2] moments[p, e], p = k - 1 - i.
    q = (w0[:, :, 1] @ moments.reshape(k, k * K)).reshape(N, k, K)
    r = g[:, :, 2] - free_motion(w0[:, :, 2:3])[:, :, 0]
    f = np.empty((N, k, 2 * m))
    f[:, :, :m] = 0.5 * (np.einsum("nj,ijl->nil", b_f, B_ab) + q[:, :, k:])
    f[:, :, m:] = 0.5 * np.einsum("ilj,nj->nil", B_ba, a_f)
    kappa = np.einsum("nj,ijl,nl->ni", b_f, B_aa, a_f) + np.einsum("nil,nl->ni", q[:, :, :k], a_f)
    kappa -= r
    offset = np.sum(a_f * a_f, axis=1) + np.sum(b_f * b_f, axis=1)
    return ReducedBatch(_quadratic_part(maps), f, kappa, offset, a_f, b_f)


def reduce_problem(
    maps: EndConditionMaps, z0: ArrayLike, goal: ArrayLike, duration: float
) -> ReducedProblem:
    """Eliminate the linear end conditions from ``z0`` to ``goal`` in time ``duration``.

    Parameters
    ----------
    maps : EndConditionMaps
        Maps of the chain's order ``k`` for ``K > k`` coefficients.
    z0, goal : array_like, shape (3 k,)
    duration : float
        ``T`` in s.
    """
    return reduce_batch(maps, z0, goal, duration).problem(0)


@lru_cache(maxsize=64)
def _constraint_parts(
    maps: EndConditionMaps,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Parts of ``bilinear[k-1-i]`` in constraint order: ``[:k, k:]``, ``[k:, :k]``,
    ``[:k, :k]``, and ``moments[k-1-i]`` laid out as ``(k_e, k_i, K)``."""
    k = maps.order
    B = maps.bilinear[::-1]
    out = (
        np.ascontiguousarray(B[:, :k, k:]),
        np.ascontiguousarray(B[:, k:, :k]),
        np.ascontiguousarray(B[:, :k, :k]),
        np.ascontiguousarray(np.transpose(maps.moments[::-1], (1, 0, 2))),
    )
    for arr in out:
        arr.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def constraint_blocks(maps: EndConditionMaps) -> FloatArray:
    """Lower-left blocks ``Q_i[m:, :m] = bilinear[k-1-i][k:, k:] / 2``, shape ``(k, m, m)``."""
    k = maps.order
    out = np.stack([0.5 * maps.bilinear[k - 1 - i][k:, k:] for i in range(k)])
    out.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def _quadratic_part(maps: EndConditionMaps) -> FloatArray:
    """``Q`` of the reduced problem (independent of the states and the duration), read-only."""
    blocks = constraint_blocks(maps)
    k, m, _ = blocks.shape
    Q = np.zeros((k, 2 * m, 2 * m))
    for i in range(k):
        Q[i, :m, m:] = blocks[i].T
        Q[i, m:, :m] = blocks[i]
    Q.setflags(write=False)
    return Q
