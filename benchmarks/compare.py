"""Comparison campaign: every registered planning method on the same seeded problems.

Run alone, the script plans the paper's example plus 30 random problems and prints the
table; outputs go to ``benchmarks/out/compare/``. A second, smaller campaign puts
python-control's ``solve_ocp`` (from its default guess and warm-started) beside
chainedform's planners and the CasADi/IPOPT baseline on the first ``--control-problems``
random problems (skipped, with a note, without python-control: it takes seconds per
problem). With ``--docs`` the script also writes ``docs/comparison.md``, its figures
(``docs/figures/comparison_*.png``) and the side-by-side table of the page "chainedform and
the tools you know" (``docs/snippets/tools_numbers.md``); ``make bench`` runs::

    .venv/bin/python benchmarks/compare.py --problems 1000 --docs
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import shutil
import statistics
import sys
import time
from pathlib import Path

import chainedform as cf
from chainedform.compare import CampaignResult, make_problems, run_campaign

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "comparison.md"
TOOLS = ROOT / "docs" / "snippets" / "tools_numbers.md"
FIGURES = ROOT / "docs" / "figures"

#: The side-by-side campaign: label in the tables -> method variant.
TWO_LEVEL = "state_switching:sequence='two_level',objective='energy'"
TOOLS_METHODS = {
    "chainedform `min_energy`": "min_energy",
    "chainedform `state_switching` (two levels, energy)": TWO_LEVEL,
    "chainedform `state_switching` (the paper's steps)": "state_switching",
    "CasADi + IPOPT (chainedform's `ocp`)": "ocp",
    "python-control `solve_ocp`, default guess": "control_ocp",
    "python-control `solve_ocp`, warm start": f'control_ocp:warm_start="{TWO_LEVEL}"',
}


def _worst_problem(result: CampaignResult, method: str) -> int | None:
    """Index of the problem with the method's largest energy ratio."""
    best = result.best_energy()
    runs = [r for r in result.records if r.method == method and r.status == "ok"]
    if not runs:
        return None
    return max(runs, key=lambda r: r.energy / best[r.problem]).problem


def _findings(result: CampaignResult) -> list[str]:
    """Plain sentences computed from the summaries (no hand-written numbers)."""
    lines = []
    for s in result.summaries():
        if s.ok == 0:
            lines.append(f"- **{s.method}**: no successful run ({s.failures} failures).")
            continue
        lines.append(
            f"- **{s.method}**: {s.ok} of {s.attempted} problems planned"
            + (f", {s.unsupported} refused (moving start)" if s.unsupported else "")
            + (f", {s.failures} failures" if s.failures else ", no failures")
            + f"; median planning time {1e3 * s.time_median:.3g} ms (p95 "
            f"{1e3 * s.time_p95:.3g} ms); "
            + (
                f"energy within 1.01x of the best found on {100 * s.near_optimal:.1f}% of its "
                f"problems (median ratio {s.ratio_median:.4g}, worst {s.ratio_max:.4g}, on "
                f"problem {_worst_problem(result, s.method)})"
                if math.isfinite(s.ratio_median)
                else "it chooses its own duration, so its energy is not compared"
            )
            + (
                f"; paper's example: energy {s.paper_energy:.5g}."
                if math.isfinite(s.paper_energy)
                else "."
            )
        )
    return lines


def _methods_table(methods: tuple[str, ...]) -> list[str]:
    rows = ["| method | what it is |", "|---|---|"]
    for label in methods:
        name = label.partition(":")[0]
        rows.append(f"| {label} | {cf.get_method(name).summary} |")
    return rows


def _converged(reason: str) -> bool:
    """A run whose library reported success (it may still miss the goal)."""
    return reason == "" or reason.startswith("misses the goal")


def tools_table(result: CampaignResult) -> list[str]:
    """The side-by-side table: every tool on the same problems (computed, never typed)."""
    labels = {v: k for k, v in TOOLS_METHODS.items()}
    best = result.best_energy()
    rows = [
        "| tool | problems | converged | reaches the goal (1e-6) | median time [ms] | "
        "median energy / best | paper's example: energy | median end error |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for method in result.methods:
        runs = [r for r in result.records if r.method == method and r.status != "unsupported"]
        conv = [r for r in runs if _converged(r.reason)]
        ratios = [r.energy / best[r.problem] for r in conv if best[r.problem] > 0]
        paper = [r for r in conv if r.kind == "paper"]
        rows.append(
            f"| {labels.get(method, method)} | {len(runs)} | {len(conv)} | "
            f"{sum(r.status == 'ok' for r in runs)} | "
            f"{_g(1e3 * _median([r.plan_time for r in conv]))} | {_g(_median(ratios))} | "
            f"{_g(paper[0].energy) if paper else 'failed'} | "
            f"{_e(_median([r.end_error for r in conv]))} |"
        )
    return rows


def tools_failures(result: CampaignResult) -> list[str]:
    """Failure reasons of the side-by-side campaign, most frequent first (missed goals merged)."""
    labels = {v: k for k, v in TOOLS_METHODS.items()}
    lines = []
    for method in result.methods:
        runs = [r for r in result.records if r.method == method and r.status == "failure"]
        missed = [r.sim_end_error for r in runs if r.reason.startswith("misses the goal")]
        counts: dict[str, int] = {}
        for r in runs:
            if not r.reason.startswith("misses the goal"):
                counts[r.reason] = counts.get(r.reason, 0) + 1
        name = labels.get(method, method)
        for text, count in sorted(counts.items(), key=lambda kv: -kv[1]):
            short = text if len(text) <= 120 else text[:117] + "..."
            lines.append(f"- {name} ({count}x): {short}")
        if missed:
            lines.append(
                f"- {name} ({len(missed)}x): misses the goal, simulated end error "
                f"{min(missed):.1e} to {max(missed):.1e}"
            )
    return lines


def _median(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if finite else math.nan


def _g(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.4g}"


def _e(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.1e}"


def write_tools(tools: CampaignResult | None, main: CampaignResult, seconds: float) -> None:
    """``docs/snippets/tools_numbers.md``: included by the page on the other tools."""
    TOOLS.parent.mkdir(parents=True, exist_ok=True)
    by = {s.method: s for s in main.summaries()}
    text = ["<!-- generated by benchmarks/compare.py --docs; do not edit -->", ""]
    if tools is None:
        text += ["*python-control was not installed when these tables were made.*", ""]
    else:
        n = len(tools.problems)
        s = tools.settings
        text += [
            f"The paper's example and {n - 1} random problems of the campaign (seed "
            f"{s.get('seed')}, T = {s.get('duration')} s, moving starts included), every tool "
            f"with the same duration; {s.get('scheduler')}, {s.get('machine')}, Python "
            f"{s.get('python')}; wall time {seconds:.0f} s. *Converged*: the library reported "
            "success; *reaches the goal*: the plan's end state, re-simulated, is within 1e-6 of "
            "the goal; *end error*: `max abs(z(T) - goal)` of the plan under the exact "
            "dynamics; energies are exact for the plan's inputs (python-control's inputs "
            "linearly interpolated, as python-control simulates them), divided by the best "
            "energy found for the problem. The paper's state switching refuses moving starts "
            "(not counted).",
            "",
            *tools_table(tools),
            "",
            *tools_failures(tools),
            "",
        ]
    me, ocp = by.get("min_energy"), by.get("ocp")
    if me is not None and ocp is not None:
        text += [
            f"On the full campaign ({len(main.problems)} problems, [Comparison of the planning "
            f"methods](comparison.md)): `min_energy` {me.ok}/{me.attempted} ok, median "
            f"{1e3 * me.time_median:.3g} ms; CasADi + IPOPT {ocp.ok}/{ocp.attempted} ok, median "
            f"{1e3 * ocp.time_median:.3g} ms.",
            "",
        ]
    TOOLS.write_text("\n".join(text))


def run_tools(args: argparse.Namespace) -> tuple[CampaignResult | None, float]:
    """The side-by-side campaign (``None`` without python-control)."""
    if args.control_problems <= 0:
        return None, 0.0
    if importlib.util.find_spec("control") is None:
        print("python-control is not installed: the side-by-side with solve_ocp is skipped")
        return None, 0.0
    problems = make_problems(args.control_problems, seed=args.seed)
    tic = time.perf_counter()
    result = run_campaign(
        problems,
        list(TOOLS_METHODS.values()),
        scheduler=args.scheduler,
        progress=not args.no_progress,
        settings={"seed": args.seed, "duration": 4.0, "moving_fraction": 0.25},
    )
    return result, time.perf_counter() - tic


def _tools_section() -> list[str]:
    return (
        TOOLS.read_text().splitlines()[2:]
        if TOOLS.exists()
        else ["*not run: python-control was not installed.*"]
    )


def write_doc(result: CampaignResult, command: str, seconds: float) -> None:
    FIGURES.mkdir(parents=True, exist_ok=True)
    s = result.settings
    text = [
        "# Comparison of the planning methods",
        "",
        "The paper's first item of future work is a comparison with other approaches. "
        "This page is generated by `benchmarks/compare.py` from one run of the campaign "
        "`chainedform compare` (module `chainedform.compare`); regenerate it with",
        "",
        "```",
        command,
        "```",
        "",
        "or run a campaign of your own with "
        "`chainedform compare --problems N --seed S --methods ... --out DIR` "
        "(add `--scheduler tcp://host:8786` to use an existing Dask cluster).",
        "",
        "## Set-up",
        "",
        f"- Problems: the paper's example (`(3, 0.5, 1)` at rest to the origin in 4 s) and "
        f"{len(result.problems) - 1} random problems from seed {s.get('seed')}: start and goal "
        f"positions uniform in `[-2, 2]^3`, goal at rest; a share "
        f"{s.get('moving_fraction')} of the starts moving, velocities uniform in `[-1, 1]^3`. "
        f"Every method gets the same total duration T = {s.get('duration')} s (methods "
        "with piece durations instead, like the paper's phases, get equal pieces summing to "
        "T). Problem i (the `problem` column of `benchmarks/out/compare/runs.csv`, which "
        f"also lists `start` and `goal`) is `chainedform.compare.make_problems("
        f"{len(result.problems) - 1}, seed={s.get('seed')})[i]`.",
        "- Per run: the plan call is timed in the Dask worker (`time.perf_counter`, after one "
        "untimed warm-up call per method and worker); energy, duration and peak inputs come "
        "from the exact plan; the end state is re-computed by the independent simulator "
        f"(`solve_ivp`, DOP853, rtol 1e-11, restarted at every switch); a run is *ok* when "
        f"that end error is at most {s.get('end_tolerance')}.",
        "- *Energy ratio*: energy divided by the lowest energy any method found for that "
        "problem (so 1 is the best found, not a certified global optimum). A run is "
        "*unsupported* when the method refuses the start (the paper's state switching needs "
        "rest); anything else that is not ok is a *failure*, with its reason.",
        f"- Machine: {s.get('machine')}, Python {s.get('python')}, chainedform "
        f"{s.get('chainedform')}, {s.get('scheduler')}; wall time of the campaign "
        f"{seconds:.0f} s. Timings on a shared machine are noisy; compare orders of "
        "magnitude, not digits.",
        "",
        "## Methods",
        "",
        *_methods_table(result.methods),
        "",
        "## Results",
        "",
        result.to_markdown(),
        "",
        *_findings(result),
        "",
        "![energy ratio per method](figures/comparison_energy_ratio.png)",
        "",
        "![planning time against energy ratio](figures/comparison_time_vs_ratio.png)",
        "",
        "## Reading the numbers",
        "",
        "- The OCP baseline (`ocp`, CasADi + IPOPT, multiple shooting with RK4 on piecewise-"
        "constant inputs, 100 intervals, cold start from zero inputs and straight-line states) "
        "is exact on its grid (RK4 is exact for constant inputs on this system), so its energy "
        "is that of a true plan; it is a local optimiser of a nonconvex problem, and a finer "
        "grid lowers its optimum slightly (3.8710 at N = 100, 3.8690 at N = 400 on the "
        "paper's example). From the paper's own plan as the initial guess it converges to a "
        "worse local minimum (8.2185). Where its energy ratio exceeds 1.01, IPOPT stopped in "
        "a worse local minimum than another method found; the grid alone costs about 0.05%.",
        "- The polynomial minimum-energy planner (`min_energy`, both inputs polynomial over "
        "the whole duration, end conditions in closed form, see "
        "[min_energy.md](min_energy.md)) is continuous in time, so it can beat the "
        "piecewise-constant OCP optimum slightly; its ratio is the test of its global search.",
        "- Holonomy extraction (`holonomy`) is a *reconstruction* from the abstract of Ito's "
        "2019 paper (the derivation is in the docstring of `chainedform.planners.holonomy` "
        "and on the page [The mathematics](mathematics.md)), not that paper's own algorithm; "
        "here with equal "
        "pieces (phases and cosine pairs) summing to T.",
        "- The paper's state switching (`state_switching`, sinusoidal rest-to-rest phases, "
        "equal phases summing to T) is the fastest to plan but spends far more energy: on the "
        "paper's example 2 pi^2 * 6.25 = 123.37 against about 3.87 for the optimum. The "
        "variant `sequence='two_level',objective='energy'` optimises the two levels of xi2 "
        "and the time split within the state-switching family (and brakes a moving start "
        "first).",
        "- Every accepted plan is confirmed by the simulator; the last column of the table "
        "is the largest simulated end error among ok runs.",
        "",
        "## python-control's solve_ocp on the same problems",
        "",
        "`control_ocp` is python-control's `control.optimal.solve_ocp` on the chained model "
        "(`chainedform.interop.to_control`), called as its documentation shows: quadratic input "
        "cost, the goal as a terminal constraint, 21 time points, its default transcription "
        "(collocation) and optimiser (SLSQP), from its default initial guess (zero inputs) or "
        "warm-started from the two-level state-switching plan. It takes seconds per problem, "
        "so it runs on a subset of the problems, beside the other methods on the same subset:",
        "",
        *(_tools_section()),
        "",
        "## The optimal-control baseline",
        "",
        "`method=\"ocp\"` (extra `pip install 'chainedform[ocp]'`, CasADi imported lazily) "
        "transcribes the problem by direct multiple shooting: states at N + 1 grid times and "
        "inputs held constant on N equal intervals are the variables of an NLP solved by IPOPT; "
        "each interval is one classical RK4 step. With constant inputs the right-hand side is "
        "affine with a nilpotent matrix (index 5 on the chain 1 -> xi2' -> xi2 -> xi3' -> xi3), "
        "so the exact flow is the degree-4 Taylor polynomial that RK4 reproduces: xi3 is "
        "quartic in time on each interval and the transcription has no discretisation error. "
        "The result is a plan of `PolynomialSegment.constant` segments that the simulator, "
        "the plots and the JSON format handle like any other.",
        "",
        '```python exec="on" source="above" result="text"',
        "import chainedform as cf",
        "",
        "a, b = (3, 0.5, 1), (0, 0, 0)",
        'opt = cf.plan(a, b, method="ocp", total_duration=4.0)',
        'fine = cf.plan(a, b, method="ocp", total_duration=4.0, n_intervals=400)',
        'warm = cf.plan(a, b, method="ocp", total_duration=4.0, warm_start=cf.paper_example())',
        'fast = cf.plan(a, b, method="ocp", objective="time", max_input=(5, 5))',
        'print(f"N = 100: energy {opt.energy():.4f}; N = 400: {fine.energy():.4f}")',
        'print(f"from the paper\'s plan: {warm.energy():.4f} (a local minimum)")',
        'print(f"minimum time with |u| <= 5: T = {fast.duration:.2f} s")',
        "```",
        "",
        'Options: `total_duration` (required for `objective="energy"`, the initial guess for '
        '`"time"`), `objective` (`"energy"` or `"time"`), `max_input=(U1, U2)` (bounds; '
        'required for `"time"`), `n_intervals` (default 100), `warm_start` (any plan, '
        "time-scaled exactly to the duration), `solver_options` (IPOPT options), "
        "`goal_tolerance` (default 1e-8). Start and goal may be any states. A solve that does "
        "not converge, or a plan that misses the goal, raises `SolverError`. The start and "
        "goal are bounds on the first and last grid states; the solver is built once per "
        "(N, objective, options) and cached, so repeated solves only pay for IPOPT. In the "
        "campaign a variant such as `ocp:warm_start='state_switching'` warm-starts from "
        "another method's plan of the same problem (made outside the timed call).",
        "",
    ]
    DOC.write_text("\n".join(text))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=30, help="random problems (30)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the problems (0)")
    parser.add_argument(
        "--methods", nargs="+", default=None, help="method variants (default: every method)"
    )
    parser.add_argument(
        "--control-problems",
        type=int,
        default=30,
        help="random problems of the side-by-side with python-control (30; 0 skips it)",
    )
    parser.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    parser.add_argument(
        "--out", default=str(ROOT / "benchmarks" / "out" / "compare"), help="output directory"
    )
    parser.add_argument(
        "--docs", action="store_true", help="write docs/comparison.md, its figures and tables"
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    args = parser.parse_args(argv)
    problems = make_problems(args.problems, seed=args.seed)
    tic = time.perf_counter()
    result = run_campaign(
        problems,
        args.methods,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        settings={"seed": args.seed, "duration": 4.0, "moving_fraction": 0.25},
    )
    seconds = time.perf_counter() - tic
    paths = result.write(args.out)
    print(result.describe())
    print()
    print(result.to_markdown())
    print()
    print("\n".join(_findings(result)))
    print(f"\ncampaign wall time {seconds:.1f} s; outputs in {args.out}")
    tools, tools_seconds = run_tools(args)
    if tools is not None:
        print()
        print("\n".join(tools_table(tools)))
        print("\n".join(tools_failures(tools)))
        print(f"\nside-by-side wall time {tools_seconds:.1f} s")
    if args.docs:
        write_tools(tools, result, tools_seconds)
        FIGURES.mkdir(parents=True, exist_ok=True)
        shutil.copy(paths["energy_ratio"], FIGURES / "comparison_energy_ratio.png")
        shutil.copy(paths["time_vs_ratio"], FIGURES / "comparison_time_vs_ratio.png")
        command = ".venv/bin/python benchmarks/compare.py " + " ".join(
            a for a in (argv if argv is not None else sys.argv[1:]) if a != "--no-progress"
        )
        write_doc(result, command.strip(), seconds)
        print(f"wrote {DOC.relative_to(ROOT)} and its figures")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
