"""Private: phase durations of a state-switching plan for each objective.

On a chain of order ``k`` a rest-to-rest phase moving by ``D`` in time ``T`` along
a profile with energy coefficient ``e`` and peak coefficient ``c`` costs
``e D**2 / T**(2k - 1)`` and peaks at ``c abs(D) / T**k`` (see
:mod:`chainedform.profiles`). With ``a_i = abs(D_i)**(1/k)``:

* energy, total ``T``: ``(2k - 1) e D_i**2 / T_i**(2k) = lambda`` (Lagrange), so
  ``T_i = T a_i / S``, ``S = sum a_i``, energy ``e S**(2k) / T**(2k - 1)``;
* peak, total ``T``: minimise ``max_i abs(u_i) / U_i`` (``U = (1, 1)`` unless
  ``max_input`` is given): all phases share the ratio, ``T_i = T b_i / S_w`` with
  ``b_i = (abs(D_i) / U_i)**(1/k)``, ratio ``c S_w**k / T**k``, ``S_w = sum b_i``;
* time under ``abs(u_j) <= U_j``: ``T_i = (c abs(D_i) / U_i)**(1/k)``, total
  ``c**(1/k) S_w``;
* energy, total ``T`` and bounds: ``T_i = max(m_i, mu a_i)`` with ``m_i`` the
  bound-limited minimum and ``mu`` such that the durations add up to ``T`` (KKT of a
  convex problem), solved exactly on the piecewise-linear sum.

Slots with zero displacement get duration 0 (they are dropped).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._validation import FloatArray

__all__ = [
    "energy_split",
    "energy_split_bounded",
    "equal_split",
    "min_time_split",
    "peak_split",
]

#: Relative slack of the KKT search of :func:`energy_split_bounded` (rounding only).
_KKT_RTOL = 1e-12


def _bounds_of(inputs: Sequence[int], max_input: tuple[float, float] | None) -> FloatArray:
    if max_input is None:
        return np.ones(len(inputs))
    return np.array([max_input[i - 1] for i in inputs], dtype=np.float64)


def equal_split(disp: FloatArray, duration: float) -> FloatArray:
    """``duration`` for every slot with a non-zero displacement."""
    return np.where(disp != 0.0, duration, 0.0)


def _share(a: FloatArray, total: float) -> FloatArray:
    s = float(a.sum())
    return total * a / s if s > 0.0 else np.zeros_like(a)


def energy_split(disp: FloatArray, total: float, order: int) -> FloatArray:
    """Energy-optimal durations ``T_i = total abs(D_i)**(1/k) / S``."""
    return _share(np.abs(disp) ** (1.0 / order), total)


def peak_split(
    disp: FloatArray,
    total: float,
    inputs: Sequence[int],
    max_input: tuple[float, float] | None,
    order: int,
) -> FloatArray:
    """Durations that minimise the largest ``abs(u_i) / U_i`` over the plan (all phases equal)."""
    return _share((np.abs(disp) / _bounds_of(inputs, max_input)) ** (1.0 / order), total)


def min_time_split(
    disp: FloatArray,
    inputs: Sequence[int],
    max_input: tuple[float, float],
    peak_coefficient: float,
    order: int,
) -> FloatArray:
    """Shortest durations under ``abs(u_j) <= U_j``: ``(c abs(D_i) / U_i)**(1/k)``."""
    return (peak_coefficient * np.abs(disp) / _bounds_of(inputs, max_input)) ** (1.0 / order)


def energy_split_bounded(
    disp: FloatArray, total: float, lower: FloatArray, order: int
) -> FloatArray | None:
    """Energy-optimal durations adding up to ``total`` with ``T_i >= lower_i``.

    KKT: ``T_i = max(lower_i, mu a_i)``, ``a_i = abs(D_i)**(1/k)``; with the phases sorted
    by ``beta_i = lower_i / a_i`` the first ``j`` are free and
    ``mu = (total - sum_{fixed} lower) / sum_{free} a_i`` for the ``j`` with
    ``beta_j <= mu <= beta_{j+1}``. Returns ``None`` when ``sum(lower) > total``.
    """
    a = np.abs(disp) ** (1.0 / order)
    idx = np.nonzero(a > 0.0)[0]
    out = np.zeros_like(a)
    if idx.size == 0:
        return out
    low = lower[idx]
    if float(low.sum()) > total * (1.0 + _KKT_RTOL):
        return None
    ranked = np.argsort(low / a[idx])
    a_s, low_s = a[idx][ranked], low[ranked]
    beta = low_s / a_s
    n = idx.size
    mu = 0.0
    for j in range(1, n + 1):
        mu = (total - float(low_s[j:].sum())) / float(a_s[:j].sum())
        if mu >= beta[j - 1] * (1.0 - _KKT_RTOL) and (j == n or mu <= beta[j]):
            break
    out[idx] = np.maximum(low, mu * a[idx])
    return out
