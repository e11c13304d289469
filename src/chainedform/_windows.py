"""Private: the times of a batch grouped by step into rectangular windows.

A batch evaluated at sorted times ``t`` (shape ``(N, M)``) has, for each step ``k``
and problem ``i``, a contiguous run of times on that step. Problems whose runs have
about the same length are gathered into one window: an array of ``(problems, m)``
times, where each problem's run is padded at its end with the times that follow (they
belong to later steps, whose own windows are evaluated afterwards). Every window is
then evaluated at once with per-problem parameters (no per-time gathers); the padding
is at most a quarter of a window's points unless the window is small. Times after a
problem's end belong to no step (its state there is its final state drifting).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ._validation import FloatArray

__all__ = ["Window", "step_windows"]

#: Times per window (bounds the temporaries of one evaluation).
_POINTS = 1 << 15
#: Run lengths within one window differ by at most this factor, unless the window
#: would hold fewer than _MIN_POINTS times.
_RATIO = 1.25
_MIN_POINTS = 1 << 13


class Window(NamedTuple):
    """Problems ``problems`` (shape ``(G,)``) on step ``step`` at the time indices
    ``columns`` (shape ``(G, m)``, clipped to the grid), of which the first ``runs[g]``
    of row ``g`` lie on the step, the others on later steps (padding); ``aligned`` when
    every row is the same slice ``columns[0]`` without padding."""

    step: int
    problems: NDArray[np.intp]
    columns: NDArray[np.intp]
    runs: NDArray[np.intp]
    aligned: bool


def step_windows(t: FloatArray, breakpoints: FloatArray) -> Iterator[Window]:
    """Windows covering every time of ``t`` (``(N, M)``, each row sorted) once.

    Parameters
    ----------
    t : ndarray, shape (N, M)
        Times (s), ascending along each row.
    breakpoints : ndarray, shape (N, P + 1)
        Step boundaries (s); a time belongs to the last step starting at or before
        it (the first step takes earlier times), unless it is after the end.
    """
    n, m_total = t.shape
    n_steps = breakpoints.shape[1] - 1
    # First index of each step's run: the number of times before the step's start.
    first = np.zeros((n, n_steps + 1), dtype=np.intp)
    inner = breakpoints[:, 1:-1]
    if t.strides[0] == 0:  # one grid shared by every problem
        first[:, 1:-1] = np.searchsorted(t[0], inner, side="left")
        first[:, n_steps] = np.searchsorted(t[0], breakpoints[:, -1], side="right")
    else:
        for k in range(1, n_steps):
            first[:, k] = np.count_nonzero(t < inner[:, k - 1 : k], axis=1)
        first[:, n_steps] = np.count_nonzero(t <= breakpoints[:, -1:], axis=1)
    counts = np.diff(first, axis=1)
    for k in range(n_steps):
        column = counts[:, k]
        if column.min() == column.max():  # every problem has the same run (a common grid)
            if column[0] == 0:
                continue
            width = int(column[0])
            per_window = max(1, _POINTS // width)
            for lo in range(0, n, per_window):
                rows = np.arange(lo, min(lo + per_window, n))
                start = first[rows, k]
                aligned = bool(start.min() == start.max())
                if aligned:  # one row of columns for all (a broadcast view)
                    columns = np.broadcast_to(start[0] + np.arange(width), (rows.size, width))
                else:
                    columns = np.minimum(start[:, None] + np.arange(width), m_total - 1)
                yield Window(k, rows, columns, column[rows], aligned)
            continue
        # Longest runs first; a window takes the runs within _RATIO of its first, and more
        # while it is small (a window's fixed cost is worth some padding).
        active = np.flatnonzero(column)
        active = active[np.argsort(-column[active], kind="stable")]
        runs = column[active]
        lo = 0
        while lo < active.size:
            width = int(runs[lo])
            similar = int(np.searchsorted(-runs, -width / _RATIO, side="right"))
            hi = min(max(similar, lo + -(-_MIN_POINTS // width)), lo + max(1, _POINTS // width))
            rows = np.sort(active[lo:hi])  # (ascending: the gathers walk memory in order)
            columns = np.minimum(first[rows, k][:, None] + np.arange(width), m_total - 1)
            yield Window(k, rows, columns, column[rows], False)
            lo = hi
