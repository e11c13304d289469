"""Minimum-time planner against the optimal-control minimum time, measured in one run.

For the paper's problem (``(3, 0.5, 1) -> 0``, ``abs(u1), abs(u2) <= 1``) and seeded random
problems, compares the duration of ``method="min_time"`` with the best of three
``method="ocp"`` runs with ``objective="time"`` (``N`` piecewise-constant intervals, IPOPT:
a cold start, a start from the state-switching plan where that method accepts the start,
and a start from the min_time plan), and reports planning times (min_time: best of three
calls per problem; IPOPT: per solve), the ratio of their medians and failures. A second
table measures the routes considered for the planner on the same problems: switching-time
optimisation from the table (the planner), from pseudo-random starts without the table,
and the time-optimal state-switching plan. A third shows the ``max_abs_xi2`` bound.

Random problems: ``xi1, xi3`` uniform in [-3, 3], ``xi2`` in [-1, 1], bounds ``U1, U2``
uniform in [0.5, 2]; every fourth start moves (velocities uniform in [-0.5, 0.5]); goals
are equilibria.

Run: ``python benchmarks/min_time.py [--problems 40] [--intervals 200] [--seed 0]
[--out docs/min_time.md]`` (``make bench`` writes ``docs/min_time.md``;
``CHAINEDFORM_BENCH_QUICK=1`` or ``--quick`` uses 6 problems and N = 50).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from _common_models import paper_boundary_states

import chainedform as cf
from chainedform.errors import SolverError
from chainedform.planners._min_time_search import LANDING_RTOL, _random_guesses, lower_bound
from chainedform.planners._min_time_sto import optimise
from chainedform.planners.min_time import _unit_scale, xi2_peak

DOC = Path(__file__).resolve().parent.parent / "docs" / "min_time.md"
PAPER = ((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), (1.0, 1.0))

Problem = tuple[np.ndarray, np.ndarray, tuple[float, float]]

INTRO = """# Minimum time under input bounds

`method="min_time"` plans the shortest motion of the paper's system from any state to any
state under `abs(u1) <= U1`, `abs(u2) <= U2` and, optionally, `abs(xi2) <= X`. The inputs
are bang-bang (each is `+U_i` or `-U_i`, with a few switches); the plan is exact: one
polynomial segment of constant inputs between consecutive switching times, whose flow is a
polynomial in time, and the bounds hold exactly because the inputs *are* `+-U_i`.

```python
import chainedform as cf

plan = cf.plan([3, 0.5, 1], [0, 0, 0], method="min_time", max_input=(1, 1))
plan.duration                      # 3.63025 s (optimal control, N = 200: 3.6304 s;
                                   # the shortest state-switching plan: 5.435 s)
plan.peak_inputs()                 # [1., 1.]
plan.meta["switch_times_u1"]       # [1.7283, 3.4260, 3.5128]  (u1: -1, +1, -1, +1)
plan.meta["switch_times_u2"]       # [0.4614, 1.4936, 2.8473]  (u2: -1, +1, -1, +1)
plan.meta["lower_bound"]           # 3.4641 = 2 sqrt(3): xi1 alone needs this long
cf.simulate(plan).final_error      # ~1e-15

# xi2 = tan(theta) on the vehicles: keep the heading within atan(0.55) = 28.8 degrees
cf.plan([3, 0.5, 1], [0, 0, 0], method="min_time", max_input=1, max_abs_xi2=0.55)
# 3.6721 s; u2 rests at 0 while xi2 rides the bound
```

| option | meaning |
|---|---|
| `max_input` | required: `(U1, U2)`, or one number for both (input units) |
| `max_abs_xi2` | optional bound on `abs(xi2)` along the motion |

Start and goal may be any states (six numbers; three mean an equilibrium). The duration is
the result, so `total_duration` is not accepted. `plan.meta` holds the duration, the
switching times and arc values of each input, `lower_bound` (the longer of the times
`xi1` and `xi2` alone need, in closed form: a motion cannot be shorter) with
`gap = (T - lower_bound) / T` (zero means the plan is certified optimal), and the number of
local solves tried (`n_starts`), landed (`n_landed`) and the tier of starting points that
gave the plan (`search_tier`, see below). Bad input raises an exception that names the
argument: `max_input` missing, zero, negative or not finite; `max_abs_xi2` below what the
start or goal already needs (`InfeasibleError`, with the smallest bound that works). The
command line takes `chainedform plan --method min_time --max-input 1,1 [--max-abs-xi2 X]`.

## How it works

**Bang-bang inputs.** The Hamiltonian of the minimum-time problem is linear in the inputs:
`u1 = -U1 sign(mu1 + mu3 xi2)` and `u2 = -U2 sign(mu2)`, where the costates `mu1`, `mu3`
are linear in time and `mu2'' = mu3 u1`. So both inputs switch between their bounds, except
on singular arcs (`u2` only where `mu3 u1` vanishes on an interval). The optimal-control
transcription of the same problem (`method="ocp", objective="time"`) converges to bang-bang
inputs on every problem measured below, with three switches of `u1` and two to four of
`u2`.

**Exact flow of the switching times.** With both inputs constant on a piece of duration
`h`, every state is a polynomial in `h` (degree 4) and an affine function of the piece's
start state. Given the arc values of each input (for instance `u1: +, -, +, -, +` and `u2`
likewise, in units of the bounds) and the switching times
`theta = (tau_1..tau_4, sigma_1..sigma_4, T)`, the end state is therefore exact, and so are
its derivatives: moving a switch of input `i` at `tau` changes the end state by
`Phi(T, tau) B_i(z(tau)) (v_before - v_after)` per second, with `Phi` the product of the
later pieces' linear maps; moving `T` by the vector field at the end. The planner minimises
`T` subject to `z(T) = goal` and `0 <= tau_1 <= ... <= T` with SLSQP on these exact
derivatives; arcs may shrink to zero length and switches of the two inputs may pass each
other (the end state is continuously differentiable there). Empty arcs are then removed and
a few minimum-norm Newton steps bring the end state to rounding level.

**Unit bounds, unit size.** Dividing `xi1` by `U1`, `xi2` by `U2` and `xi3` by `U1 U2`
turns every problem into one with `abs(u) <= 1` and the same switching times; translating
`xi1`, `xi3` and stretching time (below) then makes its largest state about 1, so the
search behaves the same for a move of a micrometre or of a kilometre.

**The rest-to-rest family and its table.** Rest-to-rest problems are, up to symmetries,
a two-parameter family. Translating `xi1` and `xi3` does not change the inputs, nor does
shifting `xi2` by `c` together with `xi3 -> xi3 - c xi1`; so a problem is
`(D1, D2, E) = (Delta xi1, Delta xi2, Delta xi3 - c Delta xi1)` with `c` the mean of the
two `xi2` levels. Flipping `xi1` (and `u1`), flipping `xi2` (and `u2`) and reversing time
make all three non-negative, and stretching time by `lambda` keeps the bounds when
`xi1, xi2` scale by `lambda^2` and `xi3` by `lambda^4`. What is left is the triangle
`p = D1 / r`, `q = D2 / r` with `r = D1 + D2 + sqrt(E)`. A table of the best solution found
at 231 grid points of that triangle (spacing 1/20; built once by switching-time optimisation
from 32 seeded random starts per point, then re-solved from every neighbour's solution until
no point improves) ships with the package. A problem is mapped into the triangle, the
solutions at the three corners of its grid cell (and their interpolation, when they share
a structure) are mapped back, and each is refined by the local solve: one to four solves
of about ten SLSQP iterations.

**Moving ends.** The same table guesses, plus those of the rest-to-rest problems between
the positions extrapolated along the end velocities (by a quarter to one times the
double-integrator bound), are refined on the moving problem itself. If no start of a tier
lands on the goal, the next tier is tried: the table points around the cell, then seeded
pseudo-random switching times.

**The `abs(xi2) <= X` bound.** On a piece with `u2 = w` constant, `xi2` is a parabola whose
extremes are its end values and its vertex when that lies inside the piece. The bound
becomes the exact constraints `X -+ xi2 >= 0` at every switching time and
`X + sign(w) xi2(tau_c) >= 0` at the clamped vertex `tau_c = clip(-xi2'/w, 0, h)` of every
piece, continuously differentiable in the switching times. The shortest motion then rides
the bound (`u2 = 0` while `xi2 = +-X`): the planner inserts such arcs, of zero length, at
every vertex of the unbounded solution that exceeds the bound and lowers the bound to `X`
in three continuation steps. This path takes several times longer than the unbounded one
(table below).

**Checks.** Before a plan is returned its exact end state must match the goal within
`1e-9` of the largest state magnitude along it, its exact input peaks must not exceed
`(U1, U2)`, and with `max_abs_xi2` its exact `xi2` peak (the maximum of each piece's
polynomial) must not exceed `X`; otherwise `SolverError`.

**Why this route.** The measurements below decided it. Plans built from fixed profiles
scaled in time (state switching with its shortest profile per phase) are much longer: they
move one coordinate at a time. The transcription finds the optimum but takes a tenth of a
second to a few seconds per IPOPT start and needs several starts (a cold start alone misses
on some problems). Switching-time optimisation is exact and fast per start, but from random
starts it lands in local minima on many problems and needs many starts; started from the
table it lands next to the optimum, so a handful of local solves in milliseconds reproduce
the transcription's best duration, or beat it slightly (free switching times against a
fixed grid).
"""

OUTRO = """## Limits

* The paper's system only (`ChainedForm(order=2, length=3)`); the exact flow and the local
  solve work on every chained form, but the table of starting points is this family's.
* A plan is the best of local optima from the table's starting points: no global
  certificate except `gap == 0` (the plan is as short as `xi1` or `xi2` alone allows).
  Singular arcs are not represented; none appeared in the transcription's solutions.
* With `max_abs_xi2`, there is no independent reference (the transcription takes input
  bounds only); the plan is feasible and checked exactly, and shorter bounds give longer
  plans.

The table is rebuilt by `python -m chainedform.planners._min_time_build` (a few minutes);
these measurements by `python benchmarks/min_time.py`.
"""


def make_problems(n: int, seed: int) -> list[Problem]:
    """Seeded random problems ``(start (6,), goal (6,), (U1, U2))``."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        z0, zf = paper_boundary_states(rng, i)
        bounds = (float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.5, 2.0)))
        out.append((z0, zf, bounds))
    return out


def _timed(
    fn: Callable[[], Any], errors: tuple[type[BaseException], ...] = (SolverError, ValueError)
) -> tuple[Any, float]:
    t0 = time.perf_counter()
    try:
        return fn(), time.perf_counter() - t0
    except errors:
        return None, time.perf_counter() - t0


#: Another method's failure on a problem only removes that comparison (or warm start).
ANY_FAILURE = (Exception,)


def _ocp_runs(problem: Problem, n: int, own: cf.Plan | None) -> tuple[list[float], list[float]]:
    """Durations (inf on failure) and solve times of the three IPOPT runs."""
    z0, zf, bounds = problem
    warm: list[cf.Plan | None] = [None]
    switching, _ = _timed(lambda: cf.plan(z0, zf, method="state_switching"), ANY_FAILURE)
    warm.append(switching)
    warm.append(own)
    durations, times = [], []
    for i, start in enumerate(warm):
        if i > 0 and start is None:
            continue
        result, elapsed = _timed(
            lambda s=start: cf.plan(
                z0,
                zf,
                method="ocp",
                objective="time",
                max_input=bounds,
                n_intervals=n,
                warm_start=s,
            )
        )
        durations.append(float("inf") if result is None else result.duration)
        times.append(elapsed)
    return durations, times


def _min_time(problem: Problem) -> tuple[cf.Plan | None, float]:
    z0, zf, bounds = problem
    best = float("inf")
    result = None
    for _ in range(3):  # best of three: the machine is shared
        result, elapsed = _timed(lambda: cf.plan(z0, zf, method="min_time", max_input=bounds))
        best = min(best, elapsed)
    return result, best


def _random_route(problem: Problem, starts: int) -> tuple[float, float]:
    """Switching-time optimisation from ``starts`` pseudo-random starts, no table."""
    z0, zf, bounds = problem
    model = cf.SECOND_ORDER
    scale = _unit_scale(model, bounds)
    a, b = model.state(z0) / scale, model.state(zf) / scale
    size = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))))
    span = lower_bound(model, a, b) + 4.0 * abs(b[2] - a[2]) ** 0.25
    t0 = time.perf_counter()
    best = float("inf")
    for k, guess in enumerate(_random_guesses(span)):
        if k == starts:
            break
        r = optimise(model, guess.switching, guess.theta, a, b, max_iter=40)
        if r.residual <= LANDING_RTOL * size:
            best = min(best, r.duration)
    return best, time.perf_counter() - t0


def _switching_time(problem: Problem) -> float:
    z0, zf, bounds = problem
    result, _ = _timed(
        lambda: cf.plan(
            z0,
            zf,
            method="state_switching",
            objective="time",
            max_input=bounds,
            sequence="two_level",
            profile="bang_bang",
        ),
        ANY_FAILURE,
    )
    return float("inf") if result is None else float(result.duration)


def _fmt(values: list[float], digits: int = 4) -> str:
    finite = [v for v in values if np.isfinite(v)]
    if not finite:
        return "n/a"
    return f"{statistics.median(finite):.{digits}f} / {max(finite):.{digits}f}"


def run(n_problems: int, n_intervals: int, seed: int) -> tuple[list[str], list[str]]:
    """The document's tables and the console summary."""
    problems = [(np.array([*PAPER[0], 0, 0, 0.0]), np.zeros(6), PAPER[2])]
    problems += make_problems(n_problems, seed)
    cf.plan(*PAPER[:2], method="min_time", max_input=PAPER[2])  # warm the caches
    rows = []
    per = []
    for idx, problem in enumerate(problems):
        plan, t_plan = _min_time(problem)
        durations, t_ocp = _ocp_runs(problem, n_intervals, plan)
        ref = min(durations)
        T = float("inf") if plan is None else plan.duration
        rnd, t_rnd = _random_route(problem, 8)
        sw = _switching_time(problem)
        moving = bool(np.any(problem[0][3:]))
        per.append(
            {
                "name": "paper" if idx == 0 else f"random {idx}",
                "kind": "paper" if idx == 0 else ("moving start" if moving else "rest to rest"),
                "T": T,
                "ref": ref,
                "ratio": T / ref,
                "t_plan": t_plan,
                "t_ocp": t_ocp,
                "cold": durations[0],
                "random": rnd / ref,
                "t_random": t_rnd,
                "switching": sw / ref,
                "gap": float("nan") if plan is None else plan.meta["gap"],
                "failed": plan is None,
            }
        )
        row = per[-1]
        rows.append(
            f"| {row['name']} | {row['kind']} | {T:.4f} | {ref:.4f} | {row['ratio']:.4f} | "
            f"{1e3 * t_plan:.1f} | {statistics.median(t_ocp):.2f} | {row['gap']:.3f} |"
        )
        print(f"  {row['name']}: ratio {row['ratio']:.4f}, {1e3 * t_plan:.1f} ms", flush=True)
    ratios = [r["ratio"] for r in per]
    plan_ms = [1e3 * r["t_plan"] for r in per]
    ocp_s = [t for r in per for t in r["t_ocp"]]
    summary = [
        "| problems | count | duration ratio to OCP, median / max | within 1.02x | "
        "min_time planning time, median / max (ms) | failures |",
        "|---|---|---|---|---|---|",
    ]
    for kind in ("paper", "rest to rest", "moving start", None):
        sel = [r for r in per if kind is None or r["kind"] == kind]
        if not sel:
            continue
        rr = [r["ratio"] for r in sel]
        ms = [1e3 * r["t_plan"] for r in sel]
        summary.append(
            f"| {kind or 'all'} | {len(sel)} | {_fmt(rr)} | "
            f"{sum(v <= 1.02 for v in rr)} of {len(rr)} | {_fmt(ms, 1)} | "
            f"{sum(r['failed'] for r in sel)} |"
        )
    speed = statistics.median(ocp_s) / (1e-3 * statistics.median(plan_ms))
    summary += [
        "",
        f"IPOPT (N = {n_intervals}) takes {statistics.median(ocp_s):.2f} s per solve (median of "
        f"{len(ocp_s)} solves, three per problem) against {statistics.median(plan_ms):.1f} ms "
        f"for min_time: {speed:.0f} times faster in this run. A cold IPOPT start alone is "
        f"more than 1 % longer than the best IPOPT run on "
        f"{sum(r['cold'] > 1.01 * r['ref'] for r in per)} of {len(per)} problems.",
    ]
    routes = [
        "| route | duration ratio to OCP, median / max | within 1.02x | time, median (ms) |",
        "|---|---|---|---|",
        f"| switching times from the table (the planner) | {_fmt(ratios)} | "
        f"{sum(v <= 1.02 for v in ratios)} of {len(ratios)} | {statistics.median(plan_ms):.1f} |",
        f"| switching times from 8 pseudo-random starts, no table | "
        f"{_fmt([r['random'] for r in per])} | "
        f"{sum(r['random'] <= 1.02 for r in per)} of {len(per)} | "
        f"{1e3 * statistics.median([r['t_random'] for r in per]):.1f} |",
        f"| shortest state switching (two levels, bang-bang phases) | "
        f"{_fmt([r['switching'] for r in per])} | "
        f"{sum(r['switching'] <= 1.02 for r in per)} of {len(per)} | - |",
        f"| IPOPT, best of three starts (the reference) | 1.0000 / 1.0000 | "
        f"{len(per)} of {len(per)} | {1e3 * statistics.median(ocp_s):.0f} per start |",
    ]
    table = [
        "| problem | kind | min_time T (s) | OCP best T (s) | ratio | min_time (ms) | "
        "IPOPT per solve (s) | gap to lower bound |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
    ]
    bounded = _bounded_rows(problems[: min(len(problems), 9)])
    doc = [*summary, "", "### Routes", "", *routes, "", "### Every problem", "", *table]
    doc += ["", "### With `max_abs_xi2`", "", *bounded]
    console = [*summary, "", *routes]
    return doc, console


def _bounded_rows(problems: list[Problem]) -> list[str]:
    """min_time with ``max_abs_xi2`` halfway between the least feasible bound and the peak
    of the unbounded plan."""
    rows = [
        "| problem | unbounded peak abs(xi2) | max_abs_xi2 | exact peak | T bounded / "
        "unbounded | time (ms) |",
        "|---|---|---|---|---|---|",
    ]
    for idx, (z0, zf, bounds) in enumerate(problems):
        free, _ = _timed(lambda a=z0, b=zf, u=bounds: cf.plan(a, b, method="min_time", max_input=u))
        if free is None:
            continue
        top = xi2_peak(free)
        need = max(abs(z0[1]), abs(zf[1]))
        if top <= need * (1 + 1e-9) or np.any(z0[3:]):
            continue
        limit = need + 0.5 * (top - need)
        plan, elapsed = _timed(
            lambda a=z0, b=zf, u=bounds, x=limit: cf.plan(
                a, b, method="min_time", max_input=u, max_abs_xi2=x
            )
        )
        name = "paper" if idx == 0 else f"random {idx}"
        if plan is None:
            rows.append(f"| {name} | {top:.4f} | {limit:.4f} | failed | - | {1e3 * elapsed:.0f} |")
            continue
        rows.append(
            f"| {name} | {top:.4f} | {limit:.4f} | {xi2_peak(plan):.4f} | "
            f"{plan.duration / free.duration:.4f} | {1e3 * elapsed:.0f} |"
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; print the summary and write the document."""
    quick_env = os.environ.get("CHAINEDFORM_BENCH_QUICK") == "1"
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=None)
    parser.add_argument("--intervals", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=DOC)
    args = parser.parse_args(argv)
    quick = args.quick or quick_env
    n_problems = args.problems if args.problems is not None else (6 if quick else 40)
    n_intervals = args.intervals if args.intervals is not None else (50 if quick else 200)
    doc, console = run(n_problems, n_intervals, args.seed)
    header = (
        f"Measured on {platform.processor() or platform.machine()}, Python "
        f"{platform.python_version()}, numpy {np.__version__}, seed {args.seed}, "
        f"{n_problems} random problems and the paper's, IPOPT with N = {n_intervals}."
    )
    args.out.write_text(_document(header, doc), encoding="utf-8")
    print("\n".join(console))
    print(f"wrote {args.out}")
    return 0


def _document(header: str, tables: list[str]) -> str:
    return "\n".join([INTRO, "## Measurements", "", header, "", *tables, "", OUTRO])


if __name__ == "__main__":
    raise SystemExit(main())
