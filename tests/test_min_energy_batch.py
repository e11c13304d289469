"""Batch minimum-energy planning, the reported optimality gap, and bad input.

``cf.plan(starts, goals, method="min_energy")`` with ``(N, n_states)`` arrays returns a
:class:`~chainedform.PolynomialBatchPlan` whose every problem equals the scalar plan;
every plan's ``meta`` carries the dual lower bound, the relative gap and ``certified``.
"""

from __future__ import annotations

import numpy as np
import pytest

import chainedform as cf
from chainedform.errors import SolverError
from chainedform.planners.min_energy import GAP_TOL

PAPER_START = (3.0, 0.5, 1.0)


def _problems(n: int, seed: int, model: cf.ChainedForm) -> tuple[np.ndarray, np.ndarray]:
    """Random starts (every third moving) and goals at rest; problem 1 is trivial."""
    rng = np.random.default_rng(seed)
    z0 = np.zeros((n, model.n_states))
    z0[:, : model.length] = rng.uniform(-2.0, 2.0, (n, model.length))
    if model.order > 1:
        z0[::3, model.length :] = rng.uniform(-0.5, 0.5, (len(z0[::3]), model.n_states - 3))
    zf = np.zeros((n, model.n_states))
    zf[:, : model.length] = rng.uniform(-2.0, 2.0, (n, model.length))
    zf[1] = z0[1]
    return z0, zf


def _rel(a: object, b: object) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def test_batch_equals_the_scalar_plans_on_the_paper_model():
    z0, zf = _problems(200, 0, cf.SECOND_ORDER)
    batch = cf.plan(z0, zf, method="min_energy")
    assert isinstance(batch, cf.PolynomialBatchPlan) and len(batch) == 200
    assert batch.model == cf.SECOND_ORDER
    for i in range(len(batch)):
        scalar = cf.plan(z0[i], zf[i], method="min_energy")
        plan = batch[i]
        assert plan.meta.keys() == scalar.meta.keys()
        assert len(plan.segments) == len(scalar.segments)
        if not scalar.segments:
            assert plan.meta == scalar.meta
            continue
        # The same coefficients up to rounding of the same arithmetic (1e-12 relative).
        for key in ("legendre_u1", "legendre_u2", "multipliers", "energy", "lower_bound"):
            assert _rel(plan.meta[key], scalar.meta[key]) <= 1e-12, key
        for key in ("certified", "search_stage", "n_starts"):
            assert plan.meta[key] == scalar.meta[key], key
        # A start that converges at the tolerance's edge may count in one run and not in the
        # other (rounding of the stacked arithmetic); the chosen point is the same.
        assert abs(plan.meta["n_converged"] - scalar.meta["n_converged"]) <= 2
        assert plan.meta["n_coefficients"] == scalar.meta["n_coefficients"]
        for s1, s2 in zip(plan.segments, scalar.segments, strict=True):
            # The batch's inputs share its largest basis: beyond the scalar plan's degree
            # its coefficients are exactly zero (the same polynomial).
            M = len(s2.u1)
            assert not np.any(s1.u1[M:]) and not np.any(s1.u2[M:])
            assert _rel(s1.u1[:M], s2.u1) <= 1e-12 and _rel(s1.u2[:M], s2.u2) <= 1e-12
    assert batch[1].segments == () and batch.duration[1] == 0.0


def test_batch_evaluation_matches_its_plans():
    z0, zf = _problems(12, 1, cf.SECOND_ORDER)
    batch = cf.plan(z0, zf, method="min_energy", total_duration=3.0)
    t = np.linspace(0.0, 3.0, 9)
    states, inputs = batch.states(t), batch.inputs(t)
    energy, peaks = batch.energy(), batch.peak_inputs()
    # The vectorised flow sums the local power series in another order than the plan's
    # flow: both round at ~1e-12 of the problem's scale (positions up to 2 here).
    np.testing.assert_allclose(batch.final_state, zf, rtol=0, atol=1e-10)
    for i in range(len(batch)):
        plan = batch[i]
        if not plan.segments:
            np.testing.assert_array_equal(states[i], np.broadcast_to(z0[i], states[i].shape))
            assert energy[i] == 0.0 and not inputs[i].any()
            continue
        np.testing.assert_allclose(states[i], plan.states(t), rtol=0, atol=1e-10)
        np.testing.assert_allclose(inputs[i], plan.inputs(t), rtol=1e-12, atol=1e-12)
        # Squaring the local power series rounds at ~1e-13 relative, in either order.
        assert energy[i] == pytest.approx(plan.energy(), rel=1e-11)
        np.testing.assert_allclose(peaks[i], plan.peak_inputs(), rtol=1e-12)
        assert batch.duration[i] == plan.duration == 3.0


@pytest.mark.parametrize("order", [1, 3])
def test_batch_on_other_orders(order):
    model = cf.ChainedForm(order, 3)
    z0, zf = _problems(6, order, model)
    batch = cf.plan(z0, zf, model=model, method="min_energy")
    assert batch.model == model
    for i in (0, 2, 5):
        scalar = cf.plan(z0[i], zf[i], model=model, method="min_energy")
        assert _rel(batch[i].meta["legendre_u1"], scalar.meta["legendre_u1"]) <= 1e-12
        np.testing.assert_allclose(batch[i].final_state, zf[i], rtol=0, atol=1e-10)


def test_every_plan_reports_its_lower_bound_and_gap():
    z0, zf = _problems(40, 2, cf.SECOND_ORDER)
    batch = cf.plan(z0, zf, method="min_energy")
    n_certified = 0
    for plan in batch:
        meta = plan.meta
        energy, bound = meta["energy"], meta["lower_bound"]
        # The bound is a bound (rounding allowance 1e-12 relative) and the gap its distance.
        assert bound <= energy * (1.0 + 1e-12)
        if energy > 0.0:
            assert meta["gap"] == pytest.approx(max(0.0, (energy - bound) / energy), abs=1e-15)
        assert meta["certified"] == (meta["gap"] < GAP_TOL)
        n_certified += meta["certified"]
    assert 0 < n_certified < 40  # both kinds occur


def test_paper_example_gap_is_the_duality_gap():
    plan = cf.plan(PAPER_START, (0, 0, 0), method="min_energy")
    # The Lagrangian dual of the paper's example peaks at 3.605 (optimum 3.869).
    assert plan.meta["lower_bound"] == pytest.approx(3.6051, abs=5e-4)
    assert plan.meta["gap"] == pytest.approx(0.0682, abs=5e-4)
    assert plan.meta["certified"] is False


def test_longer_chain_bound_comes_from_its_first_three_coordinates():
    model = cf.ChainedForm(1, 4)
    plan = cf.plan([0, 0, 0, 0], [1, 0.2, -0.3, 0.4], model=model, method="min_energy")
    three = cf.plan([0, 0, 0], [1, 0.2, -0.3], model=cf.ChainedForm(1, 3), method="min_energy")
    # Dropping the end conditions of xi4 relaxes the problem: its optimum bounds this one.
    assert plan.meta["lower_bound"] == pytest.approx(three.meta["lower_bound"], rel=1e-12)
    assert plan.meta["lower_bound"] <= plan.meta["energy"]


def test_bad_batches_and_options_are_refused():
    z0, zf = _problems(4, 3, cf.SECOND_ORDER)
    with pytest.raises(ValueError, match="differ in size"):
        cf.plan(z0, zf[:3], method="min_energy")
    with pytest.raises(TypeError, match="max_input"):
        cf.plan(PAPER_START, (0, 0, 0), method="min_energy", max_input=0.0)
    with pytest.raises(ValueError, match="total_duration"):
        cf.plan(z0, zf, method="min_energy", total_duration=-1.0)
    with pytest.raises(ValueError, match="one problem at a time"):
        cf.plan(np.zeros((2, 4)), np.ones((2, 4)), model=cf.ChainedForm(1, 4), method="min_energy")


def test_batch_indexing_and_shapes_are_checked():
    z0, zf = _problems(3, 4, cf.SECOND_ORDER)
    batch = cf.plan(z0, zf, method="min_energy")
    with pytest.raises(IndexError):
        batch[3]
    with pytest.raises(TypeError):
        batch["0"]  # type: ignore[index]
    with pytest.raises(ValueError, match="times"):
        batch.states([5.0])
    with pytest.raises(ValueError, match="u1 and u2"):
        cf.PolynomialBatchPlan(z0, 4.0, np.zeros((3, 1, 8)), np.zeros((2, 1, 8)))


def test_failed_batch_problem_raises_solver_error(monkeypatch):
    from chainedform.planners import min_energy as me

    original = me.solve_length3

    def one_lost(*args, **kwargs):
        sol = original(*args, **kwargs)
        sol.ok[0] = False
        return sol

    monkeypatch.setattr(me, "solve_length3", one_lost)
    z0, zf = _problems(3, 5, cf.SECOND_ORDER)
    with pytest.raises(SolverError, match=r"1 of 3 problems \(indices \[0\]"):
        cf.plan(z0, zf, method="min_energy")


def test_lower_bound_holds_against_the_dense_search_and_is_tight_for_order_one():
    from chainedform.planners._bilinear import reduce_problem, solve_kkt
    from chainedform.planners._kkt_starts import boundary_starts, start_points
    from chainedform.planners._legendre import end_condition_maps

    maps = end_condition_maps(8, 2)
    z0, zf = _problems(12, 6, cf.SECOND_ORDER)
    for i in range(len(z0)):
        plan = cf.plan(z0[i], zf[i], method="min_energy")
        if not plan.segments:
            continue
        problem = reduce_problem(maps, z0[i], zf[i], 4.0)
        angles = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
        polar = np.array(
            [[r * np.cos(t), r * np.sin(t)] for r in (10, 40, 100, 300) for t in angles]
        )
        lam, y = start_points(problem, maps, polar, boundary_starts(problem, maps, n_angles=48))
        dense = solve_kkt(problem, lam, y, max_iter=60)
        assert dense is not None
        # The bound lies below every feasible point's energy (T**3 = 64 converts units), up to
        # the certificate's accuracy (4e-10 relative) where the two are the same point.
        assert plan.meta["lower_bound"] * 64.0 <= dense.objective * (1.0 + 1e-9)
    model = cf.ChainedForm(1, 3)
    for start, goal in [((0, 0, 0), (1, 0.5, -0.3)), ((1, -1, 2), (0, 0, 0))]:
        plan = cf.plan(start, goal, model=model, method="min_energy")
        # One quadratic constraint: the S-lemma closes the duality gap.
        assert plan.meta["certified"] and plan.meta["gap"] < 1e-9
