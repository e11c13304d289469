"""Helpers shared by the benchmark scripts (``models.py``, ``vs_flatsys.py``, ``min_energy.py``,
``min_time.py``).

Not a benchmark itself: running it does nothing. The two scripts import it from
their own directory.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

import chainedform as cf

__all__ = [
    "QUICK_ENV",
    "Outcome",
    "failure_summary",
    "fmt",
    "fmt_seconds",
    "is_quick",
    "machine_line",
    "markdown_table",
    "median",
    "paper_boundary_states",
    "run_guarded",
    "time_call",
]

#: Environment variable that selects the tiny mode of the benchmark scripts (``1``).
QUICK_ENV = "CHAINEDFORM_BENCH_QUICK"

T = TypeVar("T")


def is_quick(flag: bool) -> bool:
    """Whether to run in the tiny mode: ``--quick`` or ``CHAINEDFORM_BENCH_QUICK=1``."""
    return flag or os.environ.get(QUICK_ENV, "").strip() not in ("", "0")


def time_call(
    fn: Callable[[], T], *, budget: float = 2e-3, max_repeats: int = 200
) -> tuple[T, float]:
    """Call ``fn`` and measure its wall time per call in s.

    A call that takes at least ``budget`` s is timed once; a faster one is then
    repeated about ``budget`` s worth of times (at most ``max_repeats``) and the
    mean over the repeats is returned, so microsecond calls are not dominated by
    the clock's resolution.

    Returns
    -------
    result
        What the first call returned (an exception of the first call propagates).
    seconds : float
        Wall time per call, ``time.perf_counter``.
    """
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    if first >= budget:
        return out, first
    repeats = max(1, min(max_repeats, int(budget / max(first, 1e-7))))
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return out, (time.perf_counter() - t0) / repeats


@dataclass(frozen=True)
class Outcome:
    """One guarded call: its value, or the class name and message of what it raised."""

    value: Any
    seconds: float
    error: str | None = None
    message: str = ""
    refused: bool = False

    @property
    def ok(self) -> bool:
        """Whether the call returned."""
        return self.error is None


def run_guarded(fn: Callable[[], Any], **timing: Any) -> Outcome:
    """:func:`time_call` that turns any exception into ``Outcome(error=class name)``.

    ``refused`` is set for a plain ``ValueError`` or ``TypeError`` (not a subclass
    such as ``InfeasibleError`` or ``ChartError``): the call rejected its arguments
    rather than failing to plan.
    """
    try:
        value, seconds = time_call(fn, **timing)
    except Exception as exc:  # a benchmark records failures, it never crashes on them
        refused = type(exc) in (ValueError, TypeError)
        return Outcome(None, math.nan, type(exc).__name__, str(exc), refused)
    return Outcome(value, seconds)


def failure_summary(labels: Iterable[str]) -> str:
    """``"ChartError x3, end error x1"`` (most frequent first) or ``"none"``."""
    counts = Counter(labels)
    if not counts:
        return "none"
    return ", ".join(f"{label} x{count}" for label, count in counts.most_common())


def median(values: Sequence[float]) -> float:
    """Median of the finite values, ``nan`` when there are none."""
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if finite else math.nan


def fmt(value: float, digits: int = 3) -> str:
    """Number with ``digits`` significant digits; ``-`` for ``nan``."""
    return "-" if not math.isfinite(value) else f"{value:.{digits}g}"


def fmt_seconds(seconds: float) -> str:
    """Duration with a readable unit (us, ms or s); ``-`` for ``nan``."""
    if not math.isfinite(seconds):
        return "-"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.3g} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds:.3g} s"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A GitHub Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def machine_line() -> str:
    """Python, numpy, chainedform versions, processor and core count."""
    return (
        f"Python {platform.python_version()}, numpy {np.__version__}, chainedform "
        f"{cf.__version__}, {platform.machine()}, {os.cpu_count()} cores"
    )


def paper_boundary_states(rng: np.random.Generator, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal ``(6,)`` of problem ``i`` on the paper's system: ``xi1, xi3`` uniform in
    ``[-3, 3]``, ``xi2`` in ``[-1, 1]``, at rest, except every fourth start, which moves."""
    z0, zf = np.zeros(6), np.zeros(6)
    for z in (z0, zf):
        z[[0, 2]] = rng.uniform(-3.0, 3.0, 2)
        z[1] = rng.uniform(-1.0, 1.0)
    if i % 4 == 3:
        z0[3:] = rng.uniform(-0.5, 0.5, 3)
    return z0, zf
