"""The optimal-control baseline (method "ocp") on the paper's system: exact transcription,
goals, warm starts, failures. Other models: tests/test_ocp_models.py."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainedform as cf
from chainedform.errors import SolverError
from chainedform.planners._ocp_flow import constant_input_flow

PAPER_START = (3.0, 0.5, 1.0)
PAPER_GOAL = (0.0, 0.0, 0.0)
# Stored IPOPT optima of the paper's example (T = 4 s) from the cold start, computed by this
# baseline (and matching the independent figures of MATH.md section 7: 3.871 and 3.869).
IPOPT_ENERGY_N100 = 3.8709710893587
IPOPT_ENERGY_N400 = 3.8690279612156
# The local minimum reached from the paper's own plan as the initial guess (MATH.md: about 8.21).
IPOPT_ENERGY_FROM_PAPER_PLAN = 8.2185000861

needs_casadi = pytest.mark.skipif(
    importlib.util.find_spec("casadi") is None,
    reason="needs CasADi: pip install 'chainedform[ocp]'",
)


def _rk4_step(x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """One classical RK4 step of the paper's system."""

    def f(z: np.ndarray) -> np.ndarray:
        return np.array([z[3], z[4], z[5], u[0], u[1], z[1] * u[0]])

    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return np.asarray(x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))


def test_transcription_step_is_the_exact_flow_and_rk4_on_the_paper_system() -> None:
    # Under constant inputs the flow is a polynomial of degree 4 in the step (an affine system
    # with a nilpotent matrix), which one RK4 step also reproduces: all three agree to rounding
    # (1e-12 relative).
    rng = np.random.default_rng(4)
    for _ in range(50):
        z0 = rng.normal(size=6) * 3
        u = rng.normal(size=2) * 5
        h = float(rng.uniform(0.01, 3.0))
        exact = cf.PolynomialSegment.constant(0.0, h, u).flow(z0, np.array([h]))[0]
        scale = max(1.0, float(np.max(np.abs(exact))))
        step = np.array(constant_input_flow(cf.SECOND_ORDER, list(z0), u[0], u[1], h))
        assert np.max(np.abs(step - exact)) <= 1e-12 * scale
        assert np.max(np.abs(_rk4_step(z0, u, h) - exact)) <= 1e-12 * scale


@pytest.fixture(scope="module")
def paper_ocp() -> cf.Plan:
    pytest.importorskip("casadi", reason="needs CasADi: pip install 'chainedform[ocp]'")
    plan: cf.Plan = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", total_duration=4.0)
    return plan


def test_paper_example_cold_start(paper_ocp: cf.Plan) -> None:
    plan = paper_ocp
    assert len(plan.segments) == 100
    assert plan.duration == pytest.approx(4.0, abs=1e-14)
    # IPOPT converges to tol 1e-10; the optimum is reproducible to far better than 1e-8.
    assert plan.energy() == pytest.approx(IPOPT_ENERGY_N100, abs=1e-8)
    # Start and goal are bounds on the NLP's variables and RK4 is exact: closed-form end error
    # is the accumulated defect, at IPOPT's constraint tolerance (1e-12) plus rounding.
    assert np.max(np.abs(plan.final_state)) < 1e-10
    # The independent simulator, restarted at 100 switches at rtol 1e-11, lands within 1e-8.
    sim = cf.simulate(plan, t_eval=plan.breakpoints)
    assert sim.final_error is not None and sim.final_error < 1e-8
    assert sim.max_deviation is not None and sim.max_deviation < 1e-8
    # Far below the paper's 123.4.
    assert plan.energy() < cf.paper_example().energy() / 30


@needs_casadi
def test_finer_grid_lowers_the_optimum() -> None:
    # Piecewise constants on 400 intervals contain those on 100, so the optimum cannot rise.
    fine = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", total_duration=4.0, n_intervals=400)
    assert fine.energy() == pytest.approx(IPOPT_ENERGY_N400, abs=1e-8)
    assert fine.energy() < IPOPT_ENERGY_N100


@needs_casadi
def test_min_energy_planner_within_one_percent_of_ipopt() -> None:
    # The stored value is recomputed here by the baseline (N = 400) before it is used.
    ref = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", total_duration=4.0, n_intervals=400)
    assert ref.energy() == pytest.approx(IPOPT_ENERGY_N400, abs=1e-8)
    if "min_energy" not in cf.available_methods():  # pragma: no cover - part 1 of the issue
        pytest.fail("method 'min_energy' is not registered")
    poly = cf.plan(PAPER_START, PAPER_GOAL, method="min_energy", total_duration=4.0)
    assert poly.duration == pytest.approx(4.0, abs=1e-12)
    assert np.max(np.abs(poly.final_state)) < 1e-8
    assert poly.energy() <= 1.01 * IPOPT_ENERGY_N400


def test_warm_start_from_the_paper_plan(paper_ocp: cf.Plan) -> None:
    warm = cf.paper_example()
    plan = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", total_duration=4.0, warm_start=warm)
    assert plan.meta is not None and plan.meta["warm_start"] is True
    assert np.max(np.abs(plan.final_state)) < 1e-10
    # The known worse local minimum (nonconvexity): xi2 goes negative on the way.
    assert plan.energy() == pytest.approx(IPOPT_ENERGY_FROM_PAPER_PLAN, rel=1e-8)
    assert plan.states(np.linspace(0, 4, 201))[:, 1].min() < 0
    # Warm-starting from the optimum itself: it stays there in very few iterations.
    again = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", total_duration=4.0, warm_start=paper_ocp)
    assert again.energy() == pytest.approx(paper_ocp.energy(), rel=1e-9)
    assert again.meta is not None and again.meta["ipopt_iterations"] <= 5


@needs_casadi
def test_warm_start_is_time_scaled() -> None:
    # A 2 s copy of the 4 s optimum (exact time scaling: u -> 4 u(2 t)) is a perfect guess for
    # T = 2, whose optimum is 8 times the energy (energy scales as T**-3 at fixed end points).
    short = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", total_duration=2.0, n_intervals=50)
    four = cf.plan(
        PAPER_START, PAPER_GOAL, method="ocp", total_duration=4.0, n_intervals=50, warm_start=short
    )
    assert four.energy() == pytest.approx(short.energy() / 8, rel=1e-8)
    assert four.meta is not None and four.meta["ipopt_iterations"] <= 5


@needs_casadi
def test_failure_raises() -> None:
    with pytest.raises(SolverError, match="IPOPT did not converge"):
        cf.plan(
            PAPER_START,
            PAPER_GOAL,
            method="ocp",
            total_duration=4.0,
            solver_options={"max_iter": 2},
        )
    # Infeasible: |u| <= 0.01 cannot move xi1 by 3 in 4 s (needs at least 4*3/16 = 0.75).
    with pytest.raises(SolverError):
        cf.plan(
            PAPER_START,
            PAPER_GOAL,
            method="ocp",
            total_duration=4.0,
            max_input=(0.01, 0.01),
            n_intervals=20,
        )


@needs_casadi
def test_minimum_time_under_bounds() -> None:
    bounds = (5.0, 5.0)
    plan = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", objective="time", max_input=bounds)
    assert np.max(np.abs(plan.final_state)) < 1e-10
    # Bounds are IPOPT variable bounds, honoured up to its bound relaxation (1e-8 relative).
    assert np.all(plan.peak_inputs() <= np.array(bounds) * (1 + 1e-7))
    # Feasible comparison: the paper's maneuver with each step bang-bang in 2 sqrt(|D|/U) s.
    steps = (0.5, 1.0, 1.0, 2.0)
    assert plan.duration < sum(2 * math.sqrt(d / 5.0) for d in steps)
    # The lower bound for moving xi1 by 3 from rest to rest alone: 2 sqrt(3/5).
    assert plan.duration > 2 * math.sqrt(3.0 / 5.0)
    # Scaling: bounds times 4 give the time divided by 2 (exact time scaling of the system).
    fast = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", objective="time", max_input=(20.0, 20.0))
    assert fast.duration == pytest.approx(plan.duration / 2, rel=1e-6)


@needs_casadi
def test_energy_with_input_bounds() -> None:
    free = cf.plan(PAPER_START, PAPER_GOAL, method="ocp", total_duration=4.0, n_intervals=40)
    cap = 0.8 * float(np.max(free.peak_inputs()))
    bounded = cf.plan(
        PAPER_START,
        PAPER_GOAL,
        method="ocp",
        total_duration=4.0,
        n_intervals=40,
        max_input=cap,
    )
    assert np.all(bounded.peak_inputs() <= cap * (1 + 1e-7))
    # A constraint that binds raises the optimum (same grid, same cold start).
    assert bounded.energy() > free.energy()
    assert np.max(np.abs(bounded.final_state)) < 1e-10


@needs_casadi
@settings(max_examples=6, deadline=None)
@given(
    st.lists(st.floats(-2, 2), min_size=6, max_size=6),
    st.lists(st.floats(-2, 2), min_size=3, max_size=3),
    st.floats(1.0, 5.0),
)
def test_random_problems_land_on_the_goal(start: list[float], goal: list[float], T: float) -> None:
    # Any start state (moving), an equilibrium goal; short grids keep this fast.
    plan = cf.plan(start, goal, method="ocp", total_duration=T, n_intervals=30)
    target = np.array([*goal, 0.0, 0.0, 0.0])
    if np.array_equal(start, target):  # nothing to do: an empty plan
        assert plan.segments == () and np.array_equal(plan.final_state, target)
        return
    assert np.max(np.abs(plan.final_state - target)) < 1e-8
    sim = cf.simulate(plan, t_eval=plan.breakpoints)
    assert sim.final_error is not None and sim.final_error < 1e-8
    assert plan.energy() == pytest.approx(
        T / 30 * float(np.sum(plan.inputs(plan.breakpoints[:-1]) ** 2)), rel=1e-12
    )


def test_json_round_trip(paper_ocp: cf.Plan) -> None:
    back = cf.plan_from_dict(cf.plan_to_dict(paper_ocp))
    assert np.array_equal(back.final_state, paper_ocp.final_state)
    assert back.energy() == paper_ocp.energy()
    assert back.meta is not None and back.meta["method"] == "ocp"


@pytest.mark.parametrize(
    ("options", "error", "match"),
    [
        ({}, ValueError, "total_duration"),
        ({"total_duration": -1.0}, ValueError, "total_duration"),
        ({"total_duration": 4.0, "objective": "fuel"}, ValueError, "objective"),
        ({"objective": "time"}, ValueError, "max_input"),
        ({"total_duration": 4.0, "n_intervals": 0}, ValueError, "n_intervals"),
        ({"total_duration": 4.0, "n_intervals": 2.5}, TypeError, "n_intervals"),
        ({"total_duration": 4.0, "max_input": (1.0, -1.0)}, ValueError, "max_input"),
        ({"total_duration": 4.0, "max_input": (1.0, 2.0, 3.0)}, ValueError, "max_input"),
        ({"total_duration": 4.0, "max_input": ("a", 1.0)}, ValueError, "max_input"),
        ({"total_duration": 4.0, "max_input": math.nan}, ValueError, "max_input"),
        ({"total_duration": 4.0, "warm_start": [1, 2]}, TypeError, "warm_start"),
        ({"total_duration": 4.0, "solver_options": 3}, TypeError, "solver_options"),
        ({"total_duration": 4.0, "horizon": 3}, TypeError, "unknown option"),
    ],
)
def test_bad_options(options: dict[str, object], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        cf.plan(PAPER_START, PAPER_GOAL, method="ocp", **options)


def test_bad_states() -> None:
    with pytest.raises(ValueError, match="start"):
        cf.plan([1.0, 2.0], PAPER_GOAL, method="ocp", total_duration=1.0)
    with pytest.raises(ValueError, match="goal"):
        cf.plan(PAPER_START, [0.0, np.nan, 0.0], method="ocp", total_duration=1.0)


@needs_casadi
def test_pure_xi3_move_from_the_degenerate_cold_start() -> None:
    # Straight-line states with xi2 = 0 and zero inputs make xi3 insensitive to first order;
    # the baseline retries from a lifted xi2 and lands (found by hypothesis).
    plan = cf.plan([0, 0, 0], [0, 0, 1], method="ocp", total_duration=4.0, n_intervals=40)
    assert plan.meta is not None and plan.meta["cold_start_retry"] is True
    assert np.max(np.abs(plan.final_state - [0, 0, 1, 0, 0, 0])) < 1e-10
    sim = cf.simulate(plan, t_eval=plan.breakpoints)
    assert sim.final_error is not None and sim.final_error < 1e-8
