"""Animations of vehicle trajectories: GIF through Pillow, MP4 through ffmpeg.

Rendering uses a figure detached from pyplot (no window, no global state), so it
works headless. Pillow, ffmpeg and tqdm are optional and imported only here.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from .._limits import MAX_FRAMES
from .._validation import positive_float
from ._drawing import VehicleArtists, trajectory_extent
from .trajectory import VehicleTrajectory

__all__ = ["animate", "frame_times"]

#: Frame counts from which a progress bar is shown by default.
PROGRESS_FROM = 100


def frame_times(
    trajectory: VehicleTrajectory, *, fps: float = 20.0, frames: int | None = None
) -> np.ndarray:
    """Times (s) of the frames: ``frames`` equally spaced, or ``fps`` per second of motion.

    Returns
    -------
    ndarray, shape (n_frames,)
        From start to end inclusive; at least 2 and at most ``MAX_FRAMES`` (10,000) frames.

    Raises
    ------
    ValueError
        For more than ``MAX_FRAMES`` frames.
    """
    fps = positive_float(fps, "fps")
    if frames is None:
        count = fps * trajectory.duration
        if count + 1 > MAX_FRAMES:
            raise ValueError(
                f"fps = {fps:g} gives {count + 1:.6g} frames over {trajectory.duration:g} s, "
                f"more than the limit of {MAX_FRAMES}; lower fps or give frames"
            )
        n = max(2, math.ceil(count) + 1)
    else:
        if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 2:
            raise ValueError(f"frames must be an integer >= 2, got {frames!r}")
        if frames > MAX_FRAMES:
            raise ValueError(f"frames must be at most {MAX_FRAMES}, got {frames}")
        n = int(frames)
    return np.linspace(trajectory.t0, trajectory.t_end, n)


def _writer(path: Path, fps: float) -> Any:
    from matplotlib import animation

    suffix = path.suffix.lower()
    if suffix == ".gif":
        try:
            import PIL  # noqa: F401
        except ImportError as exc:
            raise ImportError(
                "writing a GIF needs Pillow: pip install 'chainedform[animation]'"
            ) from exc
        return animation.PillowWriter(fps=fps)  # type: ignore[arg-type]
    if suffix == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise FileNotFoundError(
                "writing an MP4 needs the ffmpeg program on PATH, which was not found; "
                "install ffmpeg or write a .gif instead"
            )
        return animation.FFMpegWriter(fps=fps)  # type: ignore[arg-type]
    raise ValueError(f"animation path must end in .gif or .mp4, got {str(path)!r}")


def animate(
    trajectory: VehicleTrajectory,
    path: str | os.PathLike[str],
    *,
    fps: float = 20.0,
    frames: int | None = None,
    dpi: float = 80.0,
    figsize: tuple[float, float] = (6.0, 5.0),
    progress: bool | None = None,
) -> Path:
    """Write an animation of the vehicle moving along ``trajectory``.

    The vehicle is drawn to scale with its input arrows (scaled by their peaks),
    the trace point's path so far, the start and goal outlines, and the time.

    Parameters
    ----------
    trajectory : VehicleTrajectory
    path : path-like
        ``.gif`` (Pillow) or ``.mp4`` (needs ``ffmpeg`` on PATH).
    fps : float
        Frames per second of the file; also sets the default frame count
        (real time: ``ceil(fps * duration) + 1`` frames).
    frames : int, optional
        Number of frames (>= 2), equally spaced from start to end.
    dpi : float
        Resolution; the image is ``figsize * dpi`` pixels.
    figsize : (float, float)
        Figure size in inches.
    progress : bool, optional
        Show a tqdm progress bar (skipped when tqdm is missing); by default only
        from 100 frames on.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ImportError
        Pillow missing for a GIF.
    FileNotFoundError
        ffmpeg missing for an MP4.
    ValueError
        Another suffix, or bad ``fps`` / ``frames`` / ``dpi``.
    """
    from matplotlib import animation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not isinstance(trajectory, VehicleTrajectory):
        raise TypeError(f"trajectory must be a VehicleTrajectory, got {type(trajectory).__name__}")
    target = Path(path)
    times = frame_times(trajectory, fps=fps, frames=frames)
    dpi = positive_float(dpi, "dpi")
    writer = _writer(target, fps)
    fig = Figure(figsize=figsize)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.1, top=0.92)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    box = trajectory_extent(trajectory)
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{trajectory.vehicle.kind}: {trajectory.duration:.3g} s")
    from matplotlib.patches import Polygon

    for t_ghost, colour in ((trajectory.t0, "0.5"), (trajectory.t_end, "C3")):
        for body in trajectory.vehicle.sketch(trajectory.states(t_ghost)).bodies:
            ax.add_patch(Polygon(body, closed=True, fc="none", ec=colour, ls="--", lw=1.0))
    drawn = VehicleArtists(trajectory, ax, trace=True)
    anim = animation.FuncAnimation(
        fig, lambda i: drawn.update(float(times[i])), frames=len(times), blit=True
    )
    show_bar = len(times) >= PROGRESS_FROM if progress is None else bool(progress)
    bar = None
    if show_bar:
        try:
            from tqdm import tqdm
        except ImportError:  # the bar is a convenience; render without it
            bar = None
        else:
            bar = tqdm(total=len(times), desc=f"rendering {target.name}", unit="frame")
    try:
        anim.save(
            str(target),
            writer=writer,
            dpi=dpi,
            progress_callback=(lambda i, n: bar.update(1)) if bar is not None else None,
        )
    finally:
        if bar is not None:
            bar.close()
    return target
