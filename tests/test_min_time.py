"""The minimum-time planner: exact bang-bang plans under input bounds.

Checked: the closed form against independent integration, bounds held exactly (exact
peaks of the inputs and of xi2), the paper's problem against the optimal-control minimum
time, the symmetries and time scaling the search relies on, the double-integrator lower
bound, bad input, JSON round trips and the empty plan.
"""

from __future__ import annotations

import importlib.util
import json
import math

import numpy as np
import pytest

import chainedform as cf
from chainedform.planners._min_time_search import double_integrator_time
from chainedform.planners.min_time import xi2_peak

HAS_CASADI = importlib.util.find_spec("casadi") is not None

#: Minimum time of the paper's problem with abs(u1), abs(u2) <= 1 found by the
#: optimal-control transcription (CasADi, N = 200, six starts).
OCP_PAPER_TIME = 3.6304

#: Closed-form end state against the goal, relative to the plan's size: rounding only
#: (the planner itself accepts 1e-9).
EXACT_RTOL = 1e-9
#: solve_ivp (rtol 1e-11, restarted at every switch) against the closed form.
SIM_RTOL = 1e-7
#: Durations of problems mapped onto each other by a symmetry: both are local solves
#: converged to ~1e-12, started from the same table entries.
SYMMETRY_RTOL = 1e-6


def _plan(start: object, goal: object, **options: object) -> cf.Plan:
    result: cf.Plan = cf.plan(start, goal, method="min_time", **options)
    return result


def _check(plan: cf.Plan, goal: np.ndarray, bounds: tuple[float, float]) -> None:
    """End state exact and under integration; inputs exactly +-U."""
    size = max(1.0, float(np.max(np.abs(plan.boundary_states))))
    np.testing.assert_allclose(plan.final_state, goal, rtol=0, atol=EXACT_RTOL * size)
    sim = cf.simulate(plan, t_eval=np.array([plan.t0, plan.t_end]))
    np.testing.assert_allclose(sim.final_state, plan.final_state, rtol=0, atol=SIM_RTOL * size)
    peaks = plan.peak_inputs()
    assert peaks[0] <= bounds[0] and peaks[1] <= bounds[1]
    for seg in plan.segments:  # bang-bang: every input is exactly +-U on every segment
        assert abs(seg.u1[0]) in (bounds[0], 0.0) and abs(seg.u2[0]) in (bounds[1], 0.0)


def test_paper_problem_within_two_percent_of_the_optimal_control_minimum() -> None:
    plan = _plan((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), max_input=(1.0, 1.0))
    _check(plan, cf.SECOND_ORDER.state([0.0, 0.0, 0.0]), (1.0, 1.0))
    assert plan.duration <= 1.02 * OCP_PAPER_TIME
    # The transcription holds inputs on a grid of 200 intervals, so free switching times
    # can only do better (by a little).
    assert plan.duration <= OCP_PAPER_TIME
    assert plan.meta["lower_bound"] == pytest.approx(2.0 * math.sqrt(3.0), rel=1e-15)
    assert plan.meta["lower_bound"] <= plan.duration
    assert plan.meta["duration"] == plan.duration


def _random_problems(seed: int, count: int) -> list[tuple[np.ndarray, np.ndarray, tuple]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        z0, zf = np.zeros(6), np.zeros(6)
        for z in (z0, zf):
            z[[0, 2]] = rng.uniform(-3.0, 3.0, 2)
            z[1] = rng.uniform(-1.0, 1.0)
        if i % 2:
            z0[3:] = rng.uniform(-0.5, 0.5, 3)
        if i % 3 == 2:
            zf[3:] = rng.uniform(-0.5, 0.5, 3)
        out.append((z0, zf, tuple(float(v) for v in rng.uniform(0.5, 2.0, 2))))
    return out


@pytest.mark.parametrize(("start", "goal", "bounds"), _random_problems(11, 6))
def test_random_problems_are_exact_and_keep_the_bounds(
    start: np.ndarray, goal: np.ndarray, bounds: tuple[float, float]
) -> None:
    plan = _plan(start, goal, max_input=bounds)
    _check(plan, goal, bounds)
    assert plan.meta["lower_bound"] <= plan.duration * (1 + 1e-12)
    again = cf.plan_from_dict(json.loads(json.dumps(cf.plan_to_dict(plan))))
    np.testing.assert_array_equal(again.final_state, plan.final_state)
    assert again.meta["switch_times_u1"] == plan.meta["switch_times_u1"]


def test_symmetries_give_the_same_duration() -> None:
    """x1 -> -x1 (u1 -> -u1), x2 -> -x2, time reversal and a shift of xi2 map plans onto
    plans of the same duration; the search must find the same minimum for each."""
    a, b = np.array([0.4, -0.3, 1.2]), np.array([2.1, 0.6, -0.5])
    base = _plan(a, b, max_input=1.0).duration
    flip1 = np.array([-1.0, 1.0, -1.0])
    flip2 = np.array([1.0, -1.0, -1.0])
    shift = 0.7  # xi2 -> xi2 + c, xi3 -> xi3 + c xi1
    images = [
        (a * flip1, b * flip1),
        (a * flip2, b * flip2),
        (b, a),
        (a + np.array([0.0, shift, shift * a[0]]), b + np.array([0.0, shift, shift * b[0]])),
    ]
    for start, goal in images:
        assert _plan(start, goal, max_input=1.0).duration == pytest.approx(base, rel=SYMMETRY_RTOL)


@pytest.mark.parametrize("stretch", [0.01, 0.5, 3.0, 40.0])
def test_time_scaling(stretch: float) -> None:
    """Positions scaled by lambda**2 (xi1, xi2) and lambda**4 (xi3) take lambda times as
    long; bounds scaled to (a U1, b U2) with xi1 * a, xi2 * b, xi3 * a b take as long."""
    a, b = np.array([0.0, 0.2, 0.0]), np.array([1.5, -0.4, 0.9])
    base = _plan(a, b, max_input=1.0).duration
    s = np.array([stretch**2, stretch**2, stretch**4])
    assert _plan(a * s, b * s, max_input=1.0).duration == pytest.approx(
        stretch * base, rel=SYMMETRY_RTOL
    )
    u = np.array([3.0, 0.25, 0.75])
    assert _plan(a * u, b * u, max_input=(3.0, 0.25)).duration == pytest.approx(
        base, rel=SYMMETRY_RTOL
    )


@pytest.mark.parametrize("size", [1e-12, 1e-6, 1e6, 1e12])
def test_pure_xi3_moves_of_any_size(size: float) -> None:
    """A pure xi3 move of size E takes E**(1/4) times as long as one of size 1 (time
    scaling), at every magnitude floating point represents comfortably."""
    unit = _plan((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), max_input=1.0).duration
    plan = _plan((0.0, 0.0, 0.0), (0.0, 0.0, size), max_input=1.0)
    assert plan.duration == pytest.approx(unit * size**0.25, rel=SYMMETRY_RTOL)
    _check(plan, cf.SECOND_ORDER.state([0.0, 0.0, size]), (1.0, 1.0))


def test_double_integrator_bound() -> None:
    assert double_integrator_time(0.0, 0.0, 4.0, 0.0) == pytest.approx(4.0)
    assert double_integrator_time(0.0, 1.0, 0.5, 0.0) == pytest.approx(1.0)  # brake only
    # Compare with a brute-force search over one switch (+-1 then -+1).
    rng = np.random.default_rng(2)
    for _ in range(50):
        x0, v0, xf, vf = rng.uniform(-2.0, 2.0, 4)
        best = math.inf
        for s in (1.0, -1.0):
            for t1 in np.linspace(0.0, 8.0, 801):
                v1 = v0 + s * t1
                t2 = (v1 - vf) * s  # braking time to vf
                if t2 < 0:
                    continue
                x = x0 + v0 * t1 + 0.5 * s * t1 * t1 + v1 * t2 - 0.5 * s * t2 * t2
                if abs(x - xf) < 2e-2:
                    best = min(best, t1 + t2)
        exact = double_integrator_time(x0, v0, xf, vf)
        # The grid (steps of 0.01 s, landing within 2e-2) brackets the exact time closely.
        assert abs(best - exact) < 0.05


def test_xi2_bound_is_kept_exactly() -> None:
    free = _plan((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), max_input=1.0)
    assert xi2_peak(free) > 0.55
    plan = _plan((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), max_input=1.0, max_abs_xi2=0.55)
    _check(plan, cf.SECOND_ORDER.state([0.0, 0.0, 0.0]), (1.0, 1.0))
    assert xi2_peak(plan) <= 0.55
    # Sampled check of the exact peak (it is a polynomial maximum, not a sample).
    xi2 = plan.states(np.linspace(plan.t0, plan.t_end, 4001))[:, 1]
    assert np.max(np.abs(xi2)) <= xi2_peak(plan)
    assert free.duration < plan.duration < 1.05 * free.duration
    assert 0.0 in plan.meta["arcs_u2"]  # it rides the bound


def test_start_equal_to_goal_gives_an_empty_plan() -> None:
    plan = _plan((1.0, 0.2, -1.0), (1.0, 0.2, -1.0), max_input=1.0)
    assert plan.segments == () and plan.duration == 0.0


@pytest.mark.parametrize(
    ("options", "error", "match"),
    [
        ({}, ValueError, "max_input"),
        ({"max_input": 0.0}, ValueError, "max_input"),
        ({"max_input": (1.0, -2.0)}, ValueError, r"max_input\[1\]"),
        ({"max_input": (1.0, math.nan)}, ValueError, r"max_input\[1\]"),
        ({"max_input": math.inf}, ValueError, "max_input"),
        ({"max_input": 1.0, "max_abs_xi2": 0.4}, cf.InfeasibleError, "max_abs_xi2"),
        ({"max_input": 1.0, "max_abs_xi2": -1.0}, ValueError, "max_abs_xi2"),
        ({"max_input": 1.0, "total_duration": 4.0}, TypeError, "total_duration"),
    ],
)
def test_bad_input(options: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        _plan((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), **options)


def test_a_start_that_must_overshoot_the_xi2_bound_is_infeasible() -> None:
    # xi2' = 1 at xi2 = 0.3 cannot be braked (abs(u2) <= 1) before xi2 = 0.8.
    start = (0.0, 0.3, 0.0, 0.0, 1.0, 0.0)
    with pytest.raises(cf.InfeasibleError, match=r"max_abs_xi2 >= 0\.8"):
        _plan(start, (1.0, 0.0, 0.0), max_input=1.0, max_abs_xi2=0.7)


@pytest.mark.skipif(not HAS_CASADI, reason="casadi (chainedform[ocp]) is not installed")
def test_the_transcription_does_not_beat_it() -> None:
    """IPOPT warm-started from the plan (piecewise-constant inputs on 60 intervals) cannot
    find a shorter motion than free switching times by more than its grid allows."""
    start, goal = np.array([-1.0, 0.4, 2.0]), np.array([1.5, -0.2, -1.0])
    plan = _plan(start, goal, max_input=1.0)
    ocp = cf.plan(
        start,
        goal,
        method="ocp",
        objective="time",
        max_input=1.0,
        n_intervals=60,
        warm_start=plan,
    )
    assert ocp.duration >= plan.duration * (1.0 - 1e-6)


@pytest.mark.parametrize(
    ("extra", "match"),
    [([], "needs --max-input"), (["--max-input", "1,1", "--max-abs-xi2", "0.3"], "0.5")],
)
def test_cli_errors_are_one_line(
    capsys: pytest.CaptureFixture[str], extra: list[str], match: str
) -> None:
    from chainedform.cli import main

    args = ["plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--method", "min_time", *extra]
    try:
        code = main(args)
    except SystemExit as exc:  # argparse errors exit directly
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1


def test_cli_plans_the_shortest_motion(capsys: pytest.CaptureFixture[str]) -> None:
    from chainedform.cli import main

    args = ["plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--method", "min_time"]
    assert main([*args, "--max-input", "1,1"]) == 0
    assert "duration 3.63025" in capsys.readouterr().out
