"""State switching on chained forms of length 3 and order k = 1, 2, 3.

The five steps carry over unchanged in displacement (at a held level ``c``,
``(xi3 - c xi1)^(k) = 0``); only the phases' order and the time split change:
energy ``e D**2 / T**(2k - 1)``, peak ``c abs(D) / T**k``, optimal split
``T_i ~ abs(D_i)**(1/k)``. Plans are checked against the goal by independent
integration (``cf.simulate``), against their bounds on exact peaks, and against
closed forms.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import chainedform as cf
from chainedform.planners._level_costs import cost, displacements
from chainedform.planners._levels import best_levels
from chainedform.planners._switching_equal import equal_phase_levels

ORDERS = (1, 2, 3)
PROFILES = ("sinusoid", "min_energy", "bang_bang")
SEQUENCES = ("paper", "two_level", "four_phase", "three_phase")
#: Independent integration (DOP853, rtol 1e-12) and the closed form against the goal,
#: relative to the plan's amplitude: rounding and integration error only.
RTOL = 1e-9

coord = st.floats(-2.0, 2.0, allow_nan=False)
position = st.tuples(coord, st.floats(-1.0, 1.0, allow_nan=False), coord)
bounds = st.tuples(st.floats(0.3, 3.0), st.floats(0.3, 3.0))
TIMINGS = {
    "equal": {"phase_duration": 1.3},
    "energy": {"total_duration": 5.0},
    "peak": {"objective": "peak", "total_duration": 5.0},
    "time": {"objective": "time"},
    "energy_bounded": {"total_duration": 5.0},
}


def _amplitude(plan: cf.Plan) -> float:
    return max(1.0, float(np.max(np.abs(plan.boundary_states))))


def _plan(
    order: int,
    start: tuple[float, ...],
    goal: tuple[float, ...],
    seq: str,
    prof: str,
    timing: str,
    u: tuple[float, float] | None,
) -> tuple[cf.Plan, dict[str, Any]]:
    kwargs: dict[str, Any] = {"sequence": seq, "profile": prof, **TIMINGS[timing]}
    if timing in ("time", "energy_bounded"):
        kwargs["max_input"] = u
    model = cf.ChainedForm(order, 3)
    try:
        return cf.plan(start, goal, model=model, **kwargs), kwargs
    except cf.InfeasibleError as exc:  # total_duration too short for the bounds
        assert "give total_duration >=" in str(exc)
        kwargs["total_duration"] = float(str(exc).rsplit(">= ", 1)[1]) * (1 + 1e-12)
        return cf.plan(start, goal, model=model, **kwargs), kwargs


@settings(max_examples=45, deadline=None)
@given(
    order=st.sampled_from(ORDERS),
    start=position,
    goal=position,
    seq=st.sampled_from(SEQUENCES),
    prof=st.sampled_from(PROFILES),
    timing=st.sampled_from(tuple(TIMINGS)),
    u=bounds,
)
def test_random_plans_reach_the_goal_under_integration_and_keep_their_bounds(
    order: int,
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    seq: str,
    prof: str,
    timing: str,
    u: tuple[float, float],
) -> None:
    assume(start != goal)
    # three phases use xi2_0 and xi2_f as levels: too close and the u1 displacements explode
    assume(seq != "three_phase" or abs(start[1] - goal[1]) > 0.05)
    plan, kwargs = _plan(order, start, goal, seq, prof, timing, u)
    model = cf.ChainedForm(order, 3)
    zf = model.state(goal)
    amplitude = _amplitude(plan)
    assert plan.model == model and all(s.order == order for s in plan.segments)
    np.testing.assert_allclose(plan.final_state, zf, rtol=0, atol=RTOL * amplitude)
    if not plan.segments:
        return  # nothing to do but below rounding of the problem's size
    sim = cf.simulate(plan, t_eval=np.array([plan.t0, plan.t_end]), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sim.final_state, zf, rtol=0, atol=RTOL * amplitude)
    profile = cf.get_profile(prof)
    e, c = profile.energy_coefficient_at(order), profile.peak_coefficient_at(order)
    phases = plan.segments
    a = [abs(p.displacement) ** (1.0 / order) for p in phases]
    if timing == "equal":
        assert all(p.duration == 1.3 for p in phases)
        closed = e * sum(p.displacement**2 for p in phases) / 1.3 ** (2 * order - 1)
        assert plan.energy() == pytest.approx(closed, rel=1e-12)
    elif timing == "energy":
        # T_i = T a_i / S and energy e S**(2k) / T**(2k - 1)
        total = kwargs["total_duration"]
        for p, ai in zip(phases, a, strict=True):
            assert p.duration == pytest.approx(total * ai / sum(a), rel=1e-12)
        closed = e * sum(a) ** (2 * order) / total ** (2 * order - 1)
        assert plan.energy() == pytest.approx(closed, rel=1e-12)
    elif timing == "peak":
        ratios = [float(np.max(p.peak_inputs())) for p in phases]
        np.testing.assert_allclose(ratios, max(ratios), rtol=1e-9)
        closed = c * sum(a) ** order / kwargs["total_duration"] ** order
        assert max(ratios) == pytest.approx(closed, rel=1e-9)
    elif timing == "time":
        # every phase at its minimum duration (c abs(D) / U)**(1/k)
        for p in phases:
            expect = cf.min_duration(profile, p.displacement, u[p.input - 1], order=order)
            assert p.duration == pytest.approx(expect, rel=1e-12)
    if "max_input" in kwargs:
        assert np.all(plan.peak_inputs() <= np.array(u) * (1 + 1e-9))
        if timing == "energy_bounded":
            assert plan.duration == pytest.approx(kwargs["total_duration"], rel=1e-12)


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("prof", PROFILES)
def test_the_energy_split_beats_perturbed_splits(order: int, prof: str) -> None:
    plan = cf.plan(
        (1.0, 0.3, -0.5),
        (-0.8, -0.4, 0.6),
        model=cf.ChainedForm(order, 3),
        sequence="two_level",
        total_duration=4.0,
        profile=prof,
    )
    rng = np.random.default_rng(order)
    durations = np.array([p.duration for p in plan.segments])
    profile = cf.get_profile(prof)
    for _ in range(20):
        other = durations * np.exp(0.1 * rng.normal(size=durations.size))
        other *= 4.0 / other.sum()
        energy = sum(
            cf.Phase(p.input, 0.0, float(t), p.displacement, profile, order).energy()
            for p, t in zip(plan.segments, other, strict=True)
        )
        assert plan.energy() <= energy


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("seed", range(3))
def test_levels_for_a_split_against_a_brute_force_grid(order: int, seed: int) -> None:
    rng = np.random.default_rng(10 * order + seed)
    x2, g2 = rng.uniform(-1, 1, 2)
    d1, d3 = rng.uniform(-3, 3, 2)
    w = tuple(rng.uniform(0.5, 2.0, 2)) if seed else (1.0, 1.0)
    b = None if seed == 1 else max(abs(x2), abs(g2)) + 0.4
    lim = 4.0 if b is None else b
    g = np.linspace(-lim, lim, 801)
    s1, s2 = np.meshgrid(g, g, indexing="ij")
    grids = {
        "two_level": (s1, s2),
        "paper": (np.linspace(-lim, lim, 200_001), np.zeros(200_001)),  # levels (c, 0)
    }
    for family, (l1, l2) in grids.items():
        j = np.where(l1 == l2, np.inf, cost(displacements(l1, l2, x2, g2, d1, d3), *w, order))
        choice = best_levels(x2, g2, d1, d3, w1=w[0], w2=w[1], bound=b, family=family, order=order)
        a = np.abs(np.array(choice.displacements)) ** (1.0 / order)
        assert choice.cost == pytest.approx(w[1] * (a[0] + a[2] + a[4]) + w[0] * (a[1] + a[3]))
        # at least as good as the best grid point (within 1e-6, the grid's resolution)
        assert choice.cost <= float(np.min(j)) * (1 + 1e-6)


@pytest.mark.parametrize("seed", range(6))
def test_levels_for_equal_phases_against_a_brute_force_grid(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    x2, g2 = rng.uniform(-1, 1, 2)
    d1, d3 = rng.uniform(-3, 3, 2)
    if seed == 4:
        d1 = 0.0
    b = None if seed % 2 else max(abs(x2), abs(g2)) + 0.5
    lim = 4.0 if b is None else b
    g = np.linspace(-lim, lim, 801)
    s1, s2 = np.meshgrid(g, g, indexing="ij")
    y = np.linspace(-lim, lim, 200_001)
    grids = {
        "two_level": (s1, s2),
        "four_phase": (
            np.concatenate([np.full_like(y, x2), y]),
            np.concatenate([y, np.full_like(y, g2)]),
        ),
        "paper": (y, np.zeros_like(y)),  # levels (c, 0)
    }
    for family, (l1, l2) in grids.items():
        f = np.sum(displacements(l1, l2, x2, g2, d1, d3) ** 2, axis=-1)
        f = np.where(l1 == l2, np.inf, f)
        choice = equal_phase_levels(x2, g2, d1, d3, bound=b, family=family)
        assert choice.cost == pytest.approx(sum(v * v for v in choice.displacements), rel=1e-12)
        assert choice.cost <= float(np.min(f)) * (1 + 1e-6)
        if b is not None:
            assert max(abs(choice.s1), abs(choice.s2)) <= b


@pytest.mark.parametrize("order", ORDERS)
def test_batches_equal_the_plans_of_their_problems(order: int) -> None:
    model = cf.ChainedForm(order, 3)
    rng = np.random.default_rng(order)
    start = rng.uniform(-2, 2, (12, 3))
    goal = rng.uniform(-2, 2, (12, 3))
    goal[3] = start[3]  # nothing to do
    batch = cf.plan(start, goal, model=model, profile="min_energy", switch_value=-0.8)
    assert isinstance(batch, cf.BatchPlan) and batch.model == model
    for i in range(12):
        single = cf.plan(start[i], goal[i], model=model, profile="min_energy", switch_value=-0.8)
        got = batch[i]
        assert [(s.input, s.start, s.duration, s.displacement) for s in got.segments] == [
            (s.input, s.start, s.duration, s.displacement) for s in single.segments
        ]
    assert len(batch[3]) == 0
    np.testing.assert_allclose(batch.final_state, model.state(goal), rtol=0, atol=1e-12)


@pytest.mark.parametrize("order", ORDERS)
def test_the_paper_example_carries_over_unchanged_in_displacement(order: int) -> None:
    plan = cf.plan((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), model=cf.ChainedForm(order, 3))
    assert [(s.input, s.displacement) for s in plan.segments] == [
        (2, 0.5),
        (1, -1.0),
        (2, -1.0),
        (1, -2.0),
    ]
    e = cf.Sinusoid().energy_coefficient_at(order)
    assert plan.energy() == pytest.approx(e * (0.25 + 1 + 1 + 4), rel=1e-12)


def test_moving_starts_are_braked_on_the_second_order_chain_only() -> None:
    start = (0.2, 0.1, -0.3, 0.5, 0.0, 0.2, 0.0, 0.1, 0.0)
    with pytest.raises(cf.NotAtRestError, match="at rest") as info:
        cf.plan(start, (0, 0, 0), model=cf.ChainedForm(3, 3), sequence="two_level")
    assert "state_switching" not in str(info.value).split("moving starts:")[-1]
    caps = cf.get_method("state_switching").capabilities
    assert cf.SECOND_ORDER in caps.moving_start
    assert cf.ChainedForm(3, 3) not in caps.moving_start


def test_chains_without_a_sequence_are_refused_naming_the_supported_models() -> None:
    from chainedform.planners.state_switching import solve_state_switching

    model = cf.ChainedForm(2, 5)
    assert model not in cf.get_method("state_switching").capabilities.models
    with pytest.raises(ValueError, match="does not plan for") as info:
        cf.plan(np.zeros(5), np.ones(5), model=model)
    for other in cf.methods_supporting(model):
        assert other in str(info.value)
    problem = cf.Problem.build(np.zeros(5), np.ones(5), model=model)
    with pytest.raises(ValueError, match="length 3 with any order"):
        solve_state_switching(problem)


@pytest.mark.parametrize("order", ORDERS)
def test_time_optimal_plans_sum_the_minimum_durations(order: int) -> None:
    model = cf.ChainedForm(order, 3)
    plan = cf.plan(
        (1.0, 0.3, -0.5), (-0.8, -0.4, 0.6), model=model, max_input=(1.0, 2.0), profile="bang_bang"
    )
    total = sum(
        cf.min_duration("bang_bang", s.displacement, (1.0, 2.0)[s.input - 1], order=order)
        for s in plan.segments
    )
    assert plan.duration == pytest.approx(total, rel=1e-12)
