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
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .._dask import run_on_dask
from .._validation import positive_float
from ..plans import Plan
from ..vehicles import VehicleTrajectory, plan_vehicle
from ..vehicles.registry import get_vehicle
from .closed_loop import ClosedLoopResult, simulate_closed_loop
from .controller import TVLQR, Controller, ControllerDesign, OpenLoop
from .plant import Perturbation
from .reference import Reference
from .replan import Replanning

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

#: The four controllers compared, in table order.
CONTROLLERS = ("open loop", "TV-LQR", "replanning", "TV-LQR + replanning")

#: Stop reasons that make a run a failure.
FAILED_STOPS = frozenset({"replanning_failed", "left_chart", "integration_failed"})

#: The physical parameters sampled per vehicle kind (the unicycle has none: its
#: error is an actuator gain, see :class:`Uncertainty`).
UNCERTAIN_PARAMETERS: dict[str, tuple[str, ...]] = {
    "hovercraft": ("mass", "inertia"),
    "ppr": ("m1", "m2", "m3", "inertia3"),
    "pvtol": ("eps",),
    "unicycle": (),
    "car": ("wheelbase",),
}


@dataclass(frozen=True)
class Scenario:
    """One vehicle, one planner, one rest-to-rest problem.

    Parameters
    ----------
    vehicle : str
        Registered vehicle kind (``"hovercraft"``, ``"ppr"``, ...).
    method : str
        Planner name.
    start, goal : tuple of float
        Rest poses (see :func:`~chainedform.vehicles.plan_vehicle`).
    options : mapping
        Planner options.
    force_scale : float, optional
        The size the disturbance is a fraction of (N for the hovercraft and the arm,
        m/s^2 for the PVTOL, m/s for the kinematic vehicles); default the plan's own
        peak of the first physical input. Scenarios of one vehicle that should meet the
        same disturbance give the same scale.
    """

    vehicle: str
    method: str
    start: tuple[float, ...]
    goal: tuple[float, ...]
    options: Mapping[str, Any] = field(default_factory=dict)
    force_scale: float | None = None

    def __post_init__(self) -> None:
        if self.force_scale is not None:
            object.__setattr__(self, "force_scale", positive_float(self.force_scale, "force_scale"))

    @property
    def label(self) -> str:
        """``"vehicle / method"``."""
        return f"{self.vehicle} / {self.method}"

    def trajectory(self) -> VehicleTrajectory:
        """The nominal plan (raises what :func:`plan_vehicle` raises)."""
        return plan_vehicle(
            self.vehicle, self.start, self.goal, method=self.method, **dict(self.options)
        )


def default_scenarios() -> tuple[Scenario, ...]:
    """The README's hovercraft parking and the same problem for the PPR arm and the PVTOL
    with state switching and the optimal planners over the same 8 s, plus the unicycle
    and the car of the vehicle docs.

    The planners of one vehicle meet the same disturbance: its scale is the peak of the
    first input of the state-switching plan (10.85 N for the hovercraft, 8.48 N for the
    arm, 5.27 m/s^2 for the PVTOL).
    """
    start, goal = (-1.5, 0.6, 0.0), (0.0, 0.0, 0.0)
    switching = {"phase_duration": 2.0, "switch_value": -0.5}
    optimal = {"total_duration": 8.0}
    out = []
    for kind in ("hovercraft", "ppr", "pvtol"):
        first = Scenario(kind, "state_switching", start, goal, switching)
        scale = float(first.trajectory().peak_inputs()[0])
        out.append(Scenario(kind, "state_switching", start, goal, switching, scale))
        if kind != "pvtol":
            out.append(Scenario(kind, "min_energy", start, goal, optimal, scale))
            out.append(Scenario(kind, "ocp", start, goal, optimal, scale))
    out.append(Scenario("unicycle", "state_switching", (0.0, 0.0, 0.0), (1.0, 0.5, 0.0)))
    out.append(
        Scenario(
            "car",
            "murray_sastry",
            (0.0, 0.0, 0.0, 0.0),
            (4.0, -0.5, 0.0, 0.0),
            {"convention": "fixed_u1", "u1_amplitude": 8.0},
        )
    )
    return tuple(out)


@dataclass(frozen=True)
class Uncertainty:
    """The distribution of the perturbation of one run.

    Parameters
    ----------
    parameter_spread : float, default 0.2
        Each parameter of :data:`UNCERTAIN_PARAMETERS` is scaled by a factor uniform
        in ``[1 - s, 1 + s]`` (``0 <= s < 1``); for the unicycle both input gains are.
    force_fraction : float, default 0.02
        Magnitude of the constant disturbance as a fraction of the scenario's
        ``force_scale`` (by default the plan's peak of the first physical input: N for
        the hovercraft and the arm, m/s^2 for the PVTOL, m/s for the kinematic
        vehicles), in a uniformly random direction of the x-y plane; it acts while the
        first plan runs.
    force_std_fraction : float, default 0
        Standard deviation of a random force (same scale), held for 0.1 s.
    measurement_noise : float, default 0
        Standard deviation of the noise on every measured state component (needs
        ``sample_time``).
    sample_time : float, optional
        Period (s) of a sampled controller; default continuous.
    """

    parameter_spread: float = 0.2
    force_fraction: float = 0.02
    force_std_fraction: float = 0.0
    measurement_noise: float = 0.0
    sample_time: float | None = None

    def __post_init__(self) -> None:
        for name in ("parameter_spread", "force_fraction", "force_std_fraction"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, name, value)
        if self.parameter_spread >= 1.0:
            raise ValueError(
                f"parameter_spread must be below 1 (parameters stay positive), got "
                f"{self.parameter_spread!r}"
            )
        noise = float(self.measurement_noise)
        if not math.isfinite(noise) or noise < 0.0:
            raise ValueError(f"measurement_noise must be >= 0, got {noise!r}")
        object.__setattr__(self, "measurement_noise", noise)
        if self.sample_time is not None:
            object.__setattr__(self, "sample_time", positive_float(self.sample_time, "sample_time"))
        elif noise > 0.0:
            raise ValueError("measurement_noise needs sample_time= (a sampled controller)")


def sample_perturbation(
    trajectory: VehicleTrajectory,
    uncertainty: Uncertainty,
    rng: np.random.Generator,
    force_scale: float | None = None,
) -> Perturbation:
    """Draw one perturbation of ``trajectory``'s vehicle (see :class:`Uncertainty`);
    the force is a fraction of ``force_scale`` (default the plan's peak first input)."""
    vehicle = trajectory.vehicle
    spread = uncertainty.parameter_spread
    names = UNCERTAIN_PARAMETERS.get(vehicle.kind, ())
    factors = {n: float(rng.uniform(1.0 - spread, 1.0 + spread)) for n in names}
    gain: Any = 1.0
    if not names:
        gain = tuple(float(g) for g in rng.uniform(1.0 - spread, 1.0 + spread, 2))
    scale = float(trajectory.peak_inputs()[0]) if force_scale is None else force_scale
    n_force = 3 if vehicle.model.order >= 2 else len(vehicle.state_names)
    angle = float(rng.uniform(0.0, 2.0 * math.pi))
    force = np.zeros(n_force)
    force[:2] = uncertainty.force_fraction * scale * np.array([math.cos(angle), math.sin(angle)])
    std = np.zeros(n_force)
    std[:2] = uncertainty.force_std_fraction * scale
    return Perturbation(
        parameters=factors,
        input_gain=gain,
        force=force,
        force_std=std,
        measurement_noise=uncertainty.measurement_noise,
    )


@dataclass(frozen=True)
class RunRecord:
    """One controller on one sampled run of a scenario.

    Attributes
    ----------
    vehicle, method, controller : str
    run : int
        Run index within the scenario.
    status : {"ok", "failure"}
    reason : str
        Why a run failed, or the stop message.
    stop_reason : str
        See :data:`~chainedform.tracking.replan.STOP_REASONS`.
    end_error : float
        ``max abs(end state - goal)`` (vehicle units; NaN on failure).
    position_error, angle_error, velocity_error : float
        m, rad, and the largest end velocity component.
    peak_ratio_1, peak_ratio_2 : float
        Peak commanded input over the open-loop plan's peak, per input.
    n_replans : int
    duration : float
        Simulated time in s.
    wall_time : float
        Seconds spent on the run's simulation (the shared first part counted once).
    """

    vehicle: str
    method: str
    controller: str
    run: int
    status: str
    reason: str
    stop_reason: str
    end_error: float
    position_error: float
    angle_error: float
    velocity_error: float
    peak_ratio_1: float
    peak_ratio_2: float
    n_replans: int
    duration: float
    wall_time: float

    def as_row(self) -> dict[str, Any]:
        """The record as a flat dictionary (CSV row)."""
        return asdict(self)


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
