"""Vehicle trajectories: a chained plan seen through a vehicle's exact maps.

:class:`VehicleTrajectory` pairs a :class:`~chainedform.Plan` with a vehicle;
physical states and inputs at any time are the images of the plan's exact
chained states and inputs, so they are exact too. Files:

* JSON ``{"format": "chainedform.vehicle_trajectory", "version": 1,
  "vehicle": {"kind": ..., "params": {...}}, "max_angle": rad,
  "plan": <a chainedform.plan dict>, "summary": {...}}``; the plan dict records
  the chained model (``"model": {"order": k, "length": n}``, absent for the
  paper's system), and ``summary`` (model, poses, duration, peaks) is written for
  readers and ignored when loading;
* CSV with columns ``t``, the physical states and inputs, then the chained
  states and inputs ``z1..zN, u1, u2`` (``N = vehicle.model.n_states``).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _file_checks as fc
from .._validation import FloatArray
from ..errors import ChartError, PlanFormatError
from ..io import plan_from_dict, plan_to_dict
from ..plans import Plan
from ._base import SteeredVehicle, Vehicle
from ._peaks import segment_peaks
from .chart import DEFAULT_MAX_ANGLE, chart_exit, check_chart, validate_max_angle

__all__ = [
    "TRAJECTORY_FORMAT",
    "TRAJECTORY_VERSION",
    "VehicleTrajectory",
    "load_trajectory",
    "trajectory_from_dict",
]

TRAJECTORY_FORMAT = "chainedform.vehicle_trajectory"
TRAJECTORY_VERSION = 1


@dataclass(frozen=True, eq=False)
class VehicleTrajectory:
    """A chained plan for a vehicle, with exact physical states and inputs.

    Construction checks the chart: the angle must stay within ``max_angle``
    throughout (and a car's steering angle below its ``max_steering``), otherwise
    :class:`~chainedform.errors.ChartError` names the time.

    Parameters
    ----------
    vehicle : Vehicle
        The physical system (see :mod:`chainedform.vehicles`).
    plan : Plan
        A plan of ``vehicle.model`` in the vehicle's chained coordinates.
    max_angle : float
        Largest accepted ``abs(th)`` in rad, in ``(0, pi/2)``; default 80 deg.
    """

    vehicle: Vehicle
    plan: Plan
    max_angle: float = DEFAULT_MAX_ANGLE

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, Vehicle):
            raise TypeError(
                "vehicle must implement chainedform.vehicles.Vehicle (e.g. Hovercraft()), "
                f"got {type(self.vehicle).__name__}"
            )
        if not isinstance(self.plan, Plan):
            raise TypeError(
                f"plan must be a chainedform.Plan (one problem), got {type(self.plan).__name__}"
            )
        n_states = self.vehicle.model.n_states
        plan_model = getattr(self.plan, "model", None)
        if (plan_model is not None and plan_model != self.vehicle.model) or np.shape(
            self.plan.start
        )[-1] != n_states:
            raise ValueError(
                f"the plan is not one of the {self.vehicle.kind}'s chained form "
                f"{self.vehicle.model} (its start has {np.shape(self.plan.start)[-1]} states)"
            )
        object.__setattr__(self, "max_angle", validate_max_angle(self.max_angle))
        check_chart(
            self.plan,
            self.max_angle,
            sign=self.vehicle.chart_sign,
            index=self.vehicle.heading_index,
        )
        self._check_steering()

    def _check_steering(self) -> None:
        """``ChartError`` if a steered vehicle's ``abs(phi)`` reaches its ``max_steering``.

        The steering angle is watched like the heading (:func:`.chart.chart_exit`:
        dense samples, refined maxima, the crossing time by Brent's method).
        """
        vehicle = self.vehicle
        if not isinstance(vehicle, SteeredVehicle):
            return
        limit = float(vehicle.max_steering)
        # abs(phi) >= limit is refused: the largest accepted value is the float below it.
        found = chart_exit(self.plan, math.nextafter(limit, 0.0), quantity=vehicle.steering_angle)
        if found is None:
            return
        t_exit, _, t_peak, phi_peak = found
        raise ChartError(
            f"the trajectory's steering angle reaches max_steering = {math.degrees(limit):.4g} "
            f"deg at t = {t_exit:.6g} s (it reaches {math.degrees(phi_peak):.4g} deg at "
            f"t = {t_peak:.6g} s); plan a gentler motion (planner options that keep "
            "the curvature xi2 small) or raise max_steering"
        )

    # ------------------------------------------------------------------ timing
    @property
    def t0(self) -> float:
        """Start time in s."""
        return self.plan.t0

    @property
    def t_end(self) -> float:
        """Final time in s."""
        return self.plan.t_end

    @property
    def duration(self) -> float:
        """Duration in s."""
        return self.plan.duration

    @property
    def breakpoints(self) -> FloatArray:
        """Switching times including both ends, shape ``(n_segments + 1,)``."""
        return self.plan.breakpoints

    # -------------------------------------------------------------- evaluation
    def states(self, t: ArrayLike) -> FloatArray:
        """Exact physical states at times ``t`` (s): shape ``t.shape + (len(state_names),)``."""
        return self.vehicle.from_chained(self.plan.states(t))

    def inputs(self, t: ArrayLike) -> FloatArray:
        """Exact physical inputs at times ``t`` (right-continuous): ``t.shape + (2,)``."""
        return self.vehicle.inputs_from_chained(self.plan.states(t), self.plan.inputs(t))

    def chained_states(self, t: ArrayLike) -> FloatArray:
        """Chained states ``z`` at times ``t``: ``t.shape + (model.n_states,)``."""
        return self.plan.states(t)

    def chained_inputs(self, t: ArrayLike) -> FloatArray:
        """Chained inputs ``u`` at times ``t``: ``t.shape + (2,)``."""
        return self.plan.inputs(t)

    def on_segment(self, k: int, tau: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Physical states and inputs at local times ``tau`` of segment ``k`` (closed interval).

        Returns
        -------
        q : ndarray, shape tau.shape + (len(state_names),)
        f : ndarray, shape tau.shape + (2,)
            Inputs of segment ``k`` itself, also at its end (the left limit there).
        """
        seg = self.plan.segments[k]
        tau = np.asarray(tau, dtype=np.float64)
        z = seg.flow(self.plan.boundary_states[k], tau, model=self.plan.model)
        return self.vehicle.from_chained(z), self.vehicle.inputs_from_chained(z, seg.inputs(tau))

    def sample(self, n: int = 501) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Times ``(m,)``, physical states ``(m, n)``, inputs ``(m, 2)``; grid with breakpoints."""
        t = self.plan.time_grid(n)
        return t, self.states(t), self.inputs(t)

    # ----------------------------------------------------------------- figures
    @property
    def start_pose(self) -> FloatArray:
        """Start pose ``(x, y, th)``, shape ``(3,)``."""
        return self.vehicle.from_chained(self.plan.start)[:3]

    @property
    def goal_state(self) -> FloatArray:
        """Physical goal state: the planner's ``meta["goal"]`` or the final state, ``(n,)``."""
        goal = (self.plan.meta or {}).get("goal")
        z = self.plan.final_state if goal is None else np.asarray(goal, dtype=np.float64)
        return self.vehicle.from_chained(z)

    @property
    def goal_pose(self) -> FloatArray:
        """Goal pose ``(x, y, th)``, shape ``(3,)``."""
        return self.goal_state[:3]

    @property
    def final_state(self) -> FloatArray:
        """Exact physical state at the final time, shape ``(len(state_names),)``."""
        return self.vehicle.from_chained(self.plan.final_state)

    @cached_property
    def _input_peaks(self) -> tuple[FloatArray, FloatArray]:
        return segment_peaks(lambda k, tau: self.on_segment(k, tau)[1], self.plan, 2)

    def peak_inputs(self) -> FloatArray:
        """``(max abs(f1), max abs(f2))`` over the trajectory in the vehicle's units, ``(2,)``."""
        return self._input_peaks[0].copy()

    def peak_input_times(self) -> FloatArray:
        """Times (s) of :meth:`peak_inputs`, shape ``(2,)``."""
        return self._input_peaks[1].copy()

    @cached_property
    def _angle_peak(self) -> tuple[FloatArray, FloatArray]:
        return segment_peaks(lambda k, tau: self.on_segment(k, tau)[0][..., 2:3], self.plan, 1)

    def peak_angle(self) -> tuple[float, float]:
        """Largest ``abs(th)`` in rad and the time (s) it occurs."""
        value, when = self._angle_peak
        return float(value[0]), float(when[0])

    @cached_property
    def _steering_peak(self) -> tuple[FloatArray, FloatArray]:
        vehicle = self.vehicle
        if not isinstance(vehicle, SteeredVehicle):
            raise TypeError(f"the {vehicle.kind} has no steering angle")
        plan = self.plan

        def phi(k: int, tau: FloatArray) -> FloatArray:
            z = plan.segments[k].flow(plan.boundary_states[k], tau, model=plan.model)
            return np.asarray(vehicle.steering_angle(z))[..., None]

        value, when = segment_peaks(phi, plan, 1)
        start = abs(float(vehicle.steering_angle(plan.start)))
        if start >= value[0]:  # also the whole answer for a plan without segments
            return np.array([start]), np.array([plan.t0])
        return value, when

    def peak_steering(self) -> tuple[float, float]:
        """Largest ``abs(phi)`` in rad and the time (s) it occurs (steered vehicles only).

        Raises
        ------
        TypeError
            If the vehicle has no steering angle (see :class:`SteeredVehicle`).
        """
        value, when = self._steering_peak
        return float(value[0]), float(when[0])

    def summary(self) -> dict[str, Any]:
        """Model, poses, duration, peak inputs (with units and times), peak angles."""
        peaks, times = self._input_peaks
        angle, t_angle = self.peak_angle()
        extra: dict[str, Any] = {}
        if isinstance(self.vehicle, SteeredVehicle):
            phi, t_phi = self.peak_steering()
            extra["peak_steering"] = {"value": phi, "degrees": math.degrees(phi), "time": t_phi}
        return {
            "vehicle": self.vehicle.kind,
            "model": self.vehicle.model.to_dict(),
            "start_pose": self.start_pose.tolist(),
            "goal_pose": self.goal_pose.tolist(),
            "duration": self.duration,
            "peak_inputs": {
                name: {"value": float(p), "unit": unit, "time": float(t)}
                for name, unit, p, t in zip(
                    self.vehicle.input_names, self.vehicle.input_units, peaks, times, strict=True
                )
            },
            "peak_angle": {"value": angle, "degrees": math.degrees(angle), "time": t_angle},
            **extra,
        }

    # ---------------------------------------------------------------- export
    def to_dict(self) -> dict[str, Any]:
        """JSON-compatible dictionary (schema in the module docstring)."""
        return {
            "format": TRAJECTORY_FORMAT,
            "version": TRAJECTORY_VERSION,
            "vehicle": {"kind": self.vehicle.kind, "params": self.vehicle.params()},
            "max_angle": self.max_angle,
            "plan": plan_to_dict(self.plan),
            "summary": self.summary(),
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_dict` as JSON; returns the path."""
        target = Path(path)
        target.write_text(json.dumps(self.to_dict(), indent=2) + "\n", encoding="utf-8")
        return target

    def csv_columns(self) -> tuple[str, ...]:
        """Column names of :meth:`write_csv`."""
        phys = tuple(n.replace("'", "_dot") for n in self.vehicle.state_names)
        model = self.vehicle.model
        chained = (*model.state_names, *model.input_names)
        return ("t", *phys, *self.vehicle.input_names, *chained)

    def write_csv(
        self, path: str | os.PathLike[str], *, t: ArrayLike | None = None, n: int = 501
    ) -> Path:
        """Write physical and chained time series (columns :meth:`csv_columns`) to CSV.

        Parameters
        ----------
        path : path-like
        t : array_like, shape (m,), optional
            Times in s; by default about ``n`` times including every breakpoint.
        n : int
            Approximate number of rows when ``t`` is not given.
        """
        times = self.plan.time_grid(n) if t is None else np.asarray(t, dtype=np.float64).ravel()
        z, u = self.plan.states(times), self.plan.inputs(times)
        table = np.column_stack(
            [
                times,
                self.vehicle.from_chained(z),
                self.vehicle.inputs_from_chained(z, u),
                z,
                u,
            ]
        )
        target = Path(path)
        header = ",".join(self.csv_columns())
        np.savetxt(target, table, delimiter=",", header=header, comments="", fmt="%.17g")
        return target

    def __repr__(self) -> str:
        return (
            f"VehicleTrajectory({self.vehicle!r}, start_pose={self.start_pose.tolist()}, "
            f"goal_pose={self.goal_pose.tolist()}, duration={self.duration:g} s, "
            f"{len(self.plan)} segments)"
        )


def trajectory_from_dict(data: Any, *, where: str = "trajectory") -> VehicleTrajectory:
    """Rebuild a trajectory from :meth:`VehicleTrajectory.to_dict` output.

    The ``plan`` entry is read by :func:`chainedform.plan_from_dict` (same checks and
    limits); ``vehicle`` must be ``{"kind": name, "params": {name: number}}`` and
    ``max_angle`` a number; ``summary`` is ignored.

    Parameters
    ----------
    data : dict
    where : str
        Name of the source in error messages (the file's path when loading).

    Raises
    ------
    PlanFormatError
        For another format, an unsupported version, missing or malformed keys, an
        unknown vehicle or parameter, or a plan that leaves the vehicle's chart.
    """
    from .registry import get_vehicle

    data = fc.clean_tree(
        data, where, free=[("summary",), ("plan", "meta"), ("plan", "status")], fixed=("goal",)
    )
    if not isinstance(data, dict) or data.get("format") != TRAJECTORY_FORMAT:
        raise PlanFormatError(
            f"{where}: not a {TRAJECTORY_FORMAT!r} file (its 'format' key differs)"
        )
    try:
        kind, params, max_angle = fc.trajectory_fields(data, TRAJECTORY_VERSION)
    except PlanFormatError as exc:
        raise PlanFormatError(f"{where}: {exc}") from None
    try:
        vehicle = get_vehicle(kind, **params)
    except (TypeError, ValueError) as exc:
        raise PlanFormatError(f"{where}: vehicle: {' '.join(str(exc).split())}") from None
    plan = plan_from_dict(data["plan"], where=f"{where}: plan")
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            return VehicleTrajectory(vehicle, plan, max_angle)
    except (TypeError, ValueError) as exc:
        raise PlanFormatError(f"{where}: {' '.join(str(exc).split())}") from None
    except (ArithmeticError, RuntimeWarning) as exc:  # overflow: the chart cannot be checked
        raise PlanFormatError(
            f"{where}: the trajectory's values overflow ({exc}); they are too large to check "
            "the vehicle's chart"
        ) from None


def load_trajectory(path: str | os.PathLike[str]) -> VehicleTrajectory:
    """Read a trajectory written by :meth:`VehicleTrajectory.save`.

    Raises
    ------
    PlanFormatError
        If the file is not JSON, not a supported trajectory, malformed or beyond the
        limits of plan files (:mod:`chainedform.io`).
    FileNotFoundError
        If the file does not exist.
    """
    return trajectory_from_dict(fc.read_json_file(path), where=str(path))
