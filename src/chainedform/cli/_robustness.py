"""``chainedform robustness``: the closed-loop robustness campaign, on Dask."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import check_output_dir, nonnegative_int
from ._controller_args import (
    add_controller_arguments,
    flagged,
    replanning_from_args,
    weights_from_args,
)

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "robustness",
        help="Monte Carlo of every planner and vehicle under model errors (Dask)",
        description="Execute the default plans (the hovercraft parking manoeuvre and the same "
        "problem for the PPR arm and the PVTOL with state switching, min_energy and ocp, a "
        "unicycle and a car) under sampled parameter errors and a constant disturbance, open "
        "loop, with TV-LQR, with replanning only, and with both; print the table of end errors "
        "and peak inputs, and write summary.md, runs.csv, settings.json and end_errors.png to "
        "--out. Needs chainedform[distributed].",
    )
    p.add_argument("--runs", type=int, default=200, help="runs per scenario (200)")
    p.add_argument("--seed", type=int, default=0, help="seed (0)")
    p.add_argument(
        "--vehicles",
        default=None,
        help="comma-separated vehicle kinds to keep (default: all of the scenarios)",
    )
    p.add_argument(
        "--methods", default=None, help="comma-separated planners to keep (default: all)"
    )
    p.add_argument(
        "--parameter-spread",
        type=float,
        default=0.2,
        help="parameters scaled by a factor uniform in 1 +- this (%(default)g)",
    )
    p.add_argument(
        "--force-fraction",
        type=float,
        default=0.02,
        help="constant disturbance as a fraction of the planned peak of the first input, in a "
        "random direction, while the plan runs (%(default)g)",
    )
    p.add_argument(
        "--force-std-fraction", type=float, default=0.0, help="random force, same scale (0)"
    )
    p.add_argument("--noise", type=float, default=0.0, help="measurement noise std (0)")
    p.add_argument("--sample-time", type=float, default=None, help="sampled controller period")
    add_controller_arguments(p)
    p.set_defaults(replan="min_energy")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="existing Dask scheduler")
    p.add_argument("--workers", type=int, default=2, help="local cluster workers (2)")
    p.add_argument("--out", default="robustness_out", help="output directory (robustness_out)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=run)


def _keep(text: str | None) -> set[str] | None:
    return None if text is None else {v.strip() for v in text.split(",") if v.strip()}


def run(args: argparse.Namespace) -> int:
    from ..tracking import TVLQR
    from ..tracking.campaign import Uncertainty, default_scenarios, run_robustness

    nonnegative_int(args.runs, "--runs", low=1)
    nonnegative_int(args.seed, "--seed")
    nonnegative_int(args.workers, "--workers", low=1)
    check_output_dir(args.out, "--out")
    vehicles, methods = _keep(args.vehicles), _keep(args.methods)
    scenarios = [
        s
        for s in default_scenarios()
        if (vehicles is None or s.vehicle in vehicles) and (methods is None or s.method in methods)
    ]
    if not scenarios:
        known = sorted({f"{s.vehicle}/{s.method}" for s in default_scenarios()})
        raise ValueError(
            f"--vehicles/--methods select no scenario; the scenarios are {', '.join(known)}"
        )
    with flagged():
        uncertainty = Uncertainty(
            parameter_spread=args.parameter_spread,
            force_fraction=args.force_fraction,
            force_std_fraction=args.force_std_fraction,
            measurement_noise=args.noise,
            sample_time=args.sample_time,
        )
        tracking = TVLQR(**weights_from_args(args))
        replanning = replanning_from_args(args)
    if args.runs < 1:
        raise ValueError(f"--runs must be an integer >= 1, got {args.runs}")
    result = run_robustness(
        scenarios,
        n_runs=args.runs,
        seed=args.seed,
        uncertainty=uncertainty,
        tracking=tracking,
        replanning=replanning,
        scheduler=args.scheduler,
        n_workers=args.workers,
        progress=not args.no_progress,
    )
    print(result.to_markdown())
    print()
    for label, factor in result.improvement().items():
        print(f"{label}: open-loop median end error / TV-LQR + replanning median = {factor:.3g}")
    paths = result.write(args.out)
    print("written: " + ", ".join(str(p) for p in paths.values()))
    return 0
