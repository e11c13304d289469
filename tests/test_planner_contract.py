"""One contract for every registered planner, over every model it declares.

For each method and each chained form in a grid of orders 1..3 and lengths 3..6
that the method's capabilities contain: seeded random problems are planned, and
the plan must carry its model and the goal, start where asked, end at the goal
exactly (closed form) and under independent integration, round-trip through
JSON, and be empty when the start is the goal. Methods that declare a moving
start are also given one. Unsupported models must be refused naming the methods
that support them.
"""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

import chainedform as cf

GRID = [cf.ChainedForm(k, n) for k in (1, 2, 3) for n in (3, 4, 5, 6)]
HAS_CASADI = importlib.util.find_spec("casadi") is not None

#: Options that keep the slow baseline fast in this test (it is exact on every model).
FAST_OPTIONS = {"ocp": {"total_duration": 4.0, "n_intervals": 12}, "min_time": {"max_input": 1.0}}

#: Closed-form end state against the goal, relative to the problem's size: rounding only.
EXACT_RTOL = 1e-9
#: solve_ivp (DOP853, rtol 1e-11) against the goal, relative to the problem's size and the
#: plan's own amplitude (long chains amplify integration error by the input magnitudes).
SIM_RTOL = 1e-7


def _cases() -> list[tuple[str, cf.ChainedForm]]:
    out = []
    for name in cf.available_methods():
        for model in GRID:
            if model in cf.get_method(name).capabilities.models:
                out.append((name, model))
    return out


def _skip_if_missing(name: str) -> None:
    if name == "ocp" and not HAS_CASADI:
        pytest.skip("casadi (chainedform[ocp]) is not installed")


def _problems(model: cf.ChainedForm, seed: int, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-1.0, 1.0, model.length), rng.uniform(-1.0, 1.0, model.length))
        for _ in range(count)
    ]


def _check_plan(plan: cf.Plan, model: cf.ChainedForm, start: np.ndarray, goal: np.ndarray) -> None:
    z0, zf = model.state(start), model.state(goal)
    scale = max(1.0, float(np.max(np.abs(np.concatenate([z0, zf])))))
    assert isinstance(plan, cf.Plan)
    assert plan.model == model
    assert plan.meta is not None and plan.meta["method"]
    np.testing.assert_allclose(plan.meta["goal"], zf, rtol=0, atol=1e-15 * scale)
    np.testing.assert_array_equal(plan.start, z0)
    np.testing.assert_allclose(plan.final_state, zf, rtol=0, atol=EXACT_RTOL * scale)
    if plan.segments:
        sim = cf.simulate(plan, t_eval=np.array([plan.t0, plan.t_end]))
        amplitude = max(scale, float(np.max(np.abs(plan.boundary_states))))
        np.testing.assert_allclose(sim.final_state, zf, rtol=0, atol=SIM_RTOL * amplitude)
    again = cf.plan_from_dict(json.loads(json.dumps(cf.plan_to_dict(plan))))
    assert again.model == model
    np.testing.assert_array_equal(again.final_state, plan.final_state)


@pytest.mark.parametrize(("name", "model"), _cases(), ids=lambda v: str(v))
def test_every_planner_reaches_random_goals_on_every_declared_model(
    name: str, model: cf.ChainedForm
) -> None:
    _skip_if_missing(name)
    options = FAST_OPTIONS.get(name, {})
    count = 1 if name == "ocp" else 3
    for start, goal in _problems(model, seed=model.order * 10 + model.length, count=count):
        plan = cf.plan(start, goal, model=model, method=name, **options)
        _check_plan(plan, model, start, goal)


@pytest.mark.parametrize(("name", "model"), _cases(), ids=lambda v: str(v))
def test_start_equal_to_goal_gives_an_empty_plan(name: str, model: cf.ChainedForm) -> None:
    _skip_if_missing(name)
    point = np.linspace(-0.5, 0.7, model.length)
    plan = cf.plan(point, point, model=model, method=name, **FAST_OPTIONS.get(name, {}))
    assert plan.segments == ()
    np.testing.assert_array_equal(plan.final_state, model.state(point))


@pytest.mark.parametrize(("name", "model"), _cases(), ids=lambda v: str(v))
def test_moving_starts_where_declared(name: str, model: cf.ChainedForm) -> None:
    _skip_if_missing(name)
    caps = cf.get_method(name).capabilities
    if model.order == 1:
        pytest.skip("a first-order chain has no derivatives: every state is at rest")
    rng = np.random.default_rng(7)
    start = rng.uniform(-1.0, 1.0, model.n_states) * 0.5
    goal = rng.uniform(-1.0, 1.0, model.length)
    options = dict(FAST_OPTIONS.get(name, {}))
    if name == "state_switching":
        options["sequence"] = "two_level"
    if model in caps.moving_start:
        plan = cf.plan(start, goal, model=model, method=name, **options)
        _check_plan(plan, model, start, goal)
    else:
        with pytest.raises(cf.NotAtRestError, match="at rest"):
            cf.plan(start, goal, model=model, method=name, **options)


@pytest.mark.parametrize("name", cf.available_methods())
def test_unsupported_models_are_refused_naming_the_methods_that_support_them(name: str) -> None:
    caps = cf.get_method(name).capabilities
    missing = [m for m in GRID if m not in caps.models]
    if not missing:
        pytest.skip(f"{name} declares every model of the grid")
    model = missing[0]
    with pytest.raises(ValueError, match="does not plan for") as info:
        cf.plan(np.zeros(model.length), np.ones(model.length), model=model, method=name)
    for other in cf.methods_supporting(model):
        assert other in str(info.value)


def test_every_model_of_the_grid_has_a_planner() -> None:
    for model in GRID:
        assert cf.methods_supporting(model), model
