"""The state-switching family: energy, minimum time, peaks and planning latency.

Run ``python benchmarks/family.py`` (``make bench``); prints the tables and writes
``docs/family_table.md``. Problems: the paper's example and 1,000 random rest-to-rest
problems (seed 2026; xi1, xi3 uniform in [-3, 3], xi2 in [-1, 1]), plus 200 random
moving starts (velocities uniform in [-1, 1]) for the any-start rows, on the paper's
second-order chain; then the chains of order 1 and 3 (length 3).
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import chainedform as cf

PROFILES = ("sinusoid", "min_energy", "bang_bang")
PAPER = ((3.0, 0.5, 1.0), (0.0, 0.0, 0.0))
T = 4.0
BOUNDS = (1.0, 1.0)
N_RANDOM = 1000
N_MOVING = 200
SEED = 2026
OUT = Path(__file__).resolve().parent.parent / "docs" / "family_table.md"


def _paper_equal(start: Any, goal: Any, prof: str, total: float, **kw: Any) -> cf.Plan:
    n = len(cf.plan(start, goal, profile=prof, **kw))
    return cf.plan(start, goal, profile=prof, phase_duration=total / max(n, 1), **kw)


VARIANTS = {
    "paper five steps (equal phases)": lambda s, g, p: _paper_equal(s, g, p, T),
    "paper, c = 1, best split": lambda s, g, p: cf.plan(s, g, profile=p, total_duration=T),
    "paper, best level and split": lambda s, g, p: cf.plan(
        s, g, profile=p, switch_value="optimal", total_duration=T
    ),
    "three phases (levels xi2_0, xi2_f)": lambda s, g, p: cf.plan(
        s, g, profile=p, sequence="three_phase", total_duration=T
    ),
    "four phases (one free level)": lambda s, g, p: cf.plan(
        s, g, profile=p, sequence="four_phase", total_duration=T
    ),
    "two levels free (optimised)": lambda s, g, p: cf.plan(
        s, g, profile=p, sequence="two_level", total_duration=T
    ),
}
TIME_VARIANTS = {
    "paper, c = 1": lambda s, g, p: cf.plan(s, g, profile=p, max_input=BOUNDS),
    "paper, best level": lambda s, g, p: cf.plan(
        s, g, profile=p, max_input=BOUNDS, switch_value="optimal"
    ),
    "four phases": lambda s, g, p: cf.plan(
        s, g, profile=p, max_input=BOUNDS, sequence="four_phase"
    ),
    "two levels free": lambda s, g, p: cf.plan(
        s, g, profile=p, max_input=BOUNDS, sequence="two_level"
    ),
}


def _random_problems(rng: np.random.Generator, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    for _ in range(n):
        a = rng.uniform(-3, 3, 3)
        b = rng.uniform(-3, 3, 3)
        a[1], b[1] = rng.uniform(-1, 1, 2)
        out.append((a, b))
    return out


def _md_table(headers: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _latency(fn: Any, problems: list[Any], repeat: int = 1) -> float:
    """Median wall time per call in microseconds."""
    times = []
    for s, g in problems:
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn(s, g)
        times.append((time.perf_counter() - t0) / repeat)
    return 1e6 * statistics.median(times)


def main() -> int:
    rng = np.random.default_rng(SEED)
    problems = _random_problems(rng, N_RANDOM)
    sections: list[str] = []

    # 1. energy over T = 4 s, paper's example and random problems
    rows = []
    for name, fn in VARIANTS.items():
        row = [name]
        for prof in PROFILES:
            row.append(f"{fn(*PAPER, prof).energy():.4g}")
        for prof in ("sinusoid", "min_energy"):
            ratios = []
            for s, g in problems:
                try:
                    e = fn(s, g, prof).energy()
                except ValueError:
                    continue  # three phases need xi2_0 != xi2_f
                ratios.append(e / _paper_equal(s, g, prof, T).energy())
            row.append(f"{statistics.median(ratios):.3f}")
        rows.append(row)
    sections.append(
        "### Energy `integral (u1^2 + u2^2) dt` for T = 4 s\n\n"
        "Paper's example per profile; random problems: median ratio to the paper's five "
        "steps with equal phases (same profile, same T).\n\n"
        + _md_table(
            [
                "plan",
                *PROFILES,
                "random: median ratio (sinusoid)",
                "random: median ratio (min_energy)",
            ],
            rows,
        )
    )
    best_sin = VARIANTS["two levels free (optimised)"](*PAPER, "sinusoid").energy()
    best_cub = VARIANTS["two levels free (optimised)"](*PAPER, "min_energy").energy()

    # never worse than the paper (energy, same T)
    worse = 0
    for s, g in problems:
        for prof in PROFILES:
            opt = VARIANTS["two levels free (optimised)"](s, g, prof).energy()
            if opt > _paper_equal(s, g, prof, T).energy() * (1 + 1e-9):
                worse += 1

    # 1b. equal phases of 1 s: the levels of least energy for the plan returned
    rows = []
    for name, kw in (
        ("paper, c = 1", {}),
        ("paper, switch_value='optimal'", {"switch_value": "optimal"}),
        ("four phases", {"sequence": "four_phase"}),
        ("two levels", {"sequence": "two_level"}),
    ):
        row = [name]
        for prof in PROFILES:
            plan = cf.plan(*PAPER, profile=prof, phase_duration=1.0, **kw)
            row.append(f"{plan.energy():.4g} ({plan.duration:g} s)")
        rows.append(row)
    sections.append(
        "### Equal phases of 1 s on the paper's example\n\n"
        "Free levels give the plan returned its least energy (more phases can pay: each costs "
        "e D^2 / T^3 with the same T).\n\n" + _md_table(["plan", *PROFILES], rows)
    )

    # 2. minimum time under |u1|, |u2| <= 1
    rows = []
    for name, fn in TIME_VARIANTS.items():
        row = [name]
        for prof in PROFILES:
            row.append(f"{fn(*PAPER, prof).duration:.4f}")
        med = statistics.median(
            fn(s, g, "bang_bang").duration
            / TIME_VARIANTS["paper, c = 1"](s, g, "bang_bang").duration
            for s, g in problems
        )
        row.append(f"{med:.3f}")
        rows.append(row)
    sections.append(
        "### Minimum time (s) under |u1|, |u2| <= 1\n\n"
        "Every phase at its bound-limited minimum duration; random problems: median ratio to "
        "the paper's levels (c = 1), bang-bang profile.\n\n"
        + _md_table(["plan", *PROFILES, "random: median ratio (bang_bang)"], rows)
    )

    # 3. peak inputs over T = 4 s
    rows = []
    for prof in PROFILES:
        paper = _paper_equal(*PAPER, prof, T)
        best = cf.plan(
            *PAPER, profile=prof, sequence="two_level", objective="peak", total_duration=T
        )
        rows.append(
            [
                prof,
                f"{paper.peak_inputs()[0]:.4g}, {paper.peak_inputs()[1]:.4g}",
                f"{best.peak_inputs()[0]:.4g}, {best.peak_inputs()[1]:.4g}",
            ]
        )
    sections.append(
        "### Peak inputs (|u1|, |u2|) on the paper's example, T = 4 s\n\n"
        + _md_table(["profile", "paper five steps", "two levels, objective='peak'"], rows)
    )

    # 4. any start
    moving = []
    for s, g in problems[:N_MOVING]:
        z = np.concatenate([s, rng.uniform(-1, 1, 3)])
        moving.append((z, g))
    ok = 0
    worst = 0.0
    for z, g in moving:
        p = cf.plan(z, g, sequence="two_level", max_input=BOUNDS)
        err = float(np.max(np.abs(p.final_state - np.array([*g, 0, 0, 0]))))
        worst = max(worst, err / (1 + float(np.max(np.abs(p.boundary_states)))))
        ok += int(np.all(p.peak_inputs() <= 1 + 1e-9))

    # 5. other orders
    rows = []
    for order in (1, 2, 3):
        model = cf.ChainedForm(order, 3)
        row = [str(order)]
        for prof in ("sinusoid", "min_energy"):
            paper = _paper_equal(*PAPER, prof, T, model=model)
            best = cf.plan(
                *PAPER, model=model, profile=prof, sequence="two_level", total_duration=T
            )
            row += [f"{paper.energy():.4g}", f"{best.energy():.4g}"]
        fast = cf.plan(
            *PAPER, model=model, profile="bang_bang", sequence="two_level", max_input=BOUNDS
        )
        slow = cf.plan(*PAPER, model=model, profile="bang_bang", max_input=BOUNDS)
        ratios = []
        for s, g in problems[:200]:
            a = cf.plan(s, g, model=model, sequence="two_level", total_duration=T).energy()
            ratios.append(a / _paper_equal(s, g, "sinusoid", T, model=model).energy())
        row += [f"{slow.duration:.4f}", f"{fast.duration:.4f}", f"{statistics.median(ratios):.3f}"]
        rows.append(row)
    sections.append(
        "### Chains of order k (length 3), paper's example\n\n"
        "Energy for T = 4 s (paper's five steps with equal phases, and two levels with the "
        "best split), minimum time under |u1|, |u2| <= 1 (bang-bang), and the median energy "
        "ratio two levels / paper on 200 random problems (sinusoid).\n\n"
        + _md_table(
            [
                "order k",
                "paper (sinusoid)",
                "two levels (sinusoid)",
                "paper (min_energy)",
                "two levels (min_energy)",
                "min. time, paper [s]",
                "min. time, two levels [s]",
                "random: median ratio",
            ],
            rows,
        )
    )

    # 6. latency
    lat_problems = problems[:300]
    lat_rows = [
        ["paper five steps (default)", _latency(lambda s, g: cf.plan(s, g), lat_problems, 3)],
        [
            "three phases, energy, T = 4",
            _latency(
                lambda s, g: cf.plan(s, g, sequence="three_phase", total_duration=T), lat_problems
            ),
        ],
        [
            "two levels, energy, T = 4",
            _latency(
                lambda s, g: cf.plan(s, g, sequence="two_level", total_duration=T), lat_problems
            ),
        ],
        [
            "two levels, peak, T = 4",
            _latency(
                lambda s, g: cf.plan(
                    s, g, sequence="two_level", objective="peak", total_duration=T
                ),
                lat_problems,
            ),
        ],
        [
            "two levels, time, bounds (1, 1)",
            _latency(
                lambda s, g: cf.plan(s, g, sequence="two_level", max_input=BOUNDS), lat_problems
            ),
        ],
        [
            "two levels, time, bounds and max_abs_xi2 = 1.5",
            _latency(
                lambda s, g: cf.plan(s, g, sequence="two_level", max_input=BOUNDS, max_abs_xi2=1.5),
                lat_problems,
            ),
        ],
        [
            "any start, time, bounds (1, 1)",
            _latency(
                lambda z, g: cf.plan(z, g, sequence="two_level", max_input=BOUNDS), moving[:100]
            ),
        ],
        [
            "any start, energy, T = 8",
            _latency(
                lambda z, g: cf.plan(z, g, sequence="two_level", total_duration=8.0), moving[:30]
            ),
        ],
        *(
            [
                f"order {k}: {name}",
                _latency(
                    lambda s, g, k=k, kw=kw: cf.plan(s, g, model=cf.ChainedForm(k, 3), **kw),
                    lat_problems,
                ),
            ]
            for k in (1, 3)
            for name, kw in (
                ("paper five steps", {}),
                ("two levels, energy, T = 4", {"sequence": "two_level", "total_duration": T}),
                ("two levels, time, bounds (1, 1)", {"sequence": "two_level", "max_input": BOUNDS}),
            )
        ),
    ]
    sections.append(
        "### Planning latency (median per plan, this machine)\n\n"
        + _md_table(["planner call", "median [us]"], [[r[0], f"{r[1]:.0f}"] for r in lat_rows])
    )

    checks = [
        f"optimised energy on the paper's example: {best_cub:.4f} (min_energy; budget <= 11) and "
        f"{best_sin:.4f} (sinusoid; budget <= 17)",
        f"two levels never worse than the paper's five steps (energy, T = 4, "
        f"{N_RANDOM} problems x 3 profiles): {worse} exceptions",
        f"any start ({N_MOVING} random moving starts, time-optimal under (1, 1)): "
        f"{ok}/{N_MOVING} within the bounds, worst closed-form end error {worst:.1e} (relative)",
        f"planning latency (scalar): paper default {lat_rows[0][1]:.0f} us, "
        f"two levels {lat_rows[2][1]:.0f} us (energy) / {lat_rows[3][1]:.0f} us (peak) / "
        f"{lat_rows[4][1]:.0f} us (time); orders 1 and 3, paper default "
        f"{lat_rows[8][1]:.0f} / {lat_rows[11][1]:.0f} us (budget <= 100 us)",
    ]
    text = (
        "<!-- generated by benchmarks/family.py (make bench); do not edit by hand -->\n"
        "## State-switching family benchmark\n\n"
        f"Paper's example: (3, 0.5, 1) -> (0, 0, 0). Random problems: {N_RANDOM}, seed {SEED}.\n"
        f"Python {sys.version.split()[0]}, numpy {np.__version__}.\n\n"
        + "\n\n".join(sections)
        + "\n\n### Checks\n\n"
        + "\n".join(f"- {c}" for c in checks)
        + "\n"
    )
    OUT.write_text(text, encoding="utf-8")
    print(text)
    print(f"written to {OUT}")
    return 0 if best_cub <= 11 and best_sin <= 17 and worse == 0 and math.isfinite(worst) else 1


if __name__ == "__main__":
    raise SystemExit(main())
