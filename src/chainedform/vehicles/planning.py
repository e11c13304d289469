"""Planning in physical coordinates: rest poses in, a :class:`VehicleTrajectory` out."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ChartError
from ..model import SECOND_ORDER
from ..planners import DEFAULT_METHOD, default_method, get_method, plan
from ..planners._registry import PlannerSpec
from ..plans import Plan
from ._base import Vehicle
from .chart import DEFAULT_MAX_ANGLE, chart_bound, check_pose
from .registry import get_vehicle
from .trajectory import VehicleTrajectory

__all__ = ["CHART_OPTION", "DEFAULT_METHOD", "default_method", "plan_vehicle", "pose_to_chained"]

#: Problem bound on ``abs(xi2)``; given ``tan(max_angle)`` where ``xi2 = +-tan th``.
CHART_OPTION = "max_abs_xi2"


def _takes_chart_bound(spec: PlannerSpec) -> bool:
    """Whether the method honours ``max_abs_xi2`` (declared bound, or an option of its own)."""
    if spec.solve is not None:
        return CHART_OPTION in spec.capabilities.bounds
    return CHART_OPTION in spec.options  # a method registered with register_method


def pose_to_chained(vehicle: Vehicle, pose: ArrayLike, name: str = "pose") -> np.ndarray:
    """Chained positions of a rest pose, shape ``(vehicle.model.length,)``.

    ``pose`` is ``(x, y, th)``; a first-order vehicle also takes its full state
    (the car's ``(x, y, th, phi)``; ``phi = 0`` when left out).
    """
    n_state = len(vehicle.state_names)
    p = check_pose(pose, name, 0.5 * np.pi - 1e-12, n_state=n_state)
    model = vehicle.model
    if model.order == 1:
        check = getattr(vehicle, "check_state", None)
        if callable(check):
            check(p, name)  # a ChartError naming the pose (steering limit)
        return vehicle.to_chained(p)
    q = np.zeros(n_state)
    q[:3] = p
    try:
        z = vehicle.to_chained(q)
    except ChartError as exc:
        raise ChartError(f"{name}: {exc}") from None
    return z[: model.length]


def plan_vehicle(
    vehicle: Vehicle | str,
    start_pose: ArrayLike,
    goal_pose: ArrayLike,
    *,
    method: str | None = None,
    max_angle: float = DEFAULT_MAX_ANGLE,
    **planner_options: Any,
) -> VehicleTrajectory:
    """Plan a rest-to-rest motion of a vehicle between two poses.

    The rest poses map to chained equilibria (rest in physical coordinates is
    rest in chained coordinates), :func:`chainedform.plan` plans between them,
    and the result is checked against the chart.

    Parameters
    ----------
    vehicle : Vehicle or str
        A vehicle instance, or a registered kind (``"hovercraft"``, ``"ppr"``,
        ``"pvtol"``, ``"unicycle"``, ``"car"``) with default parameters.
    start_pose, goal_pose : array_like, shape (3,) or (4,)
        Poses ``(x, y, th)`` in m, m, rad (for the PPR arm: joint values), at rest;
        6-vectors with zero velocities are accepted too, and for the car
        ``(x, y, th, phi)`` with the steering angle ``phi`` in rad (0 when left out).
    method : str, optional
        A chained planner, see :func:`chainedform.available_methods`; by default
        :func:`default_method` of the vehicle's model (``"state_switching"``
        where it supports the model, else the first method that does).
    max_angle : float
        Largest accepted ``abs(th)`` in rad (default 80 deg, below 90 deg). Where
        ``xi2 = +-tan th`` (every vehicle but the car), methods that honour the
        bound ``max_abs_xi2`` receive ``tan(max_angle)`` unless the caller passes
        it; every result is checked either way.
    **planner_options
        Keyword options of ``method`` (e.g. ``switch_value``, ``phase_duration``,
        ``profile``); unknown options raise ``TypeError``.

    Returns
    -------
    VehicleTrajectory

    Raises
    ------
    ChartError
        If a pose has ``abs(th) > max_angle`` (or a car's ``abs(phi) >= max_steering``),
        or the planned motion exceeds it (the message names the time and the angle).
    ValueError, TypeError
        For bad poses, parameters or planner options.
    """
    vehicle = get_vehicle(vehicle)
    n_state = len(vehicle.state_names)
    check_pose(start_pose, "start_pose", max_angle, n_state=n_state)
    check_pose(goal_pose, "goal_pose", max_angle, n_state=n_state)
    start = pose_to_chained(vehicle, start_pose, "start_pose")
    goal = pose_to_chained(vehicle, goal_pose, "goal_pose")
    name = default_method(vehicle.model) if method is None else method
    options = dict(planner_options)
    if (
        vehicle.heading_index == 1  # the car's xi2 is curvature, not tan(th)
        and _takes_chart_bound(get_method(name))
        and CHART_OPTION not in options
    ):
        options[CHART_OPTION] = chart_bound(max_angle)
    if vehicle.model != SECOND_ORDER:
        options["model"] = vehicle.model
    result = plan(start, goal, method=name, **options)
    if not isinstance(result, Plan):
        raise TypeError(f"method {name!r} returned {type(result).__name__}, expected a Plan")
    return VehicleTrajectory(vehicle, result, max_angle)
