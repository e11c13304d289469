"""Figures of closed-loop runs and of the robustness campaign.

Every function takes ``ax=``/``axes=`` (a new figure when omitted), returns the
artists it drew and never calls ``plt.show()``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validation import positive_float
from .campaign import CONTROLLERS
from .closed_loop import ClosedLoopResult

if TYPE_CHECKING:
    from .report import RobustnessResult

__all__ = [
    "animate_closed_loop",
    "plot_end_errors",
    "plot_tracking",
    "plot_tracking_error",
]

#: End errors below this are drawn at it (log axes).
FLOOR = 1e-12


def _axes(ax: Any, figsize: tuple[float, float] = (7.0, 4.5)) -> Any:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new = plt.subplots(figsize=figsize)
    return new


def _plane(result: ClosedLoopResult, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Plotted plane: ``(x, y)`` for a vehicle, ``(xi1, xi3)`` for a plan."""
    if result.vehicle is None:
        return states[..., 0], states[..., 2]
    return states[..., 0], states[..., 1]


def plot_tracking(
    result: ClosedLoopResult, ax: Any = None, *, open_loop: ClosedLoopResult | None = None
) -> dict[str, Any]:
    """The executed path against the planned one, with the replanning events marked.

    Parameters
    ----------
    result : ClosedLoopResult
    ax : Axes, optional
    open_loop : ClosedLoopResult, optional
        A run of the same plan to draw for comparison (e.g. open loop).

    Returns
    -------
    dict
        ``"ax"``, ``"reference"``, ``"path"``, ``"events"`` (and ``"open_loop"``).
    """
    ax = _axes(ax, (6.5, 5.0))
    first = result.references[0]
    t_ref = np.linspace(first.t0, first.t_end, 400)
    z_ref = first.chained(t_ref)[0]
    planned = z_ref if result.vehicle is None else result.vehicle.from_chained(z_ref)
    out: dict[str, Any] = {"ax": ax}
    (out["reference"],) = ax.plot(*_plane(result, planned), "k--", lw=1.2, label="plan")
    if open_loop is not None:
        (out["open_loop"],) = ax.plot(
            *_plane(open_loop, open_loop.states), color="C3", lw=1.0, alpha=0.8, label="open loop"
        )
    (out["path"],) = ax.plot(*_plane(result, result.states), color="C0", lw=1.5, label="executed")
    marks = []
    for k, event in enumerate(result.events):
        i = min(int(np.searchsorted(result.t, event.time)), result.t.size - 1)
        px, py = _plane(result, result.states[i])
        marks.append(
            ax.plot(px, py, "o", color="C1", ms=6, label="replanned" if k == 0 else None)[0]
        )
    out["events"] = marks
    gx, gy = _plane(result, result.goal)
    ax.plot(gx, gy, "*", color="C2", ms=12, label="goal")
    if result.vehicle is None:
        ax.set_xlabel("xi1")
        ax.set_ylabel("xi3")
    else:
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(f"{result.stop_reason}: end error {result.end_error:.2e}")
    return out


def plot_tracking_error(result: ClosedLoopResult, ax: Any = None) -> dict[str, Any]:
    """Tracking error and distance to the goal against time (log), replans as lines.

    Returns
    -------
    dict
        ``"ax"``, ``"tracking"``, ``"goal"``, ``"events"``.
    """
    ax = _axes(ax)
    goal = np.max(np.abs(result.states - result.goal), axis=1)
    (track,) = ax.semilogy(
        result.t, np.maximum(result.tracking_error, FLOOR), label="tracking error"
    )
    (dist,) = ax.semilogy(result.t, np.maximum(goal, FLOOR), label="error to the goal")
    lines = [
        ax.axvline(e.time, color="C1", lw=0.8, ls="--", label="replan" if k == 0 else None)
        for k, e in enumerate(result.events)
    ]
    ax.set_xlabel("t [s]")
    ax.set_ylabel("largest state component")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    return {"ax": ax, "tracking": track, "goal": dist, "events": lines}


def plot_end_errors(result: RobustnessResult, axes: Any = None) -> dict[str, Any]:
    """Distribution (ECDF) of the end error per controller, one panel per scenario.

    The fraction is of all runs, so a controller whose runs fail stays below 1.

    Returns
    -------
    dict
        ``"figure"``, ``"axes"`` (one per scenario) and ``"lines"``
        (``(scenario label, controller) -> Line2D``).
    """
    scenarios = result.scenarios
    if axes is None:
        import matplotlib.pyplot as plt

        cols = min(3, len(scenarios))
        rows = math.ceil(len(scenarios) / cols)
        fig, grid = plt.subplots(rows, cols, figsize=(4.3 * cols, 3.3 * rows), squeeze=False)
        axes = list(grid.ravel())
        for extra in axes[len(scenarios) :]:
            extra.set_visible(False)
    else:
        axes = list(np.ravel(axes))
        fig = axes[0].figure
    lines: dict[tuple[str, str], Any] = {}
    for ax, s in zip(axes, scenarios, strict=False):
        for k, controller in enumerate(CONTROLLERS):
            runs = result.runs_of(s, controller)
            values = np.sort([max(r.end_error, FLOOR) for r in runs if r.status == "ok"])
            if values.size == 0:
                continue
            # Over all runs: a controller with failures stays below 1.
            y = np.arange(1, values.size + 1) / len(runs)
            (lines[(s.label, controller)],) = ax.step(
                np.concatenate([values[:1], values]),
                np.concatenate([[0.0], y]),
                where="post",
                color=f"C{k}",
                label=controller,
            )
        ax.set_xscale("log")
        ax.set_ylim(0.0, 1.02)
        ax.set_title(s.label, fontsize="medium")
        ax.set_xlabel("end error (largest state component)")
        ax.set_ylabel("fraction of runs")
        ax.grid(True, which="both", alpha=0.3)
    if lines:
        axes[0].legend(fontsize="x-small", loc="lower right")
    fig.tight_layout()
    return {"figure": fig, "axes": axes[: len(scenarios)], "lines": lines}


def _span(values: np.ndarray) -> tuple[float, float]:
    return float(np.min(values)), float(np.max(values))


def animate_closed_loop(
    result: ClosedLoopResult,
    path: str | os.PathLike[str],
    *,
    fps: float = 20.0,
    frames: int | None = None,
    dpi: float = 80.0,
) -> Path:
    """Write a GIF (Pillow) or MP4 (ffmpeg) of a vehicle's closed-loop run.

    The vehicle is drawn from its executed states, the plan's path dashed, the
    executed path traced, replans marked.

    Raises
    ------
    TypeError
        If the run has no vehicle.
    ValueError
        Another suffix than ``.gif``/``.mp4``, or bad ``fps``/``frames``.
    """
    from matplotlib import animation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    vehicle = result.vehicle
    if vehicle is None:
        raise TypeError("animate_closed_loop needs a vehicle run (track a VehicleTrajectory)")
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation path must end in .gif or .mp4, got {str(target)!r}")
    fps = positive_float(fps, "fps")
    n = max(2, math.ceil(fps * result.duration) + 1) if frames is None else frames
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ValueError(f"frames must be an integer >= 2, got {frames!r}")
    if suffix == ".gif":
        writer: Any = animation.PillowWriter(fps=fps)  # type: ignore[arg-type]
    else:
        import shutil

        if shutil.which("ffmpeg") is None:
            raise FileNotFoundError("writing an MP4 needs ffmpeg on PATH; write a .gif instead")
        writer = animation.FFMpegWriter(fps=fps)  # type: ignore[arg-type]
    times = np.linspace(result.t[0], result.t[-1], n)
    states = np.array([np.interp(times, result.t, col) for col in result.states.T]).T
    fig = Figure(figsize=(6.0, 5.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    plot_tracking(result, ax)
    boxes = [vehicle.sketch(states[i]).extent() for i in np.linspace(0, n - 1, 40).astype(int)]
    boxes.append(np.array([*_span(result.states[:, 0]), *_span(result.states[:, 1])]))
    box = np.array(boxes)
    lo_x, hi_x, lo_y, hi_y = box[:, 0].min(), box[:, 1].max(), box[:, 2].min(), box[:, 3].max()
    pad = 0.05 * max(hi_x - lo_x, hi_y - lo_y, 1e-9)
    ax.set_xlim(lo_x - pad, hi_x + pad)
    ax.set_ylim(lo_y - pad, hi_y + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_autoscale_on(False)
    bodies: list[Any] = []
    trace = ax.plot([], [], color="C0", lw=2.0)[0]
    clock = ax.text(0.02, 0.95, "", transform=ax.transAxes)

    def draw(i: int) -> list[Any]:
        for patch in bodies:
            patch.remove()
        bodies.clear()
        for body in vehicle.sketch(states[i]).bodies:
            bodies.append(ax.add_patch(Polygon(body, closed=True, fc="C0", alpha=0.4)))
        trace.set_data(states[: i + 1, 0], states[: i + 1, 1])
        clock.set_text(f"t = {times[i]:.2f} s")
        return [*bodies, trace, clock]

    anim = animation.FuncAnimation(fig, draw, frames=n, blit=False)
    anim.save(str(target), writer=writer, dpi=dpi)
    return target
