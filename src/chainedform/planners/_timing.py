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

import math
from collections.abc import Sequence

import numpy as np

__all__ = [
    "energy_split",
    "energy_split_bounded",
    "equal_split",
    "min_time_split",
    "peak_split",
    "sum_in_order",
]

#: Relative slack of the KKT search of :func:`energy_split_bounded` (rounding only).
_KKT_RTOL = 1e-12


Durations = tuple[float, ...]


def _root(m: float, e: float) -> float:
    """``m**e`` as numpy raises arrays to a power (``e = 1/2`` by a square root)."""
    return math.sqrt(m) if e == 0.5 else m**e


def sum_in_order(values: Sequence[float]) -> float:
    """The sum in order, left to right (as numpy sums a handful of numbers)."""
    out = 0.0
    for v in values:
        out += v
    return out


def _bounds_of(inputs: Sequence[int], max_input: tuple[float, float] | None) -> Durations:
    if max_input is None:
        return (1.0,) * len(inputs)
    return tuple(float(max_input[i - 1]) for i in inputs)


def equal_split(disp: Sequence[float], duration: float) -> Durations:
    """``duration`` for every slot with a non-zero displacement."""
    return tuple(duration if d != 0.0 else 0.0 for d in disp)


def _share(a: Sequence[float], total: float) -> Durations:
    s = sum_in_order(a)
    return tuple(total * v / s for v in a) if s > 0.0 else (0.0,) * len(a)


def energy_split(disp: Sequence[float], total: float, order: int) -> Durations:
    """Energy-optimal durations ``T_i = total abs(D_i)**(1/k) / S``."""
    e = 1.0 / order
    return _share([_root(abs(d), e) for d in disp], total)


def peak_split(
    disp: Sequence[float],
    total: float,
    inputs: Sequence[int],
    max_input: tuple[float, float] | None,
    order: int,
) -> Durations:
    """Durations that minimise the largest ``abs(u_i) / U_i`` over the plan (all phases equal)."""
    e = 1.0 / order
    bounds = _bounds_of(inputs, max_input)
    return _share([_root(abs(d) / u, e) for d, u in zip(disp, bounds, strict=True)], total)


def min_time_split(
    disp: Sequence[float],
    inputs: Sequence[int],
    max_input: tuple[float, float],
    peak_coefficient: float,
    order: int,
) -> Durations:
    """Shortest durations under ``abs(u_j) <= U_j``: ``(c abs(D_i) / U_i)**(1/k)``."""
    e = 1.0 / order
    bounds = _bounds_of(inputs, max_input)
    return tuple(_root(peak_coefficient * abs(d) / u, e) for d, u in zip(disp, bounds, strict=True))


def energy_split_bounded(
    disp: Sequence[float], total: float, lower: Sequence[float], order: int
) -> Durations | None:
    """Energy-optimal durations adding up to ``total`` with ``T_i >= lower_i``.

    KKT: ``T_i = max(lower_i, mu a_i)``, ``a_i = abs(D_i)**(1/k)``; with the phases sorted
    by ``beta_i = lower_i / a_i`` the first ``j`` are free and
    ``mu = (total - sum_{fixed} lower) / sum_{free} a_i`` for the ``j`` with
    ``beta_j <= mu <= beta_{j+1}``. Returns ``None`` when ``sum(lower) > total``.
    """
    a = np.abs(np.asarray(disp, dtype=np.float64)) ** (1.0 / order)
    idx = np.nonzero(a > 0.0)[0]
    out = np.zeros_like(a)
    if idx.size == 0:
        return tuple(out.tolist())
    low = np.asarray(lower, dtype=np.float64)[idx]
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
    return tuple(out.tolist())
