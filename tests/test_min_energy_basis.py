"""The default basis of ``min_energy`` on chains of length 3 grows where it costs energy.

Without ``n_coefficients`` the planner solves in the default basis (8 functions per input on
the paper's chain) and, where one Newton step in a basis of two more functions per input
predicts a relative gain above ``BASIS_GAIN_RTOL``, goes on in that basis from the padded
optimum (the same inputs), up to 12. Bases are nested, so the energy can only fall.
"""

from __future__ import annotations

import numpy as np
import pytest

import chainedform as cf
from chainedform.planners import _min_energy_basis as basis_module
from chainedform.planners._legendre import end_condition_maps, end_state
from chainedform.planners._min_energy_basis import BASIS_GAIN_RTOL, basis_gain
from chainedform.planners._min_energy_length3 import solve_length3
from chainedform.planners._reduced import reduce_batch

#: A demanding problem (small motion of xi1, large of xi3, T = 3 s): with 8 functions per
#: input its optimum is 1.4e-3 above the one with 12, more than the 1e-3 the planner allows.
HARD_START = (0.2143, -0.9046, -2.5969)
HARD_GOAL = (0.2070, -0.2953, -1.6198)
HARD_T = 3.0


def _random_problems(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        z0 = np.zeros(6)
        z0[:3] = rng.uniform(-3.0, 3.0, 3) * (1.0, 1.0 / 3.0, 1.0)
        if i % 4 == 0:
            z0[3:] = rng.uniform(-0.5, 0.5, 3)
        zf = np.zeros(6)
        zf[:3] = rng.uniform(-3.0, 3.0, 3) * (1.0, 1.0 / 3.0, 1.0)
        out.append((z0, zf, float(rng.uniform(2.0, 6.0))))
    return out


def _energy(K: int | None, start, goal, T: float) -> float:
    options = {} if K is None else {"n_coefficients": K}
    plan = cf.plan(start, goal, method="min_energy", total_duration=T, **options)
    return float(plan.meta["energy"])


def test_hard_problem_reaches_the_continuous_optimum():
    e8, e10, e12 = (_energy(K, HARD_START, HARD_GOAL, HARD_T) for K in (8, 10, 12))
    # Nested bases: the optima fall with K, and the decrease shrinks geometrically (by more
    # than 50 from one step of two functions to the next), so the optimum with 12 is within
    # (e10 - e12) / 49 of the infimum over all polynomials, the continuous optimum (smooth
    # optimal inputs are limits of polynomials): a reference good to ~1e-7 relative.
    assert e8 > e10 > e12
    assert e8 - e10 > 50.0 * (e10 - e12)
    reference = e12 - (e10 - e12) / 49.0
    assert e8 / reference > 1.001  # the fixed default basis misses the target here
    plan = cf.plan(HARD_START, HARD_GOAL, method="min_energy", total_duration=HARD_T)
    assert plan.meta["n_coefficients"] == 10
    assert plan.meta["energy"] / reference <= 1.0 + BASIS_GAIN_RTOL
    # It is the optimum of the basis it reports: the fixed-basis plan with 10 functions.
    assert plan.meta["energy"] == pytest.approx(e10, rel=1e-12)
    assert plan.energy() == pytest.approx(plan.meta["energy"], rel=1e-9)


def test_refined_plan_metadata_describes_the_basis_used():
    plan = cf.plan(HARD_START, HARD_GOAL, method="min_energy", total_duration=HARD_T)
    fixed = cf.plan(
        HARD_START, HARD_GOAL, method="min_energy", total_duration=HARD_T, n_coefficients=10
    )
    meta = plan.meta
    K = meta["n_coefficients"]
    assert len(meta["legendre_u1"]) == len(meta["legendre_u2"]) == K
    assert all(len(seg.u1) == K for seg in plan.segments)
    # The coefficients land exactly on the goal (closed-form end state in that basis).
    a = np.array(meta["legendre_u1"]) * HARD_T**2
    b = np.array(meta["legendre_u2"]) * HARD_T**2
    z0 = np.concatenate([HARD_START, np.zeros(3)])
    zf = np.concatenate([HARD_GOAL, np.zeros(3)])
    np.testing.assert_allclose(
        end_state(end_condition_maps(K, 2), z0, a, b, HARD_T), zf, atol=1e-12
    )
    # The lower bound and certificate are those of the basis used: the fixed-basis plan's.
    assert meta["lower_bound"] <= meta["energy"] * (1.0 + 1e-12)
    assert meta["lower_bound"] == pytest.approx(fixed.meta["lower_bound"], rel=1e-9)
    assert meta["certified"] == fixed.meta["certified"]
    assert meta["gap"] == pytest.approx((meta["energy"] - meta["lower_bound"]) / meta["energy"])


def test_adaptive_basis_never_raises_the_energy_and_keeps_the_default_otherwise():
    n_refined = 0
    for z0, zf, T in _random_problems(60, 3):
        plan = cf.plan(z0, zf, method="min_energy", total_duration=T)
        fixed = cf.plan(z0, zf, method="min_energy", total_duration=T, n_coefficients=8)
        assert fixed.meta["n_coefficients"] == 8
        if plan.meta["n_coefficients"] == 8:
            # No refinement: exactly the fixed-basis plan.
            assert plan.meta == fixed.meta
            for s1, s2 in zip(plan.segments, fixed.segments, strict=True):
                np.testing.assert_array_equal(s1.u1, s2.u1)
                np.testing.assert_array_equal(s1.u2, s2.u2)
        else:
            n_refined += 1
            assert plan.meta["energy"] < fixed.meta["energy"]
    assert n_refined >= 1  # the refinement is exercised (about 3 % of such problems)


def test_gain_indicator_is_exact_at_the_padded_point():
    z0 = np.concatenate([HARD_START, np.zeros(3)])[None]
    zf = np.concatenate([HARD_GOAL, np.zeros(3)])[None]
    small = solve_length3(end_condition_maps(8, 2), z0, zf, HARD_T)
    big_maps = end_condition_maps(10, 2)
    big = reduce_batch(big_maps, z0, zf, HARD_T)
    m = small.y.shape[1] // 2
    yp = np.concatenate([small.y[0, :m], [0.0, 0.0], small.y[0, m:], [0.0, 0.0]])
    # The padded point is the same inputs: the same constraints and objective.
    np.testing.assert_allclose(
        big.problem(0).residuals(yp), small.reduced.problem(0).residuals(small.y[0]), atol=1e-12
    )
    assert np.square(yp).sum() + big.offset[0] == pytest.approx(small.objective[0], rel=1e-15)
    # The indicator is the full stationarity residual of the larger basis there, which
    # vanishes but in the new coefficients.
    lam = small.lam[0]
    r = yp + lam @ (np.einsum("kab,b->ka", big.Q, yp) + big.f[0])
    assert np.abs(r[[0, 1, 2, 3, 4, 5, 8, 9, 10, 11, 12, 13]]).max() <= 1e-10
    gain = basis_gain(big_maps, small.reduced, z0, HARD_T, small.y, small.lam) / small.objective
    assert gain[0] == pytest.approx(np.square(r).sum() / small.objective[0], rel=1e-9)
    # It predicts the true gain (1.0 to 1.15 times it on 1,200 problems).
    e8 = _energy(8, HARD_START, HARD_GOAL, HARD_T)
    e10 = _energy(10, HARD_START, HARD_GOAL, HARD_T)
    assert 1.0 <= (e8 / e10 - 1.0) / gain[0] <= 1.2
    assert gain[0] > BASIS_GAIN_RTOL


def test_explicit_basis_is_kept():
    for K in (8, 9, 10):
        plan = cf.plan(
            HARD_START, HARD_GOAL, method="min_energy", total_duration=HARD_T, n_coefficients=K
        )
        assert plan.meta["n_coefficients"] == K == len(plan.meta["legendre_u1"])


def test_dilated_problem_is_refined_alike():
    rho = 1e4  # outside the planner's scale range: solved at size 1 through the dilation
    w = np.array([1.0, 1.0, 2.0])
    base = cf.plan(HARD_START, HARD_GOAL, method="min_energy", total_duration=HARD_T)
    big = cf.plan(
        np.array(HARD_START) * rho**w,
        np.array(HARD_GOAL) * rho**w,
        method="min_energy",
        total_duration=HARD_T,
    )
    assert big.meta["n_coefficients"] == base.meta["n_coefficients"] == 10
    assert big.meta["energy"] == pytest.approx(base.meta["energy"] * rho**2, rel=1e-12)


def test_batch_with_refined_problems_equals_the_scalar_plans():
    problems = [(HARD_START, HARD_GOAL), ((3.0, 0.5, 1.0), (0.0, 0.0, 0.0)), ((1.0, 0.0, 0.0),) * 2]
    z0 = np.array([np.concatenate([s, np.zeros(3)]) for s, _ in problems])
    zf = np.array([np.concatenate([g, np.zeros(3)]) for _, g in problems])
    batch = cf.plan(z0, zf, method="min_energy", total_duration=HARD_T)
    assert batch.u1.shape[2] == 10
    for i in range(len(problems)):
        scalar = cf.plan(z0[i], zf[i], method="min_energy", total_duration=HARD_T)
        row = batch[i]
        assert row.meta.keys() == scalar.meta.keys()
        if not scalar.segments:
            assert row.segments == () and row.meta == scalar.meta
            continue
        assert row.meta["n_coefficients"] == scalar.meta["n_coefficients"]
        for key in ("legendre_u1", "legendre_u2", "multipliers"):
            np.testing.assert_allclose(row.meta[key], scalar.meta[key], rtol=1e-12, atol=1e-12)
        for key in ("energy", "lower_bound"):
            assert row.meta[key] == pytest.approx(scalar.meta[key], rel=1e-12)
        for s1, s2 in zip(row.segments, scalar.segments, strict=True):
            M = len(s2.u1)
            assert not np.any(s1.u1[M:]) and not np.any(s1.u2[M:])
            np.testing.assert_allclose(s1.u1[:M], s2.u1, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(s1.u2[:M], s2.u2, rtol=1e-12, atol=1e-12)
    assert [batch[i].meta.get("n_coefficients") for i in range(2)] == [10, 8]


def test_the_ladder_climbs_to_the_largest_basis(monkeypatch):
    # With no gain threshold every step refines, from the padded optimum of the previous
    # basis, up to the largest basis the default grows to on two-piece chains (10): the
    # optimum of that basis.
    monkeypatch.setattr(basis_module, "BASIS_GAIN_RTOL", 0.0)
    z0 = np.array([[3.0, 0.5, 1.0, 0, 0, 0], [*HARD_START, 0, 0, 0], [0.5, -1.0, 2.0, 0.1, 0, 0]])
    zf = np.array([[0.0] * 6, [*HARD_GOAL, 0, 0, 0], [-1.0, 0.5, 0.0, 0, 0, 0]])
    batch = cf.plan(z0, zf, method="min_energy", total_duration=HARD_T)
    for i in range(3):
        plan = cf.plan(z0[i], zf[i], method="min_energy", total_duration=HARD_T)
        fixed = cf.plan(z0[i], zf[i], method="min_energy", total_duration=HARD_T, n_coefficients=10)
        assert plan.meta["n_coefficients"] == batch[i].meta["n_coefficients"] == 10
        assert plan.meta["energy"] == pytest.approx(fixed.meta["energy"], rel=1e-9)
        assert batch[i].meta["energy"] == pytest.approx(plan.meta["energy"], rel=1e-12)
        assert plan.meta["lower_bound"] <= plan.meta["energy"] * (1.0 + 1e-12)
    assert batch.u1.shape[2] == 10


def test_batch_of_trivial_problems_only():
    z = np.array([[1.0, 2.0, 3.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]])
    batch = cf.plan(z, z, method="min_energy")
    assert len(batch) == 2 and all(plan.segments == () for plan in batch)
    assert batch[0].meta["n_coefficients"] == 8 and batch[0].meta["energy"] == 0.0


@pytest.mark.parametrize("order", [1, 2, 3])
def test_gain_indicator_equals_the_full_residual_on_every_order(order):
    from chainedform.planners.min_energy import default_coefficients

    model = cf.ChainedForm(order, 3)
    rng = np.random.default_rng(order)
    z0 = rng.uniform(-1.5, 1.5, (4, model.n_states))
    zf = rng.uniform(-1.5, 1.5, (4, model.n_states))
    T = 2.5
    K = default_coefficients(model)
    small = solve_length3(end_condition_maps(K, order), z0, zf, T)
    big_maps = end_condition_maps(K + 2, order)
    big = reduce_batch(big_maps, z0, zf, T)
    gain = basis_gain(big_maps, small.reduced, z0, T, small.y, small.lam)
    m = K - order
    for i in range(4):
        y = small.y[i]
        yp = np.concatenate([y[:m], [0.0, 0.0], y[m:], [0.0, 0.0]])
        r = yp + small.lam[i] @ (np.einsum("kab,b->ka", big.Q, yp) + big.f[i])
        # Zero but in the new coefficients (the point is stationary in the smaller basis).
        old = np.r_[0:m, m + 2 : 2 * m + 2]
        assert np.abs(r[old]).max() <= 1e-9 * (1.0 + np.abs(r).max())
        assert gain[i] == pytest.approx(np.square(r).sum(), rel=1e-9, abs=1e-24)


def test_a_grown_basis_that_misses_the_goal_falls_back_to_the_default(monkeypatch):
    """Where the larger basis's plan rounds off the goal, the default basis is planned
    (and checked) instead of raising."""
    from chainedform.planners import _min_energy_assembly as assembly

    check = assembly.check_end

    def grown_misses(final, zf, z0, a, b):
        excess = check(final, zf, z0, a, b)
        return excess + 1.0 if a.shape[1] > 8 else excess

    monkeypatch.setattr(assembly, "check_end", grown_misses)
    plan = cf.plan(HARD_START, HARD_GOAL, method="min_energy", total_duration=HARD_T)
    fixed = cf.plan(
        HARD_START, HARD_GOAL, method="min_energy", total_duration=HARD_T, n_coefficients=8
    )
    assert plan.meta["n_coefficients"] == 8
    assert plan.meta == fixed.meta


#: A problem whose basis would grow to 12 functions without the limit of the two-piece
#: chains, where the plan's power series round off the goal by more than the planners'
#: tolerance (relative 1.4e-9 of its scale): the single plan and the batch use 10.
ROUNDING_START = (-0.8221771680095267, -0.7030607588128235, -1.5070205878177108)
ROUNDING_GOAL = (-1.029825877874179, 0.4184801988737066, 0.9239854119141855)
ROUNDING_T = 3.183589971880227


def test_a_basis_too_large_to_land_gives_way_to_the_next_smaller_one():
    plan = cf.plan(ROUNDING_START, ROUNDING_GOAL, method="min_energy", total_duration=ROUNDING_T)
    fixed8 = cf.plan(
        ROUNDING_START, ROUNDING_GOAL, method="min_energy", total_duration=ROUNDING_T,
        n_coefficients=8,
    )  # fmt: skip
    assert plan.status["relative_error"] <= 1e-9
    assert plan.meta["energy"] < fixed8.meta["energy"]
    # The batch plans it in the same basis, with the same energy.
    z0 = np.array([[*ROUNDING_START, 0, 0, 0], [3.0, 0.5, 1.0, 0, 0, 0]])
    zf = np.array([[*ROUNDING_GOAL, 0, 0, 0], [0.0] * 6])
    batch = cf.plan(z0, zf, method="min_energy", total_duration=ROUNDING_T)
    assert batch[0].meta["n_coefficients"] == plan.meta["n_coefficients"]
    assert batch[0].energy() == pytest.approx(plan.energy(), rel=1e-10)
