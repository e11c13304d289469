"""``chainedform plan``: plan one motion, print its phases, export it."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ._common import format_table, number_list

__all__ = ["phase_rows", "register"]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a motion between two equilibria",
        description="Plan a motion and print its phases. Numbers are comma-separated; "
        "negative values may follow the option directly (--start -1,2,3).",
    )
    p.add_argument(
        "--start",
        required=True,
        type=number_list("--start", (3, 6)),
        help="start: xi1,xi2,xi3, or six numbers xi1,xi2,xi3,xi1',xi2',xi3' (moving starts "
        "need a sequence other than 'paper')",
    )
    p.add_argument(
        "--goal",
        required=True,
        type=number_list("--goal", (3, 6)),
        help="goal: xi1,xi2,xi3 (or six numbers with zero velocities)",
    )
    p.add_argument("--method", default="state_switching", help="planning method")
    p.add_argument(
        "--switch-value",
        type=float,
        default=None,
        help="level of xi2 during the xi3 move (state switching; default 1)",
    )
    p.add_argument(
        "--phase-duration",
        type=float,
        default=None,
        help="duration of each phase in s (state switching; default 1)",
    )
    p.add_argument(
        "--profile",
        default=None,
        help="rest-to-rest profile of every phase: sinusoid (default), min_energy, bang_bang",
    )
    p.add_argument(
        "--sequence",
        default=None,
        help="state switching: paper (default), two_level, four_phase, three_phase",
    )
    p.add_argument(
        "--objective",
        default=None,
        help="state switching: energy or peak (with --total-duration), time (with --max-input)",
    )
    p.add_argument(
        "--total-duration", type=float, default=None, help="total duration in s to split optimally"
    )
    p.add_argument(
        "--max-input",
        type=number_list("--max-input", (1, 2)),
        default=None,
        help="input bounds U1,U2 on |u1|, |u2| (one number for both)",
    )
    p.add_argument(
        "--max-abs-xi2", type=float, default=None, help="bound on |xi2| along the whole plan"
    )
    p.add_argument(
        "--optimal-switch-value",
        action="store_true",
        help="paper sequence: choose the switching level for the objective (switch_value=optimal)",
    )
    p.add_argument("--json", default=None, help="write the plan to this JSON file")
    p.add_argument("--csv", default=None, help="write the exact time series to this CSV file")
    p.add_argument("--plot", default=None, help="write the time-series figure to this file")
    p.set_defaults(func=run)


def planner_options(args: argparse.Namespace) -> dict[str, Any]:
    """Planner keyword options from the parsed arguments (only those given)."""
    options: dict[str, Any] = {}
    if args.switch_value is not None:
        options["switch_value"] = args.switch_value
    if args.phase_duration is not None:
        options["phase_duration"] = args.phase_duration
    if getattr(args, "optimal_switch_value", False):
        if args.switch_value is not None:
            raise ValueError("give --switch-value or --optimal-switch-value, not both")
        options["switch_value"] = "optimal"
    for key in ("profile", "sequence", "objective", "total_duration", "max_abs_xi2"):
        value = getattr(args, key, None)
        if value is not None:
            options[key] = value
    bounds = getattr(args, "max_input", None)
    if bounds is not None:
        options["max_input"] = tuple(bounds) if len(bounds) == 2 else float(bounds[0])
    return options


def phase_rows(plan: Any) -> list[tuple[object, ...]]:
    """Rows (step, input, start, duration, displacement, amplitude) of a plan's segments."""
    rows: list[tuple[object, ...]] = []
    for k, seg in enumerate(plan.segments, start=1):
        moving = getattr(seg, "input", None)
        rows.append(
            (
                k,
                f"u{moving}" if moving is not None else seg.kind,
                float(seg.start),
                float(seg.duration),
                float(seg.displacement) if hasattr(seg, "displacement") else "-",
                float(seg.amplitude) if hasattr(seg, "amplitude") else "-",
            )
        )
    return rows


def run(args: argparse.Namespace) -> int:
    from ..io import save_plan, write_csv
    from ..planners import plan as make_plan

    plan = make_plan(args.start, args.goal, method=args.method, **planner_options(args))
    headers = ("step", "input", "start [s]", "duration [s]", "displacement", "amplitude")
    print(format_table(headers, phase_rows(plan)))
    goal = np.zeros(6)
    goal[: len(args.goal)] = args.goal
    if len(args.goal) == 3:
        goal[3:] = 0.0
    err = float(np.max(np.abs(plan.final_state - goal)))
    peaks = plan.peak_inputs()
    print(
        f"duration {plan.duration:.10g} s, energy {plan.energy():.10g}, "
        f"peak |u1| {peaks[0]:.10g}, peak |u2| {peaks[1]:.10g}"
    )
    meta = plan.meta or {}
    if "levels" in meta:
        s1, s2 = meta["levels"]
        print(
            f"sequence {meta.get('sequence')}, objective {meta.get('objective')}, "
            f"profile {meta.get('profile')}, levels of xi2 {s1:.10g}, {s2:.10g}"
        )
    print(f"end error (closed form) {err:.3e}")
    if args.json:
        save_plan(plan, args.json)
        print(f"plan written to {args.json}")
    if args.csv:
        write_csv(plan, args.csv)
        print(f"time series written to {args.csv}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from ..plotting import plot_time_series

        art = plot_time_series(plan)
        art["figure"].savefig(args.plot, dpi=120)
        plt.close(art["figure"])
        print(f"figure written to {args.plot}")
    return 0
