"""Helpers shared by the CLI subcommands: numbers, options, the model, tables."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from ..model import ChainedForm

__all__ = [
    "add_model_arguments",
    "choose_method",
    "format_table",
    "model_from_args",
    "number_list",
    "parse_numbers",
    "parse_option",
    "state_from_numbers",
]


def parse_numbers(text: str, name: str, lengths: Sequence[int] | None = None) -> list[float]:
    """Parse ``"1,2.5,-3"`` into floats; ``ValueError`` naming ``name`` otherwise."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if lengths is not None and len(values) not in lengths:
        allowed = " or ".join(str(n) for n in lengths)
        raise ValueError(f"{name}: expected {allowed} numbers, got {len(values)} in {text!r}")
    return values


def number_list(name: str, lengths: Sequence[int] | None = None):  # type: ignore[no-untyped-def]
    """An argparse ``type=`` that parses comma-separated numbers."""

    def convert(text: str) -> list[float]:
        try:
            return parse_numbers(text, name, lengths)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return convert


def _option_value(raw: str) -> Any:
    """``true``/``false`` -> bool, an integer -> int, a number -> float, ``a,b`` -> tuple."""
    text = raw.strip()
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for convert in (int, float):
        try:
            return convert(text)
        except ValueError:
            pass
    if "," in text:
        try:
            return tuple(float(v) for v in text.split(","))
        except ValueError:
            pass
    return text


def parse_option(text: str) -> tuple[str, Any]:
    """``"name=value"`` -> ``(name, value)``, the value converted by type.

    ``true``/``false`` become booleans, integers ints, other numbers floats,
    comma-separated numbers a tuple of floats (e.g. ``max_input=1,2``), anything
    else stays a string. Dashes in the name become underscores.
    """
    name, sep, raw = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"--option expects name=value, got {text!r}")
    return name.strip().replace("-", "_"), _option_value(raw)


def add_model_arguments(p: argparse.ArgumentParser, *, defaults: bool) -> None:
    """``--order K`` and ``--length N``; with ``defaults`` they default to the paper's 2 and 3."""
    tail = " (default %(default)s, the paper's system)" if defaults else " (default: the file's)"
    p.add_argument(
        "--order",
        type=int,
        default=2 if defaults else None,
        metavar="K",
        help="differential order k >= 1 of the chained form" + tail,
    )
    p.add_argument(
        "--length",
        type=int,
        default=3 if defaults else None,
        metavar="N",
        help="number n >= 3 of chained coordinates" + tail,
    )


def model_from_args(order: int, length: int) -> ChainedForm:
    """``ChainedForm(order, length)``; ``ValueError`` naming ``--order``/``--length``."""
    try:
        return ChainedForm(order=order, length=length)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--order {order} --length {length}: {exc}") from None


def state_from_numbers(values: Sequence[float], name: str, model: ChainedForm) -> list[float]:
    """``values`` if it is a state of ``model`` (``n`` positions or ``n k`` numbers)."""
    n, full = model.length, model.n_states
    if len(values) not in (n, full):
        need = f"{n} numbers" if n == full else f"{n} numbers (positions) or {full} (a full state)"
        raise ValueError(f"{name}: {model} needs {need}, got {len(values)}")
    return list(values)


def choose_method(method: str | None, model: ChainedForm) -> str:
    """``method``, or the default planner of ``model`` when it is ``None``."""
    if method is not None:
        return method
    from ..planners import default_method

    return default_method(model)


def format_table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A plain-text table with right-aligned columns (floats in ``%.10g``)."""

    def cell(v: object) -> str:
        if isinstance(v, float):
            return f"{v:.10g}"
        return str(v)

    body = [[cell(v) for v in row] for row in rows]
    widths = [
        max(len(h), *(len(r[i]) for r in body)) if body else len(h) for i, h in enumerate(headers)
    ]
    lines = ["  ".join(h.rjust(w) for h, w in zip(headers, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines.extend("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in body)
    return "\n".join(lines)
