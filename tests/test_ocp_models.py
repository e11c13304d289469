"""The optimal-control baseline (method "ocp") on chained forms of other orders and lengths.

The transcription's step is the exact flow of constant inputs on every model (tested
without CasADi); IPOPT then lands on random goals, minimises time under bounds, warm-starts
from time-scaled plans, and agrees with min_energy where both apply.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import chainedform as cf
from chainedform.planners._ocp_flow import constant_input_flow

HAS_CASADI = importlib.util.find_spec("casadi") is not None
needs_casadi = pytest.mark.skipif(not HAS_CASADI, reason="casadi (chainedform[ocp]) is missing")

#: A fast subset of models for IPOPT (12 to 40 intervals).
MODELS = [cf.ChainedForm(1, 3), cf.ChainedForm(1, 4), cf.ChainedForm(3, 3), cf.ChainedForm(2, 4)]


def _scale(*states: np.ndarray) -> float:
    return max(1.0, float(np.max(np.abs(np.concatenate(states)))))


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("length", [3, 4, 5, 6])
def test_transcription_step_is_the_exact_flow_of_constant_inputs(order, length):
    """The step (pure arithmetic, usable on CasADi symbols) against the core engine's flow of
    a constant-input segment: the same polynomial, summed differently (rounding, 1e-13 of
    the states' size)."""
    model = cf.ChainedForm(order, length)
    rng = np.random.default_rng(10 * order + length)
    for _ in range(5):
        z0 = rng.normal(size=model.n_states) * 2.0
        u = rng.normal(size=2) * 3.0
        h = float(rng.uniform(0.05, 2.0))
        exact = cf.PolynomialSegment.constant(0.0, h, u).end_state(z0, model=model)
        step = np.array(constant_input_flow(model, list(z0), u[0], u[1], h))
        np.testing.assert_allclose(step, exact, rtol=0, atol=1e-13 * _scale(exact))


@needs_casadi
def test_transcription_step_is_symbolic() -> None:
    import casadi as ca

    model = cf.ChainedForm(3, 4)
    x = ca.SX.sym("x", model.n_states)
    u = ca.SX.sym("u", 2)
    h = ca.SX.sym("h")
    step = ca.Function(
        "f",
        [x, u, h],
        [ca.vertcat(*constant_input_flow(model, list(ca.vertsplit(x)), u[0], u[1], h))],
    )
    z0, uu = np.linspace(-1.0, 1.0, model.n_states), np.array([0.7, -1.3])
    exact = cf.PolynomialSegment.constant(0.0, 0.8, uu).end_state(z0, model=model)
    np.testing.assert_allclose(np.array(step(z0, uu, 0.8)).ravel(), exact, rtol=0, atol=1e-13)


@needs_casadi
@pytest.mark.parametrize("model", MODELS, ids=str)
def test_energy_plans_land_on_random_goals(model):
    rng = np.random.default_rng(model.order * 10 + model.length)
    start = rng.uniform(-1.0, 1.0, model.n_states) * (0.5 if model.order > 1 else 1.0)
    goal = model.state(rng.uniform(-1.0, 1.0, model.length))
    plan = cf.plan(start, goal, model=model, method="ocp", total_duration=3.0, n_intervals=24)
    assert plan.model == model and len(plan.segments) == 24
    # Start and goal are bounds on the NLP's variables and the step is exact: the end error
    # is IPOPT's constraint tolerance (1e-12) accumulated over the intervals.
    scale = _scale(start, goal)
    np.testing.assert_allclose(plan.final_state, goal, rtol=0, atol=1e-9 * scale)
    sim = cf.simulate(plan, t_eval=plan.breakpoints)
    amplitude = max(scale, float(np.max(np.abs(plan.boundary_states))))
    np.testing.assert_allclose(sim.final_state, goal, rtol=0, atol=1e-8 * amplitude)
    # The NLP's energy h sum |U|^2 is the plan's exact energy.
    h = 3.0 / 24
    inputs = plan.inputs(plan.breakpoints[:-1])
    assert plan.energy() == pytest.approx(h * float(np.sum(inputs**2)), rel=1e-12)


@needs_casadi
@pytest.mark.parametrize("model", [cf.ChainedForm(1, 4), cf.ChainedForm(3, 3)], ids=str)
def test_minimum_time_under_bounds(model):
    start = model.state(np.zeros(model.length))
    goal = model.state(np.linspace(0.4, 0.8, model.length))
    bounds = (2.0, 2.0)
    plan = cf.plan(
        start, goal, model=model, method="ocp", objective="time", max_input=bounds, n_intervals=30
    )
    np.testing.assert_allclose(plan.final_state, goal, rtol=0, atol=1e-9)
    # Bounds are IPOPT variable bounds, honoured up to its bound relaxation (1e-8 relative).
    assert np.all(plan.peak_inputs() <= np.array(bounds) * (1 + 1e-7))
    # No faster than moving xi1 alone by its displacement, rest to rest, bang-bang.
    shortest = cf.min_duration("bang_bang", float(goal[0]), bounds[0], order=model.order)
    assert plan.duration >= shortest * (1 - 1e-9)


@needs_casadi
def test_warm_start_is_time_scaled_for_any_order():
    # Time scaling of order k: u -> alpha^k u(alpha t), derivatives d times alpha^d; the
    # energy at fixed end points scales as T^-(2k - 1).
    model = cf.ChainedForm(3, 3)
    start, goal = [0.0, 0.0, 0.0], [0.5, -0.3, 0.4]
    short = cf.plan(start, goal, model=model, method="ocp", total_duration=2.0, n_intervals=20)
    long = cf.plan(
        start, goal, model=model, method="ocp", total_duration=4.0, n_intervals=20, warm_start=short
    )
    assert long.energy() == pytest.approx(short.energy() / 2**5, rel=1e-8)
    assert long.meta is not None and long.meta["ipopt_iterations"] <= 5


@needs_casadi
def test_warm_start_of_another_model_is_refused():
    other = cf.plan([0, 0, 0], [1, 0, 0], model=cf.ChainedForm(1, 3), method="min_energy")
    with pytest.raises(ValueError, match="warm_start must be a plan of"):
        cf.plan(
            [0, 0, 0, 0],
            [1, 0, 0, 0],
            model=cf.ChainedForm(1, 4),
            method="ocp",
            total_duration=2.0,
            warm_start=other,
        )


@needs_casadi
@pytest.mark.parametrize("model", [cf.ChainedForm(1, 4), cf.ChainedForm(3, 4)], ids=str)
def test_start_equal_to_goal_gives_an_empty_plan(model):
    point = model.state(np.linspace(-0.5, 0.7, model.length))
    plan = cf.plan(point, point, model=model, method="ocp", total_duration=2.0)
    assert plan.segments == () and plan.meta is not None and plan.meta["method"] == "ocp"


@needs_casadi
@pytest.mark.parametrize("order", [1, 2, 3])
def test_min_energy_is_not_worse_than_ipopt_on_length3_chains(order):
    """The certified polynomial optimum (K = 8, 8, 10) against IPOPT with 200 piecewise-constant
    intervals: never more than 1e-3 worse (measured: 0.3e-5 to 4e-4 better on these)."""
    model = cf.ChainedForm(order, 3)
    rng = np.random.default_rng(order)
    for _ in range(2):
        start, goal = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        ref = cf.plan(
            start, goal, model=model, method="ocp", total_duration=3.0, n_intervals=200
        ).energy()
        poly = cf.plan(start, goal, model=model, method="min_energy", total_duration=3.0)
        assert poly.energy() <= ref * (1 + 1e-3)


@needs_casadi
def test_min_energy_against_ipopt_on_longer_chains():
    """On longer chains the polynomial of degree 7 (one piece of the whole interval) costs
    energy against 100 piecewise-constant intervals, and the local searches may end in
    different minima: within 10 % here (measured: -3 % to +7 %)."""
    for model in (cf.ChainedForm(1, 4), cf.ChainedForm(2, 4)):
        rng = np.random.default_rng(model.order * 10 + model.length)
        start, goal = rng.uniform(-1, 1, model.length), rng.uniform(-1, 1, model.length)
        ref = cf.plan(
            start, goal, model=model, method="ocp", total_duration=4.0, n_intervals=100
        ).energy()
        poly = cf.plan(start, goal, model=model, method="min_energy", total_duration=4.0)
        assert poly.energy() <= 1.1 * ref
