"""Closed-loop simulation: nominal reproduction, the perturbed plant, determinism, saturation."""

from __future__ import annotations

import numpy as np
import pytest

import chainedform as cf
from chainedform.tracking import (
    TVLQR,
    OpenLoop,
    Perturbation,
    Replanning,
    simulate_closed_loop,
)
from chainedform.tracking.plant import Plant
from chainedform.tracking.reference import Reference
from chainedform.vehicles import Hovercraft, PPRArm, plan_vehicle, simulate_vehicle

# Reproduction of a plan by the nominal closed loop: the feedback is zero on the plan, so
# only integration error (DOP853, rtol 1e-10, damped by the feedback) separates them.
REPRODUCE = 1e-9


@pytest.fixture(scope="module")
def hover():
    return plan_vehicle("hovercraft", (-0.4, 0.15, 0.0), (0, 0, 0), phase_duration=0.6)


@pytest.fixture(scope="module")
def arm():
    return plan_vehicle("ppr", (-0.4, 0.15, 0.0), (0, 0, 0), phase_duration=0.6)


@pytest.mark.parametrize(
    "design",
    # Physical coordinates: R scaled to the inputs (N, N m) as Bryson's rule suggests.
    [TVLQR(), TVLQR(coordinates="physical", R=[1e-2, 1e2])],
    ids=["chained", "physical"],
)
def test_tvlqr_on_the_nominal_vehicle_reproduces_the_plan(hover, arm, design):
    for traj in (hover, arm) if design.coordinates == "chained" else (hover,):
        result = simulate_closed_loop(traj, design)
        assert result.stop_reason == "finished"
        assert np.max(np.abs(result.states - traj.states(result.t))) < REPRODUCE
        assert np.max(result.tracking_error) < REPRODUCE
        np.testing.assert_allclose(result.inputs, traj.inputs(result.t), rtol=0, atol=1e-7)


@pytest.mark.parametrize(
    ("model", "method", "options", "rtol"),
    [
        # The car's kinematic chain; a third-order chain, whose last coordinate is a triple
        # integral of products, integrated more tightly.
        (cf.ChainedForm(order=1, length=4), "min_energy", {"total_duration": 2.0}, 1e-10),
        (cf.ChainedForm(order=3, length=3), "state_switching", {"phase_duration": 0.5}, 1e-11),
    ],
    ids=["order1_length4", "order3_length3"],
)
def test_tvlqr_on_chained_plans_of_other_models_reproduces_them(model, method, options, rtol):
    start = np.linspace(0.3, -0.2, model.length)
    plan = cf.plan(start, np.zeros(model.length), model=model, method=method, **options)
    result = simulate_closed_loop(plan, TVLQR(), rtol=rtol, atol=1e-2 * rtol)
    assert np.max(np.abs(result.states - plan.states(result.t))) < REPRODUCE
    assert result.angle_error is None
    assert result.end_error < REPRODUCE


def test_open_loop_matches_the_independent_vehicle_simulation(hover):
    # Both integrate the same physical model under the same inputs (rtol 1e-12).
    result = simulate_closed_loop(hover, OpenLoop(), rtol=1e-12, atol=1e-13)
    check = simulate_vehicle(hover, t_eval=result.t)
    np.testing.assert_allclose(result.states, check.states, rtol=0, atol=1e-10)


def test_the_perturbed_plant_applies_parameters_forces_and_gains():
    v = Hovercraft(mass=2.0, inertia=0.5)
    traj = plan_vehicle(v, (-0.4, 0.15, 0.0), (0, 0, 0), phase_duration=0.6)
    pert = Perturbation(parameters={"mass": 1.5}, input_gain=(0.5, 2.0), force=(1.0, 2.0, 0.3))
    plant = Plant(Reference.of(traj), pert)
    assert plant.true_vehicle == Hovercraft(mass=3.0, inertia=0.5)
    q = np.array([0.1, 0.2, 0.3, 0.0, 0.0, 0.0])
    f = np.array([4.0, 0.1])
    dq = plant.rhs(q, f, plant.force_at(0.0, None))
    # m x'' = g F cos th + Fx, m y'' = g F sin th + Fy, J th'' = g tau + torque.
    np.testing.assert_allclose(dq[3], (0.5 * 4.0 * np.cos(0.3) + 1.0) / 3.0, rtol=1e-14)
    np.testing.assert_allclose(dq[4], (0.5 * 4.0 * np.sin(0.3) + 2.0) / 3.0, rtol=1e-14)
    np.testing.assert_allclose(dq[5], (2.0 * 0.1 + 0.3) / 0.5, rtol=1e-14)
    assert plant.force_at(traj.t_end, None) is None  # the force stops with the plan


def test_arm_forces_go_through_its_true_mass_matrix(arm):
    pert = Perturbation(parameters={"m3": 1.2}, force=(0.5, -0.2, 0.05))
    plant = Plant(Reference.of(arm), pert)
    q = np.array([0.1, 0.2, 0.3, 0.4, -0.1, 0.2])
    f = np.array([1.0, -2.0])
    true = PPRArm(m3=1.2)
    expected = true.dynamics(q, f)
    expected[3:] += np.linalg.solve(true.mass_matrix(q), [0.5, -0.2, 0.05])
    np.testing.assert_allclose(plant.rhs(q, f, plant.force), expected, rtol=1e-13)


def test_tracking_beats_the_open_loop_under_model_error(hover):
    pert = Perturbation(parameters={"mass": 1.2, "inertia": 1.2}, force=(0.0, 0.1, 0.0))
    open_loop = simulate_closed_loop(hover, OpenLoop(), perturbation=pert)
    tracked = simulate_closed_loop(hover, TVLQR(), perturbation=pert)
    assert open_loop.end_error > 1e-2
    assert tracked.end_error < 0.5 * open_loop.end_error


def test_noise_and_random_forces_are_seeded(hover):
    pert = Perturbation(force_std=(0.2, 0.2, 0.0), measurement_noise=1e-3)
    kwargs = {"perturbation": pert, "sample_time": 0.05, "rtol": 1e-8, "atol": 1e-10}
    a = simulate_closed_loop(hover, TVLQR(), seed=7, **kwargs)
    b = simulate_closed_loop(hover, TVLQR(), seed=7, **kwargs)
    c = simulate_closed_loop(hover, TVLQR(), seed=8, **kwargs)
    np.testing.assert_array_equal(a.states, b.states)
    assert np.max(np.abs(a.states - c.states)) > 1e-6
    assert a.end_error > 0.0


def test_sampled_controller_without_errors_reproduces_the_plan(hover):
    result = simulate_closed_loop(hover, TVLQR(), sample_time=0.05)
    assert np.max(np.abs(result.states - hover.states(result.t))) < REPRODUCE


def test_saturation_bounds_the_commanded_inputs(hover):
    limits = 0.8 * hover.peak_inputs()
    pert = Perturbation(parameters={"mass": 1.2})
    result = simulate_closed_loop(hover, TVLQR(saturation=tuple(limits)), perturbation=pert)
    assert np.all(result.peak_inputs <= limits * (1 + 1e-12))
    assert np.any(result.peak_inputs >= limits * (1 - 1e-9))  # the limit is reached


def test_initial_error_and_the_chained_plant_with_an_input_gain():
    plan = cf.plan([0.5, 0.1, -0.2], [0, 0, 0], switch_value=0.5, phase_duration=0.5)
    pert = Perturbation(input_gain=0.9, initial_error=[0.01, 0, 0, 0, 0, 0])
    open_loop = simulate_closed_loop(plan, OpenLoop(), perturbation=pert)
    np.testing.assert_allclose(open_loop.states[0], plan.start + np.array([0.01, 0, 0, 0, 0, 0]))
    closed = simulate_closed_loop(plan, TVLQR(), perturbation=pert, replanning=Replanning())
    assert closed.stop_reason == "converged"
    assert closed.end_error <= 1e-4 < open_loop.end_error


def test_result_views(hover):
    result = simulate_closed_loop(hover, OpenLoop())
    assert result.t.shape[0] == result.states.shape[0] == result.inputs.shape[0]
    assert result.reference_states.shape == result.states.shape
    assert result.duration == pytest.approx(hover.duration)
    assert "finished" in repr(result)
    assert result.references[0].plan is hover.plan
