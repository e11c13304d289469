"""Real vehicles in chained form: plan, check and animate physically.

Each has its own physical dynamics and exact maps to and from its chained form
``vehicle.model`` (valid for ``abs(th) < pi/2``). Second order, the three
systems named in Ito's paper:

* :class:`Hovercraft` (mass, yaw inertia, thrust through the centre of mass);
* :class:`PPRArm` (two actuated prismatic joints and a passive revolute joint,
  full Lagrangian model with its mass matrix);
* :class:`PVTOL` (planar VTOL aircraft without gravity, coupling ``eps``).

First order (kinematic, the state is the pose):

* :class:`Unicycle` (speed and turn rate), ``ChainedForm(1, 3)``;
* :class:`KinematicCar` (rear-axle speed and steering rate, steering limit),
  ``ChainedForm(1, 4)``.

:func:`plan_vehicle` plans between rest poses (with the vehicle's default
planner unless one is named) and returns a
:class:`VehicleTrajectory` (exact physical states and inputs, peaks, JSON and
CSV export); :func:`simulate_vehicle` re-integrates the physical model as an
independent check; :func:`animate` writes a GIF or MP4 and
:func:`plot_vehicle_inputs` / :func:`plot_vehicle_path` draw figures.
"""

from ._base import Glyph, SecondOrderVehicle, Sketch, SteeredVehicle, Vehicle
from .animation import animate
from .car import KinematicCar
from .chart import DEFAULT_MAX_ANGLE, chart_bound, check_chart, check_pose
from .hovercraft import Hovercraft
from .planning import plan_vehicle
from .plotting import draw_vehicle, plot_vehicle_inputs, plot_vehicle_path
from .ppr import PPRArm
from .pvtol import PVTOL
from .registry import available_vehicles, get_vehicle, register_vehicle
from .simulation import VehicleSimulation, simulate_vehicle
from .trajectory import VehicleTrajectory, load_trajectory, trajectory_from_dict
from .unicycle import Unicycle

__all__ = [
    "DEFAULT_MAX_ANGLE",
    "PVTOL",
    "Glyph",
    "Hovercraft",
    "KinematicCar",
    "PPRArm",
    "SecondOrderVehicle",
    "Sketch",
    "SteeredVehicle",
    "Unicycle",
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
