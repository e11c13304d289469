"""Helpers shared by the CLI subcommands: numbers, options, the model, tables."""

from __future__ import annotations

import argparse
import math
import os
import re
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..model import ChainedForm

__all__ = [
    "FIGURE_SUFFIXES",
    "add_model_arguments",
    "check_animation_path",
    "check_output_dir",
    "check_outputs",
    "choose_method",
    "format_table",
    "in_flag_names",
    "model_from_args",
    "nonnegative_int",
    "number_list",
    "parse_numbers",
    "parse_option",
    "state_from_numbers",
    "tight_atol",
    "within",
]


#: A decimal number as written on the command line (no underscores or hex; nan and inf are
#: recognised to be refused as such).
_NUMBER = re.compile(r"^[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|nan|inf|infinity)$", re.I)


def parse_numbers(text: str, name: str, lengths: Sequence[int] | None = None) -> list[float]:
    """Parse ``"1,2.5,-3"`` into finite floats; ``ValueError`` naming ``name`` otherwise."""
    parts = [v.strip() for v in text.split(",")]
    if not all(_NUMBER.match(v) for v in parts):
        raise ValueError(f"{name}: expected comma-separated numbers, got {text!r}")
    values = [float(v) for v in parts]
    if not all(map(math.isfinite, values)):
        raise ValueError(
            f"{name}: numbers must be finite (no nan or inf, within about 1.8e308), got {text!r}"
        )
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


#: File extensions accepted for figures (matplotlib writes the format the extension names).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff")
#: File extensions of animations.
ANIMATION_SUFFIXES = (".gif", ".mp4")


def _check_output_path(path: str, flag: str, suffixes: Sequence[str]) -> None:
    """``ValueError`` naming ``flag`` unless ``path`` is a file name that can be written as is."""
    if not path.strip():
        raise ValueError(f"{flag}: the file name is empty")
    target = Path(path)
    example = f"name{suffixes[0]}"
    if target.is_dir() or path.endswith(("/", os.sep)):
        raise ValueError(
            f"{flag} {path!r} is a directory; give a file name such as {str(target / example)!r}"
        )
    suffix = target.suffix.lower()
    if suffix not in suffixes:
        what = "it has no file extension" if not suffix else f"not {suffix}"
        raise ValueError(f"{flag} must end in {', '.join(suffixes)}, got {path!r} ({what})")
    parent = target.parent
    if not parent.is_dir():
        raise ValueError(f"{flag} {path!r}: the directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK) or (target.exists() and not os.access(target, os.W_OK)):
        raise ValueError(f"{flag} {path!r}: no permission to write there")


def check_outputs(outputs: Sequence[tuple[str, str | None, Sequence[str]]]) -> None:
    """Check every output file before any work: ``(flag, path or None, suffixes)`` each.

    A directory, a missing or unsupported extension, a missing or read-only directory,
    or two flags naming the same file raise ``ValueError`` naming the flag.
    """
    seen: dict[str, str] = {}
    for flag, path, suffixes in outputs:
        if path is None:
            continue
        _check_output_path(path, flag, suffixes)
        key = os.path.realpath(path)
        if key in seen:
            raise ValueError(
                f"{seen[key]} and {flag} name the same file {path!r}; give each its own"
            )
        seen[key] = flag


def check_animation_path(path: str | None, flag: str = "--animate") -> None:
    """Like :func:`check_outputs` for an animation, and its writer is available (Pillow for
    ``.gif``, the ``ffmpeg`` program for ``.mp4``)."""
    if path is None:
        return
    _check_output_path(path, flag, ANIMATION_SUFFIXES)
    if Path(path).suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError(
            f"{flag} {path!r}: writing an MP4 needs the ffmpeg program on PATH, which was not "
            "found; install ffmpeg or write a .gif instead"
        )
    if Path(path).suffix.lower() == ".gif":
        try:
            import PIL  # noqa: F401
        except ImportError:
            raise ImportError(
                f"{flag} {path!r}: writing a GIF needs Pillow: pip install 'chainedform[animation]'"
            ) from None


def check_output_dir(path: str, flag: str) -> None:
    """``ValueError`` naming ``flag`` if ``path`` cannot be (or become) a writable directory."""
    if not path.strip():
        raise ValueError(f"{flag}: the directory name is empty")
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise ValueError(f"{flag} {path!r} is a file; give a directory (it is created if missing)")
    existing = target
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing.exists() and (not existing.is_dir() or not os.access(existing, os.W_OK)):
        raise ValueError(f"{flag} {path!r}: cannot create or write to it there")


def nonnegative_int(value: int, flag: str, *, low: int = 0) -> int:
    """``value`` if it is ``>= low``; ``ValueError`` naming ``flag`` otherwise."""
    if value < low:
        raise ValueError(f"{flag} must be an integer >= {low}, got {value}")
    return value


#: Planner and library argument names and the flags that set them.
FLAG_NAMES: dict[str, str] = {
    "max_input": "--max-input",
    "max_abs_xi2": "--max-abs-xi2",
    "total_duration": "--total-duration",
    "switch_value": "--switch-value",
    "phase_duration": "--phase-duration",
    "frame_time": "--frame-time",
    "profile": "--profile",
    "sequence": "--sequence",
    "objective": "--objective",
    "fps": "--fps",
    "frames": "--frames",
    "rtol": "--rtol",
    "atol": "--atol",
    "solver": "--solver",
}


def in_flag_names(message: str, flags: Mapping[str, str] = FLAG_NAMES) -> str:
    """``message`` with argument names replaced by their flags (``max_input`` -> ``--max-input``).

    Names with an underscore are replaced wherever they stand alone; plain words
    (``profile``, ``fps``) only where followed by ``=`` or ``must``. A message that
    already starts with a flag is left as it is.
    """
    if message.startswith("--"):
        return message
    for name, flag in flags.items():
        if "_" in name:
            pattern = rf"(?<![\w\-.]){name}(?!\w)"
        else:
            pattern = rf"(?<![\w\-.]){name}(?=\s*=|\s+must\b)"
        message = re.sub(pattern, flag, message)
    return message


def tight_atol(scales: Any, base: float) -> float:
    """``base`` times the smallest positive component scale (at most 1): an absolute
    integrator tolerance that resolves every component relative to its own size."""
    import numpy as np

    positive = np.asarray(scales, dtype=np.float64)
    positive = positive[positive > 0.0]
    return float(base * min(1.0, float(positive.min()))) if positive.size else base


def within(errors: Any, scales: Any, rtol: float, atol: float) -> tuple[bool, float]:
    """Whether every ``errors[i] <= max(rtol * scales[i], 100 * atol)``, and the largest ratio.

    NaN errors are never within (the ratio is then NaN).
    """
    import numpy as np

    err = np.asarray(errors, dtype=np.float64)
    tol = np.maximum(rtol * np.asarray(scales, dtype=np.float64), 100.0 * atol)
    ratio = err / tol
    worst = float(np.nan if np.isnan(ratio).any() else np.max(ratio, initial=0.0))
    return bool(np.all(err <= tol)), worst


def add_option_argument(
    parser: Any, help_text: str = "any other planner option (repeatable)"
) -> None:
    """``--option NAME=VALUE`` (repeatable), parsed by :func:`parse_option`."""
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        type=parse_option,
        metavar="NAME=VALUE",
        help=help_text,
    )
