"""Planning in physical coordinates: rest poses in, a :class:`VehicleTrajectory` out."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..planners import get_method, plan
from ..plans import Plan
from ._base import Vehicle
from .chart import DEFAULT_MAX_ANGLE, chart_bound, check_pose
from .registry import get_vehicle
from .trajectory import VehicleTrajectory

__all__ = ["CHART_OPTION", "plan_vehicle", "pose_to_chained"]

#: Planner option that bounds ``abs(xi2)``; given ``tan(max_angle)`` where a method has it.
CHART_OPTION = "max_abs_xi2"


def pose_to_chained(vehicle: Vehicle, pose: ArrayLike, name: str = "pose") -> np.ndarray:
    """Chained positions ``(xi1, xi2, xi3)`` of a rest pose ``(x, y, th)``, shape ``(3,)``."""
    p = check_pose(pose, name, 0.5 * np.pi - 1e-12)
    q = np.zeros(6)
    q[:3] = p
    return vehicle.to_chained(q)[:3]


def plan_vehicle(
    vehicle: Vehicle | str,
    start_pose: ArrayLike,
    goal_pose: ArrayLike,
    *,
    method: str = "state_switching",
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
        ``"pvtol"``) with default parameters.
    start_pose, goal_pose : array_like, shape (3,)
        Poses ``(x, y, th)`` in m, m, rad (for the PPR arm: joint values), at rest;
        6-vectors with zero velocities are accepted too.
    method : str
        A chained planner, see :func:`chainedform.available_methods`.
    max_angle : float
        Largest accepted ``abs(th)`` in rad (default 80 deg, below 90 deg). Methods
        whose registered options include ``max_abs_xi2`` receive ``tan(max_angle)``
        unless the caller passes that option; every result is checked either way.
    **planner_options
        Keyword options of ``method`` (e.g. ``switch_value``, ``phase_duration``,
        ``profile``); unknown options raise ``TypeError``.

    Returns
    -------
    VehicleTrajectory

    Raises
    ------
    ChartError
        If a pose has ``abs(th) > max_angle``, or the planned motion exceeds it
        (the message names the time and the angle).
    ValueError, TypeError
        For bad poses, parameters or planner options.
    """
    vehicle = get_vehicle(vehicle)
    check_pose(start_pose, "start_pose", max_angle)
    check_pose(goal_pose, "goal_pose", max_angle)
    start = pose_to_chained(vehicle, start_pose, "start_pose")
    goal = pose_to_chained(vehicle, goal_pose, "goal_pose")
    options = dict(planner_options)
    if CHART_OPTION in get_method(method).options and CHART_OPTION not in options:
        options[CHART_OPTION] = chart_bound(max_angle)
    result = plan(start, goal, method=method, **options)
    if not isinstance(result, Plan):
        raise TypeError(f"method {method!r} returned {type(result).__name__}, expected a Plan")
    return VehicleTrajectory(vehicle, result, max_angle)
