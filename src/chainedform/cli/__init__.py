"""The ``chainedform`` command line.

Each subcommand lives in its own module exposing ``register(subparsers)``,
which adds its parser and sets ``func(args) -> int``. Bad input of any kind is
reported as one line on stderr with exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import warnings
from collections.abc import Sequence

import numpy as np

from ..errors import SolverError
from . import (
    _compare,
    _methods,
    _plan,
    _reproduce,
    _robustness,
    _simulate,
    _track,
    _vehicle,
)
from ._common import in_flag_names

__all__ = ["main"]

_SUBCOMMANDS = [_reproduce, _plan, _methods, _simulate, _compare, _vehicle, _track, _robustness]

# Options that take comma-separated numbers; "--start -1,2,3" would otherwise be
# read by argparse as an unknown option "-1,2,3".
_NUMBER_LIST = re.compile(r"^-[\d.]")


class _OneLineParser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message} (see --help)\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand."""
    parser = _OneLineParser(
        prog="chainedform",
        description="Exact motion planning for chained forms of any order and length, and for "
        "vehicles that reach them (hovercraft, PPR arm, PVTOL, unicycle, car).",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"chainedform {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_OneLineParser)
    for module in _SUBCOMMANDS:
        module.register(sub)
    return parser


def _join_negative_values(argv: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if (
            arg.startswith("--")
            and "=" not in arg
            and i + 1 < len(argv)
            and _NUMBER_LIST.match(argv[i + 1])
        ):
            out.append(f"{arg}={argv[i + 1]}")
            i += 2
            continue
        out.append(arg)
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 check failed, 2 bad input).

    Every error is one line on stderr naming the flag: bad input, files that cannot be
    read or written, and solver failures exit with 2. Warnings of numpy and scipy are
    not printed (a result they would flag is checked and reported by the subcommand).
    """
    args_list = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        args = build_parser().parse_args(args_list)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            code: int = args.func(args)
    except _REPORTED as exc:
        message = in_flag_names(" ".join(str(exc).split()) or type(exc).__name__)
        if isinstance(exc, ArithmeticError):
            message = f"numerical failure ({message}); the values given are beyond the range "
            message += "this computation can represent"
        sys.stderr.write(f"chainedform {args.command}: error: {message}\n")
        return 2
    except Exception as exc:  # never a traceback: one line, with a way to see it
        if os.environ.get("CHAINEDFORM_TRACEBACK"):
            raise
        message = " ".join(str(exc).split())
        sys.stderr.write(
            f"chainedform {args.command}: internal error: {type(exc).__name__}: {message} "
            "(set CHAINEDFORM_TRACEBACK=1 to see where)\n"
        )
        return 2
    return code


#: Errors reported as one line with exit code 2 (``SolverError`` and ``RecursionError``
#: are ``RuntimeError``s; ``InfeasibleError`` and ``PlanFormatError`` are ``ValueError``s).
_REPORTED = (
    ValueError,
    TypeError,
    OSError,
    ImportError,
    RuntimeError,
    ArithmeticError,
    MemoryError,
    SolverError,
)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
