"""Figures of vehicle trajectories: a still frame, the path with snapshots, the inputs.

Functions take ``ax=``/``axes=`` and return the artists they drew; they never
call ``plt.show()``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Polygon

from .._runs import segment_runs
from .._validation import FloatArray, finite_float
from ._drawing import VehicleArtists, trajectory_extent
from .trajectory import VehicleTrajectory

__all__ = ["draw_vehicle", "plot_vehicle_inputs", "plot_vehicle_path"]


def _phase_times(trajectory: VehicleTrajectory) -> FloatArray:
    """Start, the times where one phase ends and the next begins, and the end (s); the
    pieces of an optimal-control grid are one phase."""
    runs = segment_runs(trajectory.plan.segments)
    return np.array([trajectory.t0, *(run.start for run in runs[1:]), trajectory.t_end])


def _time_labels(ax: Axes, centres: list[tuple[FloatArray, float]], near: float) -> list[Any]:
    """One ``"t1, t2 s"`` label above each place a snapshot stands (snapshots closer than
    ``near`` m, such as a turn on the spot, share their label)."""
    groups: list[tuple[FloatArray, list[float]]] = []
    for centre, t in centres:
        for place, times in groups:
            if float(np.hypot(*(centre - place))) <= near:
                times.append(t)
                break
        else:
            groups.append((centre, [t]))
    return [
        ax.annotate(
            ", ".join(f"{t:.3g}" for t in times) + " s",
            (float(place[0]), float(place[1])),
            xytext=(0, 9),
            textcoords="offset points",
            ha="center",
            fontsize=7,
            color="0.2",
            zorder=5,
        )
        for place, times in groups
    ]


def _new_axes(figsize: tuple[float, float]) -> Axes:
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def _frame_axes(ax: Axes, trajectory: VehicleTrajectory) -> None:
    box = trajectory_extent(trajectory)
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)


def _ghost(ax: Axes, trajectory: VehicleTrajectory, t: float, colour: str, label: str) -> list[Any]:
    """The vehicle's outline at time ``t``, its first body labelled for the legend."""
    sketch = trajectory.vehicle.sketch(trajectory.states(t))
    return [
        ax.add_patch(
            Polygon(
                b,
                closed=True,
                fc="none",
                ec=colour,
                ls="--",
                lw=1.0,
                zorder=1,
                label=label if k == 0 else "_nolegend_",
            )
        )
        for k, b in enumerate(sketch.bodies)
    ]


def draw_vehicle(
    trajectory: VehicleTrajectory,
    t: float,
    ax: Axes | None = None,
    *,
    trace: bool = True,
    ghosts: bool = True,
    title: str | None = None,
) -> dict[str, Any]:
    """Draw the vehicle at time ``t``: body to scale, input arrows, path traced so far.

    Input arrows are scaled by each input's peak over the trajectory: a linear
    input at its peak is ``0.8`` vehicle sizes long, a rotary one sweeps 270 deg.

    Parameters
    ----------
    trajectory : VehicleTrajectory
    t : float
        Time in s within the trajectory.
    ax : Axes, optional
        Target axes; a new figure by default.
    trace : bool
        Draw the path of the vehicle's trace point up to ``t``.
    ghosts : bool
        Outline the vehicle at the start and goal poses.
    title : str, optional
        Axes title; by default the vehicle kind.

    Returns
    -------
    dict
        ``"axes"``, ``"vehicle"`` (list of artists), ``"ghosts"`` (list), ``"updater"``
        (an object whose ``update(t)`` moves the vehicle artists).
    """
    t = finite_float(t, "t")
    if ax is None:
        ax = _new_axes((6.0, 5.0))
    _frame_axes(ax, trajectory)
    ghost_artists: list[Any] = []
    if ghosts:
        start_ghost = _ghost(ax, trajectory, trajectory.t0, "0.5", "start pose")
        goal_ghost = _ghost(ax, trajectory, trajectory.t_end, "C3", "goal pose")
        ghost_artists = [*start_ghost, *goal_ghost]
    drawn = VehicleArtists(trajectory, ax, trace=trace)
    drawn.update(t)
    handles = [start_ghost[0], goal_ghost[0]] if ghosts else []
    if drawn.trace is not None:
        drawn.trace.set_label("path so far")
        handles.append(drawn.trace)
    if handles:
        ax.legend(handles=handles, loc="best", fontsize=8)
    ax.set_title(title if title is not None else f"{trajectory.vehicle.kind}")
    return {"axes": ax, "vehicle": drawn.artists(), "ghosts": ghost_artists, "updater": drawn}


def plot_vehicle_path(
    trajectory: VehicleTrajectory,
    ax: Axes | None = None,
    *,
    n: int = 801,
    snapshots: int | Sequence[float] | None = None,
) -> dict[str, Any]:
    """The trace point's path with the vehicle outlined at several times.

    Parameters
    ----------
    trajectory : VehicleTrajectory
    ax : Axes, optional
    n : int
        Approximate number of path samples.
    snapshots : int or sequence of float, optional
        Number of equally spaced snapshots, or their times in s; by default one at
        the start, at every switch between phases and at the end (the pieces of an
        optimal-control grid are one phase). Each is labelled with its time.

    Returns
    -------
    dict
        ``"axes"``, ``"path"`` (Line2D), ``"snapshots"`` (list of Polygon), ``"times"`` (their
        time labels), ``"start"``, ``"goal"`` (markers of the trace point).
    """
    if ax is None:
        ax = _new_axes((6.0, 5.0))
    _frame_axes(ax, trajectory)
    t = trajectory.plan.time_grid(n)
    xy = trajectory.vehicle.trace_point(trajectory.states(t))
    (path,) = ax.plot(xy[:, 0], xy[:, 1], color="C1", lw=1.5, label="path")
    if snapshots is None:
        times = _phase_times(trajectory)
    elif isinstance(snapshots, (int, np.integer)):
        if snapshots < 1:
            raise ValueError(f"snapshots must be >= 1, got {snapshots!r}")
        times = np.linspace(trajectory.t0, trajectory.t_end, int(snapshots))
    else:
        times = np.asarray(snapshots, dtype=np.float64).ravel()
    shots: list[Any] = []
    centres: list[tuple[FloatArray, float]] = []
    for k, tk in enumerate(times):
        frac = 0.25 + 0.75 * k / max(len(times) - 1, 1)
        sketch = trajectory.vehicle.sketch(trajectory.states(tk))
        for j, body in enumerate(sketch.bodies):
            label = "vehicle at the times shown" if k == 0 and j == 0 else "_nolegend_"
            shots.append(
                ax.add_patch(
                    Polygon(
                        body,
                        closed=True,
                        fc="C0",
                        ec="k",
                        alpha=0.15 + 0.45 * frac,
                        lw=0.8,
                        label=label,
                    )
                )
            )
        centres.append((np.mean(sketch.bodies[0], axis=0), float(tk)))
    stamps = _time_labels(ax, centres, 0.03 * float(np.ptp(xy, axis=0).max(initial=0.0)))
    (start,) = ax.plot(*xy[0], "o", color="k", zorder=4, label="start")
    (goal,) = ax.plot(*xy[-1], "*", color="C3", ms=12, zorder=4, label="goal")
    ax.legend(loc="best", fontsize=8, framealpha=0.8)
    ax.set_title(f"{trajectory.vehicle.kind}: path and snapshots")
    return {
        "axes": ax,
        "path": path,
        "snapshots": shots,
        "times": stamps,
        "start": start,
        "goal": goal,
    }


def plot_vehicle_inputs(
    trajectory: VehicleTrajectory,
    axes: Sequence[Axes] | np.ndarray | None = None,
    *,
    n: int = 801,
) -> dict[str, Any]:
    """Physical inputs against time (and the angle with its chart bound).

    Parameters
    ----------
    trajectory : VehicleTrajectory
    axes : sequence of 2 or 3 Axes, optional
        Axes for the two inputs and, if a third is given, the angle in degrees.
        By default a new figure with three rows.
    n : int
        Approximate number of samples.

    Returns
    -------
    dict
        ``"figure"``, ``"axes"``, ``"lines"`` (one per axes), ``"switches"``,
        ``"peaks"`` (markers at the peak of each input), ``"limits"`` (max-angle lines).
    """
    if axes is None:
        import matplotlib.pyplot as plt

        fig, grid = plt.subplots(3, 1, figsize=(8, 7), sharex=True, layout="constrained")
        ax_list = list(grid)
    else:
        ax_list = list(np.asarray(axes, dtype=object).ravel())
        if len(ax_list) not in (2, 3):
            raise ValueError(f"axes must hold 2 or 3 Axes, got {len(ax_list)}")
        fig = ax_list[0].figure
    vehicle = trajectory.vehicle
    t, q, f = trajectory.sample(n)
    lines, peaks_art = [], []
    peaks, peak_times = trajectory.peak_inputs(), trajectory.peak_input_times()
    for i in range(2):
        ax = ax_list[i]
        (line,) = ax.plot(t, f[:, i], color=("C3", "C2")[i], lw=1.5)
        lines.append(line)
        value = trajectory.inputs(peak_times[i])[i]
        peaks_art.append(ax.plot(peak_times[i], value, "v" if value < 0 else "^", color="k")[0])
        ax.set_ylabel(f"{vehicle.input_names[i]} [{vehicle.input_units[i]}]")
        ax.set_title(f"peak |{vehicle.input_names[i]}| = {peaks[i]:.4g}", fontsize=9, loc="right")
    limits = []
    if len(ax_list) == 3:
        ax = ax_list[2]
        (line,) = ax.plot(t, np.degrees(q[:, 2]), color="C0", lw=1.5)
        lines.append(line)
        bound = math.degrees(trajectory.max_angle)
        limits = [ax.axhline(s * bound, color="C3", ls=":", lw=1.0) for s in (-1, 1)]
        ax.set_ylabel("th [deg]")
        if "phi" in vehicle.state_names:  # the car: steering angle and its limit too
            i_phi = vehicle.state_names.index("phi")
            (line,) = ax.plot(t, np.degrees(q[:, i_phi]), color="C1", lw=1.2, ls="--")
            lines.append(line)
            lock = math.degrees(float(getattr(vehicle, "max_steering", math.pi / 2)))
            limits += [ax.axhline(s * lock, color="C1", ls=":", lw=1.0) for s in (-1, 1)]
            ax.set_ylabel("th, phi (dashed) [deg]")
    switches = []
    for ax in ax_list:
        ax.grid(True, alpha=0.3)
        for tb in _phase_times(trajectory)[1:-1]:
            switches.append(ax.axvline(tb, color="0.5", lw=0.8, ls="--"))
    ax_list[-1].set_xlabel("time t [s]")
    return {
        "figure": fig,
        "axes": ax_list,
        "lines": lines,
        "switches": switches,
        "peaks": peaks_art,
        "limits": limits,
    }
