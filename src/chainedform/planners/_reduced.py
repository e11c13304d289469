"""The reduced minimum-energy problem: free Legendre coefficients, objective, constraints.

The linear end conditions fix the first two coefficients of each input; what is left is
``minimise |y|**2 + offset`` subject to two quadratic equality constraints (see
:mod:`._bilinear`, which solves it).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._legendre import EndConditionMaps

__all__ = ["ReducedProblem", "reduce_problem"]


@dataclass(frozen=True, eq=False)
class ReducedProblem:
    """The reduced problem of the module docstring.

    Attributes
    ----------
    Q : ndarray, shape (2, n, n)
    f : ndarray, shape (2, n)
    kappa : ndarray, shape (2,)
    offset : float
        ``|a_01|**2 + |b_01|**2``, energy of the fixed coefficients (times ``T**3``).
    a01, b01 : ndarray, shape (2,)
        Coefficients 0 and 1 of ``a`` and ``b``, fixed by the linear end conditions.
    """

    Q: FloatArray
    f: FloatArray
    kappa: FloatArray
    offset: float
    a01: FloatArray
    b01: FloatArray

    @property
    def n_free(self) -> int:
        """Number ``n`` of free coefficients."""
        return int(self.f.shape[1])

    def coefficients(self, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Full scaled coefficient vectors ``(a, b)``, each shape ``(K,)``, from ``y``."""
        y = np.asarray(y, dtype=np.float64)
        m = self.n_free // 2
        return np.concatenate([self.a01, y[:m]]), np.concatenate([self.b01, y[m:]])

    def residuals(self, y: ArrayLike) -> FloatArray:
        """``(c_1(y), c_2(y))``: errors of ``xi3`` and ``T xi3'`` at the end, shape ``(2,)``."""
        y = np.asarray(y, dtype=np.float64)
        return np.einsum("ijk,j,k->i", self.Q, y, y) + 2.0 * self.f @ y + self.kappa


def reduce_problem(
    maps: EndConditionMaps, z0: ArrayLike, goal: ArrayLike, duration: float
) -> ReducedProblem:
    """Eliminate the linear end conditions from ``z0`` to ``goal`` in time ``duration``.

    Parameters
    ----------
    maps : EndConditionMaps
        Maps for ``K >= 3`` coefficients.
    z0, goal : array_like, shape (6,)
    duration : float
        ``T`` in s.
    """
    x1, x2, x3, v1, v2, v3 = np.asarray(z0, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    T = float(duration)
    alpha, K = maps.alpha, maps.n_coefficients
    m = K - 2
    # alpha = (1/2, -sqrt(3)/6, 0, ...): a_0 from xi1', then a_1 from xi1.
    a0 = T * (g[3] - v1)
    a01 = np.array([a0, (g[0] - x1 - v1 * T - alpha[0] * a0) / alpha[1]])
    b0 = T * (g[4] - v2)
    b01 = np.array([b0, (g[1] - x2 - v2 * T - alpha[0] * b0) / alpha[1]])
    N, M = maps.N, maps.M
    # c = b^T B a + p . a - r with a = (a01, ya), b = (b01, yb), for (B, p, r) =
    # (N, x2 alpha + v2 T nu, g3 - x3 - v3 T) and (M, x2 e_0 + v2 T mu, T (g6 - v3)).
    pN = x2 * alpha + v2 * T * maps.nu
    pM = v2 * T * maps.mu
    pM[0] += x2
    f = np.empty((2, 2 * m))
    f[0, :m] = 0.5 * (b01 @ N[:2, 2:] + pN[2:])
    f[0, m:] = 0.5 * (N[2:, :2] @ a01)
    f[1, :m] = 0.5 * (b01 @ M[:2, 2:] + pM[2:])
    f[1, m:] = 0.5 * (M[2:, :2] @ a01)
    kappa = np.array(
        [
            b01 @ N[:2, :2] @ a01 + pN[:2] @ a01 - (g[2] - x3 - v3 * T),
            b01 @ M[:2, :2] @ a01 + pM[:2] @ a01 - T * (g[5] - v3),
        ]
    )
    return ReducedProblem(_quadratic_part(maps), f, kappa, float(a01 @ a01 + b01 @ b01), a01, b01)


@lru_cache(maxsize=32)
def _quadratic_part(maps: EndConditionMaps) -> FloatArray:
    """``Q`` of the reduced problem (independent of the states and the duration), read-only."""
    m = maps.n_coefficients - 2
    Q = np.zeros((2, 2 * m, 2 * m))
    for i, B in enumerate((maps.N, maps.M)):
        Q[i, :m, m:] = 0.5 * B[2:, 2:].T
        Q[i, m:, :m] = 0.5 * B[2:, 2:]
    Q.setflags(write=False)
    return Q
