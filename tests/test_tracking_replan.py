"""Replanning from the measured state: convergence, triggers, budgets, failures."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from chainedform.tracking import (
    TVLQR,
    OpenLoop,
    Perturbation,
    Replanning,
    replanning_methods,
    simulate_closed_loop,
)
from chainedform.vehicles import plan_vehicle

PERTURBED = Perturbation(parameters={"mass": 1.2, "inertia": 1.2}, force=(0.0, 0.1, 0.0))


@pytest.fixture(scope="module")
def hover():
    return plan_vehicle("hovercraft", (-0.4, 0.15, 0.0), (0, 0, 0), phase_duration=0.6)


def test_tracking_plus_replanning_reaches_the_goal(hover):
    result = simulate_closed_loop(
        hover, TVLQR(), perturbation=PERTURBED, replanning=Replanning(tolerance=1e-4)
    )
    assert result.stop_reason == "converged"
    assert result.end_error <= 1e-4
    assert result.events and all(e.trigger == "end" and e.ok for e in result.events)
    # Every replan starts where the previous plan ended, and tracks from the measured state.
    for event, ref in zip(result.events, result.references[1:], strict=True):
        assert ref.t0 == event.time
        i = int(np.searchsorted(result.t, event.time, side="right")) - 1
        np.testing.assert_allclose(
            hover.vehicle.from_chained(ref.plan.start), result.states[i], atol=1e-12
        )
    # Measured errors shrink from replan to replan.
    errors = [e.error for e in result.events]
    assert all(b < a for a, b in itertools.pairwise(errors))


def test_without_replanning_tracking_alone_leaves_an_error(hover):
    # Brockett: no smooth feedback finishes the job at the goal; TV-LQR alone stops short.
    result = simulate_closed_loop(hover, TVLQR(), perturbation=PERTURBED)
    assert result.stop_reason == "finished"
    assert result.end_error > 1e-3


def test_the_budget_stops_the_run_and_says_so(hover):
    result = simulate_closed_loop(
        hover, OpenLoop(), perturbation=PERTURBED, replanning=Replanning(budget=1, tolerance=1e-12)
    )
    assert result.stop_reason == "budget"
    assert result.n_replans == 1
    assert "budget (1) is spent" in result.message


def test_switch_and_threshold_triggers(hover):
    switches = simulate_closed_loop(
        hover,
        TVLQR(),
        perturbation=PERTURBED,
        replanning=Replanning(on_switch=True, budget=2, tolerance=1e-12),
    )
    # The first replan comes at the plan's first switch; the new (min_energy) plan is one
    # polynomial on two pieces, so the next decision is at the boundary of its pieces.
    assert [e.trigger for e in switches.events] == ["switch", "switch"]
    assert switches.events[0].time == pytest.approx(hover.plan.switch_times[0], abs=1e-12)
    assert switches.references[1].t_end == pytest.approx(
        switches.events[0].time + max(hover.duration, hover.t_end - switches.events[0].time)
    )
    threshold = simulate_closed_loop(
        hover,
        OpenLoop(),
        perturbation=PERTURBED,
        replanning=Replanning(error_threshold=1e-3, budget=1, tolerance=1e-12),
    )
    first = threshold.events[0]
    assert first.trigger == "threshold"
    assert first.time < hover.t_end
    # The event fires where the tracking error crosses the threshold.
    i = int(np.searchsorted(threshold.t, first.time, side="right")) - 1
    assert threshold.tracking_error[i] == pytest.approx(1e-3, rel=1e-6)


def test_sampled_threshold_and_noise_still_converge(hover):
    pert = Perturbation(parameters={"mass": 1.2}, measurement_noise=1e-7)
    result = simulate_closed_loop(
        hover, TVLQR(), perturbation=pert, replanning=Replanning(), sample_time=0.05,
        rtol=1e-8, atol=1e-10,
    )  # fmt: skip
    assert result.stop_reason == "converged"


def test_a_failing_replan_is_reported(hover):
    # The paper's sequence refuses a moving start: the supervisor stops and says why.
    result = simulate_closed_loop(
        hover, TVLQR(), perturbation=PERTURBED, replanning=Replanning("state_switching")
    )
    assert result.stop_reason == "replanning_failed"
    assert "two_level" in result.message
    assert result.events[-1].plan is None and not result.events[-1].ok


def test_replanning_methods_follow_the_declared_capabilities(hover):
    methods = replanning_methods(hover.vehicle.model)
    assert "min_energy" in methods and "holonomy" not in methods
    with pytest.raises(ValueError, match="holonomy cannot plan from a moving start"):
        simulate_closed_loop(hover, TVLQR(), replanning=Replanning("holonomy"))
    # On order 1 every state is at rest: any planner of the model may replan.
    assert "state_switching" in replanning_methods(
        plan_vehicle("unicycle", (0, 0, 0), (1, 0.5, 0)).vehicle.model
    )


def test_the_quick_start_of_the_tracking_docs():
    # docs/tracking.md: the README's hovercraft manoeuvre, 20 % heavier, pushed sideways.
    traj = plan_vehicle("hovercraft", (-1.5, 0.6, 0), (0, 0, 0), phase_duration=2,
                        switch_value=-0.5)  # fmt: skip
    errors = Perturbation(
        parameters={"mass": 1.2, "inertia": 1.2}, force=(0, 0.02 * traj.peak_inputs()[0], 0)
    )
    assert simulate_closed_loop(traj, OpenLoop(), perturbation=errors).position_error == (
        pytest.approx(1.32, abs=0.005)
    )
    run = simulate_closed_loop(traj, TVLQR(), perturbation=errors, replanning=Replanning())
    assert run.stop_reason == "converged" and run.n_replans == 3
    assert run.position_error < 1e-5 and run.angle_error < 1e-5 and run.velocity_error < 1e-5
    np.testing.assert_allclose(run.peak_inputs / traj.peak_inputs(), [1.206, 1.239], atol=5e-4)
    np.testing.assert_allclose([e.error for e in run.events], [0.21, 3.1e-3, 1.8e-4], rtol=0.05)
