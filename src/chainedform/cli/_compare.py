"""``chainedform compare``: every planning method on the same seeded problems, on Dask."""

from __future__ import annotations

import argparse
import math
from typing import Any

from ._common import check_output_dir, nonnegative_int

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "compare",
        help="compare the planning methods on seeded random problems (Dask)",
        description="Plan the paper's example and N seeded random problems (rest to rest and "
        "from moving starts) with every method; report planning time, energy ratio to the best "
        "found, peak inputs, simulated end error and failures. Writes summary.md, runs.csv, "
        "energy_ratio.png and time_vs_ratio.png to --out. Needs chainedform[distributed].",
    )
    p.add_argument("--problems", type=int, default=20, help="number of random problems (20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random problems (0)")
    p.add_argument(
        "--methods",
        nargs="+",
        default=None,
        metavar="METHOD",
        help="methods or variants 'name:key=value,...' (e.g. ocp:n_intervals=400); "
        "default: every registered method",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="address of an existing Dask scheduler (default: a local cluster)",
    )
    p.add_argument("--workers", type=int, default=2, help="local cluster workers (2)")
    p.add_argument("--out", default="compare_out", help="output directory (compare_out)")
    p.add_argument(
        "--duration", type=float, default=4.0, help="total duration T of each problem in s (4)"
    )
    p.add_argument(
        "--moving-fraction",
        type=float,
        default=0.25,
        help="share of random problems with a moving start (0.25)",
    )
    p.add_argument("--repeat", type=int, default=1, help="plan calls per run, fastest reported (1)")
    p.add_argument(
        "--end-tolerance",
        type=float,
        default=1e-6,
        help="largest simulated end error of a successful run (1e-6)",
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    """The flags, before any work (the campaign runs for minutes)."""
    nonnegative_int(args.problems, "--problems")
    nonnegative_int(args.seed, "--seed")
    nonnegative_int(args.workers, "--workers", low=1)
    nonnegative_int(args.repeat, "--repeat", low=1)
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        raise ValueError(f"--duration must be a positive number of seconds, got {args.duration!r}")
    if not 0.0 <= args.moving_fraction <= 1.0:
        raise ValueError(f"--moving-fraction must lie in [0, 1], got {args.moving_fraction!r}")
    if not (math.isfinite(args.end_tolerance) and args.end_tolerance > 0.0):
        raise ValueError(f"--end-tolerance must be a positive number, got {args.end_tolerance!r}")
    check_output_dir(args.out, "--out")


def run(args: argparse.Namespace) -> int:
    from ..compare import make_problems, run_campaign

    _check(args)

    problems = make_problems(
        args.problems, seed=args.seed, duration=args.duration, moving_fraction=args.moving_fraction
    )
    result = run_campaign(
        problems,
        args.methods,
        scheduler=args.scheduler,
        n_workers=args.workers,
        end_tolerance=args.end_tolerance,
        repeats=args.repeat,
        progress=not args.no_progress,
        settings={
            "seed": args.seed,
            "duration": args.duration,
            "moving_fraction": args.moving_fraction,
        },
    )
    paths = result.write(args.out)
    print(result.describe())
    print()
    print(result.to_markdown())
    print()
    print("written: " + ", ".join(str(p) for p in paths.values()))
    return 0
