"""The robustness campaign's values: scenarios, the uncertainty model and its samples, and the
record of one closed-loop run.

:mod:`chainedform.tracking.campaign` runs them; they are exported there too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .._validation import positive_float
from ..vehicles import VehicleTrajectory, plan_vehicle
from .plant import Perturbation

__all__ = [
    "CONTROLLERS",
    "FAILED_STOPS",
    "UNCERTAIN_PARAMETERS",
    "RunRecord",
    "Scenario",
    "Uncertainty",
    "default_scenarios",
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
