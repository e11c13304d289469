"""``chainedform methods``: list the planning methods, their options and what they support."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import add_model_arguments, model_from_args

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "methods",
        help="list the planning methods with their options and defaults",
        description="List every planning method: its options with their defaults, the "
        "problem bounds it honours, and the chained forms on which it plans, accepts moving "
        "starts and goals, and plans batches ('yes': on every model it plans for). With "
        "--order and --length, only the methods that plan for that chained form.",
    )
    add_model_arguments(p, defaults=False)
    p.add_argument(
        "--summaries", action="store_true", help="also print a one-line summary of each method"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..planners import methods

    model = None
    if args.order is not None or args.length is not None:
        if args.order is None or args.length is None:
            raise ValueError("give both --order and --length, or neither (to list every method)")
        model = model_from_args(args.order, args.length)
    table = methods(model)
    if not len(table):
        print(f"no planning method plans for {model}")
        return 0
    print(table)
    if args.summaries:
        print()
        width = max(len(name) for name in table.names)
        for row in table:
            print(f"{row.name.ljust(width)}  {row.summary}")
    return 0
