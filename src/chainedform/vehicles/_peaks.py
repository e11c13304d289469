"""Peaks of smooth functions over the segments of a plan (sampling plus refinement)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._validation import FloatArray
from ..plans import Plan

SegmentFunction = Callable[[int, FloatArray], FloatArray]


def segment_peaks(
    fun: SegmentFunction, plan: Plan, n_components: int, *, n_samples: int = 129
) -> tuple[FloatArray, FloatArray]:
    """Largest ``abs`` value of each component of ``fun`` over every closed segment.

    Parameters
    ----------
    fun : callable
        ``fun(k, tau)`` with local times ``tau`` of shape ``(m,)`` in segment ``k``
        returns values of shape ``(m, n_components)``. Evaluating each segment on
        its closed interval catches both one-sided limits at switching times.
    plan : Plan
    n_components : int
    n_samples : int
        Samples per segment before refinement.

    Returns
    -------
    peaks : ndarray, shape (n_components,)
    times : ndarray, shape (n_components,)
        Plan times (s) where each peak occurs.

    Notes
    -----
    The sampled maximum of each component in each segment is refined by bounded
    scalar minimisation over the neighbouring sample interval (to ``1e-12`` of
    the segment duration in time), so the peak is accurate to rounding for
    smooth, locally unimodal functions.
    """
    from scipy.optimize import minimize_scalar

    peaks = np.zeros(n_components)
    times = np.full(n_components, plan.t0)
    for k, seg in enumerate(plan.segments):
        tau = np.linspace(0.0, seg.duration, n_samples)
        values = np.abs(fun(k, tau))
        for j in range(n_components):
            i = int(np.argmax(values[:, j]))
            best_t, best_v = float(tau[i]), float(values[i, j])
            lo, hi = tau[max(i - 1, 0)], tau[min(i + 1, n_samples - 1)]
            if 0 < i < n_samples - 1:
                res = minimize_scalar(
                    lambda s, k=k, j=j: -abs(float(fun(k, np.array([s]))[0, j])),
                    bounds=(lo, hi),
                    method="bounded",
                    options={"xatol": 1e-12 * seg.duration},
                )
                if -res.fun > best_v:
                    best_t, best_v = float(res.x), float(-res.fun)
            if best_v > peaks[j]:
                peaks[j], times[j] = best_v, seg.start + best_t
    return peaks, times
