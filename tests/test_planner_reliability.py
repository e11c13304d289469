"""Planners never return a silent wrong answer: verified plans at every scale, or a clear error.

The contract checked here, on extreme, odd and scaled inputs: ``cf.plan`` returns a plan
whose exact end state is the goal to ``1e-9`` of the problem's scale and that keeps every
bound it was given, with ``plan.status["verified"]``; otherwise it raises an exception that
subclasses ``ValueError``/``TypeError`` (bad input, out of range, infeasible bound) or
``SolverError`` (an honest refusal), never anything else and never a plan that misses.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainedform as cf

#: The planners' own tolerance on the end state (relative to the problem's scale).
GOAL_RTOL = 1e-9

finite = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)
positions = st.tuples(finite, finite, finite)


def _weights(model: cf.ChainedForm) -> np.ndarray:
    # The chain's dilation: xi1, xi2 -> lam, xi_j -> lam**(j - 1), every derivative alike.
    return np.tile([1.0, 1.0, *range(2, model.length)], model.order)


def _relative_miss(plan: cf.Plan, start: Any, goal: Any) -> float:
    """The end error, each coordinate relative to the problem's scale in the dilation."""
    model = plan.model
    z0, zf = model.state(start, "start"), model.state(goal, "goal")
    w = _weights(model)
    rho = max(float(np.max(np.maximum(np.abs(z0), np.abs(zf)) ** (1.0 / w))), 1e-150)
    return float(np.max(np.abs(plan.final_state - zf) / rho**w))


def _assert_verified(plan: cf.Plan, start: Any, goal: Any, **bounds: Any) -> None:
    """The plan's exact end state is the goal and it keeps its bounds (independently of the
    planner's own check)."""
    assert _relative_miss(plan, start, goal) <= GOAL_RTOL
    assert plan.status is not None and plan.status["verified"] is True
    assert plan.status["relative_error"] <= plan.status["tolerance"]
    if "max_input" in bounds:
        u = np.broadcast_to(bounds["max_input"], 2)
        assert np.all(plan.peak_inputs() <= u * (1 + 1e-9))


def _plan_or_refusal(start: Any, goal: Any, **kwargs: Any) -> cf.Plan | None:
    try:
        return cf.plan(start, goal, **kwargs)
    except (ValueError, TypeError, cf.SolverError) as exc:
        assert str(exc)  # every refusal says what is wrong
        return None


# ----------------------------------------------------------------------------- scaling


@settings(max_examples=60, deadline=None)
@given(p0=positions, pf=positions, decade=st.integers(-12, 12))
def test_default_plan_is_exact_at_every_scale(p0: tuple, pf: tuple, decade: int) -> None:
    # The paper's five steps with the default level: a level far from the problem's xi2 is
    # lost to rounding, so the planner falls back to levels at the start's or goal's xi2.
    lam = 10.0**decade
    start, goal = np.array(p0) * lam, np.array(pf) * lam
    plan = cf.plan(start, goal)
    _assert_verified(plan, start, goal)


@settings(max_examples=40, deadline=None)
@given(p0=positions, pf=positions, decade=st.integers(-12, 12))
def test_optimised_plans_are_exact_at_every_scale_or_refused(
    p0: tuple, pf: tuple, decade: int
) -> None:
    lam = 10.0**decade
    start, goal = np.array(p0) * lam, np.array(pf) * lam
    for kwargs in ({"sequence": "two_level", "total_duration": 4.0}, {"method": "holonomy"}):
        plan = _plan_or_refusal(start, goal, **kwargs)
        if plan is not None:
            _assert_verified(plan, start, goal)


@settings(max_examples=30, deadline=None)
@given(p0=positions, pf=positions, decade=st.integers(-8, 8))
def test_first_order_planners_are_exact_at_every_scale(p0: tuple, pf: tuple, decade: int) -> None:
    model = cf.ChainedForm(1, 3)
    lam = 10.0**decade
    start, goal = np.array(p0) * lam, np.array(pf) * lam
    for method in ("state_switching", "murray_sastry"):
        plan = _plan_or_refusal(start, goal, model=model, method=method)
        if plan is not None:
            _assert_verified(plan, start, goal)


def test_scaled_problem_keeps_its_relative_accuracy() -> None:
    base_start, base_goal = np.array([3.0, 0.5, 1.0]), np.zeros(3)
    for decade in range(-12, 13, 3):
        lam = 10.0**decade
        start, goal = base_start * lam, base_goal * lam
        plan = cf.plan(start, goal)
        assert _relative_miss(plan, start, goal) <= GOAL_RTOL, decade


# ----------------------------------------------------------------- classes of findings


def test_large_coordinates_next_to_the_level_are_planned_exactly() -> None:
    start = [3e12, 5e11, 1e12]
    for kwargs in ({}, {"sequence": "two_level", "total_duration": 4.0}):
        plan = cf.plan(start, [0, 0, 0], **kwargs)
        _assert_verified(plan, start, [0, 0, 0])
    plan = cf.plan([3e99, 5e98, 1e99], [0, 0, 0])
    _assert_verified(plan, [3e99, 5e98, 1e99], [0, 0, 0])
    assert plan.meta is not None and "fallback" in plan.meta  # the level was moved


def test_a_chosen_level_that_rounding_loses_is_refused_not_missed() -> None:
    with pytest.raises(cf.SolverError, match="misses the goal"):
        cf.plan([3e40, 5e39, 1e40], [0, 0, 0], switch_value=1.0)


def test_tiny_xi2_bounds_keep_the_xi2_phases() -> None:
    plan = cf.plan([0, 0, 1], [0, 0, 0], sequence="two_level", max_input=1, max_abs_xi2=1e-8)
    _assert_verified(plan, [0, 0, 1], [0, 0, 0], max_input=1.0)
    assert plan.status is not None and plan.status["margins"]["max_abs_xi2"] >= -1e-17


def test_a_bound_the_moving_start_breaks_is_infeasible() -> None:
    with pytest.raises(cf.InfeasibleError, match=r"smallest bound that works is max_abs_xi2=0\.3"):
        cf.plan(
            [1, 0.3, 2, 0.5, -0.7, 1.2],
            [0, 0, 0],
            sequence="two_level",
            max_input=(1, 1),
            max_abs_xi2=0.2,
        )


@pytest.mark.parametrize(
    "value",
    [
        np.array([3 + 1j, 0.5, 1.0]),
        np.array([True, False, True]),
        ["3", "0.5", "1"],
        [10**400, 0, 0],
    ],
)
def test_no_silent_coercion_of_states(value: Any) -> None:
    with pytest.raises(TypeError, match="start must be an array of real numbers"):
        cf.plan(value, [0, 0, 0])


def test_no_silent_coercion_of_times() -> None:
    plan = cf.paper_example()
    with pytest.raises(TypeError, match="real numbers"):
        plan.states(np.array([0.5 + 1j]))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"phase_duration": 1e-200}, "phase_duration"),
        ({"phase_duration": 1e200}, "phase_duration"),
        ({"switch_value": 1e300}, "switch_value"),
        ({"switch_value": 1e-300}, "switch_value"),
        ({"max_input": 1e-300}, "max_input"),
        ({"total_duration": 1e-200}, "total_duration"),
        ({"max_abs_xi2": 1e300}, "max_abs_xi2"),
    ],
)
def test_out_of_range_options_are_refused_up_front(kwargs: dict[str, Any], name: str) -> None:
    with pytest.raises(ValueError, match=name):
        cf.plan([3, 0.5, 1], [0, 0, 0], **kwargs)


def test_out_of_range_states_are_refused() -> None:
    with pytest.raises(ValueError, match="representable range"):
        cf.plan([3e101, 0, 0], [0, 0, 0])


def test_phase_arithmetic_does_not_overflow_inside_the_range() -> None:
    # The extremes of the range: finite energies and peaks, no OverflowError.
    for duration in (1e-30, 1e30):
        plan = cf.plan([3, 0.5, 1], [0, 0, 0], phase_duration=duration)
        assert math.isfinite(plan.energy())
        assert np.all(np.isfinite(plan.peak_inputs()))
    phase = cf.Phase(1, 0.0, 1e-30, 1e100, cf.Sinusoid(), 3)
    assert phase.energy() == math.inf  # beyond the floating-point range: inf, not an exception
    assert math.isfinite(cf.Phase(2, 0.0, 1e30, 1e-100).energy())


def test_min_duration_refuses_nan() -> None:
    with pytest.raises(ValueError, match="displacement"):
        cf.min_duration("sinusoid", float("nan"), 1.0)


def test_every_plan_carries_its_status_and_files_keep_it(tmp_path: Any) -> None:
    plans = [
        cf.plan([3, 0.5, 1], [0, 0, 0]),
        cf.plan([3, 0.5, 1], [0, 0, 0], sequence="two_level", max_input=1.0),
        cf.plan([3, 0.5, 1], [3, 0.5, 1]),
        cf.plan([3, 0.5, 1], [0, 0, 0], method="holonomy"),
        cf.plan([3, 0.5, 1, 2], [0, 0, 0, 0], model=cf.ChainedForm(1, 4)),
        cf.plan([3, 0.5, 1, 2], [0, 0, 0, 0], model=cf.ChainedForm(1, 4), method="murray_sastry"),
    ]
    for k, plan in enumerate(plans):
        assert plan.status is not None and plan.status["verified"] is True
        path = cf.save_plan(plan, tmp_path / f"p{k}.json")
        assert cf.load_plan(path).status == plan.status
    batch = cf.plan(np.array([[3, 0.5, 1], [1, 2, 3]]), np.zeros(3))
    assert batch.status is not None and batch.status["verified"] is True
    assert batch[1].status == batch.status


def test_batches_that_rounding_would_break_are_refused_with_their_indices() -> None:
    start = np.array([[3.0, 0.5, 1.0], [3e40, 5e39, 1e40]])
    with pytest.raises(cf.SolverError, match=r"problems \[1\]"):
        cf.plan(start, np.zeros(3))


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"bogus_option": 1}, "refused by IPOPT"),
        ({"tol": -1}, r"solver_options\['tol'\] must be positive"),
        ({"max_iter": "many"}, r"solver_options\['max_iter'\] must be a non-negative integer"),
    ],
)
def test_ipopt_option_errors_name_the_option(options: dict[str, Any], match: str) -> None:
    pytest.importorskip("casadi", reason="needs the ocp extra (CasADi)")
    with pytest.raises(ValueError, match=match):
        cf.plan(
            [3, 0.5, 1],
            [0, 0, 0],
            method="ocp",
            total_duration=4.0,
            n_intervals=20,
            solver_options=options,
        )


# --------------------------------------------------------------------------------- fuzz

extreme = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e-150, 1e150, 1e100, 1e101, 5e-324]),
    st.floats(min_value=-1e6, max_value=1e6),
)
odd_array = st.one_of(
    st.lists(extreme, min_size=3, max_size=3),
    st.lists(extreme, min_size=0, max_size=7),
    st.just(np.array([1 + 2j, 0.0, 1.0])),
    st.just(np.array([True, False, True])),
    st.just(np.array([1, 2, 3], dtype=np.int8)),
    st.just(np.array([1.0, 2.0, 3.0], dtype=np.float32)),
    st.just(np.array(["1", "2", "3"])),
    st.just(np.array([1, None, 3], dtype=object)),
    st.just([[1.0, 2.0, 3.0], [4.0, 5.0]]),
    st.just(None),
)
option_values = st.one_of(extreme, st.just("optimal"), st.just(None), st.booleans())
ARGUMENTS = (
    "start",
    "goal",
    "switch_value",
    "phase_duration",
    "total_duration",
    "max_input",
    "max_abs_xi2",
    "displacement",
    "levels",
    "xi2",
    "rescale",
    "goal",
    "sequence",
    "objective",
)


@settings(max_examples=300, deadline=None)
@given(
    start=odd_array,
    goal=odd_array,
    options=st.dictionaries(
        st.sampled_from(
            ["switch_value", "phase_duration", "total_duration", "max_input", "max_abs_xi2"]
        ),
        option_values,
        max_size=3,
    ),
    sequence=st.sampled_from(["paper", "two_level", "three_phase"]),
)
def test_plan_fuzz_returns_a_verified_plan_or_a_named_refusal(
    start: Any, goal: Any, options: dict[str, Any], sequence: str
) -> None:
    options = {k: v for k, v in options.items() if v is not None}
    if sequence != "paper":
        options.pop("switch_value", None)
        options["sequence"] = sequence
    try:
        plan = cf.plan(start, goal, **options)
    except (ValueError, TypeError) as exc:
        text = str(exc)
        assert "\n" not in text.strip() or len(text) < 2000
        assert any(name in text for name in ARGUMENTS), text
        return
    except cf.SolverError as exc:
        assert "misses" in str(exc) or "solver" in str(exc).lower() or str(exc)
        return
    _assert_verified(plan, start, goal, **{k: options[k] for k in ("max_input",) if k in options})


@pytest.mark.parametrize("decade", [-12, -6, -3, 0])
def test_min_energy_keeps_its_relative_accuracy_at_every_scale(decade: int) -> None:
    # Problems far from unit size are solved through the chain's dilation at size 1. Scaled
    # up (xi3 small next to xi1 xi2), the optimum's own xi3 excursions grow like the square
    # of the scale and rounding reaches the tolerance near 1e6: there it refuses instead.
    start = np.array([3.0, 0.5, 1.0]) * 10.0**decade
    plan = cf.plan(start, [0, 0, 0], method="min_energy")
    _assert_verified(plan, start, [0, 0, 0])
