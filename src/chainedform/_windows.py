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

from collections.abc import Callable, Iterator
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ._validation import FloatArray
from .model import ChainedForm

__all__ = ["StepFlow", "Window", "drift_after_end", "fill_steps", "step_windows"]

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


#: Problems per chunk of :func:`drift_after_end` (bounds its temporaries).
_CHUNK = 1 << 14

#: ``flow(step, problems, durations, local_times, out)``: the states of ``problems`` (an
#: index array or a slice) on ``step`` at ``local_times`` (``(G, m)`` or ``(m,)``), written
#: into ``out`` when it is not ``None``; shape ``(G, m, n_states)``.
StepFlow = Callable[[int, Any, FloatArray, FloatArray, Any], FloatArray]


def _state_items(out: FloatArray) -> NDArray[np.void]:
    """``out`` (``(N, M, n_states)``) flat, each state one item: a flat ``np.put`` moves
    whole states."""
    return out.view(np.dtype((np.void, out.itemsize * out.shape[-1]))).reshape(-1)


def fill_steps(
    out: FloatArray,
    t: FloatArray,
    shared: bool,
    breakpoints: FloatArray,
    durations: FloatArray,
    flow: StepFlow,
) -> None:
    """Write the states at the times of every step into ``out``, window by window.

    Parameters
    ----------
    out : ndarray, shape (N, M, n_states)
    t : ndarray, shape (N, M)
        Sorted times of every problem; ``shared`` when they are one row broadcast
        (stride 0).
    breakpoints : ndarray, shape (N, P + 1)
        Start times of the steps and the end of each problem.
    durations : ndarray, shape (N, P)
        The steps' durations (0 where a step has nothing to do).
    flow : StepFlow
        The exact states on one step.
    """
    m_total = t.shape[1]
    items = _state_items(out)
    for win in step_windows(t, breakpoints):
        k = win.step
        rows: Any = win.problems
        target = None
        starts, lengths = breakpoints[rows, k], durations[rows, k]
        if win.aligned:
            cols: Any = slice(int(win.columns[0, 0]), int(win.columns[0, -1]) + 1)
            if rows[-1] - rows[0] + 1 == rows.size:  # consecutive problems: a view
                rows = slice(int(rows[0]), int(rows[-1]) + 1)
                target = out[rows, cols]
            same = shared and starts.min() == starts.max() and lengths.min() == lengths.max()
            if same:  # one row of local times for every problem of the window
                tau = np.minimum(t[0, cols] - starts[0], lengths[0])
            else:
                tau = np.minimum(t[rows, cols] - starts[:, None], lengths[:, None])
        else:  # (flat indices: cheaper than indexing two axes)
            flat = (rows[:, None] * m_total + win.columns).reshape(-1)
            times = (
                t[0][win.columns] if shared else np.take(t.reshape(-1), flat).reshape(rows.size, -1)
            )
            tau = np.minimum(times - starts[:, None], lengths[:, None])
        values = flow(k, rows, lengths, tau, target)
        if target is not None:
            continue
        if win.aligned:
            out[rows, cols] = values
        else:  # the padding lands on later steps' times, which their windows overwrite
            np.put(items, flat, values.view(items.dtype).reshape(-1))


def drift_after_end(
    out: FloatArray,
    t: FloatArray,
    shared: bool,
    ends: FloatArray,
    final: FloatArray,
    model: ChainedForm,
) -> None:
    """Write the states after each problem's end into ``out``: its final state drifting
    with zero input (at rest it stays put).

    ``t`` and ``shared`` as in :func:`fill_steps`; ``ends`` (``(N,)``) the problems' end
    times and ``final`` (``(N, n_states)``) their final states.
    """
    m_total = t.shape[1]
    items = _state_items(out)
    n, k_order = model.length, model.order
    # (rows sorted: the last time is the latest; in chunks of problems, so the
    # temporaries stay small)
    for lo in range(0, len(ends) if np.any(t[:, -1] > ends) else 0, _CHUNK):
        rows, cols = np.nonzero(t[lo : lo + _CHUNK] > ends[lo : lo + _CHUNK, None])
        rows += lo
        flat = rows * m_total + cols
        after = (np.take(t.reshape(-1), flat) if not shared else t[0][cols]) - ends[rows]
        z_end = final[rows]
        late = z_end.copy()
        for d in range(k_order - 1):
            gain = np.ones_like(after)
            for e in range(d + 1, k_order):
                gain = gain * after / (e - d)
                late[:, d * n : (d + 1) * n] += z_end[:, e * n : (e + 1) * n] * gain[:, None]
        np.put(items, flat, late.view(items.dtype).reshape(-1))
