"""Closed-loop execution: tracking plans under model error, disturbances and noise.

Every plan chainedform makes is open loop; this package executes one on the true
system and closes the loop:

* :func:`chained_jacobians`, :func:`plan_jacobians`, :func:`vehicle_jacobians`: the
  linearisation ``A(t)``, ``B(t)`` along a plan (exact for every chained form; by
  central differences for a vehicle's physical model);
* :func:`tvlqr_gains` and :class:`TVLQR`: finite-horizon time-varying LQR, the Riccati
  equation integrated backwards and restarted at every switch; the controller
  ``u = u_ref(t) - K(t) (z - z_ref(t))`` with input saturation; :class:`OpenLoop`;
* :class:`Replanning`: at the end of every plan (and optionally at switches or when the
  tracking error exceeds a threshold) plan again from the measured state with a
  planner that accepts moving starts, until the end error is within a tolerance;
* :class:`Perturbation` and :func:`simulate_closed_loop`: the vehicle's physical model
  with changed parameters, force and torque disturbances (constant and random),
  measurement noise, actuator gain errors, seeded; a :class:`ClosedLoopResult`;
* :func:`run_robustness`: the Monte Carlo campaign on Dask (open loop, TV-LQR,
  replanning, both; per planner and vehicle), with :class:`Scenario` and
  :class:`Uncertainty`.

Example
-------
>>> from chainedform.vehicles import plan_vehicle
>>> from chainedform.tracking import TVLQR, Perturbation, Replanning, simulate_closed_loop
>>> traj = plan_vehicle("hovercraft", (-1.5, 0.6, 0), (0, 0, 0), phase_duration=2,
...                     switch_value=-0.5)
>>> errors = Perturbation(parameters={"mass": 1.2, "inertia": 1.2}, force=(0, 0.217, 0))
>>> run = simulate_closed_loop(traj, TVLQR(), perturbation=errors,
...                            replanning=Replanning())         # doctest: +SKIP
>>> run.stop_reason, run.position_error                        # doctest: +SKIP
('converged', 6.4e-06)
"""

from .campaign import (
    CONTROLLERS,
    Scenario,
    Uncertainty,
    default_scenarios,
    run_robustness,
    run_scenario,
)
from .closed_loop import ClosedLoopResult, simulate_closed_loop
from .controller import TVLQR, OpenLoop, OpenLoopController, TrackingController
from .linearize import (
    chained_jacobians,
    finite_difference_jacobians,
    plan_jacobians,
    vehicle_jacobians,
)
from .lqr import Gains, tvlqr_gains
from .plant import Perturbation
from .plotting import animate_closed_loop, plot_end_errors, plot_tracking, plot_tracking_error
from .reference import Reference
from .replan import STOP_REASONS, ReplanEvent, Replanning, replanning_methods
from .report import RobustnessResult

__all__ = [
    "CONTROLLERS",
    "STOP_REASONS",
    "TVLQR",
    "ClosedLoopResult",
    "Gains",
    "OpenLoop",
    "OpenLoopController",
    "Perturbation",
    "Reference",
    "ReplanEvent",
    "Replanning",
    "RobustnessResult",
    "Scenario",
    "TrackingController",
    "Uncertainty",
    "animate_closed_loop",
    "chained_jacobians",
    "default_scenarios",
    "finite_difference_jacobians",
    "plan_jacobians",
    "plot_end_errors",
    "plot_tracking",
    "plot_tracking_error",
    "replanning_methods",
    "run_robustness",
    "run_scenario",
    "simulate_closed_loop",
    "tvlqr_gains",
    "vehicle_jacobians",
]
