"""Private: phase durations of a state-switching plan for each objective.

A rest-to-rest phase moving by ``D`` in time ``T`` along a profile with energy
coefficient ``k`` and peak coefficient ``c`` costs ``k D**2 / T**3`` and peaks at
``c abs(D) / T**2`` (see :mod:`chainedform.profiles`). With ``a_i = sqrt(abs(D_i))``:

* energy, total ``T``: ``T_i = T a_i / S``, ``S = sum a_i``, energy ``k S**4 / T**3``;
* peak, total ``T``: minimise ``max_i abs(u_i) / U_i`` (``U = (1, 1)`` unless
  ``max_input`` is given): ``T_i = T (a_i / sqrt(U_i)) / S_w``, ratio ``c S_w**2 / T**2``
  with ``S_w = sum a_i / sqrt(U_i)``;
* time under ``abs(u_j) <= U_j``: ``T_i = sqrt(c abs(D_i) / U_i)``, total ``sqrt(c) S_w``;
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
    "phase_energy",
    "phase_peaks",
]


def _bounds_of(inputs: Sequence[int], max_input: tuple[float, float] | None) -> FloatArray:
    if max_input is None:
        return np.ones(len(inputs))
    return np.array([max_input[i - 1] for i in inputs], dtype=np.float64)


def equal_split(disp: FloatArray, duration: float) -> FloatArray:
    """``duration`` for every slot with a non-zero displacement."""
    return np.where(disp != 0.0, duration, 0.0)


def energy_split(disp: FloatArray, total: float) -> FloatArray:
    """Energy-optimal durations ``T_i = total sqrt(abs(D_i)) / S``."""
    a = np.sqrt(np.abs(disp))
    s = float(a.sum())
    return total * a / s if s > 0.0 else np.zeros_like(a)


def peak_split(
    disp: FloatArray, total: float, inputs: Sequence[int], max_input: tuple[float, float] | None
) -> FloatArray:
    """Durations that minimise the largest ``abs(u_i) / U_i`` over the plan (all phases equal)."""
    a = np.sqrt(np.abs(disp) / _bounds_of(inputs, max_input))
    s = float(a.sum())
    return total * a / s if s > 0.0 else np.zeros_like(a)


def min_time_split(
    disp: FloatArray, inputs: Sequence[int], max_input: tuple[float, float], peak_coefficient: float
) -> FloatArray:
    """Shortest durations under ``abs(u_j) <= U_j``: ``sqrt(c abs(D_i) / U_i)``."""
    return np.sqrt(peak_coefficient * np.abs(disp) / _bounds_of(inputs, max_input))


def energy_split_bounded(disp: FloatArray, total: float, lower: FloatArray) -> FloatArray | None:
    """Energy-optimal durations adding up to ``total`` with ``T_i >= lower_i``.

    KKT: ``T_i = max(lower_i, mu sqrt(abs(D_i)))``; with the phases sorted by
    ``beta_i = lower_i / sqrt(abs(D_i))`` the first ``k`` are free and
    ``mu = (total - sum_{fixed} lower) / sum_{free} sqrt(abs(D_i))`` for the ``k`` with
    ``beta_k <= mu <= beta_{k+1}``. Returns ``None`` when ``sum(lower) > total``.
    """
    a = np.sqrt(np.abs(disp))
    idx = np.nonzero(a > 0.0)[0]
    out = np.zeros_like(a)
    if idx.size == 0:
        return out
    low = lower[idx]
    if float(low.sum()) > total * (1.0 + 1e-12):
        return None
    order = np.argsort(low / a[idx])
    a_s, low_s = a[idx][order], low[order]
    beta = low_s / a_s
    n = idx.size
    mu = 0.0
    for k in range(1, n + 1):
        mu = (total - float(low_s[k:].sum())) / float(a_s[:k].sum())
        if mu >= beta[k - 1] * (1.0 - 1e-12) and (k == n or mu <= beta[k]):
            break
    out[idx] = np.maximum(low, mu * a[idx])
    return out


def phase_energy(disp: FloatArray, durations: FloatArray, energy_coefficient: float) -> float:
    """``k sum D_i**2 / T_i**3`` over slots with ``T_i > 0``."""
    mask = durations > 0.0
    return float(energy_coefficient * np.sum(disp[mask] ** 2 / durations[mask] ** 3))


def phase_peaks(
    disp: FloatArray, durations: FloatArray, inputs: Sequence[int], peak_coefficient: float
) -> FloatArray:
    """Peak ``(abs(u1), abs(u2))`` of the slots, shape ``(2,)``."""
    peaks = np.zeros(2)
    for d, t, i in zip(disp, durations, inputs, strict=True):
        if t > 0.0:
            peaks[i - 1] = max(peaks[i - 1], peak_coefficient * abs(float(d)) / float(t) ** 2)
    return peaks
