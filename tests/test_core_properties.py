"""Hypothesis properties of the state-switching planner over random equilibria."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import chainedform as cf

coord = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
position = st.tuples(coord, coord, coord)
switch = st.one_of(st.floats(0.2, 3.0), st.floats(-3.0, -0.2))
duration = st.floats(0.1, 10.0)


def _scale(start: tuple[float, ...], goal: tuple[float, ...], c: float) -> float:
    # The problem's scale: its coordinates and the displacements the plan makes (|D3| / |c|).
    return 1.0 + max(map(abs, (*start, *goal))) + abs(goal[2] - start[2]) / abs(c) + abs(c)


@given(start=position, goal=position, c=switch, dur=duration)
def test_closed_form_lands_on_the_goal(
    start: tuple[float, float, float], goal: tuple[float, float, float], c: float, dur: float
) -> None:
    plan = cf.plan(start, goal, switch_value=c, phase_duration=dur)
    err = np.max(np.abs(plan.final_state - np.array([*goal, 0, 0, 0])))
    # Only rounding of a handful of additions: far below 1e-9 of the scale.
    assert err <= 1e-9 * _scale(start, goal, c)
    assert len(plan) <= 5
    assert all(s.displacement != 0.0 for s in plan.segments)
    np.testing.assert_allclose(plan.duration, dur * len(plan), rtol=1e-14)


@given(start=position, goal=position, c=switch, dur=duration)
def test_simulator_agrees_with_the_closed_form(
    start: tuple[float, float, float], goal: tuple[float, float, float], c: float, dur: float
) -> None:
    plan = cf.plan(start, goal, switch_value=c, phase_duration=dur)
    if len(plan) == 0:
        return
    sim = cf.simulate(plan, t_eval=plan.time_grid(60))
    assert sim.max_deviation is not None
    # DOP853 at rtol 1e-11 restarted at every switch: the global error is ~1e-10 of the scale.
    assert sim.max_deviation <= 1e-7 * _scale(start, goal, c)
    assert sim.final_error is not None and sim.final_error <= 1e-7 * _scale(start, goal, c)


@given(start=position, goal=position, c=switch)
def test_xi3_minus_c_xi1_is_invariant_during_step_2(
    start: tuple[float, float, float], goal: tuple[float, float, float], c: float
) -> None:
    plan = cf.plan(start, goal, switch_value=c)
    for seg, z0 in zip(plan.segments, plan.boundary_states, strict=False):
        if seg.input == 1 and abs(z0[1] - c) < 1e-12:
            z = seg.flow(z0, np.linspace(0, seg.duration, 9))
            invariant = z[:, 2] - c * z[:, 0]
            np.testing.assert_allclose(invariant, invariant[0], atol=1e-9 * _scale(start, goal, c))
