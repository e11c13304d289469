"""Plots of plans: time series (the paper's missing Fig. 1) and the (xi1, xi3) path.

Functions take ``ax=``/``axes=`` and return the artists they drew; they never
call ``plt.show()``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection

from ._runs import segment_runs
from .model import ChainedForm
from .plans import Plan

__all__ = ["plot_path", "plot_time_series", "state_label"]

_INPUT_LABELS = (r"$u_1$", r"$u_2$")


def state_label(model: ChainedForm, index: int) -> str:
    """TeX label of state ``index``: ``$z_4 = \\dot\\xi_1$`` for the paper's system."""
    d, i = divmod(index, model.length)
    xi = rf"\xi_{{{i + 1}}}" if i >= 9 else rf"\xi_{i + 1}"
    mark = (xi, rf"\dot{xi}", rf"\ddot{xi}")[d] if d < 3 else rf"{xi}^{{({d})}}"
    return rf"$z_{{{index + 1}}} = {mark}$" if index >= 9 else rf"$z_{index + 1} = {mark}$"


def _check_plan(plan: object, where: str) -> None:
    """``TypeError`` naming ``plan`` unless it is one :class:`~chainedform.Plan`."""
    if not isinstance(plan, Plan):
        hint = "; plot one plan of a BatchPlan at a time (batch[i])"
        raise TypeError(
            f"{where}: plan must be a chainedform.Plan, got {type(plan).__name__}"
            + (hint if type(plan).__name__ == "BatchPlan" else "")
        )


def plot_time_series(
    plan: Plan, axes: Sequence[Axes] | np.ndarray | None = None, *, n: int = 801
) -> dict[str, Any]:
    """Plot every state and ``u1, u2`` against time with the phases marked and numbered.

    Parameters
    ----------
    plan : Plan
    axes : sequence of n_states + 2 Axes, optional
        Axes for ``z1..z{n_states}, u1, u2`` in that order. By default a new figure
        with one row per chained coordinate and one column per derivative (for the
        paper's system a 4 x 2 grid: positions and velocities side by side, inputs last).
    n : int
        Approximate number of samples.

    Returns
    -------
    dict
        ``"figure"``, ``"axes"`` (n_states + 2 Axes), ``"lines"`` (n_states + 2 Line2D),
        ``"switches"`` (vertical lines), ``"bands"`` (shaded spans of grouped pieces) and
        ``"labels"`` (phase texts). Consecutive polynomial pieces (an optimal-control
        plan's grid) are one phase, shaded and labelled ``"u (N pieces)"``.
    """
    _check_plan(plan, "plot_time_series")
    model = plan.model
    n_states, length, order = model.n_states, model.length, model.order
    if axes is None:
        import matplotlib.pyplot as plt

        # One row per coordinate, one column per derivative, inputs in their own row; a
        # first-order chain shows its inputs beside the coordinates instead.
        cols = max(order, 2)
        rows = length if order == 1 else length + 1
        fig, grid = plt.subplots(
            rows,
            cols,
            figsize=(5 * cols, 2 * rows),
            sharex=True,
            layout="constrained",
            squeeze=False,
        )
        states = [grid[i, d] for d in range(order) for i in range(length)]
        inputs = [grid[0, 1], grid[1, 1]] if order == 1 else [grid[length, 0], grid[length, 1]]
        ax_list = [*states, *inputs]
        used = {id(ax) for ax in ax_list}
        for ax in grid.ravel():
            if id(ax) not in used:
                ax.set_visible(False)
    else:
        ax_list = list(np.asarray(axes, dtype=object).reshape(-1))
        if len(ax_list) != n_states + 2:
            raise ValueError(
                f"axes must hold {n_states + 2} Axes (z1..z{n_states}, u1, u2), got {len(ax_list)}"
            )
        fig = ax_list[0].figure
    t, z, u = plan.sample(n)
    lines = []
    for i, ax in enumerate(ax_list):
        data = z[:, i] if i < n_states else u[:, i - n_states]
        (line,) = ax.plot(t, data, color="C0" if i < n_states else "C3", lw=1.6)
        ax.set_ylabel(state_label(model, i) if i < n_states else _INPUT_LABELS[i - n_states])
        ax.grid(True, alpha=0.3)
        lines.append(line)
    runs = segment_runs(plan.segments)
    switches: list[Artist] = []
    bands: list[Artist] = []
    for ax in ax_list:
        for run in runs[1:]:
            switches.append(ax.axvline(run.start, color="0.5", lw=0.8, ls="--"))
        for run in runs:
            if run.count > 1:  # the pieces of an optimal-control grid: one shaded band
                bands.append(ax.axvspan(run.start, run.end, color="C0", alpha=0.06, lw=0))
    labels: list[Artist] = []
    top_axes = [ax_list[d * length] for d in range(order)]
    for i, run in enumerate(runs):
        mid = run.start + 0.5 * run.duration
        for ax in top_axes:
            labels.append(
                ax.text(
                    mid,
                    1.02,
                    f"{i + 1}: {run.label}",
                    transform=ax.get_xaxis_transform(),
                    ha="center",
                    va="bottom",
                    fontsize=8,
                    color="0.3",
                )
            )
    bottom = ax_list[-2:] if order > 1 else [ax_list[length - 1], *ax_list[-2:]]
    for ax in bottom:
        ax.set_xlabel("time t [s]")
    return {
        "figure": fig,
        "axes": ax_list,
        "lines": lines,
        "switches": switches,
        "bands": bands,
        "labels": labels,
    }


def plot_path(
    plan: Plan,
    ax: Axes | None = None,
    *,
    n: int = 801,
    cmap: str = "viridis",
    colorbar: bool = True,
) -> dict[str, Any]:
    """Plot the ``(xi1, xi3)`` path coloured by ``xi2`` (of any chained form), phases numbered.

    Parameters
    ----------
    plan : Plan
    ax : Axes, optional
        Target axes; a new figure by default.
    n : int
        Approximate number of samples.
    cmap : str
        Colormap for ``xi2``.
    colorbar : bool
        Whether to add a colour bar for ``xi2``.

    Returns
    -------
    dict
        ``"axes"``, ``"path"`` (LineCollection), ``"start"``, ``"goal"`` (markers, labelled
        ``start`` and ``goal``, or ``end`` for a plan without a goal in its ``meta``),
        ``"switches"`` (markers where one phase ends and the next begins), ``"numbers"``
        (each phase's number at its midpoint), ``"annotations"`` (the start and goal
        texts), ``"colorbar"`` (or None). Consecutive polynomial pieces are one phase.
    """
    _check_plan(plan, "plot_path")
    from matplotlib.axes import Axes as _Axes

    if ax is not None and not isinstance(ax, _Axes):
        raise TypeError(f"plot_path: ax must be a matplotlib Axes or None, got {type(ax).__name__}")
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 5), layout="constrained")
    _, z, _ = plan.sample(n)
    points = z[:, [0, 2]]
    segs = np.stack([points[:-1], points[1:]], axis=1)
    coll = LineCollection(list(segs), cmap=cmap, linewidths=2.0)
    coll.set_array(0.5 * (z[:-1, 1] + z[1:, 1]))
    ax.add_collection(coll)
    ax.autoscale_view()
    runs = segment_runs(plan.segments)
    zb = plan.boundary_states[[run.first for run in runs[1:]]].reshape(-1, plan.model.n_states)
    # The start on top of a switch marker that shares its (xi1, xi3) (a first u2 phase).
    (start,) = ax.plot(*points[0], "o", color="k", ms=6, zorder=4, label="start")
    goal_word = "goal" if (plan.meta or {}).get("goal") is not None else "end"
    (goal,) = ax.plot(*points[-1], "*", color="C3", ms=12, zorder=4, label=goal_word)
    (switches,) = ax.plot(
        zb[:, 0], zb[:, 2], "s", mfc="none", color="0.3", ms=7, zorder=3, label="switch"
    )
    notes = [
        ax.annotate(word, xy, xytext=(6, 6), textcoords="offset points", fontsize=8, zorder=5)
        for word, xy in (("start", points[0]), (goal_word, points[-1]))
    ]
    numbers = []
    for i, run in enumerate(runs):
        zm = plan.states(run.start + 0.5 * run.duration)
        numbers.append(
            ax.annotate(
                str(i + 1),
                (zm[0], zm[2]),
                xytext=(8, -11),  # beside the path: a phase that stays put keeps its marker
                textcoords="offset points",
                ha="center",
                va="center",
                fontsize=7,
                zorder=5,
                bbox={"boxstyle": "circle,pad=0.2", "fc": "white", "ec": "0.5", "lw": 0.6},
            )
        )
    ax.set_xlabel(r"$\xi_1$")
    ax.set_ylabel(r"$\xi_3$")
    ax.legend(loc="best", fontsize=8, framealpha=0.8)
    ax.grid(True, alpha=0.3)
    cbar = ax.figure.colorbar(coll, ax=ax, label=r"$\xi_2$") if colorbar else None
    return {
        "axes": ax,
        "path": coll,
        "start": start,
        "goal": goal,
        "switches": switches,
        "numbers": numbers,
        "annotations": notes,
        "colorbar": cbar,
    }
