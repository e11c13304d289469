"""``chainedform simulate``: re-integrate a saved plan and report the deviation."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ._common import add_model_arguments, model_from_args, tight_atol, within

__all__ = ["TOLERANCE", "register"]

#: Default largest end error and deviation of the re-integration, relative to the plan's scale.
TOLERANCE = 1e-6


def register(sub: Any) -> None:
    p = sub.add_parser(
        "simulate",
        help="re-integrate a saved plan with solve_ivp",
        description="Integrate the chained form of a plan file (its 'model' entry; the "
        "paper's system when absent) under the plan's inputs and report the deviation from "
        "the exact trajectory. --order/--length, when given, must match the file.",
    )
    p.add_argument("file", help="plan JSON file written by 'chainedform plan --json'")
    add_model_arguments(p, defaults=False)
    p.add_argument("--rtol", type=float, default=1e-11, help="integrator rtol (%(default)g)")
    p.add_argument(
        "--atol",
        type=float,
        default=None,
        help="integrator atol (default 1e-12 times the plan's scale, its largest |state|)",
    )
    p.add_argument("--solver", default="DOP853", help="solve_ivp method (%(default)s)")
    p.add_argument(
        "--tolerance",
        type=float,
        default=TOLERANCE,
        help="largest accepted end error and deviation, relative to the plan's scale; "
        "exit 1 beyond it (%(default)g)",
    )
    p.set_defaults(func=run)


def _check_model(args: argparse.Namespace, model: Any) -> None:
    """``ValueError`` if an explicit ``--order``/``--length`` differs from the file's model."""
    if args.order is None and args.length is None:
        return
    expected = model_from_args(
        model.order if args.order is None else args.order,
        model.length if args.length is None else args.length,
    )
    if expected != model:
        raise ValueError(
            f"{args.file} holds a plan of {model}, but --order/--length ask for {expected}; "
            "leave --order and --length out to use the file's model"
        )


def _scales(plan: Any) -> Any:
    """Scale of each state component: its largest ``abs`` along the exact plan and in the goal,
    shape ``(n_states,)`` (positions, velocities, ... have their own)."""
    exact = plan.states(plan.time_grid(201))
    scales = np.max(np.abs(np.vstack([exact, plan.start[None, :]])), axis=0)
    goal = (plan.meta or {}).get("goal")
    if goal is not None:
        scales = np.maximum(scales, np.abs(np.asarray(goal, dtype=np.float64)))
    return scales


def run(args: argparse.Namespace) -> int:
    from ..io import load_plan
    from ..simulate import simulate

    for flag, value in (
        ("--rtol", args.rtol),
        ("--atol", args.atol),
        ("--tolerance", args.tolerance),
    ):
        if value is not None and not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{flag} must be a positive number, got {value!r}")
    plan = load_plan(args.file)
    _check_model(args, plan.model)
    scales = _scales(plan)
    if not np.all(np.isfinite(scales)):
        raise ValueError(f"{args.file}: the plan's exact states overflow (beyond about 1.8e308)")
    atol = args.atol if args.atol is not None else tight_atol(scales, 1e-12)
    result = simulate(plan, rtol=args.rtol, atol=atol, solver=args.solver)
    model = "" if plan.model.is_paper else f" of {plan.model}"
    print(f"plan{model}: {len(plan)} segments, duration {plan.duration:.10g} s")
    print(
        f"integrated with solve_ivp {args.solver} (rtol {args.rtol:g}, atol {atol:g}), "
        f"restarted at {len(plan.breakpoints) - 2} switching times, {result.n_rhs} rhs calls"
    )
    print(f"final state (integrated) {np.array2string(result.final_state, precision=10)}")
    blocks = scales.reshape(plan.model.order, plan.model.length).max(axis=1)
    print(
        f"tolerance {args.tolerance:g} x each component's scale (its largest |value|; by "
        f"derivative order {', '.join(f'{v:.3g}' for v in blocks)}), at least 100 x atol"
    )
    deviation = np.max(np.abs(result.states - plan.states(result.t)), axis=0)
    ok, worst = within(deviation, scales, args.tolerance, atol)
    print(f"max deviation from the exact trajectory {float(np.max(deviation)):.3e}")
    failed = [] if ok else [f"the deviation from the exact trajectory ({worst:.3g} x tolerance)"]
    goal = (plan.meta or {}).get("goal")
    if result.final_error is not None and goal is not None:
        print(f"end error against the plan's goal {result.final_error:.3e}")
        end = np.abs(result.final_state - np.asarray(goal, dtype=np.float64))
        ok, worst = within(end, scales, args.tolerance, atol)
        if not ok:
            failed.append(f"the end error against the plan's goal ({worst:.3g} x tolerance)")
    else:
        print("end error: the plan records no goal (its 'meta' has no 'goal')")
    if failed:
        print(f"FAILED: beyond the tolerance: {'; '.join(failed)}")
        return 1
    print("ok: within the tolerance")
    return 0
