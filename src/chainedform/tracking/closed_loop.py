"""Closed-loop simulation of a plan or a vehicle trajectory under a perturbation.

The true plant (:class:`~chainedform.tracking.plant.Plant`: a vehicle's own
physical model with its parameters changed, or the chained form) is integrated
with ``solve_ivp`` under the input of a controller built from the plan
(:class:`~chainedform.tracking.OpenLoop`, :class:`~chainedform.tracking.TVLQR`),
optionally supervised by :class:`~chainedform.tracking.Replanning`. The
integration is restarted wherever something jumps: at every cut of the tracked
reference (switches, input jumps inside segments), when the disturbance ends or
its random part changes, at every sample of a sampled controller, at replans.

Two controller timings:

* ``sample_time=None`` (default): the controller sees the true state at every
  instant (no measurement noise is possible);
* ``sample_time=Ts``: a digital controller measures ``x + noise`` at multiples of
  ``Ts``, computes its correction ``f(t_k, y_k) - f_ref(t_k)`` and adds it, held,
  to the continuous feedforward ``f_ref(t)`` until the next sample. Without
  errors the correction is zero, so the plan is reproduced exactly either way.

Randomness (measurement noise, random forces) comes from ``seed`` through two
independent streams, so a run is reproducible.
"""

from __future__ import annotations

import numpy as np

from .._validation import positive_float
from ..plans import Plan
from ..vehicles import VehicleTrajectory
from ..vehicles._base import Vehicle
from ..vehicles.chart import DEFAULT_MAX_ANGLE
from ._run import Run
from .controller import TVLQR, ControllerDesign
from .lqr import check_method
from .plant import Perturbation, Plant
from .reference import Reference
from .replan import Replanning, Supervisor
from .result import ClosedLoopResult

__all__ = ["ClosedLoopResult", "simulate_closed_loop"]


def simulate_closed_loop(
    target: Plan | VehicleTrajectory,
    controller: ControllerDesign | None = None,
    *,
    vehicle: Vehicle | None = None,
    perturbation: Perturbation | None = None,
    replanning: Replanning | None = None,
    sample_time: float | None = None,
    seed: int | None = 0,
    output_step: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    solver: str = "DOP853",
) -> ClosedLoopResult:
    """Simulate a controller tracking a plan on the true (perturbed) plant.

    Parameters
    ----------
    target : Plan or VehicleTrajectory
        What to execute. A vehicle trajectory (from ``plan_vehicle``) is run on the
        vehicle's physical model; a plan on its chained form, or on ``vehicle``.
    controller : OpenLoop, TVLQR or another ControllerDesign, optional
        Default ``TVLQR()`` (unit weights, chained coordinates).
    vehicle : Vehicle, optional
        Run a plain plan on this vehicle (the plan must be of ``vehicle.model``).
    perturbation : Perturbation, optional
        Parameter errors, disturbances, noise (default: none).
    replanning : Replanning, optional
        Replan from the measured state (default: track the plan once).
    sample_time : float, optional
        Period (s) of a sampled controller; needed for measurement noise.
    seed : int or None, default 0
        Seed of the noise and random forces.
    output_step : float, optional
        Spacing (s) of the output times (default: the plan's duration / 400);
        every restart time is an output time too.
    rtol, atol : float
        ``solve_ivp`` tolerances of the plant.
    solver : str
        ``solve_ivp`` method.

    Returns
    -------
    ClosedLoopResult

    Raises
    ------
    ValueError, TypeError
        Bad arguments (each names the argument): a plan of another model than the
        vehicle, ``measurement_noise`` without ``sample_time``, bad weights, ...
    SolverError
        If a Riccati solve fails.
    """
    if isinstance(target, VehicleTrajectory):
        if vehicle is not None:
            raise ValueError(
                "vehicle: the trajectory already has its vehicle; pass a plain Plan with "
                "vehicle=, or the trajectory alone"
            )
        reference = Reference.of(target)
        max_angle = target.max_angle
    elif isinstance(target, Plan):
        if vehicle is not None and vehicle.model != target.model:
            raise ValueError(
                f"vehicle: the plan drives {target.model} but the {vehicle.kind} maps to "
                f"{vehicle.model}; plan for the vehicle (plan_vehicle) or pick another vehicle"
            )
        reference = Reference(target, target.t0, vehicle)
        max_angle = DEFAULT_MAX_ANGLE
        if vehicle is not None:
            VehicleTrajectory(vehicle, target, max_angle)  # the chart check
    else:
        raise TypeError(
            "target must be a chainedform.Plan or a VehicleTrajectory (from plan_vehicle), "
            f"got {type(target).__name__}"
        )
    design = TVLQR() if controller is None else controller
    if not isinstance(design, ControllerDesign):
        raise TypeError(
            "controller must be a controller design such as OpenLoop() or TVLQR(Q=..., R=...), "
            f"got {type(design).__name__}"
        )
    pert = Perturbation() if perturbation is None else perturbation
    if not isinstance(pert, Perturbation):
        raise TypeError(f"perturbation must be a Perturbation, got {type(pert).__name__}")
    plant = Plant(reference, pert)
    if sample_time is not None:
        sample_time = positive_float(sample_time, "sample_time")
    elif pert.has_noise:
        raise ValueError(
            "measurement_noise needs a sampled controller: give sample_time= (s), the period "
            "at which the controller measures"
        )
    solver = check_method(solver, "solver")
    supervisor = None if replanning is None else Supervisor(replanning, reference, max_angle)
    duration = reference.plan.duration
    step = (
        (duration / 400.0 if duration > 0 else 1.0)
        if output_step is None
        else positive_float(output_step, "output_step")
    )
    run = Run(
        reference,
        design,
        plant,
        supervisor,
        sample_time,
        seed,
        step,
        solver,
        positive_float(rtol, "rtol"),
        positive_float(atol, "atol"),
    )
    t, x = reference.t0, plant.initial_state()
    run.record(np.array([t]), x[None, :], reference.piece_index(t))
    stop, message = "", ""
    while not stop:
        t, x, outcome, detail = run.track(t, x)
        ref = run.reference
        if outcome in ("left_chart", "integration_failed"):
            stop = str(outcome)
            message = f"the run stopped: {detail}"
            break
        y = run.measure(x)
        if outcome is None:  # the plan ended
            error = float(np.max(np.abs(y - run.goal)))
            if supervisor is None:
                stop, message = "finished", f"the plan ended at t = {t:.6g} s (no replanning)"
                break
            if supervisor.converged(error):
                stop = "converged"
                message = (
                    f"measured end error {error:.3e} <= tolerance {supervisor.policy.tolerance:g} "
                    f"at t = {t:.6g} s after {supervisor.n_replans} replans"
                )
                break
            if not supervisor.budget_left:
                stop = "budget"
                message = (
                    f"the replanning budget ({supervisor.policy.budget}) is spent; measured end "
                    f"error {error:.3e} > tolerance {supervisor.policy.tolerance:g}"
                )
                break
            trigger = "end"
        else:
            trigger = str(outcome)
            error = float(np.max(np.abs(y - run.reference_state(t, ref.piece_index(t)))))
            if trigger == "switch":
                error = float(np.max(np.abs(y - run.goal)))
        failed = run.replan(t, x, trigger, error, y)
        if failed is not None:
            stop = failed
            last = supervisor.events[-1].reason if supervisor and supervisor.events else ""
            message = f"replanning at t = {t:.6g} s ({trigger}) failed: {last}".rstrip(": ")
            if failed == "left_chart" and not last:
                message = f"the measured state at t = {t:.6g} s is outside the chart"
    times = np.concatenate(run.out_t)
    states = np.concatenate(run.out_x)
    refs = np.concatenate(run.out_r)
    return ClosedLoopResult(
        t=times,
        states=states,
        inputs=np.concatenate(run.out_f),
        reference_states=refs,
        tracking_error=np.max(np.abs(states - refs), axis=1),
        goal=run.goal,
        events=tuple(supervisor.events) if supervisor is not None else (),
        references=tuple(run.references),
        stop_reason=stop,
        message=message,
        vehicle=reference.vehicle,
        true_vehicle=plant.true_vehicle,
        n_rhs=run.n_rhs,
    )
