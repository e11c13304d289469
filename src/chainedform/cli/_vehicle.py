"""``chainedform vehicle``: plan a real vehicle between poses, re-simulate it, draw it."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from typing import Any

import numpy as np

from .._limits import MAX_FPS, MAX_FRAMES
from ._common import (
    FIGURE_SUFFIXES,
    add_option_argument,
    check_animation_path,
    check_outputs,
    format_table,
    number_list,
    parse_option,
    tight_atol,
    within,
)

__all__ = ["MAX_FPS", "TOLERANCE", "parse_option", "register"]

#: Largest accepted end-state error of the physical re-simulation, relative to each state
#: component's scale (its largest abs along the trajectory); exit 1 beyond it.
TOLERANCE = 1e-6

_PARAM_HELP = {
    "mass": "mass m in kg",
    "inertia": "yaw inertia J in kg m^2",
    "length": "length in m (hull; link 3 for ppr; drawing)",
    "width": "hull width in m (drawing)",
    "m1": "mass of link 1 (x carriage) in kg",
    "m2": "mass of link 2 (y carriage) in kg",
    "m3": "mass of link 3 (passive) in kg",
    "inertia3": "inertia of link 3 about its centre of mass in kg m^2",
    "d": "joint to centre-of-mass distance of link 3 in m (non-zero)",
    "eps": "coupling eps in m",
    "span": "wing span in m (drawing)",
    "radius": "body radius in m (drawing)",
    "wheelbase": "wheelbase L in m",
    "max_steering": "steering-angle limit in rad (even with --degrees), below pi/2",
}


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--start",
        required=True,
        type=number_list("--start", (3, 4)),
        help="start pose x,y,th at rest (m, m, rad; joint values for ppr; car: x,y,th[,phi] "
        "with the steering angle phi, 0 if left out)",
    )
    p.add_argument(
        "--goal",
        required=True,
        type=number_list("--goal", (3, 4)),
        help="goal pose x,y,th at rest (car: x,y,th[,phi])",
    )
    p.add_argument(
        "--degrees", action="store_true", help="read the angles of --start/--goal in degrees"
    )
    p.add_argument(
        "--method",
        default=None,
        help="chained planner (default: state_switching where it plans for the vehicle's "
        "chained form, else the first method that does)",
    )
    p.add_argument(
        "--switch-value", type=float, default=None, help="xi2 level c (1 is 45 deg; default 1)"
    )
    p.add_argument("--phase-duration", type=float, default=None, help="phase duration in s")
    p.add_argument("--profile", default=None, help="rest-to-rest profile (default sinusoid)")
    add_option_argument(p)
    p.add_argument(
        "--max-angle-deg",
        type=float,
        default=80.0,
        help="largest accepted abs(th) in degrees, below 90 (%(default)g)",
    )
    p.add_argument("--animate", default=None, metavar="F", help="write an animation (.gif/.mp4)")
    p.add_argument(
        "--frames",
        type=int,
        default=None,
        help=f"animation frames, 2 to {MAX_FRAMES} (default fps*T+1)",
    )
    p.add_argument(
        "--fps",
        type=float,
        default=20.0,
        help=f"animation frame rate, at most {MAX_FPS:g} (%(default)g); fps*T+1 at most "
        f"{MAX_FRAMES} frames",
    )
    p.add_argument(
        "--frame", default=None, metavar="F", help="write one still frame (.png, .pdf, ...)"
    )
    p.add_argument(
        "--frame-time", type=float, default=None, help="time of --frame in s (default: middle)"
    )
    p.add_argument("--csv", default=None, metavar="F", help="physical and chained time series")
    p.add_argument("--json", default=None, metavar="F", help="the trajectory as JSON")
    p.add_argument("--plot", default=None, metavar="F", help="figure of inputs and angle")
    p.add_argument("--path-plot", default=None, metavar="F", help="figure of path and snapshots")


def register(sub: Any) -> None:
    from ..vehicles.registry import available_vehicles, vehicle_factory

    p = sub.add_parser(
        "vehicle",
        help="plan a hovercraft, PPR arm, PVTOL, unicycle or car between poses, re-simulate it",
        description="Plan a rest-to-rest motion of a real vehicle in physical coordinates, "
        "print its peak inputs and the end-pose error of an independent physical "
        "re-simulation, and optionally animate, plot or export it.",
    )
    kinds = p.add_subparsers(dest="vehicle", required=True, parser_class=type(p))
    for kind in available_vehicles():
        factory = vehicle_factory(kind)
        doc = (factory.__doc__ or kind).strip().splitlines()[0]
        vp = kinds.add_parser(kind, help=doc, description=doc)
        group = vp.add_argument_group("vehicle parameters (SI units; defaults in brackets)")
        if dataclasses.is_dataclass(factory):
            for field in dataclasses.fields(factory):
                default = field.default
                group.add_argument(
                    f"--{field.name.replace('_', '-')}",
                    dest=f"param_{field.name}",
                    metavar=field.name.upper(),
                    type=float,
                    default=None,
                    help=f"{_PARAM_HELP.get(field.name, field.name)} [{default:g}]",
                )
        _add_common(vp)
        vp.set_defaults(func=run)


def _options(args: argparse.Namespace) -> dict[str, Any]:
    options: dict[str, Any] = dict(args.option)
    for name in ("switch_value", "phase_duration", "profile"):
        value = getattr(args, name)
        if value is not None:
            options[name] = value
    return options


def run(args: argparse.Namespace) -> int:
    from ..planners import default_method
    from ..vehicles import get_vehicle, plan_vehicle, simulate_vehicle
    from ..vehicles._base import SteeredVehicle

    _check_request(args)
    params = {
        k[len("param_") :]: v
        for k, v in vars(args).items()
        if k.startswith("param_") and v is not None
    }
    vehicle = get_vehicle(args.vehicle, **params)
    start, goal = _start_goal(args)
    if not 0.0 < args.max_angle_deg < 90.0:
        raise ValueError(f"--max-angle-deg must lie in (0, 90), got {args.max_angle_deg:g}")
    traj = plan_vehicle(
        vehicle,
        start,
        goal,
        method=args.method,
        max_angle=math.radians(args.max_angle_deg),
        **_options(args),
    )
    method = default_method(vehicle.model) if args.method is None else args.method
    print(f"{vehicle!r}, chained form {vehicle.model}")
    print(
        f"plan: {method}, {len(traj.plan)} segments, duration {traj.duration:.10g} s, "
        f"from pose {_pose(traj.start_pose)} to {_pose(traj.goal_pose)}"
    )
    peaks, times = traj.peak_inputs(), traj.peak_input_times()
    rows = [
        (name, float(p), unit, float(t))
        for name, unit, p, t in zip(
            vehicle.input_names, vehicle.input_units, peaks, times, strict=True
        )
    ]
    print(format_table(("input", "peak |value|", "unit", "at t [s]"), rows))
    angle, t_angle = traj.peak_angle()
    print(
        f"peak |th| {math.degrees(angle):.6g} deg at t = {t_angle:.6g} s "
        f"(max_angle {args.max_angle_deg:g} deg)"
    )
    if isinstance(vehicle, SteeredVehicle):
        phi, t_phi = traj.peak_steering()
        print(
            f"peak |phi| {math.degrees(phi):.6g} deg at t = {t_phi:.6g} s "
            f"(max_steering {math.degrees(vehicle.max_steering):.6g} deg)"
        )
    if args.frame and args.frame_time is not None and not traj.t0 <= args.frame_time <= traj.t_end:
        raise ValueError(
            f"--frame-time must lie in [{traj.t0:g}, {traj.t_end:g}] s, got {args.frame_time:g}"
        )
    if args.animate:
        from ..vehicles.animation import frame_times

        frame_times(traj, fps=args.fps, frames=args.frames)  # the frame count, before any work
    _, states, _ = traj.sample(201)
    scales = np.max(np.abs(np.vstack([states, traj.goal_state[None, :]])), axis=0)
    atol = tight_atol(scales, 1e-13)
    sim = simulate_vehicle(traj, atol=atol)
    print(
        f"physical re-simulation (solve_ivp DOP853, rtol 1e-12, atol {atol:.3g}, restarted at "
        f"{len(traj.breakpoints) - 2} switches, {sim.n_rhs} rhs calls):"
    )
    velocity = f", velocity {sim.velocity_error:.3e}" if vehicle.model.order >= 2 else ""
    print(
        f"  end-pose error: position {sim.position_error:.3e} m, angle {sim.angle_error:.3e} rad"
        f"{velocity}, largest state component {sim.final_error:.3e}; max deviation from the "
        f"exact trajectory {sim.max_deviation:.3e}"
    )
    ok, worst = within(np.abs(sim.final_state - traj.goal_state), scales, TOLERANCE, atol)
    print(
        f"  tolerance {TOLERANCE:g} x each state component's scale (its largest |value| along "
        f"the trajectory), at least 100 x atol: end error {worst:.3g} x tolerance"
    )
    _outputs(args, traj)
    if not ok:
        print(f"FAILED: end-state error {sim.final_error:.3e} is {worst:.3g} x the tolerance")
        return 1
    return 0


def _check_request(args: argparse.Namespace) -> None:
    """Output files and animation limits, checked before any work."""
    if not (math.isfinite(args.fps) and 0.0 < args.fps <= MAX_FPS):
        raise ValueError(f"--fps must lie in (0, {MAX_FPS:g}], got {args.fps:g}")
    if args.frames is not None and not 2 <= args.frames <= MAX_FRAMES:
        raise ValueError(f"--frames must be an integer from 2 to {MAX_FRAMES}, got {args.frames}")
    if args.frame_time is not None and not math.isfinite(args.frame_time):
        raise ValueError(f"--frame-time must be a finite time in s, got {args.frame_time!r}")
    check_outputs(
        [
            ("--json", args.json, (".json",)),
            ("--csv", args.csv, (".csv",)),
            ("--plot", args.plot, FIGURE_SUFFIXES),
            ("--path-plot", args.path_plot, FIGURE_SUFFIXES),
            ("--frame", args.frame, FIGURE_SUFFIXES),
            ("--animate", args.animate, (".gif", ".mp4")),
        ]
    )
    check_animation_path(args.animate)


def _pose(p: Any) -> str:
    return f"({p[0]:.6g} m, {p[1]:.6g} m, {math.degrees(p[2]):.6g} deg)"


def _start_goal(args: argparse.Namespace) -> tuple[list[float], list[float]]:
    """``--start``/``--goal`` in SI units (angles, from the third number on, in rad)."""
    start, goal = list(args.start), list(args.goal)
    if args.degrees:
        start[2:] = [math.radians(a) for a in start[2:]]
        goal[2:] = [math.radians(a) for a in goal[2:]]
    return start, goal


def _outputs(args: argparse.Namespace, traj: Any) -> None:
    if args.json:
        traj.save(args.json)
        print(f"trajectory written to {args.json}")
    if args.csv:
        traj.write_csv(args.csv)
        print(f"time series written to {args.csv}")
    if args.plot or args.path_plot or args.frame:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from ..vehicles import draw_vehicle, plot_vehicle_inputs, plot_vehicle_path

        if args.plot:
            art = plot_vehicle_inputs(traj)
            art["figure"].savefig(args.plot, dpi=110)
            plt.close(art["figure"])
            print(f"input figure written to {args.plot}")
        if args.path_plot:
            art = plot_vehicle_path(traj)
            art["axes"].figure.savefig(args.path_plot, dpi=110)
            plt.close(art["axes"].figure)
            print(f"path figure written to {args.path_plot}")
        if args.frame:
            t = traj.t0 + 0.5 * traj.duration if args.frame_time is None else args.frame_time
            if not traj.t0 <= t <= traj.t_end:
                raise ValueError(
                    f"--frame-time must lie in [{traj.t0:g}, {traj.t_end:g}] s, got {t:g}"
                )
            art = draw_vehicle(traj, t)
            art["axes"].figure.savefig(args.frame, dpi=100, bbox_inches="tight")
            plt.close(art["axes"].figure)
            print(f"frame at t = {t:.6g} s written to {args.frame}")
    if args.animate:
        from ..vehicles import animate

        # No progress bar unless stderr is a terminal: stderr carries only the error line.
        bar = sys.stderr.isatty()
        path = animate(traj, args.animate, fps=args.fps, frames=args.frames, progress=bar)
        print(f"animation written to {path}")
