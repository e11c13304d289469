"""``chainedform plan``: plan one motion, print its phases, export it."""

from __future__ import annotations

import argparse
import re
from typing import Any

import numpy as np

from ._common import (
    FIGURE_SUFFIXES,
    add_model_arguments,
    add_option_argument,
    check_outputs,
    choose_method,
    format_table,
    model_from_args,
    number_list,
    state_from_numbers,
)

__all__ = ["TOLERANCE", "phase_rows", "planner_options", "register"]

#: Largest accepted closed-form end error, relative to the problem's scale (its largest
#: start or goal component); exit 1 beyond it.
TOLERANCE = 1e-6


def register(sub: Any) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a motion between two equilibria",
        description="Plan a motion of a chained form of order K and length N (default the "
        "paper's K = 2, N = 3) and print its phases. Numbers are comma-separated; negative "
        "values may follow the option directly (--start -1,2,3).",
    )
    add_model_arguments(p, defaults=True)
    p.add_argument(
        "--start",
        required=True,
        type=number_list("--start"),
        help="start: N positions xi1..xiN at rest, or N*K numbers (a full state, derivatives "
        "after positions: xi1..xiN, xi1'..xiN', ...); moving starts need a method and "
        "sequence that accept them",
    )
    p.add_argument(
        "--goal",
        required=True,
        type=number_list("--goal"),
        help="goal: N positions, or N*K numbers",
    )
    p.add_argument(
        "--method",
        default=None,
        help="planning method (default: state_switching where it plans for the model, else "
        "the first method that does)",
    )
    add_option_argument(
        p, "any planner option, e.g. stage_duration=2 or max_input=1,2 (repeatable)"
    )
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
    p.add_argument("--json", default=None, help="write the plan to this JSON file (.json)")
    p.add_argument(
        "--csv", default=None, help="write the exact time series to this CSV file (.csv)"
    )
    p.add_argument(
        "--plot",
        default=None,
        help="write the time-series figure to this file (.png, .pdf, .svg, ...)",
    )
    p.set_defaults(func=run)


def planner_options(args: argparse.Namespace) -> dict[str, Any]:
    """Planner keyword options from the parsed arguments (only those given).

    ``--option NAME=VALUE`` pairs are added to the dedicated flags; naming an option
    twice, or ``model``/``method`` (which have their own flags), is an error.
    """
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
    for name, value in getattr(args, "option", []):
        if name in ("model", "method"):
            raise ValueError(f"--option {name}=...: use --order/--length and --method instead")
        if name in options:
            raise ValueError(f"--option {name}: the option {name!r} is given twice")
        options[name] = value
    return options


def phase_rows(plan: Any) -> list[tuple[object, ...]]:
    """Rows (step, input, start, duration, displacement, amplitude) of a plan's segments.

    Consecutive polynomial pieces (an optimal-control plan's grid) are one row, its step
    the range of pieces (``"1-100"``) and its input ``"u (100 pieces)"``.
    """
    from .._runs import segment_runs

    rows: list[tuple[object, ...]] = []
    for run in segment_runs(plan.segments):
        seg = plan.segments[run.first]
        if run.count > 1:
            rows.append(
                (f"{run.first + 1}-{run.stop}", run.label, run.start, run.duration, "-", "-")
            )
            continue
        moving = getattr(seg, "input", None)
        rows.append(
            (
                run.first + 1,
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

    check_outputs(
        [
            ("--json", args.json, (".json",)),
            ("--csv", args.csv, (".csv",)),
            ("--plot", args.plot, FIGURE_SUFFIXES),
        ]
    )
    model = model_from_args(args.order, args.length)
    start = state_from_numbers(args.start, "--start", model)
    goal = model.state(state_from_numbers(args.goal, "--goal", model), "--goal")
    method = choose_method(args.method, model)
    options = planner_options(args)
    if not model.is_paper:
        options["model"] = model
    try:
        plan = make_plan(start, goal, method=method, **options)
    except (ValueError, TypeError) as exc:
        _name_option_flags(exc, [name for name, _ in args.option])
        raise
    headers = ("step", "input", "start [s]", "duration [s]", "displacement", "amplitude")
    print(format_table(headers, phase_rows(plan)))
    if not model.is_paper:
        print(f"model {model}, method {method}")
    err = float(np.max(np.abs(plan.final_state - goal)))
    peaks = plan.peak_inputs()
    print(
        f"duration {plan.duration:.10g} s, energy {plan.energy():.10g}, "
        f"peak |u1| {peaks[0]:.10g}, peak |u2| {peaks[1]:.10g}"
    )
    meta = plan.meta or {}
    if "levels" in meta:
        levels = ", ".join(f"{float(v):.10g}" for v in np.ravel(meta["levels"]))
        given = [(k, meta.get(k)) for k in ("sequence", "objective", "profile")]
        parts = [f"{k} {v}" for k, v in given if v is not None]
        print(", ".join([*parts, f"levels of xi2 {levels}"]))
    if isinstance(meta.get("lower_bound"), float) and isinstance(meta.get("gap"), float):
        verdict = "certified global minimum" if meta.get("certified") else "not certified"
        print(
            f"lower bound {meta['lower_bound']:.10g} ({meta.get('bound_method', 'dual')}), "
            f"relative gap {meta['gap']:.3g}: {verdict}"
        )
    scale = float(max(np.max(np.abs(plan.start)), np.max(np.abs(goal))))
    tol = TOLERANCE * scale
    print(f"end error (closed form) {err:.3e} (tolerance {TOLERANCE:g} x scale {scale:.6g})")
    if not err <= tol:
        print(
            f"FAILED: the plan misses the goal by {err:.3e}, more than {tol:.3e}; no file written"
        )
        return 1
    if args.json:
        save_plan(plan, args.json)
        print(f"plan written to {args.json}")
    if args.csv:
        write_csv(plan, args.csv)
        print(f"time series written to {args.csv}")
    if args.plot:
        _plot(plan, args.plot)
    return 0


def _name_option_flags(exc: Exception, names: list[str]) -> None:
    """Speak of options given as ``--option NAME=VALUE`` by that flag in ``exc``'s message."""
    if not names or len(exc.args) != 1 or not isinstance(exc.args[0], str):
        return
    message = exc.args[0]
    for name in names:
        message = re.sub(
            rf"(?<![\w\-.=]){re.escape(name)}(?=\s*=|\s+must\b)", f"--option {name}", message
        )
    exc.args = (message,)


def _plot(plan: Any, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plotting import plot_time_series

    art = plot_time_series(plan)
    art["figure"].savefig(path, dpi=120)
    plt.close(art["figure"])
    print(f"figure written to {path}")
