"""Helpers shared by the CLI subcommands: number parsing and table printing."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

__all__ = ["format_table", "number_list", "parse_numbers"]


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


def format_table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A plain-text table with right-aligned columns (floats in ``%.6g``)."""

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
