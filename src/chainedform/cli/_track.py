"""``chainedform track``: execute a plan in closed loop under model errors and disturbances."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ._common import (
    add_model_arguments,
    add_option_argument,
    check_animation_path,
    check_outputs,
    choose_method,
    format_table,
    model_from_args,
    nonnegative_int,
    number_list,
    parse_option,
    state_from_numbers,
)
from ._controller_args import (
    add_controller_arguments,
    flagged,
    replanning_from_args,
    weights_from_args,
)

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "track",
        help="execute a plan in closed loop (TV-LQR, replanning) under model errors",
        description="Execute a plan on the true system (a vehicle's physical model with "
        "changed parameters, or the chained form) under disturbances and measurement noise, "
        "open loop and with the chosen controller, and print both end errors. The plan comes "
        "from FILE (a plan or vehicle trajectory JSON), or is planned: --vehicle KIND with "
        "poses, or chained --start/--goal with --order/--length.",
    )
    p.add_argument("file", nargs="?", default=None, help="plan or vehicle trajectory JSON")
    p.add_argument("--vehicle", default=None, help="plan for this vehicle kind (e.g. hovercraft)")
    p.add_argument(
        "--start",
        type=number_list("--start"),
        default=None,
        help="start: a vehicle pose x,y,th (rad), or chained positions/state",
    )
    p.add_argument("--goal", type=number_list("--goal"), default=None, help="goal, likewise")
    add_model_arguments(p, defaults=True)
    p.add_argument("--method", default=None, help="planner (default: the model's default)")
    p.add_argument("--switch-value", type=float, default=None, help="state switching level c")
    p.add_argument("--phase-duration", type=float, default=None, help="phase duration in s")
    add_option_argument(p)
    p.add_argument(
        "--controller",
        choices=("tvlqr", "open-loop"),
        default="tvlqr",
        help="closed-loop controller (%(default)s); the open loop is always run as well",
    )
    p.add_argument(
        "--saturation",
        type=number_list("--saturation", (1, 2)),
        default=None,
        help="largest abs of each input (vehicle units), one number or U1,U2",
    )
    add_controller_arguments(p)
    e = p.add_argument_group("errors and disturbances")
    e.add_argument(
        "--param",
        action="append",
        default=[],
        type=parse_option,
        metavar="NAME=FACTOR",
        help="scale a vehicle parameter, e.g. mass=1.2 (repeatable)",
    )
    e.add_argument(
        "--input-gain",
        type=number_list("--input-gain", (1, 2)),
        default=None,
        help="actuator gain error: applied = gain * commanded (one number or G1,G2)",
    )
    e.add_argument(
        "--force",
        type=number_list("--force"),
        default=None,
        help="constant generalised force: Fx,Fy,tau for a second-order vehicle (N, N, N m), "
        "velocities for a kinematic one, xi terms for a plan",
    )
    e.add_argument(
        "--force-std", type=float, default=0.0, help="std of a random force, held 0.1 s (0)"
    )
    e.add_argument(
        "--force-until",
        default="plan",
        help="end of the disturbance: plan (the first plan's end), always, or a time in s",
    )
    e.add_argument(
        "--initial-error",
        type=number_list("--initial-error"),
        default=None,
        help="added to the true initial state (the vehicle's physical state, or chained)",
    )
    e.add_argument("--noise", type=float, default=0.0, help="measurement noise std (0)")
    e.add_argument(
        "--sample-time",
        type=float,
        default=None,
        help="period of a sampled controller in s (needed with --noise)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of noise and random forces (0)")
    p.add_argument("--rtol", type=float, default=1e-10, help="plant integrator rtol (%(default)g)")
    p.add_argument("--atol", type=float, default=1e-12, help="plant integrator atol (%(default)g)")
    p.add_argument("--plot", default=None, metavar="F", help="figure: path and errors (PNG)")
    p.add_argument("--animate", default=None, metavar="F", help="animation of a vehicle run")
    p.set_defaults(func=run)


def _target(args: argparse.Namespace) -> Any:
    """The plan or vehicle trajectory to execute."""
    from .._file_checks import read_json_file
    from ..io import plan_from_dict
    from ..planners import plan
    from ..vehicles import plan_vehicle, trajectory_from_dict

    options: dict[str, Any] = dict(args.option)
    for name in ("switch_value", "phase_duration"):
        value = getattr(args, name)
        if value is not None:
            options[name] = value
    if args.file is not None:
        if args.vehicle or args.start or args.goal:
            raise ValueError("give either FILE or --vehicle/--start/--goal, not both")
        data = read_json_file(args.file)
        if isinstance(data, dict) and data.get("format") == "chainedform.vehicle_trajectory":
            return trajectory_from_dict(data, where=args.file)
        return plan_from_dict(data, where=args.file)
    if args.start is None or args.goal is None:
        raise ValueError("give FILE, or --start and --goal (with --vehicle for a vehicle)")
    if args.vehicle is not None:
        return plan_vehicle(args.vehicle, args.start, args.goal, method=args.method, **options)
    model = model_from_args(args.order, args.length)
    start = state_from_numbers(args.start, "--start", model)
    goal = state_from_numbers(args.goal, "--goal", model)
    method = choose_method(args.method, model)
    extra = {} if model.is_paper else {"model": model}
    return plan(start, goal, method=method, **extra, **options)


def _perturbation(args: argparse.Namespace) -> Any:
    from ..tracking import Perturbation

    until: Any = args.force_until
    if until not in ("plan", "always"):
        try:
            until = float(until)
        except ValueError:
            raise ValueError(
                f"--force-until must be plan, always or a time in s, got {until!r}"
            ) from None
    gain: Any = 1.0 if args.input_gain is None else args.input_gain
    if isinstance(gain, list) and len(gain) == 1:
        gain = gain[0]
    return Perturbation(
        parameters={k: v for k, v in args.param},
        input_gain=gain,
        force=args.force,
        force_std=args.force_std,
        force_until=until,
        measurement_noise=args.noise,
        initial_error=args.initial_error,
    )


def _errors(result: Any) -> str:
    if result.vehicle is None:
        return (
            f"end error {result.end_error:.3e} (coordinates {result.position_error:.3e}, "
            f"derivatives {result.velocity_error:.3e})"
        )
    velocity = f", velocity {result.velocity_error:.3e}" if result.model.order >= 2 else ""
    return (
        f"end error {result.end_error:.3e}: position {result.position_error:.3e} m, angle "
        f"{result.angle_error:.3e} rad{velocity}"
    )


def run(args: argparse.Namespace) -> int:
    from ..tracking import TVLQR, OpenLoop, simulate_closed_loop

    check_outputs([("--plot", args.plot, (".png",)), ("--animate", args.animate, (".gif", ".mp4"))])
    check_animation_path(args.animate)
    nonnegative_int(args.seed, "--seed")
    saturation = args.saturation
    if saturation is not None and len(saturation) == 1:
        saturation = saturation[0]
    with flagged():
        perturbation = _perturbation(args)
        replanning = replanning_from_args(args)
        if args.controller == "tvlqr":
            design: Any = TVLQR(**weights_from_args(args), saturation=saturation)
        else:
            design = OpenLoop(saturation=saturation)
    target = _target(args)
    common = {
        "perturbation": perturbation,
        "sample_time": args.sample_time,
        "seed": args.seed,
        "rtol": args.rtol,
        "atol": args.atol,
    }
    with flagged():
        open_loop = simulate_closed_loop(target, OpenLoop(saturation=saturation), **common)
        result = simulate_closed_loop(target, design, replanning=replanning, **common)
    vehicle = result.vehicle
    who = f"{vehicle!r}" if vehicle is not None else f"plan of {result.model}"
    print(f"{who}: {len(result.references[0].plan)} segments, {open_loop.duration:.6g} s")
    if vehicle is not None and perturbation.parameters:
        print(f"true vehicle: {result.true_vehicle!r}")
    print(f"open loop:   {_errors(open_loop)}")
    label = "TV-LQR" if args.controller == "tvlqr" else "open loop"
    if replanning is not None:
        label += f" + replanning ({replanning.method})"
    print(f"{label}: {_errors(result)}")
    ratio = result.peak_inputs / np.maximum(open_loop.peak_inputs, 1e-300)
    print(
        "peak inputs "
        + ", ".join(f"{v:.6g}" for v in result.peak_inputs)
        + " (x "
        + ", ".join(f"{v:.3g}" for v in ratio)
        + " of the open loop's)"
    )
    if result.events:
        rows = [
            (
                k + 1,
                e.time,
                e.trigger,
                f"{e.error:.3e}",
                e.duration if e.ok else "-",
                e.reason or "ok",
            )
            for k, e in enumerate(result.events)
        ]
        print(
            format_table(
                ("replan", "t [s]", "trigger", "measured error", "duration", "result"), rows
            )
        )
    print(f"stopped: {result.stop_reason} ({result.message})")
    if args.plot:
        _plot(result, open_loop, args.plot)
        print(f"figure written to {args.plot}")
    if args.animate:
        from ..tracking.plotting import animate_closed_loop

        if vehicle is None:
            raise ValueError("--animate needs a vehicle (--vehicle or a vehicle trajectory file)")
        path = animate_closed_loop(result, args.animate)
        print(f"animation written to {path}")
    failed = result.stop_reason in ("replanning_failed", "left_chart", "integration_failed")
    missed = replanning is not None and result.stop_reason == "budget"
    return 1 if failed or missed else 0


def _plot(result: Any, open_loop: Any, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..tracking.plotting import plot_tracking, plot_tracking_error

    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.8))
    plot_tracking(result, left, open_loop=open_loop)
    plot_tracking_error(result, right)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
