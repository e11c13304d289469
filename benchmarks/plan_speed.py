"""Planning and evaluation speed of the state-switching planner.

Prints a table and writes it to ``docs/plan_speed.md``. Budgets: <= 15 us per
scalar plan of the paper's system, >= 2.5e7 plans/s in batch (N = 1e5), <= 100 us
per plan on the other chains of length 3, >= 1e7 exact state rows/s, <= 300 MB
peak memory for a batch of 1e6 plans.

Run: ``python benchmarks/plan_speed.py`` (``make bench`` runs every benchmark).
"""

from __future__ import annotations

import gc
import platform
import statistics
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import chainedform as cf

RNG = np.random.default_rng(2026)


def _median_us(fn: Callable[[Any, Any], Any], starts: list[Any], goals: list[Any]) -> float:
    samples = []
    for s, g in zip(starts, goals, strict=True):
        t0 = time.perf_counter_ns()
        fn(s, g)
        samples.append(time.perf_counter_ns() - t0)
    return statistics.median(samples) / 1e3


def scalar_latency(n: int = 20_000) -> float:
    """Median wall time of one ``cf.plan`` call from Python lists, in us."""
    starts = RNG.uniform(-10, 10, size=(n, 3)).tolist()
    goals = RNG.uniform(-10, 10, size=(n, 3)).tolist()
    return _median_us(cf.plan, starts, goals)


def problem_latency(n: int = 20_000) -> float:
    """Median wall time of building and validating the :class:`~chainedform.Problem`, in us."""
    starts = RNG.uniform(-10, 10, size=(n, 3)).tolist()
    goals = RNG.uniform(-10, 10, size=(n, 3)).tolist()
    return _median_us(cf.Problem.build, starts, goals)


def model_latency(model: cf.ChainedForm, n: int = 5_000, **options: Any) -> float:
    """Median wall time of one state-switching plan on ``model``, in us."""
    starts = RNG.uniform(-10, 10, size=(n, 3)).tolist()
    goals = RNG.uniform(-10, 10, size=(n, 3)).tolist()
    return _median_us(lambda s, g: cf.plan(s, g, model=model, **options), starts, goals)


def batch_rate(n: int, repeats: int = 7, *, one_goal: bool = False) -> float:
    """Best-of-``repeats`` plans per second for ``n`` problems (to one goal, or to ``n``)."""
    start = RNG.uniform(-10, 10, size=(n, 3))
    goal = np.zeros(3) if one_goal else RNG.uniform(-10, 10, size=(n, 3))
    best = np.inf
    for _ in range(repeats):
        gc.collect()
        t0 = time.perf_counter()
        cf.plan(start, goal)
        best = min(best, time.perf_counter() - t0)
    return n / best


def state_rows_rate(n: int = 1_000_000, repeats: int = 5) -> tuple[float, float]:
    """Exact ``states(t)`` rows per second: one plan at ``n`` times, and a batch of 1e4 x 100."""
    plan = cf.paper_example()
    t = np.sort(RNG.uniform(0, plan.duration, n))
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        plan.states(t)
        best = min(best, time.perf_counter() - t0)
    batch = cf.plan(RNG.uniform(-10, 10, (10_000, 3)), RNG.uniform(-10, 10, (10_000, 3)))
    grid = np.linspace(0, float(batch.duration.min()), 100)
    best_b = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        batch.states(grid)
        best_b = min(best_b, time.perf_counter() - t0)
    return n / best, 10_000 * 100 / best_b


def batch_peak_memory(n: int = 1_000_000) -> float:
    """Peak traced memory (MB) of planning ``n`` problems, inputs included."""
    gc.collect()
    tracemalloc.start()
    start = RNG.uniform(-10, 10, size=(n, 3))
    goal = RNG.uniform(-10, 10, size=(n, 3))
    batch = cf.plan(start, goal)
    _ = batch.final_state  # the exact end states of all problems, too
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


def main() -> None:
    load = _load()
    lat = scalar_latency()
    problem = problem_latency()
    r5 = batch_rate(100_000, one_goal=True)
    r5n = batch_rate(100_000)
    r6 = batch_rate(1_000_000)
    others = [
        (f"{m}, paper's five steps", model_latency(m))
        for m in (cf.ChainedForm(1, 3), cf.ChainedForm(3, 3))
    ]
    others += [
        (
            f"{m}, two levels, energy over 4 s",
            model_latency(m, 2_000, sequence="two_level", total_duration=4.0),
        )
        for m in (cf.ChainedForm(1, 3), cf.ChainedForm(2, 3), cf.ChainedForm(3, 3))
    ]
    rows_one, rows_batch = state_rows_rate()
    mem = batch_peak_memory()
    table = [
        ("scalar plan latency (median of 20,000)", f"{lat:.1f} us", "<= 15 us", lat <= 15),
        (
            "  of which building the Problem",
            f"{problem:.1f} us",
            "",
            None,
        ),
        ("batch plans/s, N = 1e5, one goal", f"{r5:.3g}", ">= 2.5e7", r5 >= 2.5e7),
        ("batch plans/s, N = 1e5 goals", f"{r5n:.3g}", ">= 1e7", r5n >= 1e7),
        ("batch plans/s, N = 1e6", f"{r6:.3g}", ">= 1e7", r6 >= 1e7),
        *((f"plan latency {name}", f"{v:.0f} us", "<= 100 us", v <= 100) for name, v in others),
        ("exact state rows/s, one plan, 1e6 times", f"{rows_one:.3g}", ">= 1e7", rows_one >= 1e7),
        (
            "exact state rows/s, batch 1e4 x 100 times",
            f"{rows_batch:.3g}",
            ">= 1e7",
            rows_batch >= 1e7,
        ),
        ("peak memory, batch of 1e6 (+ end states)", f"{mem:.0f} MB", "<= 300 MB", mem <= 300),
    ]
    mark = {True: "yes", False: "NO", None: ""}
    lines = [
        "| measure | value | budget | within |",
        "|---|---|---|---|",
        *(f"| {a} | {b} | {c} | {mark[d]} |" for a, b, c, d in table),
    ]
    header = (
        f"Plan speed, measured by `python benchmarks/plan_speed.py` "
        f"(Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, "
        f"2 cores, load average {load:.1f} at the start):"
    )
    text = header + "\n\n" + "\n".join(lines) + "\n"
    print(text)
    out = Path(__file__).resolve().parent.parent / "docs" / "plan_speed.md"
    out.write_text("# Planning speed\n\n" + text, encoding="utf-8")


def _load() -> float:
    try:
        return float(Path("/proc/loadavg").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return float("nan")


if __name__ == "__main__":
    main()
