"""State switching from any start state (velocities allowed) to an equilibrium."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainedform as cf

coord = st.floats(-3.0, 3.0, allow_nan=False)
level = st.floats(-1.0, 1.0, allow_nan=False)
speed = st.one_of(st.just(0.0), st.floats(-2.0, 2.0, allow_nan=False))
state = st.tuples(coord, level, coord, speed, speed, speed)
goal_pos = st.tuples(coord, level, coord)


def _size(plan: cf.Plan, *points: tuple[float, ...]) -> float:
    # Problem size: coordinates, and the largest state reached (brake drift included).
    z = plan.boundary_states
    return 1.0 + max(abs(v) for p in points for v in p) + float(np.max(np.abs(z)))


def _check_lands(
    plan: cf.Plan, goal: tuple[float, float, float], *points: tuple[float, ...]
) -> None:
    err = np.max(np.abs(plan.final_state - np.array([*goal, 0, 0, 0])))
    # Closed form: a few dozen roundings, far below 1e-9 of the problem's size.
    assert err <= 1e-9 * _size(plan, *points)


@pytest.mark.parametrize(
    "z0",
    [
        (1.0, 0.3, 2.0, 0.5, -0.7, 1.2),  # generic: level v3/v1 = 2.4
        (1.0, 0.3, 2.0, 0.0, -0.7, 1.2),  # xi1' = 0 with xi3' != 0: no level works
        (1.0, 0.3, 2.0, 0.4, 0.0, 0.0),  # only xi1' moves: stop at level 0
        (0.0, 0.0, 0.0, 0.0, 1.0, 0.0),  # only xi2' moves
        (0.0, 0.5, 0.0, 0.0, 0.0, -0.3),  # only xi3' moves
        (0.0, 0.5, 0.0, 1.0, 0.0, 0.5),  # already at the right level v3/v1
    ],
)
@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"total_duration": 9.0},
        {"max_input": (1.0, 2.0)},
        {"max_input": (1.0, 2.0), "max_abs_xi2": 1.0, "profile": "bang_bang"},
        {"objective": "peak", "total_duration": 12.0, "profile": "min_energy"},
    ],
    ids=["equal", "energy", "time", "time-bounded", "peak"],
)
def test_special_cases_land_exactly_and_simulate(z0: tuple[float, ...], kwargs: dict) -> None:  # type: ignore[type-arg]
    goal = (-1.0, 0.2, 0.5)
    plan = cf.plan(z0, goal, sequence="two_level", **kwargs)
    _check_lands(plan, goal, z0)
    np.testing.assert_array_equal(plan.start, z0)
    if "total_duration" in kwargs:
        assert plan.duration == pytest.approx(kwargs["total_duration"], rel=1e-12)
    if "max_input" in kwargs:
        assert np.all(plan.peak_inputs() <= np.array(kwargs["max_input"]) * (1 + 1e-9))
    if "max_abs_xi2" in kwargs:
        t = plan.time_grid(4001)
        assert np.max(np.abs(plan.states(t)[:, 1])) <= kwargs["max_abs_xi2"] * (1 + 1e-12)
    if kwargs == {} or "profile" in kwargs:
        result = cf.simulate(plan)
        # Integration restarted at every switch and kink (rtol 1e-11): 1e-7 is generous.
        assert result.final_error is not None and result.final_error < 1e-7


def test_generic_brake_stops_at_the_level_v3_over_v1() -> None:
    plan = cf.plan((1.0, 0.3, 2.0, 0.5, -0.7, 1.2), (0, 0, 0), sequence="two_level")
    kinds = [seg.kind for seg in plan.segments[:3]]
    assert kinds == ["polynomial", "rest_to_rest", "polynomial"]
    z = plan.boundary_states
    # After stop2, xi2' = 0; after move2, xi2 = v3/v1 = 2.4; after stop1, at rest.
    assert z[1, 4] == pytest.approx(0.0, abs=1e-15)
    assert z[2, 1] == pytest.approx(2.4, rel=1e-15)
    np.testing.assert_allclose(z[3, 3:], 0.0, atol=1e-15)


def test_xi1_at_rest_with_xi3_moving_uses_two_levels() -> None:
    z0 = (0.0, 0.5, 0.0, 0.0, 0.0, -0.3)
    plan = cf.plan(z0, (0, 0, 0), sequence="two_level", phase_duration=0.5)
    z = plan.boundary_states
    # accel1 at level 0.5 gives xi1' = v* = -0.3 / (c1 - c0) with c1 = -0.5 (unit gap).
    assert z[1, 3] == pytest.approx(-0.3 / (-0.5 - 0.5), rel=1e-15)
    np.testing.assert_allclose(z[3, 3:], 0.0, atol=1e-15)


@settings(max_examples=30, deadline=None)
@given(
    z0=state,
    goal=goal_pos,
    seq=st.sampled_from(["two_level", "four_phase"]),
    bounds=st.tuples(st.floats(0.3, 3.0), st.floats(0.3, 3.0)),
    b_extra=st.one_of(st.none(), st.floats(0.1, 1.0)),
)
def test_random_moving_starts_respect_bounds(
    z0: tuple[float, ...],
    goal: tuple[float, float, float],
    seq: str,
    bounds: tuple[float, float],
    b_extra: float | None,
) -> None:
    b = None if b_extra is None else max(abs(z0[1]), abs(goal[1])) + b_extra
    try:
        plan = cf.plan(z0, goal, sequence=seq, max_input=bounds, max_abs_xi2=b)
    except cf.InfeasibleError as exc:
        # Only stopping xi2' can be infeasible, and the message says the bound that works.
        assert b is not None and "the smallest bound that works is" in str(exc)
        need = float(str(exc).rsplit("max_abs_xi2=", 1)[1])
        assert need > b
        plan = cf.plan(z0, goal, sequence=seq, max_input=bounds, max_abs_xi2=need * (1 + 1e-12))
        b = need * (1 + 1e-12)
    _check_lands(plan, goal, z0)
    assert np.all(plan.peak_inputs() <= np.array(bounds) * (1 + 1e-9))
    t = plan.time_grid(3001)
    # Sampling adds the rounding of absolute times over the shortest phase (see the levels tests).
    shortest = min((s.duration for s in plan.segments), default=1.0)
    slack = 1e-9 + 1e-13 * max(1.0, plan.t_end) / shortest
    assert np.all(np.max(np.abs(plan.inputs(t)), axis=0) <= np.array(bounds) * (1 + slack))
    if b is not None:
        assert np.max(np.abs(plan.states(t)[:, 1])) <= b * (1 + 1e-9)


@settings(max_examples=12, deadline=None)
@given(z0=state, goal=goal_pos, total=st.floats(2.0, 10.0))
def test_random_moving_starts_energy_over_a_fixed_time(
    z0: tuple[float, ...], goal: tuple[float, float, float], total: float
) -> None:
    plan = cf.plan(z0, goal, sequence="two_level", total_duration=total)
    _check_lands(plan, goal, z0)
    assert plan.duration == pytest.approx(total, rel=1e-12) or len(plan) == 0


def test_simulator_agrees_on_random_moving_starts() -> None:
    rng = np.random.default_rng(3)
    for _ in range(4):
        z0 = tuple(rng.uniform(-1, 1, 6))
        goal = tuple(rng.uniform(-1, 1, 3))
        plan = cf.plan(z0, goal, sequence="two_level", max_input=(1.0, 1.0), profile="bang_bang")
        result = cf.simulate(plan)
        assert result.final_error is not None and result.final_error < 1e-7
        assert result.max_deviation is not None and result.max_deviation < 1e-7


def test_moving_plans_round_trip_through_files(tmp_path) -> None:  # type: ignore[no-untyped-def]
    plan = cf.plan((1.0, 0.3, 2.0, 0.5, -0.7, 1.2), (0, 0, 0), sequence="two_level")
    back = cf.load_plan(cf.save_plan(plan, tmp_path / "m.json"))
    t = plan.time_grid(201)
    np.testing.assert_array_equal(back.states(t), plan.states(t))


def test_moving_goal_and_paper_sequence_are_refused() -> None:
    with pytest.raises(cf.NotAtRestError, match="goal must be at rest"):
        cf.plan((0, 0, 0), (1, 0, 0, 0.1, 0, 0), sequence="two_level")
    with pytest.raises(cf.NotAtRestError, match="sequence='two_level'"):
        cf.plan((0, 0, 0, 0.1, 0, 0), (1, 0, 0))


def test_stopping_xi2_beyond_the_bound_is_infeasible_with_a_clear_message() -> None:
    # xi2' = 2 at xi2 = 0.9 with |u2| <= 1 overshoots to 0.9 + 2**2 / 2 = 2.9.
    with pytest.raises(cf.InfeasibleError, match=r"max_abs_xi2=2\.9"):
        cf.plan(
            (0, 0.9, 0, 0, 2.0, 0),
            (0, 0, 0),
            sequence="two_level",
            max_input=(1, 1),
            max_abs_xi2=1.0,
        )
