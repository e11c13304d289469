"""End-condition maps of the chained form for inputs in a shifted Legendre basis.

For the chained form of order ``k`` on ``[0, T]``, with ``s = t / T``, the inputs are

    u1(t) = T**-k sum_i a_i phi_i(s),    u2(t) = T**-k sum_i b_i phi_i(s),

``phi_i(s) = sqrt(2i + 1) P_i(2s - 1)`` (orthonormal on ``[0, 1]``), so the scaled
coefficients ``a, b`` have the units of a position and the energy is
``integral (u1**2 + u2**2) dt = (|a|**2 + |b|**2) / T**(2k - 1)``. In the scaled
time ``s`` the chain is the same chain with ``T = 1``:
``d^k xi1/ds^k = alpha(s) = sum a_i phi_i``, ``d^k xi2/ds^k = beta(s)``,
``d^k xi3/ds^k = xi2 alpha``, ..., from the scaled state ``w_{d,j} = T**d xi_j^(d)``.

With ``omega_p(s) = (1 - s)**p / p!`` the end values are exactly (docs/min_energy.md)::

    w_{d,1}(1) = sum_{e=d}^{k-1} w_{e,1} / (e - d)! + sum_i moments[p, 0, i] a_i
    w_{d,2}(1) = (the same with b)
    w_{d,3}(1) = sum_{e=d}^{k-1} w_{e,3} / (e - d)! + sum_i (sum_e w_{e,2} moments[p, e, i]) a_i
                 + b^T bilinear[p] a,                                  p = k - 1 - d,

with the moments ``moments[p, e, i] = int omega_p(s) s**e / e! phi_i(s) ds`` and the
matrices ``bilinear[p, j, i] = int omega_p psi_j phi_i``, ``psi_j`` the ``k``-fold
antiderivative of ``phi_j`` from 0 (all over ``[0, 1]``). ``moments[p, 0, i]`` vanishes
for ``i > p`` (orthogonality), so the ``k`` conditions on ``xi1`` fix ``a_0..a_{k-1}``
by a triangular solve, and likewise ``b``. For the paper's order 2 these are the familiar
``alpha = moments[1, 0]``, ``nu = moments[1, 1]``, ``mu = moments[0, 1]``,
``N = bilinear[1]``, ``M = bilinear[0]``.

They are computed once per basis size and order by exact polynomial arithmetic in the
Legendre basis (``int P_i = (P_{i+1} - P_{i-1}) / (2i + 1)`` and Legendre products),
never by quadrature. :func:`piece_maps` gives the local power series of the basis on
sub-intervals (the inputs of the planner's polynomial segments).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre as leg
from numpy.typing import ArrayLike

from .._validation import FloatArray

__all__ = [
    "EndConditionMaps",
    "end_condition_maps",
    "end_state",
    "piece_maps",
    "to_power_series",
]

#: ``(1 - s)`` and ``s`` as Legendre series in ``x = 2 s - 1``.
_ONE_MINUS_S = np.array([0.5, -0.5])
_S = np.array([0.5, 0.5])


def _mean(c: np.ndarray) -> float:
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
    """Moments and matrices of the end-condition maps for ``K`` basis functions, order ``k``.

    Attributes
    ----------
    order : int
        Order ``k`` of the chain.
    moments : ndarray, shape (k, k, K)
        ``moments[p, e, i] = int (1 - s)**p / p! s**e / e! phi_i(s) ds``.
    bilinear : ndarray, shape (k, K, K)
        ``bilinear[p, j, i] = int (1 - s)**p / p! psi_j(s) phi_i(s) ds``.
    to_power : ndarray, shape (K, K)
        Column ``i`` holds the power-series coefficients in ``s`` of ``phi_i``.
    """

    order: int
    moments: FloatArray
    bilinear: FloatArray
    to_power: FloatArray

    @property
    def n_coefficients(self) -> int:
        """Basis size ``K``."""
        return int(self.to_power.shape[0])


def _shifted_legendre_power(k: int) -> list[float]:
    """Exact power-series coefficients of ``P_k(2 s - 1)``: ``(-1)^(k+j) C(k, j) C(k+j, j)``."""
    return [float((-1) ** (k + j) * math.comb(k, j) * math.comb(k + j, j)) for j in range(k + 1)]


def _weight(p: int, e: int) -> FloatArray:
    """Legendre series of ``(1 - s)**p / p! * s**e / e!``."""
    c = np.array([1.0 / (math.factorial(p) * math.factorial(e))])
    for _ in range(p):
        c = leg.legmul(c, _ONE_MINUS_S)
    for _ in range(e):
        c = leg.legmul(c, _S)
    return np.asarray(c, dtype=np.float64)


@lru_cache(maxsize=64)
def end_condition_maps(n_coefficients: int, order: int = 2) -> EndConditionMaps:
    """The maps of the module docstring for ``K = n_coefficients`` and ``k = order`` (cached).

    Parameters
    ----------
    n_coefficients : int
        Basis size ``K >= 1`` per input.
    order : int
        Order ``k >= 1`` of the chain.

    Returns
    -------
    EndConditionMaps
    """
    K, k = int(n_coefficients), int(order)
    scale = np.sqrt(2.0 * np.arange(K) + 1.0)
    phi = [np.eye(K)[i] * scale[i] for i in range(K)]
    psi = []
    for p in phi:
        c = p
        for _ in range(k):
            c = _antiderivative(c)
        psi.append(c)
    moments = np.empty((k, k, K))
    bilinear = np.empty((k, K, K))
    for p in range(k):
        for e in range(k):
            w = _weight(p, e)
            moments[p, e] = [_mean(leg.legmul(w, ph)) for ph in phi]
        w = _weight(p, 0)
        for j in range(K):
            for i in range(K):
                bilinear[p, j, i] = _mean(leg.legmul(leg.legmul(psi[j], phi[i]), w))
    to_power = np.zeros((K, K))
    for i in range(K):
        to_power[: i + 1, i] = scale[i] * np.array(_shifted_legendre_power(i))
    return EndConditionMaps(k, _frozen(moments), _frozen(bilinear), _frozen(to_power))


@lru_cache(maxsize=64)
def piece_maps(n_coefficients: int, n_pieces: int) -> FloatArray:
    """Local power series of the basis on ``n_pieces`` equal sub-intervals of ``[0, 1]``.

    On piece ``q``, ``s = (q + r) / P`` with ``r in [0, 1]``:
    ``phi_i(s) = sum_m maps[q, m, i] r**m``, the Taylor coefficients
    ``phi_i^(m)(q / P) / (m! P**m)`` (Legendre derivatives and Clenshaw sums: the
    local coefficients stay small where the global power series of ``phi_i`` cancels).
    For one piece this is :attr:`EndConditionMaps.to_power` (exact integers).

    Returns
    -------
    ndarray, shape (n_pieces, K, K)
        Read-only.
    """
    K, P = int(n_coefficients), int(n_pieces)
    if P == 1:
        out = end_condition_maps(K, 1).to_power[None].copy()
        out.setflags(write=False)
        return out
    scale = np.sqrt(2.0 * np.arange(K) + 1.0)
    out = np.zeros((P, K, K))
    h = 1.0 / P
    for i in range(K):
        c = np.zeros(K)
        c[i] = scale[i]
        x = 2.0 * np.arange(P) * h - 1.0
        for m in range(i + 1):
            out[:, m, i] = leg.legval(x, c) * h**m / math.factorial(m)
            c = np.asarray(leg.legder(c, scl=2.0), dtype=np.float64)
    out.setflags(write=False)
    return out


def end_state(
    maps: EndConditionMaps, z0: ArrayLike, a: ArrayLike, b: ArrayLike, duration: float
) -> FloatArray:
    """Exact state at ``t = T`` of the chain of length 3 under scaled coefficients ``a``, ``b``.

    Parameters
    ----------
    maps : EndConditionMaps
        Maps of the chain's order ``k``.
    z0 : array_like, shape (3 k,)
        Start state ``(xi1, xi2, xi3, xi1', ...)``.
    a, b : array_like, shape (K,)
        Scaled coefficients of ``u1`` and ``u2`` (position units, see the module docstring).
    duration : float
        ``T`` in s.

    Returns
    -------
    ndarray, shape (3 k,)
    """
    k = maps.order
    T = float(duration)
    powers = T ** np.arange(k)
    w = np.asarray(z0, dtype=np.float64).reshape(k, 3) * powers[:, None]  # scaled, w[d, j]
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    out = np.empty((k, 3))
    for d in range(k):
        p = k - 1 - d
        taylor = np.sum([w[e] / math.factorial(e - d) for e in range(d, k)], axis=0)
        mom = maps.moments[p]
        out[d, 0] = taylor[0] + mom[0] @ a
        out[d, 1] = taylor[1] + mom[0] @ b
        out[d, 2] = taylor[2] + (w[:, 1] @ mom) @ a + b @ maps.bilinear[p] @ a
    return np.asarray((out / powers[:, None]).reshape(-1), dtype=np.float64)


def to_power_series(maps: EndConditionMaps, coefficients: ArrayLike, duration: float) -> FloatArray:
    """Power-series coefficients in ``s`` of ``T**-k sum_i c_i phi_i(s)`` (input units)."""
    c = np.asarray(coefficients, dtype=np.float64)
    return np.asarray(maps.to_power @ c, dtype=np.float64) / float(duration) ** maps.order
