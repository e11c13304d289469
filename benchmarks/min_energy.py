"""Minimum-energy polynomial planner against an IPOPT reference.

For the paper's example (T = 4) and seeded random problems, compares the energy
of ``method="min_energy"`` (its default basis) with the optimal-control baseline
``method="ocp"`` (multiple shooting, N = 400 piecewise-constant intervals, IPOPT),
taking for the reference the better of a cold IPOPT start and IPOPT warm-started
from the polynomial plan; reports the planning time (median, p95) and failures.
Targets: energy within 1.001x of IPOPT on every problem, median planning time <= 0.5 ms
and p95 <= 1.5 ms, no failures, >= 2,000 problems/s in a batch of 10,000.

Random problems: ``xi1, xi3`` uniform in [-3, 3], ``xi2`` in [-1, 1], ``T`` in
[2, 6] s; every fourth start moves (velocities uniform in [-0.5, 0.5]); goals
are equilibria.

A second table covers the other models the method declares (orders 1 to 3, lengths 3 to
6): planning time (median, p95), certified share, failures and the largest closed-form
end error on ``--model-problems`` seeded problems per model (positions uniform in
[-1, 1], T = 4 s, every other start moving for orders >= 2).

The comparison campaign's problems (``chainedform.compare.make_problems``: the paper's
example and random problems, T = 4 s, a quarter with moving starts) come first, then the
random problems above. Every plan reports its dual lower bound and relative gap; the table
gives the certified share (gap < 1e-9) and the gap quantiles, with the default dual bound and
with ``bound_method="split"`` (planned again for the problems with a dual gap). IPOPT's
planning time (cold start) is measured in the same run, problem by problem. A last row plans
``--batch`` campaign problems in one vectorised call (problems per second).

Run: ``python benchmarks/min_energy.py [--problems 1000] [--ipopt-problems 1000]
[--campaign 200] [--batch 10000] [--model-problems 30] [--seed 0] [--out FILE]``
(``make bench`` runs every benchmark; ``CHAINEDFORM_BENCH_QUICK=1`` uses 100 problems,
5 per model).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np
from _common_models import paper_boundary_states

import chainedform as cf
from chainedform.errors import SolverError

PAPER_IPOPT = 3.869  # the published IPOPT optimum (N = 400, zero guess)
QUANTILES = [0.5, 0.75, 0.9, 0.99, 1.0]

DOCS = Path(__file__).resolve().parents[1] / "docs" / "min_energy.md"
BEGIN, END = "<!-- benchmark table: begin -->", "<!-- benchmark table: end -->"


def write_docs(page: Path, table: str) -> None:
    """Replace the text between the benchmark markers of ``page`` by ``table``."""
    text = page.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{page} lacks the markers {BEGIN!r} and {END!r}")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    page.write_text(f"{head}{BEGIN}\n{table}\n{END}{tail}")


def make_problems(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Seeded random problems ``(start (6,), goal (6,), T)``."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        z0, zf = paper_boundary_states(rng, i)
        out.append((z0, zf, float(rng.uniform(2.0, 6.0))))
    return out


def _ipopt(z0: np.ndarray, zf: np.ndarray, T: float, warm: cf.Plan | None) -> float:
    return _ipopt_timed(z0, zf, T, warm)[0]


def _ipopt_timed(
    z0: np.ndarray, zf: np.ndarray, T: float, warm: cf.Plan | None
) -> tuple[float, float]:
    """IPOPT's energy (inf on failure) and its planning time in s."""
    t0 = time.perf_counter()
    try:
        p = cf.plan(z0, zf, method="ocp", total_duration=T, n_intervals=400, warm_start=warm)
    except SolverError:
        return float("inf"), time.perf_counter() - t0
    return float(p.energy()), time.perf_counter() - t0


def campaign_problems(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The comparison campaign's problems (the paper's example first)."""
    from chainedform.compare import make_problems as campaign

    return [(p.start, p.goal, p.duration) for p in campaign(n, seed=seed)]


def batch_rate(n: int, seed: int) -> tuple[float, float]:
    """Problems per second of one batch call on ``n`` campaign problems, and the largest
    relative energy difference to the scalar plans of the first 20."""
    probs = campaign_problems(n, seed + 1)[1:]
    z0 = np.array([p[0] for p in probs])
    zf = np.array([p[1] for p in probs])
    t0 = time.perf_counter()
    batch = cf.plan(z0, zf, method="min_energy")
    dt = time.perf_counter() - t0
    diff = max(
        abs(batch[i].meta["energy"] / cf.plan(z0[i], zf[i], method="min_energy").meta["energy"] - 1)
        for i in range(min(20, len(probs)))
    )
    return len(probs) / dt, diff


def split_bounds(
    problems: list[tuple[np.ndarray, np.ndarray, float]], plans: list[cf.Plan | None]
) -> tuple[np.ndarray, np.ndarray, float]:
    """Gaps with ``bound_method="split"`` (every solved problem; those certified by the dual
    keep their gap), its planning times (ms) on the problems with a dual gap, and the largest
    relative energy difference to the default plans."""
    gaps, times, diff = [], [], 0.0
    for (z0, zf, T), p in zip(problems, plans, strict=True):
        if p is None:
            continue
        if p.meta["gap"] < 1e-9:
            gaps.append(p.meta["gap"])
            continue
        t0 = time.perf_counter()
        q = cf.plan(z0, zf, method="min_energy", total_duration=T, bound_method="split")
        times.append(1e3 * (time.perf_counter() - t0))
        gaps.append(q.meta["gap"])
        diff = max(diff, abs(q.meta["energy"] / p.meta["energy"] - 1.0))
    return np.array(gaps), np.array(times), diff


def model_rows(n_problems: int, seed: int) -> list[str]:
    """The per-model table (every declared model of orders 1-3, lengths 3-6)."""
    rows = [
        "| model | problems | median / p95 time | certified | failures | max end error |",
        "|---|---|---|---|---|---|",
    ]
    caps = cf.get_method("min_energy").capabilities
    for k in (1, 2, 3):
        for n in (3, 4, 5, 6):
            model = cf.ChainedForm(k, n)
            if model not in caps.models:
                continue
            rng = np.random.default_rng(seed + 10 * k + n)
            times, errors, certified, failed = [], [], 0, 0
            for i in range(n_problems):
                start = model.state(rng.uniform(-1.0, 1.0, n))
                if k > 1 and i % 2:
                    start = rng.uniform(-0.5, 0.5, model.n_states)
                goal = model.state(rng.uniform(-1.0, 1.0, n))
                t0 = time.perf_counter()
                try:
                    p = cf.plan(start, goal, model=model, method="min_energy")
                except SolverError:
                    failed += 1
                    continue
                finally:
                    times.append(time.perf_counter() - t0)
                certified += bool(p.meta["certified"])
                errors.append(float(np.max(np.abs(p.final_state - goal))))
            ms = np.array(times) * 1e3
            rows.append(
                f"| ({k}, {n}) | {n_problems} | {np.median(ms):.2f} / "
                f"{np.percentile(ms, 95):.2f} ms | {certified} | {failed} | "
                f"{max(errors, default=float('nan')):.1e} |"
            )
    return rows


def main() -> None:
    quick = os.environ.get("CHAINEDFORM_BENCH_QUICK") == "1"
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=100 if quick else 1000)
    parser.add_argument("--ipopt-problems", type=int, default=100 if quick else 1000)
    parser.add_argument("--model-problems", type=int, default=5 if quick else 30)
    parser.add_argument("--campaign", type=int, default=50 if quick else 200)
    parser.add_argument("--batch", type=int, default=1000 if quick else 10000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    parser.add_argument(
        "--docs",
        type=Path,
        default=None if quick else DOCS,
        help="replace the table between the benchmark markers of this page "
        "(default docs/min_energy.md; not in quick mode)",
    )
    args = parser.parse_args()

    problems = campaign_problems(args.campaign, args.seed) + make_problems(args.problems, args.seed)
    cf.plan((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), method="min_energy")  # warm the caches
    times, plans, failures = [], [], []
    for z0, zf, T in problems:
        t0 = time.perf_counter()
        try:
            p = cf.plan(z0, zf, method="min_energy", total_duration=T)
        except SolverError as exc:
            failures.append(str(exc))
            p = None
        times.append(time.perf_counter() - t0)
        plans.append(p)
    end_errors = [
        float(np.max(np.abs(p.final_state - zf)))
        for p, (_, zf, _) in zip(plans, problems, strict=True)
        if p is not None
    ]
    sim_errors = [cf.simulate(p).final_error or 0.0 for p in plans[:50] if p is not None]

    paper = cf.plan((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), method="min_energy", total_duration=4.0)
    paper_cold = _ipopt(np.array([3.0, 0.5, 1, 0, 0, 0]), np.zeros(6), 4.0, None)
    paper_warm = _ipopt(np.array([3.0, 0.5, 1, 0, 0, 0]), np.zeros(6), 4.0, paper)
    paper_ref = min(paper_cold, paper_warm)

    ratios, cold_ratios, ipopt_times = [], [], []
    n_ipopt = min(args.ipopt_problems, len(problems))
    t_ipopt = time.perf_counter()
    for k in range(n_ipopt):
        z0, zf, T = problems[k]
        p = plans[k]
        cold, t_cold = _ipopt_timed(z0, zf, T, None)
        ipopt_times.append(t_cold)
        warm = _ipopt(z0, zf, T, p) if p is not None else float("inf")
        ref = min(cold, warm)
        if p is not None and np.isfinite(ref):
            ratios.append(p.energy() / ref)
            cold_ratios.append(p.energy() / cold)
        if (k + 1) % 100 == 0:
            print(f"  IPOPT reference: {k + 1}/{n_ipopt} ({time.perf_counter() - t_ipopt:.0f} s)")
    r = np.array(ratios)
    ms = np.array(times) * 1e3
    stage = np.array([p.meta["search_stage"] if p is not None else 0 for p in plans])
    certified = np.array([bool(p is not None and p.meta["certified"]) for p in plans])

    def _times(sel: np.ndarray) -> str:
        if not np.any(sel):
            return "n/a"
        return f"{statistics.median(ms[sel]):.2f} ms / {np.percentile(ms[sel], 95):.2f} ms"

    n_starts = np.array([p.meta["n_starts"] if p is not None else 0 for p in plans])
    n_coef = np.array([p.meta["n_coefficients"] if p is not None else 0 for p in plans])

    def _starts(sel: np.ndarray) -> str:
        return f"{statistics.median(n_starts[sel]):.0f}" if np.any(sel) else "n/a"

    within = float(np.mean(r <= 1.01)) if r.size else float("nan")
    within_tight = float(np.mean(r <= 1.001)) if r.size else float("nan")
    gaps = np.array([p.meta["gap"] for p in plans if p is not None])
    split_gaps, split_ms, split_diff = split_bounds(problems, plans)
    ipopt_ms = np.array(ipopt_times) * 1e3
    rate, batch_diff = batch_rate(args.batch, args.seed)
    lines = [
        f"# Minimum-energy planner benchmark (seed {args.seed})",
        "",
        f"Machine: {platform.processor() or platform.machine()}, Python "
        f"{platform.python_version()}, numpy {np.__version__}; default basis (K = 8, grown "
        f"to K = 10 on {np.count_nonzero(n_coef > 8)} problems, K = 12 on "
        f"{np.count_nonzero(n_coef > 10)}), IPOPT N = 400.",
        "",
        "| quantity | value | budget |",
        "|---|---|---|",
        f"| paper example energy (min_energy, K = {paper.meta['n_coefficients']}) | "
        f"{paper.energy():.6f} | |",
        f"| paper example energy, IPOPT best of cold/warm | {paper_ref:.6f} "
        f"(cold {paper_cold:.6f}) | |",
        f"| paper example ratio to IPOPT | {paper.energy() / paper_ref:.6f} | <= 1.01 |",
        f"| paper example ratio to the published 3.869 | {paper.energy() / PAPER_IPOPT:.6f} | |",
        f"| random problems with an IPOPT reference | {r.size} of {n_ipopt} | |",
        f"| share with ratio <= 1.01 | {100 * within:.1f} % | >= 99 % |",
        f"| share with ratio <= 1.001 | {100 * within_tight:.1f} % | 100 % |",
        f"| ratio median / max / min | {np.median(r):.6f} / {r.max():.6f} / {r.min():.6f} | |"
        if r.size
        else "| ratio | n/a | |",
        f"| share where cold IPOPT is >1 % worse than min_energy | "
        f"{100 * float(np.mean(np.array(cold_ratios) < 1 / 1.01)):.1f} % | |"
        if cold_ratios
        else "| cold IPOPT | n/a | |",
        f"| planning time median / p95 ({len(ms)} problems) | "
        f"{statistics.median(ms):.2f} ms / {np.percentile(ms, 95):.2f} ms | "
        f"<= 0.5 ms / <= 1.5 ms |",
        f"| solved in stage 1 (certified from the dual-angle starts) | "
        f"{np.count_nonzero(stage == 1)} | |",
        f"| solved in stage 2 (main search) / 3 (fallback start sets) | "
        f"{np.count_nonzero(stage == 2)} / {np.count_nonzero(stage == 3)} | |",
        f"| certified global minimum (H(lam) >= 0), any stage | {np.count_nonzero(certified)} | |",
        f"| starts per problem, median: stage 1 / stage 2 | {_starts(stage == 1)} / "
        f"{_starts(stage >= 2)} | |",
        f"| planning time median / p95, stage 1 | {_times(stage == 1)} | |",
        f"| planning time median / p95, stage 2 | {_times(stage >= 2)} | |",
        f"| IPOPT (cold, N = 400) planning time median / p95 ({ipopt_ms.size} problems) | "
        f"{np.median(ipopt_ms):.1f} ms / {np.percentile(ipopt_ms, 95):.1f} ms | |"
        if ipopt_ms.size
        else "| IPOPT time | n/a | |",
        f"| median time ratio IPOPT / min_energy (same problems) | "
        f"{np.median(ipopt_ms) / statistics.median(ms[:n_ipopt]):.0f} x | |"
        if ipopt_ms.size
        else "| time ratio | n/a | |",
        f"| certified (gap < 1e-9) | {100 * float(np.mean(gaps < 1e-9)):.1f} % | |",
        "| gap quantiles 50 / 75 / 90 / 99 / max % | "
        + " / ".join(f"{100 * q:.2f}" for q in np.quantile(gaps, [0.5, 0.75, 0.9, 0.99, 1.0]))
        + " | |",
        f"| certified with bound_method='split' (gap < 1e-9) | "
        f"{100 * float(np.mean(split_gaps < 1e-9)):.1f} % | |",
        "| relative gap with bound_method='split', the problems with a dual gap, "
        "50 / 75 / 90 / 99 / max | "
        + " / ".join(f"{q:.1e}" for q in np.quantile(split_gaps[split_gaps >= 1e-9], QUANTILES))
        + " | |"
        if np.any(split_gaps >= 1e-9)
        else "| relative gap with bound_method='split' | every problem certified | |",
        f"| planning time with bound_method='split', the {split_ms.size} problems with a dual "
        f"gap, median / p95 | {np.median(split_ms):.1f} ms / {np.percentile(split_ms, 95):.1f} ms "
        f"(the same plans: energies equal to {split_diff:.1e}) | |"
        if split_ms.size
        else "| bound_method='split' | no problem with a dual gap | |",
        f"| batch of {args.batch} campaign problems (one call) | {rate:.0f} problems/s "
        f"(energies equal to the scalar plans to {batch_diff:.1e}) | >= 2000 /s |",
        f"| failures (SolverError) | {len(failures)} | 0 |",
        f"| max end error, closed form | {max(end_errors):.2e} | |",
        f"| max end error, simulated (first {len(sim_errors)}) | {max(sim_errors):.2e} | |",
    ]
    lines_models = ["### Other models", "", *model_rows(args.model_problems, args.seed)]
    text = "\n".join([*lines, "", *lines_models])
    print(text)
    for msg in failures[:5]:
        print("failure:", msg)
    if args.out is not None:
        args.out.write_text(text + "\n")
    if args.docs is not None:
        write_docs(args.docs, "\n".join(lines[1:]).strip() + "\n\n" + "\n".join(lines_models))


if __name__ == "__main__":
    main()
