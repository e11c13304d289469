"""Minimum-energy polynomial planner: end-condition maps, plans, energy, optimality."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import legendre as leg
from scipy.integrate import quad

import chainedform as cf
from chainedform.errors import SolverError
from chainedform.planners import _min_energy_length3 as l3_module
from chainedform.planners._bilinear import (
    CERTIFICATE_TOL,
    certificate_margin,
    reduce_problem,
    solve_kkt,
)
from chainedform.planners._kkt_starts import boundary_starts, start_points
from chainedform.planners._legendre import end_condition_maps, end_state, to_power_series
from chainedform.planners.min_energy import min_energy

PAPER_START = (3.0, 0.5, 1.0)
#: Energy of the K = 8 optimum on the paper's example (T = 4), from this planner; the
#: published IPOPT optimum (N = 400) is 3.869, the K -> infinity limit 3.8688985.
PAPER_ENERGY_K8 = 3.8689479119506585


def _legendre_input(coefficients: np.ndarray, duration: float, order: int = 2):
    """``u(t) = T**-k sum c_k sqrt(2k+1) P_k(2t/T - 1)`` evaluated by numpy.legendre."""
    scaled = coefficients * np.sqrt(2.0 * np.arange(coefficients.size) + 1.0)

    def u(t: float) -> float:
        return float(leg.legval(2.0 * t / duration - 1.0, scaled)) / duration**order

    return u


@pytest.mark.parametrize(("K", "order"), [(3, 2), (6, 2), (10, 2), (5, 1), (8, 1), (6, 3), (9, 3)])
def test_end_condition_maps_match_integration(K, order):
    rng = np.random.default_rng(K + 10 * order)
    maps = end_condition_maps(K, order)
    model = cf.ChainedForm(order, 3)
    for _ in range(3):
        z0 = rng.normal(size=3 * order)
        a, b = rng.normal(size=K), rng.normal(size=K)
        T = float(rng.uniform(0.5, 3.0))
        u1, u2 = _legendre_input(a, T, order), _legendre_input(b, T, order)
        sim = cf.simulate(
            lambda t, u1=u1, u2=u2: np.array([u1(t), u2(t)]),
            z0,
            [0.0, T],
            t_span=(0.0, T),
            model=model,
        )
        # Integration at rtol 1e-11 / atol 1e-12 over O(1) states: agreement to ~1e-11.
        np.testing.assert_allclose(end_state(maps, z0, a, b, T), sim.final_state, atol=1e-10)


def test_moments_have_the_closed_forms():
    maps = end_condition_maps(8)
    alpha, nu, mu = maps.moments[1, 0], maps.moments[1, 1], maps.moments[0, 1]
    M, N = maps.bilinear[0], maps.bilinear[1]
    # alpha = (1/2, -sqrt(3)/6, 0...), mu = (1/2, sqrt(3)/6, 0...), nu = (1/6, 0, -sqrt(5)/30, 0...)
    np.testing.assert_allclose(alpha[:2], [0.5, -math.sqrt(3) / 6], rtol=1e-15)
    np.testing.assert_allclose(mu[:2], [0.5, math.sqrt(3) / 6], rtol=1e-15)
    np.testing.assert_allclose(nu[[0, 2]], [1 / 6, -math.sqrt(5) / 30], rtol=1e-14)
    assert np.all(alpha[2:] == 0) and np.all(mu[2:] == 0)
    assert np.all(np.abs(nu[[1, 3, 4, 5, 6, 7]]) < 1e-16)
    np.testing.assert_array_equal(maps.moments[0, 0], np.eye(8)[0])
    # psi_j has Legendre degree j + 2, so M and N are banded (|j - k| <= 2 and <= 3).
    j, k = np.indices(M.shape)
    assert np.all(np.abs(M[np.abs(j - k) > 2]) < 1e-16)
    assert np.all(np.abs(N[np.abs(j - k) > 3]) < 1e-16)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_moments_of_any_order_vanish_beyond_the_weight_degree(order):
    """``moments[p, e, i] = int (1-s)^p/p! s^e/e! phi_i`` is zero for ``i > p + e`` (degree of
    the weight), ``moments[p, 0, p]`` (the pivot of the triangular solve) is not, and the
    rest agree with quadrature of the defining integral (to 1e-13, quad's accuracy)."""
    K = 9
    maps = end_condition_maps(K, order)
    for p in range(order):
        assert abs(maps.moments[p, 0, p]) > 1e-3
        for e in range(order):
            assert np.all(np.abs(maps.moments[p, e, p + e + 1 :]) < 1e-15)
            for i in range(min(K, p + e + 1)):
                c = np.zeros(K)
                c[i] = math.sqrt(2 * i + 1)

                def integrand(s, p=p, e=e, c=c):
                    weight = (1 - s) ** p / math.factorial(p) * s**e / math.factorial(e)
                    return weight * leg.legval(2 * s - 1, c)

                val, _ = quad(integrand, 0.0, 1.0, epsabs=1e-14)
                assert maps.moments[p, e, i] == pytest.approx(val, abs=1e-13)


@pytest.mark.parametrize("K", [4, 8, 12])
def test_power_series_conversion_is_accurate(K):
    maps = end_condition_maps(K)
    c = np.random.default_rng(0).normal(size=K)
    s = np.linspace(0.0, 1.0, 101)
    T = 2.0
    power = np.polynomial.polynomial.polyval(s, to_power_series(maps, c, T))
    ref = _legendre_input(c, T)
    expected = np.array([ref(v * T) for v in s])
    # Rounding bound of the power-series sum: a few eps times the largest term
    # (integer coefficients up to 6e7 at K = 12 times abs(c)).
    bound = 4e-16 * np.abs(maps.to_power).max() * np.abs(c).sum() / T**2
    np.testing.assert_allclose(power, expected, rtol=0, atol=bound)
    assert bound < 1e-7


def test_paper_example_energy_and_landing():
    p = cf.plan(PAPER_START, (0, 0, 0), method="min_energy", total_duration=4.0)
    assert len(p.segments) == 2 and all(isinstance(s, cf.PolynomialSegment) for s in p.segments)
    # The exact energy of the segment equals the coefficient norm; both are the optimum.
    assert p.energy() == pytest.approx(PAPER_ENERGY_K8, rel=1e-10)
    assert p.meta["energy"] == pytest.approx(PAPER_ENERGY_K8, rel=1e-12)
    assert p.energy() <= 1.01 * 3.869  # the target against IPOPT
    np.testing.assert_allclose(p.final_state, 0.0, atol=1e-11)
    sim = cf.simulate(p)
    # Closed form against the integrator (rtol 1e-11): deviations ~1e-11 on O(1) states.
    assert sim.max_deviation < 1e-8
    assert sim.final_error < 1e-8


def test_energy_against_quadrature():
    start = [1.0, -0.5, 2.0, 0.3, 0.1, -0.2]
    p = cf.plan(start, [0.0, 1.0, -1.0], method="min_energy", total_duration=3.0, n_coefficients=10)
    seg = p.segments[0]
    val, _ = quad(
        lambda t: float(np.sum(seg.inputs(t) ** 2)), 0.0, 3.0, epsabs=1e-13, epsrel=1e-13, limit=200
    )
    # PolynomialSegment.energy() squares the power series in s, whose alternating
    # coefficients reach ~1e4 at K = 10: cancellation costs ~1e-9 relative.
    assert p.energy() == pytest.approx(val, rel=5e-9)
    # The Legendre-coefficient energy has no such cancellation.
    assert p.meta["energy"] == pytest.approx(val, rel=1e-12)
    a = np.array(p.meta["legendre_u1"])
    b = np.array(p.meta["legendre_u2"])
    # Orthonormal basis: integral of u^2 = T * sum c_k^2.
    assert 3.0 * (a @ a + b @ b) == pytest.approx(val, rel=1e-10)


def test_energy_decreases_with_basis_size():
    energies = [
        cf.plan(PAPER_START, (0, 0, 0), method="min_energy", n_coefficients=k).energy()
        for k in range(4, 13)
    ]
    # Nested bases: the optimum cannot rise (1e-12 allows for rounding).
    assert all(e2 <= e1 * (1 + 1e-12) for e1, e2 in itertools.pairwise(energies))
    assert energies[-1] == pytest.approx(3.8688985, rel=1e-7)


def test_kkt_conditions_hold_at_the_solution():
    z0 = np.array([3.0, 0.5, 1.0, 0.0, 0.0, 0.0])
    maps = end_condition_maps(8)
    problem = reduce_problem(maps, z0, np.zeros(6), 4.0)
    p = cf.plan(z0, np.zeros(6), method="min_energy")
    lam = np.array(p.meta["multipliers"])
    y = np.concatenate([np.array(p.meta["legendre_u1"])[2:], np.array(p.meta["legendre_u2"])[2:]])
    y = y * 16.0  # scaled coefficients: T**2 times the input-unit ones
    grad = y + np.einsum("i,ijk,k->j", lam, problem.Q, y) + lam @ problem.f
    assert np.max(np.abs(grad)) < 1e-10
    np.testing.assert_allclose(problem.residuals(y), 0.0, atol=1e-11)


def test_zero_motion_gives_an_empty_plan():
    p = cf.plan([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], method="min_energy")
    assert p.segments == () and p.energy() == 0.0
    np.testing.assert_array_equal(p.final_state, [1, 2, 3, 0, 0, 0])
    assert p.meta["method"] == "min_energy" and p.meta["certified"] is True


def test_moving_start_and_goal_land_exactly():
    rng = np.random.default_rng(7)
    for _ in range(3):
        z0, zf = rng.uniform(-2, 2, 6), rng.uniform(-2, 2, 6)
        p = cf.plan(z0, zf, method="min_energy", total_duration=float(rng.uniform(2, 5)))
        sim = cf.simulate(p)
        assert sim.final_error < 1e-8 and sim.max_deviation < 1e-8
        assert p.meta["goal"] == pytest.approx(zf.tolist())


def test_plan_file_round_trip(tmp_path):
    p = cf.plan(PAPER_START, (0, 0, 0), method="min_energy")
    path = tmp_path / "p.json"
    cf.save_plan(p, path)
    q = cf.load_plan(path)
    np.testing.assert_array_equal(q.final_state, p.final_state)
    assert q.energy() == p.energy() and q.meta["method"] == "min_energy"


@pytest.mark.parametrize(
    ("options", "exc"),
    [
        ({"n_coefficients": 3}, ValueError),
        ({"n_coefficients": 13}, ValueError),
        ({"n_coefficients": 8.0}, TypeError),
        ({"n_coefficients": True}, TypeError),
        ({"total_duration": 0.0}, ValueError),
        ({"total_duration": "4"}, TypeError),
        ({"max_input": 1.0}, TypeError),
    ],
)
def test_bad_options_are_rejected(options, exc):
    with pytest.raises(exc):
        cf.plan(PAPER_START, (0, 0, 0), method="min_energy", **options)


def test_bad_states_are_rejected():
    with pytest.raises(ValueError, match="start"):
        cf.plan([1.0, 2.0], (0, 0, 0), method="min_energy")
    with pytest.raises(ValueError, match="goal"):
        cf.plan(PAPER_START, [0.0, np.nan, 0.0], method="min_energy")


def test_failed_solve_raises_solver_error(monkeypatch):
    original = l3_module.newton_rows

    def no_steps(*args, **kwargs):  # every start stays where it is: nothing converges
        kwargs["max_iter"] = 0
        return original(*args, **kwargs)

    monkeypatch.setattr(l3_module, "newton_rows", no_steps)
    with pytest.raises(SolverError, match="converged from no start"):
        cf.plan(PAPER_START, (0, 0, 0), method="min_energy")
    with pytest.raises(SolverError, match="converged from no start"):
        cf.plan([PAPER_START, (1, 0, 0)], (0, 0, 0), method="min_energy")


def _best_state_switching_energy(start, goal, T: float) -> float:
    """The least energy of the state-switching plans that plan this problem (``inf`` if none
    does: that planner may refuse a problem whose levels floating point cannot honour)."""
    energies = []

    def attempt(**options):
        try:
            return cf.plan(start, goal, method="state_switching", **options)
        except (SolverError, cf.InfeasibleError):
            return None

    paper = attempt(phase_duration=1.0)
    n = 0 if paper is None else len(paper.segments)
    if paper is not None and not n:
        return 0.0
    if n:
        scaled = attempt(phase_duration=T / n)
        if scaled is not None:
            energies.append(scaled.energy())
    options = cf.get_method("state_switching").options
    if {"sequence", "objective", "total_duration"} <= options:
        for profile in ("sinusoid", "min_energy"):
            optimised = attempt(
                sequence="two_level", objective="energy", total_duration=T, profile=profile
            )
            if optimised is not None:
                energies.append(optimised.energy())
    return min(energies) if energies else float("inf")


coordinate = st.floats(-3.0, 3.0, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(
    start=st.tuples(coordinate, st.floats(-1.5, 1.5), coordinate),
    goal=st.tuples(coordinate, st.floats(-1.5, 1.5), coordinate),
    T=st.floats(2.0, 6.0),
)
def test_random_problems_land_and_beat_state_switching(start, goal, T):
    p = cf.plan(start, goal, method="min_energy", total_duration=T)
    scale = 1.0 + max(abs(v) for v in (*start, *goal))
    # Exact flow: only rounding in the polynomial arithmetic (~1e-12 relative).
    np.testing.assert_allclose(p.final_state, [*goal, 0, 0, 0], atol=1e-9 * scale)
    # Every state-switching plan of duration T is a feasible input of finite energy, but
    # not a polynomial; the polynomial optimum with K = 8 still beats the best of them.
    assert p.energy() <= _best_state_switching_energy(start, goal, T) * (1 + 1e-9) + 1e-12


@pytest.mark.parametrize(("x2", "d3", "T"), [(0.0, 1.0, 2.0), (0.7, -2.0, 3.0), (-1.2, 0.5, 4.0)])
def test_pure_xi3_move_is_certified_by_the_dual_bound(x2, d3, T):
    """With f = 0 the Lagrangian dual is tight: energy = dual bound, H(lam) PSD."""
    z0 = np.array([1.0, x2, 0.3, 0.0, 0.0, 0.0])
    zf = z0.copy()
    zf[2] += d3
    p = cf.plan(z0, zf, method="min_energy", total_duration=T)
    problem = reduce_problem(end_condition_maps(8), z0, zf, T)
    lam = np.array(p.meta["multipliers"])
    H = np.eye(problem.n_free) + np.tensordot(lam, problem.Q, axes=1)
    # Dual function at lam with y*(lam) = 0: offset + lam . kappa; a lower bound when H >= 0.
    assert np.linalg.eigvalsh(H)[0] > -1e-12
    assert p.meta["energy"] * T**3 == pytest.approx(problem.offset + lam @ problem.kappa, rel=1e-12)
    # The optimum scales as |D3| / T^3 (y -> sqrt|D3| y): one number for every such move.
    assert p.meta["energy"] * T**3 / abs(d3) == pytest.approx(406.8333967, rel=1e-9)
    assert cf.simulate(p).final_error < 1e-8


# Near-degenerate problems (a large xi3 move, small xi1/xi2 moves: f nearly zero) where a
# coarser start set once missed the global minimum by a factor ~2; the energies are those
# of a dense search (36 x 13 polar starts + 144 boundary starts, 80 iterations).
NEAR_DEGENERATE = [
    (
        [2.9884047403980682, 0.41448807388761044, -2.5273817716309015],
        [2.4189591532953907, 0.7455171810128238, 2.3669454260808447],
        3.1149886267265106,
        66.20056985211465,
    ),
    (
        [0.18217698038399188, 0.09682544112828984, 0.7978953447306947],
        [0.4953873805610547, 0.0005625697435260868, -2.3792462859443253],
        4.999348735057307,
        9.990192485146109,
    ),
    (
        [-2.566774838809054, -0.4906923500437095, 1.3934184310999695],
        [-2.3876714662368963, -0.2384020689959938, -1.9840830284953317],
        4.60647039429184,
        13.42591771869541,
    ),
]


@pytest.mark.parametrize(("start", "goal", "T", "energy"), NEAR_DEGENERATE)
def test_near_degenerate_problems_reach_the_global_minimum(start, goal, T, energy):
    p = cf.plan(start, goal, method="min_energy", total_duration=T)
    assert p.meta["energy"] == pytest.approx(energy, rel=1e-9)


def _dense_search_energy(z0: np.ndarray, zf: np.ndarray, T: float) -> float:
    """The optimum by brute force: 13 x 36 polar starts + 144 boundary starts, 80 iterations."""
    maps = end_condition_maps(8)
    problem = reduce_problem(maps, z0, zf, T)
    angles = np.linspace(0.0, 2.0 * np.pi, 36, endpoint=False)
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    polar = np.concatenate([np.zeros((1, 2)), *(r * unit for r in np.geomspace(2.0, 3000.0, 13))])
    lam, y = start_points(problem, maps, polar, boundary_starts(problem, maps, n_angles=72))
    result = solve_kkt(problem, lam, y, max_iter=80)
    assert result is not None
    return result.objective / T**3


def _random_problems(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Rest to rest, moving starts and goals, pure xi3 moves and xi2 = 0 edge cases."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        z0, zf = np.zeros(6), np.zeros(6)
        for z in (z0, zf):
            z[[0, 2]] = rng.uniform(-3.0, 3.0, 2)
            z[1] = rng.uniform(-1.0, 1.0)
        kind = i % 4
        if kind == 1:
            z0[3:] = rng.uniform(-0.5, 0.5, 3)
            zf[3:] = rng.uniform(-0.5, 0.5, 3)
        elif kind == 2:
            zf[[0, 1]] = z0[[0, 1]] + rng.uniform(-0.05, 0.05, 2)  # nearly pure xi3 move
        elif kind == 3:
            z0[1] = zf[1] = 0.0
        out.append((z0, zf, float(rng.uniform(2.0, 6.0))))
    return out


def test_staged_search_finds_the_dense_search_minimum():
    """Stage 1 (certified) or stage 2 (full start set): the same optimum as brute force."""
    certified = 0
    for z0, zf, T in _random_problems(24, 11):
        p = cf.plan(z0, zf, method="min_energy", total_duration=T)
        certified += p.meta["search_stage"] == 1
        # Both are KKT points converged to ~1e-12 relative: equal energies to rounding.
        assert p.meta["energy"] == pytest.approx(_dense_search_energy(z0, zf, T), rel=1e-9)
    assert 0 < certified < 24  # both stages are exercised


def test_certificate_means_zero_duality_gap():
    """A certified plan: H(lam) >= 0, and the energy equals the dual bound at lam."""
    maps = end_condition_maps(8)
    n_certified = 0
    for z0, zf, T in _random_problems(16, 5):
        p = cf.plan(z0, zf, method="min_energy", total_duration=T)
        problem = reduce_problem(maps, z0, zf, T)
        lam = np.array(p.meta["multipliers"])
        H = np.eye(problem.n_free) + np.tensordot(lam, problem.Q, axes=1)
        least = np.linalg.eigvalsh(H)[0]
        assert p.meta["certified"] == bool(least >= -CERTIFICATE_TOL)
        assert least == pytest.approx(certificate_margin(problem, lam), abs=1e-12)
        if not p.meta["certified"]:
            continue
        n_certified += 1
        # Dual bound d(lam) = min_y L(y, lam) = offset + lam.kappa - f(lam)^T H^+ f(lam)
        # (H singular on the boundary: the pseudo-inverse; f(lam) is in its range at a
        # KKT point). Zero gap: the energy times T**3.
        g = lam @ problem.f
        bound = problem.offset + lam @ problem.kappa - g @ np.linalg.pinv(H, rcond=1e-10) @ g
        assert p.meta["energy"] * T**3 == pytest.approx(bound, rel=1e-9, abs=1e-12)
    assert n_certified >= 4


def test_failed_certification_falls_back_to_the_full_search(monkeypatch):
    """Without stage 1 (no certificate ever), the full start set gives the same plan."""
    fast = [
        cf.plan(z0, zf, method="min_energy", total_duration=T)
        for z0, zf, T in _random_problems(8, 2)
    ]
    monkeypatch.setattr(l3_module, "CERTIFY_ITERATIONS", 0)
    for p, (z0, zf, T) in zip(fast, _random_problems(8, 2), strict=True):
        q = cf.plan(z0, zf, method="min_energy", total_duration=T)
        assert q.meta["search_stage"] == 2
        assert q.meta["energy"] == pytest.approx(p.meta["energy"], rel=1e-9)


def test_end_state_is_the_flow_at_the_end_time():
    """A polynomial segment's end state (what a plan reports and the planner checks) is its
    flow at tau = T, to rounding, on every Python version.

    Both sum the same terms, in different orders (and Python >= 3.12's builtin ``sum`` is
    compensated), so they may differ by rounding only: at most (number of terms) * eps *
    sum(|terms|) for each state. Every term is a product of coefficients, start values,
    powers of T and positive integration constants, so the flow of the segment with
    absolute coefficients from the absolute start bounds sum(|terms|); 1e-12 (4500 eps)
    covers the few hundred terms of the largest segments here.
    """
    rng = np.random.default_rng(3)
    for k1, k2 in [(1, 1), (4, 8), (8, 8), (12, 3), (12, 12)]:
        for _ in range(20):
            seg = cf.PolynomialSegment(
                0.0,
                float(rng.uniform(0.5, 6.0)),
                rng.normal(size=k1) * 10.0 ** rng.uniform(-2, 6),
                rng.normal(size=k2) * 10.0 ** rng.uniform(-2, 6),
            )
            z0 = rng.normal(size=6) * 3.0
            flow = seg.flow(z0, np.array([seg.duration]))[0]
            magnitude = cf.PolynomialSegment(0.0, seg.duration, np.abs(seg.u1), np.abs(seg.u2))
            bound = magnitude.flow(np.abs(z0), np.array([seg.duration]))[0]
            error = np.abs(seg.end_state(z0) - flow)
            assert np.all(error <= 1e-12 * bound), (error / bound).max()


def test_public_function_is_the_registered_method():
    direct = min_energy(PAPER_START, (0, 0, 0), total_duration=4.0)
    via = cf.plan(PAPER_START, (0, 0, 0), method="min_energy", total_duration=4.0)
    assert direct.meta == via.meta and direct.model == cf.SECOND_ORDER
    with pytest.raises(TypeError, match="unknown option"):
        min_energy(PAPER_START, (0, 0, 0), horizon=3.0)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_certificate_screen_agrees_with_the_eigenvalues(order):
    """The norm screen of ``certifiable`` decides exactly as ``margins``, also within
    rounding of the boundary ``sigma_max(B(lam)) = 1``."""
    from chainedform.planners._min_energy_newton import CERTIFICATE_TOL, certifiable, margins
    from chainedform.planners._reduced import _quadratic_part

    Q = _quadratic_part(end_condition_maps(8 if order < 3 else 10, order))
    rng = np.random.default_rng(order)
    edge = rng.normal(size=(4000, order))
    edge /= (1.0 - margins(Q, edge))[:, None]  # on the boundary
    lam = edge * rng.uniform(0.0, 2.0, size=(4000, 1))
    edge *= 1.0 + rng.uniform(-3.0, 3.0, size=(4000, 1)) * CERTIFICATE_TOL
    for x in (lam, edge):
        expected = margins(Q, x) >= -CERTIFICATE_TOL
        assert expected.any() and not expected.all()
        np.testing.assert_array_equal(certifiable(Q, x), expected)


def test_grid_starts_are_distinct():
    """Each bracketed grid start (a grid corner of one problem) is started once."""
    from chainedform.planners._min_energy_grid import grid_rows
    from chainedform.planners._reduced import reduce_batch

    rng = np.random.default_rng(3)
    z0 = np.concatenate([rng.uniform(-2.0, 2.0, (40, 3)), np.zeros((40, 3))], axis=1)
    zf = np.zeros((40, 6))
    maps = end_condition_maps(8, 2)
    pid, lam, _ = grid_rows(maps, reduce_batch(maps, z0, zf, 4.0), np.arange(40))
    key = np.concatenate([pid[:, None], lam], axis=1)
    assert pid.size > 40
    assert np.unique(key, axis=0).shape[0] == pid.size
    assert np.all(np.diff(pid) >= 0)  # grouped by problem


@pytest.mark.parametrize("K", [5, 8, 12])
def test_dual_crossings_match_the_whole_grid(K):
    """The bucketed search finds exactly the arcs of the full 1440-angle test."""
    from chainedform.planners._kkt_starts import _dual_grid, dual_crossings

    maps = end_condition_maps(K, 2)
    rng = np.random.default_rng(K)
    kappa = rng.normal(size=(3000, 2)) * 10.0 ** rng.uniform(-4, 4, size=(3000, 1))
    kappa = np.concatenate([kappa, np.eye(2), -np.eye(2), [[1.0, -1.0], [0.0, 0.0]]])
    _, q, q_next = _dual_grid(maps)
    cross = kappa[:, 1:] * q[:, 0] - kappa[:, :1] * q[:, 1]
    cross_next = kappa[:, 1:] * q_next[:, 0] - kappa[:, :1] * q_next[:, 1]
    hit = (np.sign(cross) != np.sign(cross_next)) & (kappa @ q.T < 0) & (kappa @ q_next.T < 0)
    pid, gi = np.nonzero(hit)
    got_pid, got_gi, angle = dual_crossings(maps, kappa)
    assert np.array_equal(got_pid, pid) and np.array_equal(got_gi, gi)
    # The interpolated angle is where q x kappa vanishes on the chord of the arc.
    assert np.all(angle >= 2.0 * np.pi * gi / q.shape[0] - 1e-12)
    assert np.all(angle <= 2.0 * np.pi * (gi + 1) / q.shape[0] + 1e-12)


def test_ray_bound_is_a_valid_bound_above_the_dual_on_its_grid():
    """The refined ray maximum is at least ``d(lam)`` (dense algebra) at every coarse grid
    point inside the region, and at most the energy of the plan (weak duality)."""
    from chainedform.planners._min_energy_bound import _eps_grid, _ray_bound, _ray_grid
    from chainedform.planners._reduced import reduce_batch

    maps = end_condition_maps(8, 2)
    rng = np.random.default_rng(7)
    z0 = rng.uniform(-2.0, 2.0, size=(6, 3))
    zf = np.zeros((6, 3))
    red = reduce_batch(maps, np.concatenate([z0, np.zeros((6, 3))], 1), np.zeros((6, 6)), 4.0)
    bound = _ray_bound(maps, red.f, red.kappa, red.offset)
    dirs, _, S, _ = _ray_grid(maps)
    Q = red.Q
    for i in range(6):
        best = red.offset[i]
        for e, s1 in zip(dirs, S[:, 0], strict=True):
            for eps in _eps_grid()[::5]:
                lam = e * (1.0 - eps) / s1
                H = np.eye(Q.shape[1]) + np.einsum("k,kab->ab", lam, Q)
                if np.linalg.eigvalsh(H)[0] <= 1e-9:
                    continue
                fl = lam @ red.f[i]
                best = max(best, red.offset[i] + lam @ red.kappa[i] - fl @ np.linalg.solve(H, fl))
        assert bound[i] >= best - 1e-9 * abs(best)
        plan = cf.plan(z0[i], zf[i], method="min_energy")
        assert bound[i] / 4.0**3 <= plan.meta["energy"] * (1.0 + 1e-12)
