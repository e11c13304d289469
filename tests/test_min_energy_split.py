"""The split lower bound of ``min_energy`` (``bound_method="split"``).

Splitting the range of ``t = e . y`` (``e`` the eigenvector of the least eigenvalue of the
Lagrangian's Hessian at the plan's multipliers) into pieces adds the cut
``(t - l)(t - u) <= 0`` and the ball ``|y| <= |y*|`` to the Lagrangian of each piece. The
tests check the mathematics: every piece bound lies below every feasible point of its piece,
the refined pieces tile the whole range, the bound stays below the optimum even when the
plan given is a worse point, it lies between the dual bound and the plan's energy, and it
narrows the paper's duality gap from 6.8 % to about 2e-6.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import chainedform as cf
from chainedform.compare import make_problems
from chainedform.planners._legendre import end_condition_maps
from chainedform.planners._min_energy_length3 import solve_length3
from chainedform.planners._min_energy_split import (
    FIRST_PASS,
    SECOND_PASS,
    _cell_bounds,
    _pass,
    split_bound,
)
from chainedform.planners.min_energy import GAP_TOL

PAPER = ([3.0, 0.5, 1.0], [0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def campaign():
    """Campaign problems of the paper's model with a duality gap, solved (K = 8)."""
    probs = make_problems(40)
    z0 = np.array([p.start for p in probs])
    zf = np.array([p.goal for p in probs])
    sol = solve_length3(end_condition_maps(8, 2), z0, zf, 4.0)
    gap = (sol.objective - sol.lower_bound) / sol.objective
    return z0, zf, sol, np.flatnonzero(gap > GAP_TOL)


def test_the_paper_example_gap_narrows_to_a_few_millionths():
    dual = cf.plan(*PAPER, method="min_energy", total_duration=4.0)
    split = cf.plan(*PAPER, method="min_energy", total_duration=4.0, bound_method="split")
    # the same plan; only the bound differs
    assert split.meta["energy"] == dual.meta["energy"]
    assert split.meta["legendre_u1"] == dual.meta["legendre_u1"]
    assert dual.meta["gap"] > 0.06 and not dual.meta["certified"]  # the duality gap: 6.8 %
    assert split.meta["bound_method"] == "split" and "bound_method" not in dual.meta
    assert split.meta["lower_bound"] <= split.meta["energy"]
    # measured 2.1e-6: no polynomial plan of this degree costs 3.868940 or less
    assert 0.0 < split.meta["gap"] < 1e-5 and not split.meta["certified"]
    assert split.meta["lower_bound"] > 3.86893


def test_bounds_are_ordered_and_tighter(campaign):
    _, _, sol, gaps = campaign
    assert gaps.size >= 10  # about half the campaign's problems have a duality gap
    r = sol.reduced
    tight = split_bound(r.Q, r.f[gaps], r.kappa[gaps], r.offset[gaps], sol.y[gaps], sol.lam[gaps])
    objective = sol.objective[gaps]
    assert np.all(tight <= objective)
    dual_gap = (objective - sol.lower_bound[gaps]) / objective
    split_gap = (objective - np.maximum(tight, sol.lower_bound[gaps])) / objective
    assert np.all(split_gap <= dual_gap)
    # measured: median 2e-6, largest 8e-5 here, against a median dual gap of 14 %
    assert np.median(split_gap) < 1e-5 and 0.05 < np.median(dual_gap)
    assert np.max(split_gap) < 1e-3


def _feasible_points(Q, f, kappa, rng, scale, count):
    """Points of ``c(y) = 0`` by Gauss-Newton (least-norm steps) from random points."""
    n = Q.shape[1]
    y = rng.normal(size=(count, n)) * scale * rng.uniform(0.2, 1.0, (count, 1))
    for _ in range(60):
        c = np.einsum("kab,pa,pb->pk", Q, y, y) + 2.0 * y @ f.T + kappa
        J = 2.0 * (np.einsum("kab,pb->pka", Q, y) + f)
        step = np.linalg.solve(J @ J.transpose(0, 2, 1), c[:, :, None])[:, :, 0]
        y = y - np.einsum("pka,pk->pa", J, step)
    c = np.einsum("kab,pa,pb->pk", Q, y, y) + 2.0 * y @ f.T + kappa
    return y[np.abs(c).max(axis=1) <= 1e-10 * (1.0 + np.abs(kappa).max())]


@pytest.mark.parametrize("which", [0, 1, 2])
def test_every_piece_bound_is_below_the_feasible_points_of_its_piece(campaign, which):
    # Weak duality piece by piece, with a ball of twice the plan's radius so that many
    # feasible points (not only the optimum) fall inside it.
    _, _, sol, gaps = campaign
    i = gaps[which]
    r = sol.reduced
    Q, f, kappa = r.Q, r.f[i], r.kappa[i]
    radius = 2.0 * np.linalg.norm(sol.y[i])
    n = Q.shape[1]
    e = np.linalg.eigh(np.eye(n) + np.tensordot(sol.lam[i], Q, axes=1))[1][:, 0]
    edges = np.linspace(-1.0, 1.0, 9)
    bounds = _cell_bounds(
        Q, (f / radius)[None], (kappa / radius**2)[None], e[None, None],
        edges[None, :-1, None], edges[None, 1:, None],
    )[0]  # fmt: skip
    points = _feasible_points(Q, f, kappa, np.random.default_rng(which), radius, 4000)
    inside = points[np.linalg.norm(points, axis=1) <= radius] / radius
    t = inside @ e
    piece = np.minimum(np.searchsorted(edges, t, side="right") - 1, 7)
    energy = np.square(inside).sum(axis=1)
    assert inside.shape[0] >= 20 and len(set(piece.tolist())) >= 3
    # a bound may not exceed a feasible point's |y|**2 (units of R**2) beyond rounding
    assert np.all(bounds[piece] <= energy + 1e-9)
    assert np.all(np.isfinite(bounds))
    # sharper: local minima of each piece from its feasible points (SLSQP), which the bound
    # meets on most pieces (measured: 0 to 0.06 below them)
    fn, kn = f / radius, kappa / radius**2

    def con(v: np.ndarray) -> np.ndarray:
        return np.einsum("kab,a,b->k", Q, v, v) + 2.0 * fn @ v + kn

    def within(lo: float, hi: float) -> dict[str, object]:
        return {"type": "ineq", "fun": lambda v: np.array([e @ v - lo, hi - e @ v])}

    slack = []
    for j in sorted(set(piece.tolist())):
        for y0 in inside[piece == j][:4]:
            res = minimize(
                lambda v: v @ v, y0, jac=lambda v: 2.0 * v, method="SLSQP",
                constraints=[{"type": "eq", "fun": con}, within(edges[j], edges[j + 1])],
                options={"maxiter": 300, "ftol": 1e-14},
            )  # fmt: skip
            if res.success and np.abs(con(res.x)).max() <= 1e-10 and abs(res.x @ res.x) <= 1.0:
                slack.append(res.fun - bounds[j])
    assert len(slack) >= 6
    assert min(slack) >= -1e-9
    assert min(slack) <= 1e-6  # the bound is attained on some piece: the test is sharp


@pytest.mark.parametrize("spec", [FIRST_PASS, SECOND_PASS], ids=["1-D", "2-D"])
def test_refined_cells_tile_the_square(campaign, spec):
    # Every point of [-1, 1]**C (units of R) lies in exactly one final cell: no part of the
    # range of t escapes the bound.
    _, _, sol, gaps = campaign
    r = sol.reduced
    i = gaps[:3]
    n = r.Q.shape[1]
    radius = np.linalg.norm(sol.y[i], axis=1)
    V = np.linalg.eigh(np.eye(n) + np.tensordot(sol.lam[i], r.Q, axes=1))[1]
    e = V[:, :, : spec.cuts].transpose(0, 2, 1)
    fn = r.f[i] / radius[:, None, None]
    kn = r.kappa[i] / radius[:, None] ** 2
    lo, hi, bound = _pass(r.Q, fn, kn, e, spec)
    assert bound.shape == lo.shape[:2]
    cells = spec.grid**spec.cuts + spec.rounds * spec.worst * (spec.parts**spec.cuts - 1)
    assert lo.shape == (3, cells, spec.cuts)
    assert np.all(hi > lo)
    # the volumes add up to the square's and random points are covered once
    assert np.allclose(np.prod(hi - lo, axis=2).sum(axis=1), 2.0**spec.cuts, rtol=0, atol=1e-12)
    pts = np.random.default_rng(0).uniform(-1, 1, (2000, spec.cuts))
    inside = np.all((pts[None, :, None] >= lo[:, None]) & (pts[None, :, None] < hi[:, None]), -1)
    assert np.all(inside.sum(axis=2) == 1)


def test_the_bound_stays_below_the_optimum_from_a_worse_point(campaign):
    # Given a worse feasible point (a larger ball, the same multipliers), the bound must stay
    # at or below the energy of the better plan, which lies inside the ball.
    _, _, sol, gaps = campaign
    r = sol.reduced
    checked = 0
    for i in gaps[:4]:
        Q, f, kappa = r.Q, r.f[i], r.kappa[i]
        rng = np.random.default_rng(int(i))
        best = np.linalg.norm(sol.y[i])
        points = _feasible_points(Q, f, kappa, rng, 2.0 * best, 3000)
        norm = np.linalg.norm(points, axis=1)
        worse = points[(norm > 1.1 * best) & (norm < 1.6 * best)][:3]
        for y in worse:
            bound = split_bound(Q, f[None], kappa[None], r.offset[i : i + 1], y[None],
                                sol.lam[i][None])[0]  # fmt: skip
            assert bound <= sol.objective[i] * (1.0 + 1e-9)
            checked += 1
    assert checked >= 6


def test_batch_bounds_equal_the_scalar_ones(campaign):
    z0, zf, _, gaps = campaign
    pick = gaps[:8]
    batch = cf.plan(z0[pick], zf[pick], method="min_energy", bound_method="split")
    for j, i in enumerate(pick):
        scalar = cf.plan(z0[i], zf[i], method="min_energy", bound_method="split")
        row = batch[j]
        assert row.meta.keys() == scalar.meta.keys()
        assert row.meta["energy"] == pytest.approx(scalar.meta["energy"], rel=1e-12)
        # the barrier iteration amplifies the rounding differences of the stacked arithmetic
        # (measured: up to 2e-9 relative)
        assert row.meta["lower_bound"] == pytest.approx(scalar.meta["lower_bound"], rel=1e-7)


def test_order_one_and_three_keep_valid_bounds():
    for order in (1, 3):
        model = cf.ChainedForm(order, 3)
        start = np.zeros(model.n_states)
        start[:3] = [1.0, -0.5, 0.8]
        goal = np.zeros(model.n_states)
        goal[:3] = [-0.4, 0.6, -1.1]
        dual = cf.plan(start, goal, model=model, method="min_energy")
        split = cf.plan(start, goal, model=model, method="min_energy", bound_method="split")
        assert split.meta["energy"] == pytest.approx(dual.meta["energy"], rel=1e-12)
        assert dual.meta["lower_bound"] <= split.meta["lower_bound"] * (1 + 1e-12)
        assert split.meta["lower_bound"] <= split.meta["energy"]


def test_an_empty_plan_reports_its_bound_method():
    plan = cf.plan([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], method="min_energy", bound_method="split")
    assert plan.segments == () and plan.meta["bound_method"] == "split"
    assert plan.meta["certified"]


@pytest.mark.parametrize("value", ["tight", 3, None])
def test_bad_bound_method_is_refused(value):
    with pytest.raises(ValueError, match="bound_method"):
        cf.plan(*PAPER, method="min_energy", bound_method=value)


def test_split_is_refused_on_longer_chains():
    car = cf.ChainedForm(order=1, length=4)
    with pytest.raises(ValueError, match=r"bound_method='split'.*length 3"):
        cf.plan([0, 0, 0, 0], [1, 0, 0, 0.5], model=car, method="min_energy", bound_method="split")


def test_the_command_line_reports_the_bound(capsys: pytest.CaptureFixture[str]) -> None:
    from cli_runner import run

    base = ("plan", "--method", "min_energy", "--start", "3,0.5,1", "--goal", "0,0,0")
    code, out, _ = run(capsys, *base)
    assert code == 0 and "lower bound 3.605" in out and "(dual)" in out and "not certified" in out
    code, out, _ = run(capsys, *base, "--option", "bound_method=split")
    assert code == 0 and "lower bound 3.86893" in out and "(split)" in out
    code, out, err = run(capsys, *base, "--option", "bound_method=tight")
    assert code == 2 and not out and len(err.strip().splitlines()) == 1 and "bound_method" in err
    code, out, _ = run(
        capsys, "plan", "--method", "min_energy", "--start", "1,0,0", "--goal", "0,0,0"
    )
    assert code == 0 and "certified global minimum" in out
