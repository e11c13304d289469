"""Plan evaluation: shapes, continuity, conventions, errors."""

from __future__ import annotations

import numpy as np
import pytest

import chainedform as cf


@pytest.fixture(scope="module")
def paper_plan() -> cf.Plan:
    return cf.paper_example()


def test_shapes_follow_the_input_shape(paper_plan: cf.Plan) -> None:
    assert paper_plan.states(1.5).shape == (6,)
    assert paper_plan.inputs(1.5).shape == (2,)
    assert paper_plan.states(np.linspace(0, 4, 7)).shape == (7, 6)
    assert paper_plan.states(np.zeros((2, 3))).shape == (2, 3, 6)
    assert paper_plan.inputs(np.zeros((2, 3))).shape == (2, 3, 2)
    assert paper_plan.breakpoints.shape == (5,)
    assert paper_plan.boundary_states.shape == (5, 6)


def test_states_are_continuous_at_switches(paper_plan: cf.Plan) -> None:
    eps = 1e-9
    for tb in paper_plan.switch_times:
        left, right = paper_plan.states([tb - eps, tb + eps])
        # States are C^1 with bounded second derivative: the jump over 2e-9 s is O(1e-8).
        np.testing.assert_allclose(left, right, atol=1e-7)


def test_inputs_are_right_continuous() -> None:
    # Cubic-free construction: constant inputs jump at t = 1; the value at 1 is the next segment's.
    a = cf.PolynomialSegment.constant(0.0, 1.0, (1.0, 0.0))
    b = cf.PolynomialSegment.constant(1.0, 1.0, (0.0, 2.0))
    plan = cf.Plan(np.zeros(6), [a, b])
    np.testing.assert_array_equal(plan.inputs([0.5, 1.0, 2.0]), [[1, 0], [0, 2], [0, 2]])


def test_time_outside_the_plan_is_rejected(paper_plan: cf.Plan) -> None:
    with pytest.raises(ValueError, match=r"times must lie in the plan's interval \[0.0, 4.0\]"):
        paper_plan.states([-0.1, 1.0])
    with pytest.raises(ValueError, match="interval"):
        paper_plan.inputs(4.5)
    with pytest.raises(ValueError, match="finite"):
        paper_plan.states([np.nan])


def test_segments_must_be_contiguous() -> None:
    with pytest.raises(ValueError, match="contiguous"):
        cf.Plan(np.zeros(6), [cf.Phase(1, 0, 1, 1.0), cf.Phase(2, 1.5, 1, 1.0)])


def test_start_shape_and_values_validated() -> None:
    with pytest.raises(ValueError, match=r"start must have shape \(6,\)"):
        cf.Plan(np.zeros(5), [])
    with pytest.raises(ValueError, match="finite"):
        cf.Plan([0, 0, np.inf, 0, 0, 0], [])


def test_empty_plan_stays_put() -> None:
    plan = cf.plan([1, 2, 3], [1, 2, 3], switch_value=2.0)
    # A start equal to the goal gives an empty plan on every planner (no excursion of xi2).
    assert plan.segments == ()
    np.testing.assert_allclose(plan.final_state, [1, 2, 3, 0, 0, 0], atol=1e-15)
    empty = cf.Plan([1, 2, 3, 0, 0, 0], [])
    assert empty.duration == 0.0 and empty.energy() == 0.0
    np.testing.assert_array_equal(empty.states([0.0, 0.0]), [[1, 2, 3, 0, 0, 0]] * 2)


def test_time_grid_contains_breakpoints(paper_plan: cf.Plan) -> None:
    grid = paper_plan.time_grid(10)
    assert set(paper_plan.breakpoints) <= set(grid)
    assert np.all(np.diff(grid) > 0)
    t, z, u = paper_plan.sample(50)
    assert z.shape == (t.size, 6) and u.shape == (t.size, 2)


def test_plan_is_immutable(paper_plan: cf.Plan) -> None:
    with pytest.raises(ValueError):
        paper_plan.start[0] = 1.0
    with pytest.raises(AttributeError):
        paper_plan.segments = ()  # type: ignore[misc]
