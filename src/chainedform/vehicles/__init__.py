"""Real vehicles in the second-order chained form: plan, check and animate physically.

Three systems named in Ito's paper, each with its own physical dynamics and
exact maps to and from the chained form (valid for ``abs(th) < pi/2``):

* :class:`Hovercraft` (mass, yaw inertia, thrust through the centre of mass);
* :class:`PPRArm` (two actuated prismatic joints and a passive revolute joint,
  full Lagrangian model with its mass matrix);
* :class:`PVTOL` (planar VTOL aircraft without gravity, coupling ``eps``).

:func:`plan_vehicle` plans between rest poses and returns a
:class:`VehicleTrajectory` (exact physical states and inputs, peaks, JSON and
CSV export); :func:`simulate_vehicle` re-integrates the physical model as an
independent check; :func:`animate` writes a GIF or MP4 and
:func:`plot_vehicle_inputs` / :func:`plot_vehicle_path` draw figures.
"""

from ._base import Glyph, Sketch, Vehicle
from .animation import animate
from .chart import DEFAULT_MAX_ANGLE, chart_bound, check_chart, check_pose
from .hovercraft import Hovercraft
from .planning import plan_vehicle
from .plotting import draw_vehicle, plot_vehicle_inputs, plot_vehicle_path
from .ppr import PPRArm
from .pvtol import PVTOL
from .registry import available_vehicles, get_vehicle, register_vehicle
from .simulation import VehicleSimulation, simulate_vehicle
from .trajectory import VehicleTrajectory, load_trajectory, trajectory_from_dict

__all__ = [
    "DEFAULT_MAX_ANGLE",
    "PVTOL",
    "Glyph",
    "Hovercraft",
    "PPRArm",
    "Sketch",
    "Vehicle",
    "VehicleSimulation",
    "VehicleTrajectory",
    "animate",
    "available_vehicles",
    "chart_bound",
    "check_chart",
    "check_pose",
    "draw_vehicle",
    "get_vehicle",
    "load_trajectory",
    "plan_vehicle",
    "plot_vehicle_inputs",
    "plot_vehicle_path",
    "register_vehicle",
    "simulate_vehicle",
    "trajectory_from_dict",
]
