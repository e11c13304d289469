"""End-condition maps of the chained form for inputs in a shifted Legendre basis.

On ``[0, T]`` with ``s = t / T`` the inputs are

    u1(t) = T**-2 sum_k a_k phi_k(s),    u2(t) = T**-2 sum_k b_k phi_k(s),

``phi_k(s) = sqrt(2k + 1) P_k(2s - 1)`` (orthonormal on ``[0, 1]``), so the
scaled coefficients ``a, b`` have the units of a position and the energy is
``integral (u1**2 + u2**2) dt = (|a|**2 + |b|**2) / T**3``. From
``z0 = (x1, x2, x3, v1, v2, v3)`` the end state is exactly (docs/min_energy.md)::

    xi1(T)  = x1 + v1 T + alpha . a           xi1'(T) = v1 + a_0 / T
    xi2(T)  = x2 + v2 T + alpha . b           xi2'(T) = v2 + b_0 / T
    xi3(T)  = x3 + v3 T + b^T N a + (x2 alpha + v2 T nu) . a
    xi3'(T) = v3 + (b^T M a + x2 a_0 + v2 T mu . a) / T

with the moments ``alpha_k = int (1 - s) phi_k``, ``mu_k = int s phi_k``,
``nu_k = int s (1 - s) phi_k`` and the matrices ``M_jk = int psi_j phi_k``,
``N_jk = int (1 - s) psi_j phi_k``, ``psi_j(s) = int_0^s (s - r) phi_j(r) dr``.
They are computed once per basis size by exact polynomial arithmetic in the
Legendre basis (the recurrence ``int P_k = (P_{k+1} - P_{k-1}) / (2k + 1)``
and Legendre products), never by quadrature; ``alpha`` has only two non-zero
entries, ``mu`` two, ``nu`` two, and ``M``, ``N`` are banded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre as leg
from numpy.typing import ArrayLike

from .._validation import FloatArray

__all__ = ["EndConditionMaps", "end_condition_maps", "end_state", "to_power_series"]

#: ``(1 - s)`` and ``s`` as Legendre series in ``x = 2 s - 1``.
_ONE_MINUS_S = np.array([0.5, -0.5])
_S = np.array([0.5, 0.5])


def _mean(c: FloatArray) -> float:
    """``int_0^1 f(s) ds`` of a Legendre series ``c`` in ``x = 2 s - 1`` (its ``P_0`` term)."""
    return float(c[0]) if c.size else 0.0


def _antiderivative(c: FloatArray) -> FloatArray:
    """Legendre series of ``int_0^s f`` (``ds = dx / 2``, lower bound ``x = -1``)."""
    return np.asarray(leg.legint(c, lbnd=-1, scl=0.5), dtype=np.float64)


def _frozen(a: ArrayLike) -> FloatArray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class EndConditionMaps:
    """Moments and matrices of the end-condition maps for ``K`` basis functions.

    Attributes
    ----------
    alpha, mu, nu : ndarray, shape (K,)
        ``int (1 - s) phi_k``, ``int s phi_k``, ``int s (1 - s) phi_k`` over ``[0, 1]``.
    M, N : ndarray, shape (K, K)
        ``int psi_j phi_k`` and ``int (1 - s) psi_j phi_k``.
    to_power : ndarray, shape (K, K)
        Column ``k`` holds the power-series coefficients in ``s`` of ``phi_k``.
    """

    alpha: FloatArray
    mu: FloatArray
    nu: FloatArray
    M: FloatArray
    N: FloatArray
    to_power: FloatArray

    @property
    def n_coefficients(self) -> int:
        """Basis size ``K``."""
        return int(self.alpha.size)


def _shifted_legendre_power(k: int) -> list[float]:
    """Exact power-series coefficients of ``P_k(2 s - 1)``: ``(-1)^(k+j) C(k, j) C(k+j, j)``."""
    return [float((-1) ** (k + j) * math.comb(k, j) * math.comb(k + j, j)) for j in range(k + 1)]


@lru_cache(maxsize=32)
def end_condition_maps(n_coefficients: int) -> EndConditionMaps:
    """The maps of the module docstring for ``K = n_coefficients`` (cached).

    Parameters
    ----------
    n_coefficients : int
        Basis size ``K >= 1`` per input.

    Returns
    -------
    EndConditionMaps
    """
    K = int(n_coefficients)
    scale = np.sqrt(2.0 * np.arange(K) + 1.0)
    phi = [np.eye(K)[k] * scale[k] for k in range(K)]
    psi = [_antiderivative(_antiderivative(p)) for p in phi]
    alpha = [_mean(leg.legmul(_ONE_MINUS_S, p)) for p in phi]
    mu = [_mean(leg.legmul(_S, p)) for p in phi]
    nu = [_mean(leg.legmul(leg.legmul(_S, _ONE_MINUS_S), p)) for p in phi]
    M = np.empty((K, K))
    N = np.empty((K, K))
    for j in range(K):
        for k in range(K):
            prod = leg.legmul(psi[j], phi[k])
            M[j, k] = _mean(prod)
            N[j, k] = _mean(leg.legmul(prod, _ONE_MINUS_S))
    to_power = np.zeros((K, K))
    for k in range(K):
        to_power[: k + 1, k] = scale[k] * np.array(_shifted_legendre_power(k))
    return EndConditionMaps(
        _frozen(alpha), _frozen(mu), _frozen(nu), _frozen(M), _frozen(N), _frozen(to_power)
    )


def end_state(
    maps: EndConditionMaps, z0: ArrayLike, a: ArrayLike, b: ArrayLike, duration: float
) -> FloatArray:
    """Exact state at ``t = T`` from ``z0`` under scaled Legendre coefficients ``a``, ``b``.

    Parameters
    ----------
    maps : EndConditionMaps
    z0 : array_like, shape (6,)
    a, b : array_like, shape (K,)
        Scaled coefficients of ``u1`` and ``u2`` (position units, see the module docstring).
    duration : float
        ``T`` in s.

    Returns
    -------
    ndarray, shape (6,)
    """
    x1, x2, x3, v1, v2, v3 = np.asarray(z0, dtype=np.float64)
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    T = float(duration)
    bNa = float(b @ maps.N @ a)
    bMa = float(b @ maps.M @ a)
    return np.array(
        [
            x1 + v1 * T + float(maps.alpha @ a),
            x2 + v2 * T + float(maps.alpha @ b),
            x3 + v3 * T + bNa + float((x2 * maps.alpha + v2 * T * maps.nu) @ a),
            v1 + a[0] / T,
            v2 + b[0] / T,
            v3 + (bMa + x2 * a[0] + v2 * T * float(maps.mu @ a)) / T,
        ]
    )


def to_power_series(maps: EndConditionMaps, coefficients: ArrayLike, duration: float) -> FloatArray:
    """Power-series coefficients in ``s`` of ``T**-2 sum_k c_k phi_k(s)`` (input units)."""
    c = np.asarray(coefficients, dtype=np.float64)
    return np.asarray(maps.to_power @ c, dtype=np.float64) / float(duration) ** 2
