"""min_energy on chained forms of other orders and lengths: maps, certificates, landing.

The paper's chain is covered by tests/test_min_energy.py. Here: the generalised end maps
(order k, any length) against the exact flow and their derivatives against polynomial
interpolation; the certified quadratic program of length-3 chains of every order; the
local solver of longer chains; every declared model lands (closed form and solve_ivp).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import chainedform as cf
from chainedform.planners._bilinear import CERTIFICATE_TOL, certificate_margin
from chainedform.planners._legendre import end_condition_maps, piece_maps
from chainedform.planners._min_energy_chain import chain_problem
from chainedform.planners._min_energy_long import wide_starts
from chainedform.planners._min_energy_sqp import FEASIBLE_RTOL, chain_starts, feasible_points
from chainedform.planners._reduced import reduce_problem
from chainedform.planners.min_energy import (
    SUPPORTED_MODELS,
    default_coefficients,
    min_coefficients,
)
from chainedform.planners.min_energy import solve as min_energy_solve
from chainedform.problem import Problem

GRID = [cf.ChainedForm(k, n) for k in (1, 2, 3) for n in (3, 4, 5, 6)]
DECLARED = [m for m in GRID if m in SUPPORTED_MODELS]

#: Closed-form end state against the goal, relative to the problem's size (rounding of the
#: power series; the planner's own acceptance is 1e-9 of its scale, which includes the
#: coefficients).
EXACT_RTOL = 1e-9
#: solve_ivp (DOP853, rtol 1e-11) against the goal, relative to the plan's amplitude.
SIM_RTOL = 1e-8


def _scale(*states: np.ndarray) -> float:
    return max(1.0, float(np.max(np.abs(np.concatenate(states)))))


def _check_lands(plan: cf.Plan, start: np.ndarray, goal: np.ndarray, T: float) -> None:
    """The plan's exact end state is the goal (rounding), the simulated one too (the
    integrator's error grows with the plan's own amplitude), and its energy is the
    coefficient energy (orthonormal basis)."""
    scale = _scale(start, goal)
    np.testing.assert_allclose(plan.final_state, goal, rtol=0, atol=EXACT_RTOL * scale)
    sim = cf.simulate(plan, t_eval=np.array([0.0, T]))
    amplitude = max(scale, float(np.max(np.abs(plan.boundary_states))))
    np.testing.assert_allclose(sim.final_state, goal, rtol=0, atol=SIM_RTOL * amplitude)
    assert plan.energy() == pytest.approx(plan.meta["energy"], rel=1e-8)


def _segment_plan(model: cf.ChainedForm, z0, a, b, T: float, pieces: int) -> cf.Plan:
    local = piece_maps(a.size, pieces)
    h = T / pieces
    k = model.order
    segments = [
        cf.PolynomialSegment(q * h, h, local[q] @ a / T**k, local[q] @ b / T**k)
        for q in range(pieces)
    ]
    return cf.Plan(z0, segments, model=model)


def test_declared_models():
    # Length 3: orders 1 to 6 (certified program); longer chains where the local search
    # landed on (nearly) every test problem.
    for k in range(1, 7):
        assert cf.ChainedForm(k, 3) in SUPPORTED_MODELS
    for model in GRID:
        declared = model.length <= 5 or (model.order, model.length) == (1, 6)
        assert (model in SUPPORTED_MODELS) == declared, model
    assert cf.get_method("min_energy").capabilities.moving_start == SUPPORTED_MODELS
    assert cf.ChainedForm(7, 3) not in SUPPORTED_MODELS
    with pytest.raises(ValueError, match="does not plan for"):
        cf.plan(np.zeros(6), np.ones(6), model=cf.ChainedForm(2, 6), method="min_energy")


def test_basis_size_bounds_and_defaults():
    assert min_coefficients(cf.SECOND_ORDER) == 4 and default_coefficients(cf.SECOND_ORDER) == 8
    assert min_coefficients(cf.ChainedForm(1, 3)) == 2
    assert min_coefficients(cf.ChainedForm(3, 4)) == 7
    assert default_coefficients(cf.ChainedForm(3, 3)) == 10
    model = cf.ChainedForm(2, 4)
    assert min_coefficients(model) == 5
    with pytest.raises(ValueError, match="between 5 and 12"):
        cf.plan([0, 0, 0, 0], [1, 0, 0, 0], model=model, method="min_energy", n_coefficients=4)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_length3_chain_map_is_the_quadratic_program(order):
    """The recursion of the flow (any length) and the Legendre maps (length 3) agree: the
    constraints are the quadratic ``y^T Q y + 2 f^T y + kappa``, exactly (to rounding)."""
    rng = np.random.default_rng(order)
    model = cf.ChainedForm(order, 3)
    K = 8
    z0, zf = rng.normal(size=3 * order), rng.normal(size=3 * order)
    T = 2.3
    reduced = reduce_problem(end_condition_maps(K, order), z0, zf, T)
    chain = chain_problem(model, z0, zf, T, K, 8)
    y = rng.normal(size=(4, reduced.n_free))
    values = chain.evaluate(y, 2)
    assert values.J is not None and values.H is not None
    # The recursion sums local power series on 8 pieces: rounding ~1e-13 of the largest
    # term for O(1) coefficients; the Legendre maps are exact to ~1e-15.
    expected = np.array([reduced.residuals(v) for v in y])
    np.testing.assert_allclose(values.c, expected, rtol=0, atol=1e-11 * np.abs(expected).max())
    grad = 2.0 * (np.einsum("ijk,sk->sij", reduced.Q, y) + reduced.f)
    np.testing.assert_allclose(values.J, grad, rtol=0, atol=1e-11 * np.abs(grad).max())
    hess = np.broadcast_to(2.0 * reduced.Q, values.H.shape)
    np.testing.assert_allclose(values.H, hess, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("order", "length"), [(1, 4), (1, 6), (2, 4), (2, 5), (3, 6)])
def test_chain_map_is_the_flow_and_its_derivatives_are_exact(order, length):
    """``c(y)`` is the plan's own end error; along a line ``c(y + t v)`` is a polynomial of
    degree ``n - 1`` in ``t``, so interpolation at ``n`` points gives its derivatives at 0
    exactly (up to rounding, amplified ~1e4 by the interpolation): ``J v`` and ``v^T H v``."""
    rng = np.random.default_rng(10 * order + length)
    model = cf.ChainedForm(order, length)
    K, T, P = 9, 1.7, 8
    z0, zf = rng.normal(size=model.n_states), rng.normal(size=model.n_states)
    chain = chain_problem(model, z0, zf, T, K, P)
    y = rng.normal(size=chain.n_free) * 0.5
    a, b = chain.coefficients(y)
    plan = _segment_plan(model, z0, a, b, T, P)
    end = plan.final_state.reshape(order, length) * (T ** np.arange(order))[:, None]
    expected = (end - chain.goal)[:, 2:].T.reshape(-1)
    values = chain.evaluate(y[None], 2)
    assert values.J is not None and values.H is not None
    # Two summation orders of the same power series (the planner's recursion and the core
    # engine): rounding ~1e-13 of the states' size.
    np.testing.assert_allclose(values.c[0], expected, rtol=0, atol=1e-11 * _scale(expected))
    v = rng.normal(size=chain.n_free)
    ts = np.linspace(-1.0, 1.0, length)
    samples = np.array([chain.evaluate((y + t * v)[None], 0).c[0] for t in ts])
    coef = np.polynomial.polynomial.polyfit(ts, samples, length - 1)
    np.testing.assert_allclose(values.J[0] @ v, coef[1], rtol=0, atol=1e-9 * _scale(coef[1]))
    curvature = np.einsum("ipq,p,q->i", values.H[0], v, v)
    np.testing.assert_allclose(curvature, 2.0 * coef[2], rtol=0, atol=1e-9 * _scale(coef[2]))


def test_first_order_length3_is_always_certified():
    """One quadratic equality constraint: the S-lemma (the constraint takes both signs) gives
    zero duality gap, and the dual-direction stage certifies every optimum."""
    rng = np.random.default_rng(0)
    model = cf.ChainedForm(1, 3)
    for _ in range(12):
        start, goal = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        T = float(rng.uniform(1.0, 5.0))
        plan = cf.plan(start, goal, model=model, method="min_energy", total_duration=T)
        assert plan.meta["certified"] and plan.meta["search_stage"] == 1
        problem = reduce_problem(end_condition_maps(8, 1), model.state(start), model.state(goal), T)
        lam = np.array(plan.meta["multipliers"])
        assert certificate_margin(problem, lam) >= -CERTIFICATE_TOL


@pytest.mark.parametrize("order", [1, 3])
def test_certified_plans_attain_the_dual_bound(order):
    """A certified plan of any order: ``H(lam) >= 0`` and the energy equals the Lagrangian
    dual bound at ``lam`` (zero gap), ``offset + lam.kappa - f(lam)^T H^+ f(lam)``."""
    model = cf.ChainedForm(order, 3)
    rng = np.random.default_rng(order + 5)
    K = default_coefficients(model)
    n_certified = 0
    for _ in range(10):
        z0 = model.state(rng.uniform(-1, 1, 3))
        zf = model.state(rng.uniform(-1, 1, 3))
        T = float(rng.uniform(2.0, 5.0))
        plan = cf.plan(z0, zf, model=model, method="min_energy", total_duration=T)
        if not plan.meta["certified"]:
            continue
        n_certified += 1
        problem = reduce_problem(end_condition_maps(K, order), z0, zf, T)
        lam = np.array(plan.meta["multipliers"])
        H = np.eye(problem.n_free) + np.tensordot(lam, problem.Q, axes=1)
        assert np.linalg.eigvalsh(H)[0] >= -CERTIFICATE_TOL
        g = lam @ problem.f
        bound = problem.offset + lam @ problem.kappa - g @ np.linalg.pinv(H, rcond=1e-10) @ g
        energy = plan.meta["energy"] * T ** (2 * order - 1)
        assert energy == pytest.approx(bound, rel=1e-9, abs=1e-12)
    assert n_certified >= 2


@pytest.mark.parametrize("model", DECLARED, ids=str)
def test_random_problems_land_on_every_declared_model(model):
    rng = np.random.default_rng(100 + 10 * model.order + model.length)
    # Chains of length 5 and 6 take seconds per plan: one problem (moving for order > 1).
    for i in range(2) if model.length < 5 else (1,):
        start = model.state(rng.uniform(-1.0, 1.0, model.length))
        if model.order > 1 and i == 1:
            start = rng.uniform(-1.0, 1.0, model.n_states) * 0.5  # a moving start
        goal = model.state(rng.uniform(-1.0, 1.0, model.length))
        T = float(rng.uniform(3.0, 5.0))
        plan = cf.plan(start, goal, model=model, method="min_energy", total_duration=T)
        assert plan.model == model and plan.duration == pytest.approx(T, rel=1e-12)
        _check_lands(plan, start, goal, T)
        a = np.array(plan.meta["legendre_u1"])
        b = np.array(plan.meta["legendre_u2"])
        assert T * (a @ a + b @ b) == pytest.approx(plan.meta["energy"], rel=1e-12)
        if model.length > 3:
            assert plan.meta["certified"] is False and len(plan.segments) == 8


@pytest.mark.parametrize("model", [cf.ChainedForm(k, 3) for k in (4, 5, 6)], ids=str)
def test_higher_orders_of_length_three(model):
    rng = np.random.default_rng(model.order)
    start = rng.uniform(-1.0, 1.0, model.n_states) * 0.5
    goal = model.state(rng.uniform(-1.0, 1.0, 3))
    plan = cf.plan(start, goal, model=model, method="min_energy")
    scale = _scale(start, goal)
    np.testing.assert_allclose(plan.final_state, goal, rtol=0, atol=EXACT_RTOL * scale)
    sim = cf.simulate(plan, t_eval=np.array([0.0, plan.t_end]))
    amplitude = max(scale, float(np.max(np.abs(plan.boundary_states))))
    np.testing.assert_allclose(sim.final_state, goal, rtol=0, atol=SIM_RTOL * amplitude)


@pytest.mark.parametrize("model", DECLARED, ids=str)
def test_start_equal_to_goal_gives_an_empty_plan(model):
    point = model.state(np.linspace(-0.5, 0.7, model.length))
    if model.order > 1:
        point[model.length :] = 0.3  # moving, yet nothing to do
    plan = cf.plan(point, point, model=model, method="min_energy")
    assert plan.segments == () and plan.energy() == 0.0
    np.testing.assert_array_equal(plan.final_state, point)


def test_longer_basis_cannot_raise_the_energy_on_a_length3_chain():
    """Nested bases: the optimum over degree K - 1 is feasible for K (order 3, certified or
    not, the search finds a point at least as good here)."""
    model = cf.ChainedForm(3, 3)
    start, goal = [1.0, -0.5, 0.3], [-0.2, 0.4, 1.0]
    energies = [
        cf.plan(start, goal, model=model, method="min_energy", n_coefficients=K).meta["energy"]
        for K in (6, 8, 10, 12)
    ]
    assert all(e2 <= e1 * (1 + 1e-9) for e1, e2 in itertools.pairwise(energies))
    assert math.isfinite(energies[-1])


def test_feasible_points_satisfy_the_end_conditions():
    """Levenberg-Marquardt from wide starts reaches the constraint set of a chain of length 5
    (where the SQP from small starts stalls); the points come by increasing size."""
    model = cf.ChainedForm(2, 5)
    rng = np.random.default_rng(3)
    z0, zf = model.state(rng.uniform(-3, 3, 5)), model.state(rng.uniform(-3, 3, 5))
    chain = chain_problem(model, z0, zf, 4.0, default_coefficients(model), 8)
    points = feasible_points(chain, wide_starts(chain_starts(chain, None, 8), 24))
    assert points.shape[0] >= 1
    scale0 = 1.0 + np.abs(chain.evaluate(np.zeros((1, chain.n_free))).c).max()
    assert np.abs(chain.evaluate(points).c).max() <= FEASIBLE_RTOL * scale0
    norms = np.linalg.norm(points, axis=1)
    assert np.all(np.diff(norms) >= 0.0)


def test_order3_length5_lands_from_the_last_resort_starts():
    """Order 3 with length 5: on this problem (a moving start) Levenberg-Marquardt reaches
    no point of the constraint set from the first wide starts and the SQP converges from
    no fixed start; the further wide starts of the last stage reach a few, and the plan
    from them meets the goal (closed form and solve_ivp)."""
    model = cf.ChainedForm(3, 5)
    rng = np.random.default_rng(305)
    _ = rng.uniform(-3, 3, 10)  # the positions of the set's first problem
    start = model.state(rng.uniform(-3, 3, 5))
    start[5:] = rng.uniform(-1, 1, 10)
    goal = model.state(rng.uniform(-3, 3, 5))
    T = 4.0
    chain = chain_problem(model, start, goal, T, default_coefficients(model), 8)
    first = chain_starts(chain, None, 32)
    assert feasible_points(chain, wide_starts(first, 48)).shape[0] == 0
    problem = Problem.build(start, goal, model=model, total_duration=T)
    plan = min_energy_solve(problem)
    _check_lands(plan, start, goal, T)
