"""The controller, perturbation and replanning flags shared by ``chainedform track`` and
``chainedform robustness``, and the flag names in their messages."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from ._common import (
    parse_numbers,
    parse_option,
)

__all__ = [
    "add_controller_arguments",
    "flagged",
    "replanning_from_args",
    "weights_from_args",
]

#: Python argument names in messages and the flags that set them.
_FLAGS = {
    "measurement_noise": "--noise",
    "force_std": "--force-std",
    "force_until": "--force-until",
    "force": "--force",
    "input_gain": "--input-gain",
    "parameters": "--param",
    "initial_error": "--initial-error",
    "sample_time": "--sample-time",
    "saturation": "--saturation",
    "budget": "--budget",
    "tolerance": "--tolerance",
    "error_threshold": "--threshold",
    "duration": "--replan-duration",
    "options": "--replan-option",
    "replanning": "--replan",
    "rtol": "--rtol",
    "atol": "--atol",
}


@contextmanager
def flagged() -> Iterator[None]:
    """Re-raise ``ValueError``/``TypeError`` with the flag of the argument they name."""
    try:
        yield
    except (ValueError, TypeError) as exc:
        text = str(exc)
        for name, flag in _FLAGS.items():
            if text.startswith(name) and not text[len(name) : len(name) + 1].isalnum():
                raise type(exc)(f"{flag}: {text}") from None
        raise


def add_controller_arguments(p: argparse.ArgumentParser) -> None:
    """``--q``, ``--r``, ``--qf``, ``--coordinates`` and the replanning options."""
    g = p.add_argument_group("TV-LQR")
    g.add_argument(
        "--q",
        default="100",
        metavar="Q",
        help="state weight: a number (times the identity) or the comma-separated diagonal "
        "(%(default)s)",
    )
    g.add_argument("--r", default="1", metavar="R", help="input weight, number or diagonal (1)")
    g.add_argument("--qf", default=None, metavar="QF", help="terminal weight (default: Q)")
    g.add_argument(
        "--coordinates",
        choices=("chained", "physical"),
        default="chained",
        help="deviation coordinates of a vehicle's TV-LQR (%(default)s)",
    )
    r = p.add_argument_group("replanning")
    r.add_argument(
        "--replan",
        default=None,
        metavar="METHOD",
        help="replan from the measured state with this planner (one that accepts moving "
        "starts, e.g. min_energy) until the end error is within --tolerance",
    )
    r.add_argument(
        "--replan-option",
        action="append",
        default=[],
        type=parse_option,
        metavar="NAME=VALUE",
        help="option of the replanning planner (repeatable)",
    )
    r.add_argument(
        "--replan-duration",
        type=float,
        default=None,
        help="total_duration of a replan in s (default: the plan's duration)",
    )
    r.add_argument("--budget", type=int, default=5, help="largest number of replans (5)")
    r.add_argument(
        "--tolerance", type=float, default=1e-4, help="end-error tolerance (%(default)g)"
    )
    r.add_argument(
        "--threshold",
        type=float,
        default=None,
        help="also replan when the tracking error exceeds this",
    )
    r.add_argument(
        "--on-switch", action="store_true", help="also replan at every switch of the plan"
    )


def _weight(text: str | None, flag: str) -> Any:
    if text is None:
        return None
    values = parse_numbers(text, flag)
    return values[0] if len(values) == 1 else values


def weights_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """``Q``, ``R``, ``Qf`` and ``coordinates`` of a :class:`TVLQR` from the flags."""
    out = {"Q": _weight(args.q, "--q"), "R": _weight(args.r, "--r"), "Qf": _weight(args.qf, "--qf")}
    for name, flag in (("Q", "--q"), ("R", "--r"), ("Qf", "--qf")):
        value = out[name]
        if value is None:
            continue
        from ..tracking.lqr import check_weight

        try:
            check_weight(value, name, definite=name == "R")
        except ValueError as exc:
            raise ValueError(f"{flag}: {exc}") from None
    return {**out, "coordinates": args.coordinates}


def replanning_from_args(args: argparse.Namespace) -> Any:
    """A :class:`Replanning` from the flags, or None without ``--replan``."""
    from ..tracking import Replanning

    if args.replan is None:
        return None
    return Replanning(
        method=args.replan,
        options=dict(args.replan_option),
        duration=args.replan_duration,
        on_switch=args.on_switch,
        error_threshold=args.threshold,
        tolerance=args.tolerance,
        budget=args.budget,
    )
