"""Running the campaign: one task per problem, executed on Dask workers.

Each task plans its problem with every method variant, timing each plan call
inside the worker (``time.perf_counter`` around :func:`chainedform.plan` only),
and re-checks the end state with the independent simulator. A run is

* ``"ok"``: a plan whose simulated end state is within ``end_tolerance`` of the goal;
* ``"unsupported"``: the method refused the problem's start state
  (:class:`~chainedform.errors.NotAtRestError`, e.g. the paper's state switching
  from a moving start);
* ``"failure"``: anything else (an exception, or a plan that misses the goal), with the reason.

The same code path serves a local cluster (the default) and an existing
scheduler given by address.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .._dask import run_on_dask
from ..errors import NotAtRestError
from ..plans import Plan
from ..simulate import simulate
from ._methods import MethodVariant, plan_variant, variant_options
from ._problems import Problem

__all__ = ["RUN_STATUSES", "RunRecord", "run_problem", "run_tasks"]

RUN_STATUSES = ("ok", "unsupported", "failure")

#: Method labels already run once in this process (the first call pays for imports and builds).
_WARMED: set[str] = set()


@dataclass(frozen=True)
class RunRecord:
    """One method on one problem.

    Attributes
    ----------
    problem, kind : int, str
        Problem index and kind (``"paper"``, ``"rest"``, ``"moving"``).
    method : str
        Variant label.
    status : {"ok", "unsupported", "failure"}
    reason : str
        Why a run is not ``"ok"`` (empty otherwise).
    plan_time : float
        Wall time of the plan call in s, measured in the worker (best of the repeats).
    energy : float
        Exact ``integral (u1^2 + u2^2) dt`` of the plan (NaN without a plan).
    duration : float
        Plan duration in s.
    peak_u1, peak_u2 : float
        Exact peak absolute inputs.
    end_error : float
        ``max abs(final_state - goal)`` of the closed-form trajectory.
    sim_end_error : float
        The same from the independent simulator.
    n_segments : int
        Number of segments of the plan.
    """

    problem: int
    kind: str
    method: str
    status: str
    reason: str
    plan_time: float
    energy: float
    duration: float
    peak_u1: float
    peak_u2: float
    end_error: float
    sim_end_error: float
    n_segments: int

    def as_row(self) -> dict[str, Any]:
        """The record as a flat dictionary (CSV row)."""
        return asdict(self)


def _record(problem: Problem, label: str, status: str, reason: str, **values: Any) -> RunRecord:
    nan = math.nan
    base: dict[str, Any] = {
        "plan_time": nan,
        "energy": nan,
        "duration": nan,
        "peak_u1": nan,
        "peak_u2": nan,
        "end_error": nan,
        "sim_end_error": nan,
        "n_segments": 0,
    }
    base.update(values)
    return RunRecord(problem.index, problem.kind, label, status, reason, **base)


def _reason(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}"[:300]


def _run_one(
    problem: Problem, variant: MethodVariant, end_tolerance: float, repeats: int
) -> RunRecord:
    label = variant.label
    try:
        options = variant_options(variant, problem)
        if label not in _WARMED:
            _WARMED.add(label)
            try:
                plan_variant(variant, problem, options)
            except Exception:  # the timed call below reports it
                pass
        best = math.inf
        result: Any = None
        for _ in range(repeats):
            tic = time.perf_counter()
            result = plan_variant(variant, problem, options)
            best = min(best, time.perf_counter() - tic)
    except NotAtRestError as exc:
        return _record(problem, label, "unsupported", _reason(exc))
    except Exception as exc:  # every failure is data in a campaign
        return _record(problem, label, "failure", _reason(exc))
    if not isinstance(result, Plan):
        return _record(problem, label, "failure", f"returned {type(result).__name__}, not a Plan")
    peaks = result.peak_inputs()
    values: dict[str, Any] = {
        "plan_time": best,
        "energy": result.energy(),
        "duration": result.duration,
        "peak_u1": float(peaks[0]),
        "peak_u2": float(peaks[1]),
        "end_error": float(np.max(np.abs(result.final_state - problem.goal))),
        "n_segments": len(result.segments),
    }
    if not result.segments:
        values["sim_end_error"] = values["end_error"]
    else:
        try:
            sim = simulate(result, t_eval=np.array([result.t0, result.t_end]))
            z_end = sim.final_state
        except Exception as exc:
            reason = f"simulation failed: {_reason(exc)}"
            return _record(problem, label, "failure", reason, **values)
        values["sim_end_error"] = float(np.max(np.abs(z_end - problem.goal)))
    if not values["sim_end_error"] <= end_tolerance:
        reason = (
            f"misses the goal: simulated end error {values['sim_end_error']:.3e} "
            f"> {end_tolerance:g}"
        )
        return _record(problem, label, "failure", reason, **values)
    return _record(problem, label, "ok", "", **values)


def run_problem(
    problem: Problem,
    variants: Sequence[MethodVariant],
    end_tolerance: float = 1e-6,
    repeats: int = 1,
) -> list[RunRecord]:
    """Plan one problem with every variant (the task executed by a worker)."""
    return [_run_one(problem, v, end_tolerance, repeats) for v in variants]


def run_tasks(
    problems: Sequence[Problem],
    variants: Sequence[MethodVariant],
    *,
    scheduler: str | None,
    n_workers: int,
    threads_per_worker: int,
    end_tolerance: float,
    repeats: int,
    progress: bool,
) -> tuple[list[RunRecord], str]:
    """Submit one task per problem to Dask; returns the records and a scheduler description."""
    records, where = run_on_dask(
        run_problem,
        [(p,) for p in problems],
        scheduler=scheduler,
        n_workers=n_workers,
        threads_per_worker=threads_per_worker,
        progress=progress,
        desc="compare",
        unit="problem",
        variants=list(variants),
        end_tolerance=end_tolerance,
        repeats=repeats,
    )
    records.sort(key=lambda r: (r.problem, [v.label for v in variants].index(r.method)))
    return records, where
