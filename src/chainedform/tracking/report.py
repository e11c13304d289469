"""Results of the robustness campaign: per-controller summaries, Markdown, CSV, figures."""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .campaign import CONTROLLERS, RunRecord, Scenario

__all__ = ["RobustnessResult", "Summary"]


def _quantile(values: Sequence[float], q: float) -> float:
    arr = np.asarray([v for v in values if math.isfinite(v)], dtype=np.float64)
    return float(np.quantile(arr, q)) if arr.size else math.nan


@dataclass(frozen=True)
class Summary:
    """One controller on one scenario over the campaign (statistics over runs that did
    not fail; errors in vehicle units, the largest state component).

    ``peak_ratio_*`` is the larger of the two inputs' peak over the open-loop plan's
    peak; ``converged`` the share of runs ending within the replanning tolerance.
    """

    vehicle: str
    method: str
    controller: str
    runs: int
    failures: int
    end_median: float
    end_p95: float
    position_median: float
    angle_median: float
    velocity_median: float
    peak_ratio_median: float
    peak_ratio_p95: float
    converged: float
    replans_median: float


@dataclass(frozen=True, eq=False)
class RobustnessResult:
    """Everything a campaign produced.

    Attributes
    ----------
    scenarios : tuple of Scenario
    records : tuple of RunRecord
        One per (scenario, controller, run).
    settings : dict
        Runs, seed, uncertainty, weights, replanning, scheduler, versions.
    """

    scenarios: tuple[Scenario, ...]
    records: tuple[RunRecord, ...]
    settings: dict[str, Any] = field(default_factory=dict)

    def runs_of(self, scenario: Scenario, controller: str) -> list[RunRecord]:
        """Records of one controller on one scenario."""
        return [
            r
            for r in self.records
            if r.vehicle == scenario.vehicle
            and r.method == scenario.method
            and r.controller == controller
        ]

    def summaries(self) -> list[Summary]:
        """One :class:`Summary` per scenario and controller, in table order."""
        tol = float(self.settings.get("replanning", {}).get("tolerance", math.nan))
        out = []
        for s in self.scenarios:
            for c in CONTROLLERS:
                runs = self.runs_of(s, c)
                ok = [r for r in runs if r.status == "ok"]
                peaks = [max(r.peak_ratio_1, r.peak_ratio_2) for r in ok]
                conv = [r.end_error <= tol for r in ok]
                out.append(
                    Summary(
                        vehicle=s.vehicle,
                        method=s.method,
                        controller=c,
                        runs=len(runs),
                        failures=len(runs) - len(ok),
                        end_median=_quantile([r.end_error for r in ok], 0.5),
                        end_p95=_quantile([r.end_error for r in ok], 0.95),
                        position_median=_quantile([r.position_error for r in ok], 0.5),
                        angle_median=_quantile([r.angle_error for r in ok], 0.5),
                        velocity_median=_quantile([r.velocity_error for r in ok], 0.5),
                        peak_ratio_median=_quantile(peaks, 0.5),
                        peak_ratio_p95=_quantile(peaks, 0.95),
                        converged=float(np.mean(conv)) if conv else math.nan,
                        replans_median=_quantile([float(r.n_replans) for r in ok], 0.5),
                    )
                )
        return out

    def improvement(self) -> dict[str, float]:
        """Per scenario label: open-loop median end error over the TV-LQR + replanning one."""
        table = {(x.vehicle, x.method, x.controller): x for x in self.summaries()}
        out = {}
        for s in self.scenarios:
            ol = table[(s.vehicle, s.method, CONTROLLERS[0])].end_median
            cl = table[(s.vehicle, s.method, CONTROLLERS[3])].end_median
            out[s.label] = ol / cl if cl > 0 else math.inf
        return out

    def to_markdown(self) -> str:
        """The summary table in Markdown."""
        head = (
            "| vehicle | planner | controller | runs | failures | median end error | "
            "p95 end error | median position [m] | median angle [rad] | median velocity | "
            "peak input / open loop (median, p95) | within tolerance | median replans |"
        )
        rule = "|" + "---|" * 13
        lines = [head, rule]
        for x in self.summaries():
            lines.append(
                f"| {x.vehicle} | {x.method} | {x.controller} | {x.runs} | {x.failures} | "
                f"{_g(x.end_median)} | {_g(x.end_p95)} | {_g(x.position_median)} | "
                f"{_g(x.angle_median)} | {_g(x.velocity_median)} | "
                f"{x.peak_ratio_median:.3f}, {x.peak_ratio_p95:.3f} | "
                f"{_pct(x.converged) if 'replanning' in x.controller else '-'} | "
                f"{x.replans_median:.0f} |"
            )
        return "\n".join(lines)

    @classmethod
    def load(cls, out_dir: str | os.PathLike[str]) -> RobustnessResult:
        """Read back what :meth:`write` wrote (``runs.csv`` and ``settings.json``)."""
        folder = Path(out_dir)
        settings = json.loads((folder / "settings.json").read_text(encoding="utf-8"))
        scenarios = tuple(
            Scenario(
                d["vehicle"],
                d["method"],
                tuple(d["start"]),
                tuple(d["goal"]),
                dict(d.get("options", {})),
                d.get("force_scale"),
            )
            for d in settings.get("scenarios", [])
        )
        kinds = {f.name: f.type for f in fields(RunRecord)}
        records = []
        with (folder / "runs.csv").open(newline="", encoding="utf-8") as handle:
            for row in csv.DictReader(handle):
                values: dict[str, Any] = {}
                for name, text in row.items():
                    kind = kinds[name]
                    values[name] = int(text) if kind == "int" else (
                        float(text) if kind == "float" else text
                    )  # fmt: skip
                records.append(RunRecord(**values))
        return cls(scenarios, tuple(records), settings)

    def write(self, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
        """Write ``summary.md``, ``runs.csv``, ``settings.json`` and the end-error figure."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {"summary": out / "summary.md", "runs": out / "runs.csv"}
        paths["summary"].write_text(self.to_markdown() + "\n", encoding="utf-8")
        with paths["runs"].open("w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, [f.name for f in fields(RunRecord)])
            writer.writeheader()
            for r in self.records:
                writer.writerow(r.as_row())
        paths["settings"] = out / "settings.json"
        paths["settings"].write_text(
            json.dumps(self.settings, indent=2, default=str) + "\n", encoding="utf-8"
        )
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from .plotting import plot_end_errors

        art = plot_end_errors(self)
        paths["end_errors"] = out / "end_errors.png"
        art["figure"].savefig(paths["end_errors"], dpi=110)
        plt.close(art["figure"])
        return paths


def _g(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{value:.2e}"


def _pct(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{100.0 * value:.0f} %"
