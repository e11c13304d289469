"""Private: matplotlib artists for one vehicle, updated in place (figures and animations)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

from .._validation import FloatArray
from ._base import Glyph
from .trajectory import VehicleTrajectory

#: Arrow length (in units of the vehicle size) of an input at its peak value.
ARROW_LENGTH = 0.8
#: Arc (rad) of a rotary input at its peak value.
ARC_SPAN = 1.5 * math.pi
_INPUT_COLOURS = ("C3", "C2")


def glyph_geometry(
    glyph: Glyph, value: float, peak: float, size: float
) -> tuple[FloatArray, FloatArray]:
    """Shaft polyline ``(k, 2)`` and arrow head ``(3, 2)`` of an input glyph."""
    ratio = value / peak if peak > 0.0 else 0.0
    head = 0.12 * size * min(1.0, 4.0 * abs(ratio))
    if glyph.rotary:
        radius = 0.45 * size
        phi0 = math.atan2(glyph.direction[1], glyph.direction[0]) - 0.5 * math.pi
        phi = phi0 + np.linspace(0.0, ratio * ARC_SPAN, 40)
        shaft = glyph.anchor + radius * np.column_stack([np.cos(phi), np.sin(phi)])
        tangent = np.sign(ratio) * np.array([-math.sin(phi[-1]), math.cos(phi[-1])])
    else:
        tip = glyph.anchor + ARROW_LENGTH * size * ratio * glyph.direction
        shaft = np.array([glyph.anchor, tip])
        tangent = np.sign(ratio) * glyph.direction
    normal = np.array([-tangent[1], tangent[0]])
    tip = shaft[-1]
    base = tip - head * tangent
    arrow = np.array(
        [tip + head * tangent * 0.0, base + 0.5 * head * normal, base - 0.5 * head * normal]
    )
    return shaft, arrow


class VehicleArtists:
    """The artists of one vehicle drawn on ``ax``; :meth:`update` moves them to time ``t``."""

    def __init__(
        self,
        trajectory: VehicleTrajectory,
        ax: Axes,
        *,
        trace: bool = True,
        show_time: bool = True,
        colour: str = "C0",
    ) -> None:
        self.trajectory = trajectory
        self.ax = ax
        self.peaks = trajectory.peak_inputs()
        self.size = trajectory.vehicle.size
        q0 = trajectory.states(trajectory.t0)
        sketch = trajectory.vehicle.sketch(q0)
        self.bodies = [
            Polygon(b, closed=True, fc=colour, ec="k", alpha=0.6, lw=1.0, zorder=3)
            for b in sketch.bodies
        ]
        for patch in self.bodies:
            ax.add_patch(patch)
        self.lines = [ax.plot(*ln.T, color="0.3", lw=2.0, zorder=2)[0] for ln in sketch.lines]
        self.points: Line2D = ax.plot(*sketch.points.T, "o", color="k", ms=3, zorder=5)[0]
        self.shafts: list[Line2D] = []
        self.heads: list[Polygon] = []
        for g in sketch.glyphs:
            c = _INPUT_COLOURS[g.input]
            self.shafts.append(ax.plot([], [], color=c, lw=2.0, zorder=4)[0])
            head = Polygon(np.zeros((3, 2)), fc=c, ec=c, zorder=4)
            ax.add_patch(head)
            self.heads.append(head)
        self.trace: Line2D | None = None
        if trace:
            self.trace = ax.plot([], [], color="C1", lw=1.2, zorder=1, label="path")[0]
            t_dense = trajectory.plan.time_grid(801)
            self._trace_t = t_dense
            self._trace_xy = trajectory.vehicle.trace_point(trajectory.states(t_dense))
        self.time_text: Any = None
        if show_time:
            self.time_text = ax.text(
                0.02, 0.97, "", transform=ax.transAxes, va="top", ha="left", fontsize=9
            )
        self.update(trajectory.t0)

    def artists(self) -> list[Any]:
        """Every artist drawn, in drawing order."""
        out: list[Any] = [*self.bodies, *self.lines, self.points, *self.shafts, *self.heads]
        if self.trace is not None:
            out.append(self.trace)
        if self.time_text is not None:
            out.append(self.time_text)
        return out

    def update(self, t: float) -> list[Any]:
        """Move every artist to time ``t`` (s); returns :meth:`artists`."""
        traj = self.trajectory
        q = traj.states(t)
        f = traj.inputs(t)
        sketch = traj.vehicle.sketch(q)
        for patch, body in zip(self.bodies, sketch.bodies, strict=True):
            patch.set_xy(body)
        for line, poly in zip(self.lines, sketch.lines, strict=True):
            line.set_data(poly[:, 0], poly[:, 1])
        self.points.set_data(sketch.points[:, 0], sketch.points[:, 1])
        for shaft, head, g in zip(self.shafts, self.heads, sketch.glyphs, strict=True):
            line_xy, head_xy = glyph_geometry(
                g, float(f[g.input]), float(self.peaks[g.input]), self.size
            )
            shaft.set_data(line_xy[:, 0], line_xy[:, 1])
            head.set_xy(head_xy)
        if self.trace is not None:
            keep = self._trace_t <= t
            xy = np.vstack([self._trace_xy[keep], traj.vehicle.trace_point(q)[None, :]])
            self.trace.set_data(xy[:, 0], xy[:, 1])
        if self.time_text is not None:
            names = traj.vehicle.input_names
            units = traj.vehicle.input_units
            angles = f"th = {math.degrees(float(q[2])):6.1f} deg"
            if "phi" in traj.vehicle.state_names:  # the car's steering angle
                phi = float(q[traj.vehicle.state_names.index("phi")])
                angles += f"   phi = {math.degrees(phi):6.1f} deg"
            self.time_text.set_text(
                f"t = {t:6.3f} s   {angles}\n"
                f"{names[0]} = {f[0]:8.3g} {units[0]}   {names[1]} = {f[1]:8.3g} {units[1]}"
            )
        return self.artists()


def trajectory_extent(trajectory: VehicleTrajectory, n: int = 60) -> FloatArray:
    """Axis limits ``(xmin, xmax, ymin, ymax)`` holding the vehicle and its arrows throughout."""
    t = np.linspace(trajectory.t0, trajectory.t_end, n)
    boxes = np.array([trajectory.vehicle.sketch(q).extent() for q in trajectory.states(t)])
    pad = (ARROW_LENGTH + 0.2) * trajectory.vehicle.size
    box = np.array(
        [
            boxes[:, 0].min() - pad,
            boxes[:, 1].max() + pad,
            boxes[:, 2].min() - pad,
            boxes[:, 3].max() + pad,
        ]
    )
    return box
