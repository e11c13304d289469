"""``chainedform simulate``: re-integrate a saved plan and report the deviation."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ._common import add_model_arguments, model_from_args

__all__ = ["register"]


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
    p.add_argument("--atol", type=float, default=1e-12, help="integrator atol (%(default)g)")
    p.add_argument("--solver", default="DOP853", help="solve_ivp method (%(default)s)")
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


def run(args: argparse.Namespace) -> int:
    from ..io import load_plan
    from ..simulate import simulate

    plan = load_plan(args.file)
    _check_model(args, plan.model)
    result = simulate(plan, rtol=args.rtol, atol=args.atol, solver=args.solver)
    model = "" if plan.model.is_paper else f" of {plan.model}"
    print(f"plan{model}: {len(plan)} segments, duration {plan.duration:.10g} s")
    print(
        f"integrated with solve_ivp {args.solver} (rtol {args.rtol:g}, atol {args.atol:g}), "
        f"restarted at {len(plan.breakpoints) - 2} switching times, {result.n_rhs} rhs calls"
    )
    print(f"final state (integrated) {np.array2string(result.final_state, precision=10)}")
    print(f"max deviation from the exact trajectory {result.max_deviation:.3e}")
    if result.final_error is not None:
        print(f"end error against the plan's goal {result.final_error:.3e}")
    return 0
