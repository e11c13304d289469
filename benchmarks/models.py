"""Every planner on every chained form it declares: latency, energy, peaks, end error.

For each model ``(k, n)`` in (1,3), (1,4), (1,5), (2,3), (2,4), (3,3) and each
registered method whose capabilities include it (read from the registry when the
script runs, so new planners are measured as they land), seeded random
rest-to-rest problems are planned with ``cf.plan`` and checked by ``cf.simulate``.
A method that raises is counted as a failure with its exception class.

Then the planning speed of the paper's model (scalar and batch) and of state
switching on the other models is measured and printed next to its targets:
scalar paper plan <= 15 us median, batch >= 2.5e7 plans/s at N = 1e5, state
switching on any other model <= 100 us median.

Prints the tables and writes ``docs/models.md``. Run::

    .venv/bin/python benchmarks/models.py            # full: 50 problems per cell (10 for ocp)
    .venv/bin/python benchmarks/models.py --quick    # one problem per cell (or
                                                     # CHAINEDFORM_BENCH_QUICK=1)

The quick mode writes no file unless ``--out`` is given.
"""

from __future__ import annotations

import argparse
import gc
import math
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from _common_models import (
    failure_summary,
    fmt,
    fmt_seconds,
    is_quick,
    machine_line,
    markdown_table,
    median,
    run_guarded,
)

import chainedform as cf

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "models.md"

MODELS: tuple[tuple[int, int], ...] = ((1, 3), (1, 4), (1, 5), (2, 3), (2, 4), (3, 3))
#: Fixed duration (s) given where a configuration asks for one.
DURATION = 4.0
#: Configurations measured per method (each becomes a row); others run with defaults.
CONFIGS: dict[str, tuple[dict[str, Any], ...]] = {
    "ocp": ({"n_intervals": 20, "total_duration": DURATION},),
    "state_switching": ({}, {"total_duration": DURATION}),
}
#: Methods that get fewer problems because one plan takes a solver run.
SLOW_METHODS = frozenset({"ocp"})
#: A plan whose simulated end misses the goal by more than this (relative) is a failure.
END_TOLERANCE = 1e-6
#: Planning wall time (s) after which a cell skips its remaining problems.
CELL_BUDGET = 60.0
#: Sampling range of the random start and goal positions.
LOW, HIGH = -1.0, 1.0


def problems(model: cf.ChainedForm, count: int, seed: int) -> list[tuple[list[float], list[float]]]:
    """``count`` rest-to-rest problems: start and goal positions uniform in ``[LOW, HIGH]^n``.

    The generator is seeded by ``(seed, order, length)``, so each model's problems
    are reproducible and independent of the other models.
    """
    rng = np.random.default_rng([seed, model.order, model.length])
    pos = rng.uniform(LOW, HIGH, size=(count, 2, model.length))
    return [(p[0].tolist(), p[1].tolist()) for p in pos]


def configs(method: str) -> tuple[dict[str, Any], ...]:
    """The option sets a method is measured with."""
    return CONFIGS.get(method, ({},))


def label(method: str, options: dict[str, Any]) -> str:
    """``"ocp (n_intervals=20, total_duration=4)"``."""
    if not options:
        return method
    return f"{method} ({', '.join(f'{k}={v:g}' for k, v in options.items())})"


@dataclass
class Cell:
    """Results of one method configuration on one model."""

    model: cf.ChainedForm
    name: str
    attempted: int = 0
    seconds: list[float] = field(default_factory=list)
    durations: list[float] = field(default_factory=list)
    energies: list[float] = field(default_factory=list)
    peaks: list[tuple[float, float]] = field(default_factory=list)
    end_errors: list[float] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    refusals: list[str] = field(default_factory=list)

    @property
    def ok(self) -> int:
        return self.attempted - len(self.failures)

    @property
    def refused(self) -> str:
        """The message when the method rejected these options on every problem, else ``""``."""
        if self.attempted and len(self.refusals) == self.attempted:
            return self.refusals[0]
        return ""

    def row(self) -> list[str]:
        u1 = median([p[0] for p in self.peaks])
        u2 = median([p[1] for p in self.peaks])
        worst = max(self.end_errors, default=math.nan)
        return [
            f"({self.model.order}, {self.model.length})",
            self.name,
            f"{self.ok} / {self.attempted}",
            failure_summary(self.failures),
            fmt_seconds(median(self.seconds)),
            fmt(median(self.durations)),
            fmt(median(self.energies), 4),
            fmt(u1),
            fmt(u2),
            fmt(worst, 2),
        ]


HEADER = (
    "model (k, n)",
    "method",
    "ok / problems",
    "failures",
    "plan time median",
    "duration median [s]",
    "energy median",
    "peak abs(u1) median",
    "peak abs(u2) median",
    "max rel. end error",
)


def relative_end_error(
    plan: Any, model: cf.ChainedForm, start: list[float], goal: list[float]
) -> float:
    """``max abs(simulated end - goal) / scale``, ``scale = max abs`` over both positions."""
    end = cf.simulate(plan).final_state
    target = model.state(goal, "goal")
    scale = max(float(np.max(np.abs(np.concatenate([start, goal])))), 1e-300)
    return float(np.max(np.abs(end - target))) / scale


def measure(
    model: cf.ChainedForm,
    method: str,
    options: dict[str, Any],
    cases: Sequence[Any],
    *,
    warm_up: bool = True,
) -> Cell:
    """Plan, time and simulate every case; failures are recorded, never raised.

    ``warm_up`` makes one untimed call first (imports, caches). Once the timed
    calls of the cell add up to ``CELL_BUDGET`` s the remaining cases are skipped
    (``attempted`` counts the cases run).
    """
    cell = Cell(model, label(method, options))
    is_paper = model.is_paper

    def call(start: list[float], goal: list[float]) -> Any:
        if is_paper:  # the paper's model is the default: no model argument
            return cf.plan(start, goal, method=method, **options)
        return cf.plan(start, goal, model=model, method=method, **options)

    if warm_up:
        run_guarded(lambda: call(*cases[0]))
    for start, goal in cases:
        if sum(cell.seconds) >= CELL_BUDGET:
            break
        cell.attempted += 1
        out = run_guarded(partial(call, start, goal))
        if not out.ok:
            cell.failures.append(str(out.error))
            if out.refused:
                cell.refusals.append(f"{out.error}: {out.message}")
            continue
        plan = out.value
        if not isinstance(plan, cf.Plan):
            cell.failures.append(f"returned {type(plan).__name__}")
            continue
        cell.seconds.append(out.seconds)
        cell.durations.append(float(plan.duration))
        cell.energies.append(plan.energy())
        peak = plan.peak_inputs()
        cell.peaks.append((float(peak[0]), float(peak[1])))
        check = run_guarded(partial(relative_end_error, plan, model, start, goal))
        if not check.ok:
            cell.failures.append(f"simulation {check.error}")
            continue
        cell.end_errors.append(check.value)
        if not check.value <= END_TOLERANCE:
            cell.failures.append(f"end error > {END_TOLERANCE:g}")
    return cell


def campaign(
    count: int, slow_count: int, seed: int, *, warm_up: bool = True
) -> tuple[list[Cell], list[str]]:
    """All cells, and the models no method declares."""
    cells, uncovered = [], []
    for order, length in MODELS:
        model = cf.ChainedForm(order=order, length=length)
        methods = [
            m for m in cf.available_methods() if model in cf.get_method(m).capabilities.models
        ]
        if not methods:
            uncovered.append(f"({order}, {length})")
            continue
        for method in methods:
            cases = problems(model, slow_count if method in SLOW_METHODS else count, seed)
            for options in configs(method):
                cell = measure(model, method, options, cases, warm_up=warm_up)
                print(" ".join(cell.row()[:5]), "(refused)" if cell.refused else "", flush=True)
                cells.append(cell)
    return cells, uncovered


# ----------------------------------------------------------------- speed section
@dataclass(frozen=True)
class Speed:
    """One speed measurement and its target (``at_most``: lower is better)."""

    measure: str
    value: float
    shown: str
    target: float
    at_most: bool

    @property
    def met(self) -> bool:
        return self.value <= self.target if self.at_most else self.value >= self.target


def scalar_median(model: cf.ChainedForm, count: int, seed: int) -> float:
    """Median wall time (s) of one default ``cf.plan`` call from Python lists."""
    cases = problems(model, count, seed + 1)
    kwargs: dict[str, Any] = {} if model.is_paper else {"model": model}
    cf.plan(*cases[0], **kwargs)
    samples = []
    for start, goal in cases:
        t0 = time.perf_counter_ns()
        cf.plan(start, goal, **kwargs)
        samples.append(time.perf_counter_ns() - t0)
    return statistics.median(samples) * 1e-9


def batch_rate(n: int, repeats: int, seed: int) -> float:
    """Best-of-``repeats`` plans per second for a batch of ``n`` paper problems."""
    rng = np.random.default_rng(seed)
    start = rng.uniform(LOW, HIGH, size=(n, 3))
    goal = rng.uniform(LOW, HIGH, size=(n, 3))
    best = math.inf
    for _ in range(repeats):
        gc.collect()
        t0 = time.perf_counter()
        cf.plan(start, goal)
        best = min(best, time.perf_counter() - t0)
    return n / best


def speeds(quick: bool, seed: int) -> list[Speed]:
    """Paper scalar and batch speed, and state switching on every other model it declares."""
    n_scalar, n_other = (300, 50) if quick else (20_000, 2_000)
    n_batch, repeats = (10_000, 2) if quick else (100_000, 5)
    paper = cf.ChainedForm(order=2, length=3)
    lat = scalar_median(paper, n_scalar, seed)
    rate = batch_rate(n_batch, repeats, seed)
    out = [
        Speed(
            f"paper model, scalar plan (median of {n_scalar:,})", lat, fmt_seconds(lat), 15e-6, True
        ),
        Speed(f"paper model, batch plans/s (N = {n_batch:,})", rate, f"{rate:.3g}", 2.5e7, False),
    ]
    caps = cf.get_method("state_switching").capabilities.models
    for order, length in MODELS:
        model = cf.ChainedForm(order=order, length=length)
        if model.is_paper or model not in caps:
            continue
        try:
            t = scalar_median(model, n_other, seed)
        except Exception as exc:  # reported, the campaign goes on
            print(f"state_switching on {model}: {type(exc).__name__}: {exc}")
            continue
        out.append(
            Speed(
                f"state switching ({order}, {length}), scalar plan (median of {n_other:,})",
                t,
                fmt_seconds(t),
                100e-6,
                True,
            )
        )
    return out


def speed_table(rows: Sequence[Speed], *, with_targets: bool) -> str:
    if not with_targets:
        return markdown_table(("measure", "value"), ([s.measure, s.shown] for s in rows))
    return markdown_table(
        ("measure", "value", "target", "met"),
        (
            [
                s.measure,
                s.shown,
                ("<= " + fmt_seconds(s.target)) if s.at_most else f">= {s.target:.3g}",
                "yes" if s.met else "NO",
            ]
            for s in rows
        ),
    )


# ------------------------------------------------------------------------ output
def notes(cells: Sequence[Cell], uncovered: Sequence[str]) -> list[str]:
    """Lines for the models no method declares and the option sets a method refused."""
    out = [f"- No registered method plans for {', '.join(uncovered)}."] if uncovered else []
    for c in cells:
        if c.refused:
            out.append(
                f"- `{c.name}` on ({c.model.order}, {c.model.length}) is not measured: the "
                f"method refuses these options there ({c.refused})"
            )
    return out


def document(
    table: str,
    remarks: list[str],
    speed: str,
    count: int,
    slow_count: int,
    seed: int,
    wall: float,
) -> str:
    missing = "\n" + "\n".join(remarks) + "\n" if remarks else ""
    return f"""# Planners on every chained form

A chained form of order `k` and length `n` (`ChainedForm(order=k, length=n)`) is planned
with the same call as the paper's system; only the model argument changes:

```python
import chainedform as cf

car = cf.ChainedForm(order=1, length=4)  # the kinematic car's chained form
plan = cf.plan([0, 0, 0, 0], [1, 0, 0, 0.5], model=car, method="min_energy")
cf.get_method("min_energy").capabilities.models.describe()  # the models it plans for
```

The table below runs every registered method on every model it declares, on the same
seeded random rest-to-rest problems, and checks each plan independently.

## How it is measured

- Problems: for each model, {count} problems (ocp: {slow_count}) with start and goal
  positions uniform in `[{LOW:g}, {HIGH:g}]^n`, at rest (seed {seed}; problem `i` of model
  `(k, n)` comes from `numpy.random.default_rng([{seed}, k, n])`).
- Options: each method's defaults; `ocp` with `n_intervals=20, total_duration={DURATION:g}`;
  `state_switching` both with its default timing (equal phases) and with
  `total_duration={DURATION:g}` (time split chosen for least energy).
- A method whose plans add up to {CELL_BUDGET:g} s of planning on a model stops there (the
  "ok / problems" column counts the problems it ran).
- Plan time: wall time of the `cf.plan` call alone (`time.perf_counter`; calls faster than
  2 ms are repeated and averaged), median over the problems, after one untimed warm-up call.
- Energy `integral (u1^2 + u2^2) dt` and peak inputs come from the exact plan; the
  medians of `ocp` are over the first {slow_count} problems of the model only.
- End error: the plan's inputs are integrated by `cf.simulate` (solve_ivp, DOP853,
  rtol 1e-11, restarted at every switch); the error is the largest component of
  `simulated end - goal`, divided by the problem's scale (largest absolute start or goal
  position). A plan whose error exceeds {END_TOLERANCE:g} counts as a failure, as does any
  exception (listed by its class).
{missing}
## Results

{table}

## Planning speed

Median time of one default `cf.plan` call from Python lists, and the throughput of a
batch (`(N, 3)` arrays planned in one call):

{speed}

Measured on {machine_line()}; the whole run took {wall:.0f} s. Timings on a shared machine
are noisy: compare orders of magnitude. Regenerate with `python benchmarks/models.py`.
"""


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="tiny run (one problem per cell, no warm-up)"
    )
    parser.add_argument("--problems", type=int, default=None, help="problems per cell")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help=f"Markdown file (default {DOC})")
    args = parser.parse_args(argv)
    quick = is_quick(args.quick)
    count = args.problems or (1 if quick else 50)
    slow_count = 1 if quick else min(count, 10)
    t0 = time.perf_counter()
    cells, uncovered = campaign(count, slow_count, args.seed, warm_up=not quick)
    table = markdown_table(HEADER, (c.row() for c in cells if not c.refused))
    remarks = notes(cells, uncovered)
    rows = speeds(quick, args.seed)
    wall = time.perf_counter() - t0
    print()
    print(table)
    if remarks:
        print("\n" + "\n".join(remarks))
    print()
    print(speed_table(rows, with_targets=True))
    print(f"\n{machine_line()}; {wall:.0f} s")
    out = args.out if args.out is not None else (None if quick else DOC)
    if out is not None:
        text = document(
            table,
            remarks,
            speed_table(rows, with_targets=False),
            count,
            slow_count,
            args.seed,
            wall,
        )
        out.write_text(text, encoding="utf-8")
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
