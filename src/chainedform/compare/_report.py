"""Campaign results: energy ratios, per-method summaries, Markdown and CSV."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ._problems import Problem
from ._runner import RunRecord

__all__ = ["CampaignResult", "MethodSummary"]

#: A run counts as "near-optimal" within this factor of the best energy found for its problem.
NEAR_OPTIMAL = 1.01


@dataclass(frozen=True)
class MethodSummary:
    """Figures of one method over the campaign (times in s; ratios to the best per problem).

    ``attempted`` counts every problem, ``unsupported`` the refused starts,
    ``failures`` errors and missed goals; statistics are over the ``ok`` runs.
    """

    method: str
    attempted: int
    ok: int
    unsupported: int
    failures: int
    time_median: float
    time_p95: float
    ratio_median: float
    ratio_p95: float
    ratio_max: float
    near_optimal: float
    peak_u1_median: float
    peak_u2_median: float
    sim_end_error_max: float
    paper_energy: float


def _stat(values: Sequence[float], q: float) -> float:
    arr = np.asarray([v for v in values if math.isfinite(v)], dtype=np.float64)
    return float(np.quantile(arr, q)) if arr.size else math.nan


@dataclass(frozen=True, eq=False)
class CampaignResult:
    """Everything a campaign produced.

    Attributes
    ----------
    problems : tuple of Problem
    methods : tuple of str
        Variant labels in the order given.
    records : tuple of RunRecord
        One per (problem, method), sorted by problem then method.
    settings : dict
        Seed, sizes, scheduler, versions: what reproduces the campaign.
    """

    problems: tuple[Problem, ...]
    methods: tuple[str, ...]
    records: tuple[RunRecord, ...]
    settings: dict[str, Any] = field(default_factory=dict)

    def _comparable(self, r: RunRecord) -> bool:
        """An ``ok`` run that planned over its problem's duration (energies over other
        durations, such as the shortest motions, are not comparable)."""
        if r.status != "ok":
            return False
        duration = self._durations[r.problem]
        return abs(r.duration - duration) <= 1e-9 * max(1.0, abs(duration))

    @cached_property
    def _durations(self) -> dict[int, float]:
        return {p.index: p.duration for p in self.problems}

    def best_energy(self) -> dict[int, float]:
        """Lowest energy per problem index of the ``ok`` runs over the problem's duration
        (NaN when none succeeded)."""
        best: dict[int, float] = {p.index: math.inf for p in self.problems}
        for r in self.records:
            if self._comparable(r):
                best[r.problem] = min(best[r.problem], r.energy)
        return {k: (v if math.isfinite(v) else math.nan) for k, v in best.items()}

    def energy_ratios(self) -> dict[str, np.ndarray]:
        """Per method, ``energy / best energy`` of its ``ok`` runs over the problem's
        duration, shape ``(n,)`` (empty for methods that choose their own duration)."""
        best = self.best_energy()
        out: dict[str, list[float]] = {m: [] for m in self.methods}
        for r in self.records:
            if self._comparable(r) and best[r.problem] > 0:
                out[r.method].append(r.energy / best[r.problem])
        return {m: np.asarray(v, dtype=np.float64) for m, v in out.items()}

    def summaries(self) -> list[MethodSummary]:
        """One :class:`MethodSummary` per method, in :attr:`methods` order."""
        ratios = self.energy_ratios()
        out = []
        for m in self.methods:
            runs = [r for r in self.records if r.method == m]
            ok = [r for r in runs if r.status == "ok"]
            paper = [r.energy for r in ok if r.kind == "paper"]
            rat = ratios[m]
            out.append(
                MethodSummary(
                    method=m,
                    attempted=len(runs),
                    ok=len(ok),
                    unsupported=sum(r.status == "unsupported" for r in runs),
                    failures=sum(r.status == "failure" for r in runs),
                    time_median=_stat([r.plan_time for r in ok], 0.5),
                    time_p95=_stat([r.plan_time for r in ok], 0.95),
                    ratio_median=_stat(list(rat), 0.5),
                    ratio_p95=_stat(list(rat), 0.95),
                    ratio_max=_stat(list(rat), 1.0),
                    near_optimal=float(np.mean(rat <= NEAR_OPTIMAL)) if rat.size else math.nan,
                    peak_u1_median=_stat([r.peak_u1 for r in ok], 0.5),
                    peak_u2_median=_stat([r.peak_u2 for r in ok], 0.5),
                    sim_end_error_max=_stat([r.sim_end_error for r in ok], 1.0),
                    paper_energy=paper[0] if paper else math.nan,
                )
            )
        return out

    def failure_reasons(self, limit: int = 5) -> dict[str, list[tuple[str, int]]]:
        """Per method, the most frequent failure reasons with their counts."""
        out: dict[str, dict[str, int]] = {m: {} for m in self.methods}
        for r in self.records:
            if r.status == "failure":
                out[r.method][r.reason] = out[r.method].get(r.reason, 0) + 1
        return {m: sorted(c.items(), key=lambda kv: -kv[1])[:limit] for m, c in out.items() if c}

    # ------------------------------------------------------------------ output
    def to_markdown(self) -> str:
        """The summary table (and failure reasons) as GitHub Markdown."""
        head = (
            "| method | ok / attempted | unsupported | failures | time median [ms] | "
            "time p95 [ms] | energy ratio median | p95 | max | within 1.01x | "
            "peak abs(u1) median | peak abs(u2) median | max sim. end error | paper energy |"
        )
        lines = [head, "|" + "---|" * 14]
        for s in self.summaries():
            lines.append(
                f"| {s.method} | {s.ok} / {s.attempted} | {s.unsupported} | {s.failures} | "
                f"{_g(1e3 * s.time_median)} | {_g(1e3 * s.time_p95)} | {_g(s.ratio_median)} | "
                f"{_g(s.ratio_p95)} | {_g(s.ratio_max)} | {_pct(s.near_optimal)} | "
                f"{_g(s.peak_u1_median)} | {_g(s.peak_u2_median)} | "
                f"{_e(s.sim_end_error_max)} | {_g(s.paper_energy)} |"
            )
        reasons = self.failure_reasons()
        if reasons:
            lines += ["", "Failure reasons (most frequent first):", ""]
            for m, items in reasons.items():
                for text, count in items:
                    lines.append(f"- {m} ({count}x): {text}")
        return "\n".join(lines)

    def write_csv(self, path: str | os.PathLike[str]) -> Path:
        """Every run, one row each, with its energy ratio; returns the path."""
        path = Path(path)
        best = self.best_energy()
        by_index = {p.index: p for p in self.problems}
        names = [f.name for f in fields(RunRecord)]
        extra = ["energy_ratio", "problem_duration", "start", "goal"]
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=names + extra)
            writer.writeheader()
            for r in self.records:
                row = r.as_row()
                b = best[r.problem]
                row["energy_ratio"] = r.energy / b if self._comparable(r) and b > 0 else math.nan
                p = by_index[r.problem]
                row["problem_duration"] = p.duration
                row["start"] = " ".join(repr(float(v)) for v in p.start)
                row["goal"] = " ".join(repr(float(v)) for v in p.goal)
                writer.writerow(
                    {k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()}
                )
        return path

    def write(self, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
        """Write ``summary.md``, ``runs.csv``, ``energy_ratio.png`` and ``time_vs_ratio.png``."""
        from matplotlib.figure import Figure

        from ._plots import plot_energy_ratios, plot_time_vs_ratio

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {"summary": out / "summary.md", "runs": out / "runs.csv"}
        paths["summary"].write_text(self.describe() + "\n\n" + self.to_markdown() + "\n")
        self.write_csv(paths["runs"])
        for key, fn in (
            ("energy_ratio", plot_energy_ratios),
            ("time_vs_ratio", plot_time_vs_ratio),
        ):
            fig = Figure(figsize=(7, 4.5), layout="constrained")
            fn(self, ax=fig.add_subplot())
            paths[key] = out / f"{key}.png"
            fig.savefig(paths[key], dpi=120)
        return paths

    def describe(self) -> str:
        """One paragraph: problem counts and settings."""
        kinds = {k: sum(p.kind == k for p in self.problems) for k in ("paper", "rest", "moving")}
        s = self.settings
        return (
            f"{len(self.problems)} problems ({kinds['paper']} paper example, {kinds['rest']} "
            f"rest-to-rest, {kinds['moving']} from moving starts), seed {s.get('seed', '?')}, "
            f"duration {s.get('duration', '?')} s, {len(self.methods)} methods, run on "
            f"{s.get('scheduler', '?')}; energy ratio = energy / lowest energy found for the "
            f"problem; a run is ok when the simulated end error is at most "
            f"{s.get('end_tolerance', '?')}; times are per plan call, measured in the worker."
        )


def _g(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.4g}"


def _e(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.1e}"


def _pct(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{100 * v:.1f}%"
