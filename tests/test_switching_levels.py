"""Optimised state switching rest to rest: levels, time split, bounds, minimum time."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import chainedform as cf
from chainedform.planners._levels import cost, displacements

PAPER = ((3.0, 0.5, 1.0), (0.0, 0.0, 0.0))
SEQUENCES = ("two_level", "four_phase", "three_phase")
coord = st.floats(-5.0, 5.0, allow_nan=False)
level = st.floats(-1.5, 1.5, allow_nan=False)
position = st.tuples(coord, level, coord)
profile = st.sampled_from(["sinusoid", "min_energy", "bang_bang"])
bound_pair = st.tuples(st.floats(0.2, 5.0), st.floats(0.2, 5.0))


def _scale(plan: cf.Plan, *points: tuple[float, ...]) -> float:
    # The problem's size: its coordinates and the displacements the plan makes.
    disp = [abs(getattr(s, "displacement", 0.0)) for s in plan.segments]
    return 1.0 + max(abs(v) for p in points for v in p) + max(disp, default=0.0)


def _landing_error(plan: cf.Plan, goal: tuple[float, float, float]) -> float:
    return float(np.max(np.abs(plan.final_state - np.array([*goal, 0.0, 0.0, 0.0]))))


def _sampling_slack(plan: cf.Plan) -> float:
    # Sampling evaluates p''((t - t_start) / T): rounding of the absolute times (1e-16 of
    # t_end) moves s by that over T, so a very short phase shows a relative input error of
    # about 1e-15 t_end / T on top of the 1e-12 of the closed form.
    shortest = min((s.duration for s in plan.segments), default=1.0)
    return 1e-12 + 1e-13 * max(1.0, plan.t_end) / shortest


def _dense_max_abs(plan: cf.Plan, n: int = 4001) -> tuple[np.ndarray, float]:
    t = plan.time_grid(n)
    return np.max(np.abs(plan.inputs(t)), axis=0), float(np.max(np.abs(plan.states(t)[:, 1])))


# ------------------------------------------------------------------ paper's example
def test_paper_example_energies_for_four_seconds() -> None:
    # Closed form: energy k S^4 / T^3 with S = sum sqrt|D_i| = sqrt(1/6) + sqrt(3) + sqrt(1/3).
    s = math.sqrt(1 / 6) + math.sqrt(3) + math.sqrt(1 / 3)
    for name, k, target in (("sinusoid", 2 * math.pi**2, 17.0), ("min_energy", 12.0, 11.0)):
        plan = cf.plan(*PAPER, sequence="two_level", total_duration=4.0, profile=name)
        assert plan.energy() == pytest.approx(k * s**4 / 64.0, rel=1e-9)
        assert plan.energy() <= target
        assert plan.duration == pytest.approx(4.0, rel=1e-14)
        assert len(plan) == 3  # one level D3/D1 = 1/3: u2, u1, u2
        assert plan.meta["levels"] == pytest.approx([1 / 3, 1 / 3])
    paper = cf.plan(*PAPER)
    assert paper.energy() == pytest.approx(123.37005501361698, rel=1e-12)
    best_c = cf.plan(*PAPER, switch_value="optimal", total_duration=4.0)
    assert best_c.meta["switch_value"] == pytest.approx(1 / 3)
    assert best_c.energy() == pytest.approx(2 * math.pi**2 * s**4 / 64.0, rel=1e-9)
    fixed_c = cf.plan(*PAPER, total_duration=4.0)  # paper's levels, optimal split
    s1 = math.sqrt(0.5) + 1 + 1 + math.sqrt(2)
    assert fixed_c.energy() == pytest.approx(2 * math.pi**2 * s1**4 / 64.0, rel=1e-12)


def test_default_is_still_exactly_the_paper() -> None:
    plan = cf.plan(*PAPER)
    assert [s.input for s in plan.segments] == [2, 1, 2, 1]
    assert [s.displacement for s in plan.segments] == [0.5, -1.0, -1.0, -2.0]
    assert plan.meta == {
        "method": "state_switching",
        "switch_value": 1.0,
        "phase_duration": 1.0,
        "goal": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    }


def test_three_phase_uses_start_and_goal_levels() -> None:
    plan = cf.plan((0.0, 0.2, 0.0), (1.0, -0.3, 0.5), sequence="three_phase", total_duration=2.0)
    assert [s.input for s in plan.segments] == [1, 2, 1]
    d1 = (0.5 - (-0.3) * 1.0) / (0.2 + 0.3)
    assert plan.segments[0].displacement == pytest.approx(d1, rel=1e-15)
    with pytest.raises(ValueError, match=r"three_phase.*four_phase"):
        cf.plan((0.0, 0.2, 0.0), (1.0, 0.2, 0.5), sequence="three_phase", total_duration=2.0)


def test_four_phase_has_one_free_level_when_xi2_returns() -> None:
    plan = cf.plan((0.0, 0.2, 0.0), (0.1, 0.2, 1.0), sequence="four_phase", total_duration=4.0)
    assert len(plan) == 4
    s1, s2 = plan.meta["levels"]
    assert 0.2 in (s1, s2)
    assert _landing_error(plan, (0.1, 0.2, 1.0)) < 1e-12


# ------------------------------------------------------------------ properties
@settings(max_examples=40, deadline=None)
@given(
    start=position,
    goal=position,
    seq=st.sampled_from(SEQUENCES),
    prof=profile,
    total=st.floats(0.5, 10.0),
    objective=st.sampled_from(["energy", "peak"]),
)
def test_optimised_plans_land_and_beat_the_paper(
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    seq: str,
    prof: str,
    total: float,
    objective: str,
) -> None:
    if seq == "three_phase" and abs(start[1] - goal[1]) < 1e-3:
        return  # its two levels coincide (or nearly: ill-conditioned, refused)
    plan = cf.plan(
        start, goal, sequence=seq, objective=objective, total_duration=total, profile=prof
    )
    # Closed form: a handful of roundings, far below 1e-9 of the problem's size.
    assert _landing_error(plan, goal) <= 1e-9 * _scale(plan, start, goal)
    # The whole duration is used (an empty plan when there is nothing to do).
    assert plan.duration == pytest.approx(total if len(plan) else 0.0, rel=1e-12)
    if seq == "two_level":
        # The family contains the paper's levels (c = 1, 0), and the optimal split beats equal
        # phases: never worse than the paper's five steps over the same duration.
        n = len(cf.plan(start, goal, profile=prof))
        paper_split = cf.plan(start, goal, profile=prof, objective=objective, total_duration=total)
        candidates = [paper_split]
        if n:
            candidates.append(cf.plan(start, goal, profile=prof, phase_duration=total / n))
        for other in candidates:
            if objective == "energy":
                assert plan.energy() <= other.energy() * (1 + 1e-9)
            else:
                assert np.max(plan.peak_inputs()) <= np.max(other.peak_inputs()) * (1 + 1e-9)
    if objective == "peak" and len(plan):
        # Every phase at the same peak: the minimax split.
        peaks = [float(np.max(s.peak_inputs())) for s in plan.segments]
        np.testing.assert_allclose(peaks, max(peaks), rtol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    start=position,
    goal=position,
    seq=st.sampled_from(("paper", *SEQUENCES)),
    prof=profile,
    bounds=bound_pair,
    b_extra=st.one_of(st.none(), st.floats(0.05, 2.0)),
)
def test_time_optimal_plans_respect_every_bound(
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    seq: str,
    prof: str,
    bounds: tuple[float, float],
    b_extra: float | None,
) -> None:
    if seq == "three_phase" and abs(start[1] - goal[1]) < 1e-3:
        return  # its two levels coincide (or nearly: ill-conditioned, refused)
    b = None if b_extra is None else max(abs(start[1]), abs(goal[1])) + b_extra
    kwargs = {"switch_value": "optimal"} if seq == "paper" else {}
    try:
        plan = cf.plan(
            start, goal, sequence=seq, max_input=bounds, max_abs_xi2=b, profile=prof, **kwargs
        )
    except cf.SolverError:
        # The planner's own landing check refused an ill-conditioned level choice (never a
        # silent wrong answer); such cases are the subject of the reliability tests.
        assume(False)
    assert plan.meta["objective"] == "time"
    assert _landing_error(plan, goal) <= 1e-9 * _scale(plan, start, goal)
    # Exact peaks and dense samples both within the bounds (rounding slack 1e-12).
    assert np.all(plan.peak_inputs() <= np.array(bounds) * (1 + 1e-12))
    sampled, max_xi2 = _dense_max_abs(plan)
    assert np.all(sampled <= np.array(bounds) * (1 + _sampling_slack(plan)))
    if b is not None:
        assert max_xi2 <= b * (1 + 1e-12)
    # Every phase at its bound: the shortest duration for its displacement.
    for seg in plan.segments:
        assert float(np.max(seg.peak_inputs())) == pytest.approx(bounds[seg.input - 1], rel=1e-9)
    if seq == "two_level" and (b is None or b >= 1.0):
        paper = cf.plan(start, goal, max_input=bounds, profile=prof)
        assert plan.duration <= paper.duration * (1 + 1e-9)


def test_simulator_agrees_with_optimised_plans() -> None:
    rng = np.random.default_rng(7)
    for k in range(6):
        start = tuple(rng.uniform(-3, 3, 3))
        goal = tuple(rng.uniform(-3, 3, 3))
        prof = ("sinusoid", "min_energy", "bang_bang")[k % 3]
        plan = cf.plan(start, goal, sequence="two_level", max_input=(1.0, 2.0), profile=prof)
        result = cf.simulate(plan)
        # rtol 1e-11 integration restarted at every switch: agreement well within 1e-7.
        assert result.final_error is not None and result.final_error < 1e-7
        assert result.max_deviation is not None and result.max_deviation < 1e-7


# ------------------------------------------------------------------ brute force
def _grid_min_time(x2, g2, d1, d3, u, c, b=None, n=801):  # type: ignore[no-untyped-def]
    lim = 4.0 if b is None else b
    g = np.linspace(-lim, lim, n)
    s1, s2 = np.meshgrid(g, g, indexing="ij")
    j = cost(displacements(s1, s2, x2, g2, d1, d3), 1 / math.sqrt(u[0]), 1 / math.sqrt(u[1]))
    j = np.where(s1 == s2, np.inf, j)
    return math.sqrt(c) * float(np.min(j))


@pytest.mark.parametrize("seed", range(8))
def test_time_optimum_against_brute_force_over_the_levels(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x2, g2 = rng.uniform(-1, 1, 2)
    d1, d3 = rng.uniform(-3, 3, 2)
    u = tuple(rng.uniform(0.3, 3.0, 2))
    b = None if seed % 2 else max(abs(x2), abs(g2)) + 0.3
    plan = cf.plan(
        (0.0, x2, 0.0),
        (d1, g2, d3),
        sequence="two_level",
        max_input=u,
        max_abs_xi2=b,
        profile="bang_bang",
    )
    brute = _grid_min_time(x2, g2, d1, d3, u, 4.0, b)
    # The optimum returned is at least as good as the best grid point, within 1e-6.
    assert plan.duration <= brute * (1 + 1e-6)
    # ... and it is what its levels cost: sqrt(c) J(s1, s2) (no phantom optimum).
    s1, s2 = plan.meta["levels"]
    if s1 != s2:
        j = cost(displacements(s1, s2, x2, g2, d1, d3), 1 / math.sqrt(u[0]), 1 / math.sqrt(u[1]))
        assert plan.duration == pytest.approx(2.0 * float(j), rel=1e-12)


def test_four_phase_free_level_against_a_fine_grid() -> None:
    x2 = g2 = 0.3
    d1, d3 = 2.0, -1.5
    u = (1.0, 2.0)
    plan = cf.plan((0.0, x2, 0.0), (d1, g2, d3), sequence="four_phase", max_input=u)
    c = cf.Sinusoid().peak_coefficient
    y = np.linspace(-6, 6, 400_001)
    w = (1 / math.sqrt(u[0]), 1 / math.sqrt(u[1]))
    j1 = cost(displacements(np.full_like(y, x2), y, x2, g2, d1, d3), *w)
    j2 = cost(displacements(y, np.full_like(y, g2), x2, g2, d1, d3), *w)
    brute = math.sqrt(c) * float(min(np.min(j1[y != x2]), np.min(j2[y != g2])))
    assert plan.duration <= brute * (1 + 1e-6)
    assert plan.duration >= brute * (1 - 1e-6)


# ------------------------------------------------------------------ bounds and infeasibility
def test_max_abs_xi2_is_respected_and_infeasible_requests_say_what_works() -> None:
    start, goal = (0.0, 0.5, 0.0), (1.0, -0.2, 2.0)
    plan = cf.plan(start, goal, sequence="two_level", total_duration=5.0, max_abs_xi2=0.6)
    assert _dense_max_abs(plan)[1] <= 0.6 * (1 + 1e-12)
    with pytest.raises(cf.InfeasibleError, match=r"smallest bound that works is max_abs_xi2=0\.5"):
        cf.plan(start, goal, sequence="two_level", total_duration=5.0, max_abs_xi2=0.4)
    assert cf.plan(start, goal, sequence="two_level", total_duration=5.0, max_abs_xi2=0.5)
    with pytest.raises(cf.InfeasibleError, match=r"max_abs_xi2 >= 1\.0"):
        cf.plan(start, goal, max_abs_xi2=0.8)  # the paper's c = 1 is outside


def test_too_short_total_duration_says_the_shortest() -> None:
    start, goal = (0.0, 0.5, 0.0), (1.0, -0.2, 2.0)
    fast = cf.plan(start, goal, sequence="two_level", max_input=(1.0, 1.0))
    with pytest.raises(cf.InfeasibleError, match="give total_duration >= ") as info:
        cf.plan(
            start,
            goal,
            sequence="two_level",
            total_duration=0.5 * fast.duration,
            max_input=(1.0, 1.0),
        )
    t_min = float(str(info.value).rsplit(">= ", 1)[1])
    assert t_min == pytest.approx(fast.duration, rel=1e-12)
    for objective in ("energy", "peak"):
        ok = cf.plan(
            start,
            goal,
            sequence="two_level",
            objective=objective,
            total_duration=t_min * (1 + 1e-9),
            max_input=(1.0, 1.0),
        )
        assert np.all(ok.peak_inputs() <= 1.0 + 1e-9)


@settings(max_examples=30, deadline=None)
@given(start=position, goal=position, bounds=bound_pair, stretch=st.floats(1.0, 4.0))
def test_energy_under_bounds_is_feasible_and_between_the_extremes(
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    bounds: tuple[float, float],
    stretch: float,
) -> None:
    fast = cf.plan(start, goal, sequence="two_level", max_input=bounds)
    if len(fast) == 0:
        return
    total = fast.duration * stretch * (1 + 1e-9)
    plan = cf.plan(start, goal, sequence="two_level", total_duration=total, max_input=bounds)
    free = cf.plan(start, goal, sequence="two_level", total_duration=total)
    assert plan.duration == pytest.approx(total, rel=1e-12)
    assert np.all(plan.peak_inputs() <= np.array(bounds) * (1 + 1e-9))
    # The bounded optimum costs at least the unbounded one and at most the time-optimal plan
    # stretched (which is feasible: all phases slower by the same factor).
    assert plan.energy() >= free.energy() * (1 - 1e-9)
    assert plan.energy() <= fast.energy() / (stretch * (1 + 1e-9)) ** 3 * (1 + 1e-9)
    assert _landing_error(plan, goal) <= 1e-9 * _scale(plan, start, goal)


# ------------------------------------------------------------------ level search
@settings(max_examples=60, deadline=None)
@given(
    x2=level,
    g2=level,
    d1=coord,
    d3=coord,
    w=st.tuples(st.floats(0.3, 2.0), st.floats(0.3, 2.0)),
    b_extra=st.one_of(st.none(), st.floats(0.05, 2.0)),
)
def test_best_levels_costs_what_it_says_and_beats_the_fixed_members(
    x2: float, g2: float, d1: float, d3: float, w: tuple[float, float], b_extra: float | None
) -> None:
    from chainedform.planners._levels import best_levels

    b = None if b_extra is None else max(abs(x2), abs(g2)) + b_extra
    choice = best_levels(x2, g2, d1, d3, w1=w[0], w2=w[1], bound=b)
    # The choice costs what its displacements cost (no phantom optimum) ...
    a = np.sqrt(np.abs(np.array(choice.displacements)))
    expected = w[1] * (a[0] + a[2] + a[4]) + w[0] * (a[1] + a[3])
    assert choice.cost == pytest.approx(expected, rel=1e-12)
    # ... and no fixed member of the family is better: the three-phase point and the unit
    # gaps next to the start and goal levels (evaluated exactly, 1e-12: rounding only).
    u = 1.0 if b is None else min(1.0, b)
    members = [(x2, g2), (x2, x2 + u), (x2, x2 - u), (g2 + u, g2), (g2 - u, g2)]
    lim = math.inf if b is None else b
    for s1, s2 in members:
        if s1 != s2 and abs(s1) <= lim and abs(s2) <= lim:
            j = float(cost(displacements(s1, s2, x2, g2, d1, d3), *w))
            assert choice.cost <= j * (1 + 1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_best_levels_against_a_brute_force_grid(seed: int) -> None:
    from chainedform.planners._levels import best_levels

    rng = np.random.default_rng(100 + seed)
    x2, g2 = rng.uniform(-1, 1, 2)
    d1, d3 = rng.uniform(-3, 3, 2)
    w = (1.0, 1.0) if seed % 3 else tuple(rng.uniform(0.5, 2.0, 2))
    b = None if seed % 2 else max(abs(x2), abs(g2)) + 0.4
    choice = best_levels(x2, g2, d1, d3, w1=w[0], w2=w[1], bound=b)
    lim = 4.0 if b is None else b
    g = np.linspace(-lim, lim, 801)
    s1, s2 = np.meshgrid(g, g, indexing="ij")
    j = np.where(s1 == s2, np.inf, cost(displacements(s1, s2, x2, g2, d1, d3), *w))
    # At least as good as the best grid point, within 1e-6 (as for the time objective above).
    assert choice.cost <= float(np.min(j)) * (1 + 1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_bracket_floor_is_below_the_line_cost_on_the_bracket(seed: int) -> None:
    from chainedform.planners._level_costs import LevelProblem
    from chainedform.planners._line_search import _bracket_floor, _line_cost_function

    rng = np.random.default_rng(seed)
    for _ in range(200):
        x2, g2 = rng.uniform(-1, 1, 2)
        d1 = 0.0 if rng.random() < 0.1 else float(rng.uniform(-3, 3))
        d3 = float(rng.uniform(-3, 3))
        w = tuple(rng.uniform(0.5, 2.0, 2))
        wk = int(rng.integers(2))
        fx = float(x2 if wk == 0 else g2)
        lo = float(rng.uniform(-3, 3))
        hi = lo + float(rng.uniform(1e-6, 1.0))
        problem = LevelProblem(float(x2), float(g2), d1, d3, w[0], w[1])
        floor = _bracket_floor(wk, fx, lo, hi, problem)
        f = _line_cost_function(wk, fx, problem)
        least = min(f(float(v)) for v in np.linspace(lo, hi, 401))
        # A lower bound (1e-12: rounding of the five terms).
        assert floor <= least * (1 + 1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_first_order_line_minima_beat_a_dense_scan_of_the_piece(seed: int) -> None:
    """On a first-order chain ``J = A + B u + C / u`` between cusps: its minimum on a piece
    is at an end or at a level :meth:`LineBounds.first_order_minima` gives."""
    from chainedform.planners._level_costs import LevelProblem
    from chainedform.planners._line_search import _line_cost_function
    from chainedform.planners._switching_line_bounds import LineBounds

    rng = np.random.default_rng(seed)
    for _ in range(200):
        x2, g2 = (float(v) for v in rng.uniform(-2, 2, 2))
        d1 = 0.0 if rng.random() < 0.1 else float(rng.uniform(-3, 3))
        d3 = float(rng.uniform(-3, 3))
        w1, w2 = (float(v) for v in rng.uniform(0.3, 3.0, 2))
        wk = int(rng.integers(2))
        fx = x2 if wk == 0 else g2
        problem = LevelProblem(x2, g2, d1, d3, w1, w2, order=1)
        line = LineBounds(wk, fx, problem)
        f = _line_cost_function(wk, fx, problem)
        lo = float(rng.uniform(-4, 4))
        hi = lo + float(rng.uniform(1e-3, 3.0))
        cusps = [g2 if wk == 0 else x2] + ([d3 / d1] if d1 != 0.0 else [])
        ends = sorted([lo, hi, *(y for y in cusps if lo < y < hi)])
        for a, c in itertools.pairwise(ends):
            found = min(f(y) for y in (a, c, *line.first_order_minima(a, c)))
            scan = min(f(float(y)) for y in np.linspace(a, c, 2001))
            # the scan's points include the ends: found is the least of the piece up to
            # rounding of the five terms (1e-12)
            assert found <= scan * (1 + 1e-12) + 1e-300


@pytest.mark.parametrize("order", [1, 2, 3])
def test_line_grid_matches_the_cost_at_the_clipped_levels(order: int) -> None:
    """The line grid (cached powers, levels beyond the bound set to J at the bound) is ``J``
    at every clipped grid level: inf at the same places, equal values up to rounding."""
    from chainedform.planners._level_costs import LevelProblem
    from chainedform.planners._line_grid import UNIT_GRID, clip_row, free_grid

    rng = np.random.default_rng(order)
    for _ in range(100):
        x2, g2, d1, d3 = (float(v) for v in rng.uniform(-10, 10, 4))
        if rng.random() < 0.2:
            d3 = x2 * d1  # the single level on a line: its u1 slot vanishes there
        w1, w2 = (float(v) for v in rng.uniform(0.3, 3.0, 2))
        b = max(abs(x2), abs(g2)) * float(rng.uniform(1.0, 1.5))
        problem = LevelProblem(x2, g2, d1, d3, w1, w2, order)
        lines = [(0, x2), (1, g2), (0, -b), (0, b), (1, -b), (1, b)]
        radius = float(rng.uniform(0.1, 30.0))
        padded = free_grid(lines, problem, radius)
        assert padded is not None
        y = np.clip(np.add.outer([fx for _, fx in lines], radius * UNIT_GRID), -b, b)
        s1, s2 = y.copy(), y.copy()
        for r, (wk, fx) in enumerate(lines):
            (s1 if wk == 0 else s2)[r] = fx
            at_bound = {
                yk: problem.cost(fx, yk) if wk == 0 else problem.cost(yk, fx)
                for yk in (-b, b)
                if yk != fx
            }
            clip_row(padded[r], fx, radius, b, at_bound)
        got, want = padded[:, 1:-1], problem.grid(s1, s2)
        finite = np.isfinite(want)
        assert np.array_equal(np.isfinite(got), finite)
        # The grid uses u = radius * unit, the cost the rounded level fx + u: beside the
        # pole (u ~ radius / 2304) they differ by ulp(fx) / u ~ 1e-11 relative, and J
        # ~ 1 / u**(1/k) there (1e-9 relative covers it); beside the single level a
        # vanishing slot of size 1e-15 enters as its root (1e-15**(1/3) = 1e-5 of the scale)
        scale = 1.0 + abs(x2) + abs(g2) + abs(d1) + abs(d3)
        tol = 1e-9 * want[finite] + 1e-4 * scale ** (1.0 / order) * (order > 1)
        assert np.all(np.abs(got[finite] - want[finite]) <= tol)


def test_minimum_beside_the_bound_is_found() -> None:
    """Regression: a line minimum between the last free grid level and the bound was missed.

    On the line ``s1 = x2 = 0`` the cost has an interior minimum at ``s2 ~ 2.0711``, just
    inside the bound 2.125; a 2,000,001-point scan of that line is the reference (its spacing
    2e-6 puts it within ~1e-12 of the minimum of this smooth piece).
    """
    from chainedform.planners._levels import best_levels

    x2, g2, d1, d3, w1, w2, b = 0.0, 0.625, 0.0, 3.25, 0.453, 0.359, 2.125
    y = np.linspace(-b, b, 2_000_001)
    scan = cost(displacements(np.zeros_like(y), y, x2, g2, d1, d3), w1, w2)
    reference = float(np.nanmin(scan))
    got = best_levels(x2, g2, d1, d3, w1=w1, w2=w2, bound=b).cost
    assert got <= reference * (1 + 1e-9)
