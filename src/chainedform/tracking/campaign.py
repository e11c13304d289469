"""The robustness campaign: every planner and vehicle under sampled model errors, on Dask.

For each :class:`Scenario` (a vehicle, a planner and a rest-to-rest problem) the
campaign draws ``n_runs`` seeded perturbations (:class:`Uncertainty`: every
listed vehicle parameter scaled by a factor uniform in ``1 +- spread``, a
constant disturbance of a given fraction of the planned peak of the first input
in a random direction of the plane, optionally random forces and measurement
noise) and executes the plan under four controllers:

* ``open loop``: the planned inputs;
* ``TV-LQR``: time-varying LQR tracking of the plan;
* ``replanning``: open loop, replanning from the measured state at each plan's end;
* ``TV-LQR + replanning``: both.

Replanning happens only at the ends of plans, so the first two are the first
plans of the last two (same perturbation, same seed): two simulations per run.
Each record holds the end error (largest state component, vehicle units), the
position, angle and velocity errors, the peak inputs against the open-loop plan's
peaks, the replans and why the run stopped. A run fails when the plant leaves the
chart, the integration or a replan fails, or anything raises.

Runs on Dask like :mod:`chainedform.compare`: a local cluster by default or an
existing scheduler by address, one task per chunk of runs of a scenario.
"""

from __future__ import annotations

import math
import platform
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .._dask import run_on_dask
from ..plans import Plan
from ..vehicles.registry import get_vehicle
from .closed_loop import ClosedLoopResult, simulate_closed_loop
from .controller import TVLQR, Controller, ControllerDesign, OpenLoop
from .reference import Reference
from .replan import Replanning
from .scenarios import (
    CONTROLLERS,
    FAILED_STOPS,
    UNCERTAIN_PARAMETERS,
    RunRecord,
    Scenario,
    Uncertainty,
    default_scenarios,
    sample_perturbation,
)

__all__ = [
    "CONTROLLERS",
    "FAILED_STOPS",
    "UNCERTAIN_PARAMETERS",
    "RunRecord",
    "Scenario",
    "Uncertainty",
    "default_scenarios",
    "run_robustness",
    "run_scenario",
    "sample_perturbation",
]


@dataclass(frozen=True, eq=False)
class _Reuse:
    """A design that returns a prebuilt controller for the nominal plan (the gains of
    the first plan are the same in every run of a scenario)."""

    design: ControllerDesign
    plan: Plan
    controller: Controller

    def build(self, reference: Reference) -> Controller:
        first = self.controller.reference
        if reference.plan is self.plan and reference.offset == first.offset:
            return self.controller
        return self.design.build(reference)


def _errors(result: ClosedLoopResult, upto: int) -> tuple[float, float, float, float]:
    """End, position, angle and velocity errors of the state at output index ``upto``."""
    x, goal = result.states[upto], result.goal
    d = x - goal
    vel = float(np.max(np.abs(d[3:]))) if result.model.order >= 2 else 0.0
    return float(np.max(np.abs(d))), float(math.hypot(d[0], d[1])), float(abs(d[2])), vel


def _records(
    scenario: Scenario,
    run: int,
    labels: tuple[str, str],
    result: ClosedLoopResult,
    peaks: np.ndarray,
    wall: float,
) -> list[RunRecord]:
    """The record of the first plan alone and of the whole supervised run."""
    t1 = result.references[0].t_end
    first = int(np.searchsorted(result.t, t1, side="right")) - 1
    reached = result.t[first] >= t1 - 1e-9 * max(1.0, t1)
    out = []
    for label, whole in ((labels[0], False), (labels[1], True)):
        if whole:
            upto, stop = result.t.size - 1, result.stop_reason
            failed = stop in FAILED_STOPS
        else:
            upto, stop = first, ("finished" if reached else result.stop_reason)
            failed = not reached
        errors = (math.nan,) * 4 if failed else _errors(result, upto)
        applied = np.max(np.abs(result.inputs[: upto + 1]), axis=0) / peaks
        out.append(
            RunRecord(
                vehicle=scenario.vehicle,
                method=scenario.method,
                controller=label,
                run=run,
                status="failure" if failed else "ok",
                reason=result.message if (failed or whole) else "",
                stop_reason=stop,
                end_error=errors[0],
                position_error=errors[1],
                angle_error=errors[2],
                velocity_error=errors[3],
                peak_ratio_1=float(applied[0]),
                peak_ratio_2=float(applied[1]),
                n_replans=result.n_replans if whole else 0,
                duration=float(result.t[upto] - result.t[0]),
                wall_time=wall,
            )
        )
    return out


def _failed(scenario: Scenario, run: int, labels: Sequence[str], why: str) -> list[RunRecord]:
    nan = math.nan
    return [
        RunRecord(
            scenario.vehicle,
            scenario.method,
            label,
            run,
            "failure",
            why,
            "error",
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            0,
            nan,
            nan,
        )
        for label in labels
    ]


def run_scenario(
    scenario: Scenario,
    runs: Sequence[int],
    *,
    seed: int,
    uncertainty: Uncertainty,
    tracking: TVLQR,
    replanning: Replanning,
    rtol: float = 1e-7,
    atol: float = 1e-9,
) -> list[RunRecord]:
    """Execute the given runs of one scenario with the four controllers (a Dask task).

    Run ``i`` of scenario ``s`` draws its perturbation and noise from
    ``SeedSequence([seed, i])`` after the scenario's label, so results do not depend
    on how runs are chunked or scheduled.
    """
    try:
        trajectory = scenario.trajectory()
        peaks = np.maximum(trajectory.peak_inputs(), 1e-300)
        nominal = tracking.build(Reference.of(trajectory))
    except Exception as exc:  # the whole scenario fails; every run says why
        why = f"planning failed: {type(exc).__name__}: {' '.join(str(exc).split())}"[:300]
        return [r for i in runs for r in _failed(scenario, i, CONTROLLERS, why)]
    reuse = _Reuse(tracking, trajectory.plan, nominal)
    key = [int(b) for b in scenario.label.encode()]
    out: list[RunRecord] = []
    for i in runs:
        sequence = np.random.SeedSequence([seed, *key, int(i)])
        rng = np.random.default_rng(sequence)
        perturbation = sample_perturbation(trajectory, uncertainty, rng, scenario.force_scale)
        sim_seed = int(rng.integers(2**31))
        for labels, design in (
            ((CONTROLLERS[0], CONTROLLERS[2]), OpenLoop()),
            ((CONTROLLERS[1], CONTROLLERS[3]), reuse),
        ):
            tic = time.perf_counter()
            try:
                result = simulate_closed_loop(
                    trajectory,
                    design,
                    perturbation=perturbation,
                    replanning=replanning,
                    sample_time=uncertainty.sample_time,
                    seed=sim_seed,
                    rtol=rtol,
                    atol=atol,
                )
            except Exception as exc:  # every failure is data in a campaign
                why = f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:300]
                out.extend(_failed(scenario, i, labels, why))
                continue
            out.extend(_records(scenario, i, labels, result, peaks, time.perf_counter() - tic))
    return out


def run_robustness(
    scenarios: Sequence[Scenario] | None = None,
    *,
    n_runs: int = 200,
    seed: int = 0,
    uncertainty: Uncertainty | None = None,
    tracking: TVLQR | None = None,
    replanning: Replanning | None = None,
    scheduler: str | None = None,
    n_workers: int = 2,
    chunk: int = 10,
    progress: bool = True,
) -> Any:
    """Run the campaign on Dask; returns a :class:`~chainedform.tracking.report.RobustnessResult`.

    Parameters
    ----------
    scenarios : sequence of Scenario, optional
        Default :func:`default_scenarios`.
    n_runs : int, default 200
        Runs per scenario (each with the four controllers).
    seed : int, default 0
    uncertainty : Uncertainty, optional
        Default ``Uncertainty()`` (parameters +-20 %, a 2 % constant force).
    tracking : TVLQR, optional
        The tracking design (default ``TVLQR()``).
    replanning : Replanning, optional
        Default ``Replanning(budget=5)`` with ``min_energy``.
    scheduler : str, optional
        Address of an existing Dask scheduler; default a local cluster.
    n_workers : int, default 2
        Workers of the local cluster.
    chunk : int, default 10
        Runs per task.
    progress : bool, default True
        Show a tqdm progress bar (one tick per task).
    """
    from .report import RobustnessResult

    chosen = tuple(default_scenarios() if scenarios is None else scenarios)
    if not chosen or not all(isinstance(s, Scenario) for s in chosen):
        raise TypeError("scenarios must be a non-empty sequence of Scenario")
    for name, value in (("n_runs", n_runs), ("n_workers", n_workers), ("chunk", chunk)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    for s in chosen:
        get_vehicle(s.vehicle)  # a clear error for an unknown kind, before any work
    unc = Uncertainty() if uncertainty is None else uncertainty
    design = TVLQR() if tracking is None else tracking
    policy = Replanning(budget=5) if replanning is None else replanning
    if policy.on_switch or policy.error_threshold is not None:
        raise ValueError(
            "replanning: the campaign replans only at the ends of plans (its open-loop and "
            "TV-LQR rows are the first plans of the replanning runs); leave on_switch and "
            "error_threshold out"
        )
    tasks = [
        (s, list(range(lo, min(lo + chunk, n_runs))))
        for s in chosen
        for lo in range(0, n_runs, chunk)
    ]
    tic = time.perf_counter()
    records, where = run_on_dask(
        run_scenario,
        tasks,
        scheduler=scheduler,
        n_workers=n_workers,
        progress=progress,
        desc="robustness",
        seed=seed,
        uncertainty=unc,
        tracking=design,
        replanning=policy,
    )
    order = {s.label: k for k, s in enumerate(chosen)}
    records.sort(
        key=lambda r: (order[f"{r.vehicle} / {r.method}"], CONTROLLERS.index(r.controller), r.run)
    )
    from .. import __version__

    settings: dict[str, Any] = {
        "scenarios": [asdict(sc) for sc in chosen],
        "n_runs": n_runs,
        "seed": seed,
        "uncertainty": asdict(unc),
        "tracking": {
            "Q": _jsonable(design.Q),
            "R": _jsonable(design.R),
            "Qf": _jsonable(design.Qf),
            "coordinates": design.coordinates,
        },
        "replanning": {
            "method": policy.method,
            "options": dict(policy.options),
            "duration": policy.duration,
            "tolerance": policy.tolerance,
            "budget": policy.budget,
        },
        "scheduler": where,
        "wall_time": time.perf_counter() - tic,
        "chainedform": __version__,
        "python": platform.python_version(),
    }
    return RobustnessResult(chosen, tuple(records), settings)


def _jsonable(value: Any) -> Any:
    if value is None or isinstance(value, float):
        return value
    return np.asarray(value).tolist()
