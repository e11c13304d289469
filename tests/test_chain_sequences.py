"""State-switching sequences for longer chains, checked by integrating the model."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.polynomial import Polynomial
from scipy.integrate import solve_ivp

from chainedform.model import ChainedForm
from chainedform.planners._chain_sequences import (
    chain_sequence,
    first_order_sequence,
    first_order_sequence_fewest_phases,
    four_coordinate_sequence,
    position_shift_coefficient,
    sequence_end_state,
    u1_levels,
    velocity_residue_coefficient,
)

TWO_PI = 2.0 * math.pi
SHAPES: dict[tuple[int, str], tuple[Callable[[float], float], tuple[float, ...]]] = {
    (1, "sinusoid"): (lambda s: 1.0 - math.cos(TWO_PI * s), ()),
    (1, "min_energy"): (lambda s: 1.0, ()),
    (1, "bang_bang"): (lambda s: 1.0, ()),
    (2, "sinusoid"): (lambda s: TWO_PI * math.sin(TWO_PI * s), ()),
    (2, "min_energy"): (lambda s: 6.0 - 12.0 * s, ()),
    (2, "bang_bang"): (lambda s: 4.0 if s < 0.5 else -4.0, (0.5,)),
    (3, "sinusoid"): (lambda s: TWO_PI**2 * math.cos(TWO_PI * s), ()),
    (3, "min_energy"): (lambda s: 60.0 - 360.0 * s + 360.0 * s * s, ()),
    (3, "bang_bang"): (lambda s: -32.0 if 0.25 <= s < 0.75 else 32.0, (0.25, 0.75)),
}


def _min_energy_input(order: int) -> Callable[[float], float]:
    speed = Polynomial([0.0, 1.0, -1.0]) ** (order - 1)
    shape = speed.integ()
    top = (shape / shape(1.0)).deriv(order)
    return lambda s: float(top(s))


SHAPES[(4, "min_energy")] = (_min_energy_input(4), ())


def _integrate(
    order: int,
    length: int,
    start: np.ndarray,
    steps: Sequence[tuple[int, float]],
    profile: str,
    duration: float = 1.0,
    ratio: float = 1.0,
) -> np.ndarray:
    """Integrate phase by phase, restarting at every switch and at every jump of the input.

    Profiles with jumps (bang-bang) are constant between them, so each piece uses the
    value at its midpoint (the solver also evaluates at the piece's ends).
    """
    model = ChainedForm(order, length)
    shape, breaks = SHAPES[(order, profile)]
    edges = [0.0, *breaks, 1.0]
    z = model.equilibrium(start)
    for inp, disp in steps:
        t_phase = duration if inp == 1 else ratio * duration
        gain = disp / t_phase**order
        for lo, hi in itertools.pairwise(edges):
            mid = shape(0.5 * (lo + hi))

            def rhs(
                t: float,
                z: np.ndarray,
                inp: int = inp,
                gain: float = gain,
                t_phase: float = t_phase,
                mid: float = mid,
            ) -> np.ndarray:
                u = np.zeros(2)
                u[inp - 1] = gain * (mid if breaks else shape(t / t_phase))
                return model.rhs(z, u)

            sol = solve_ivp(
                rhs, (lo * t_phase, hi * t_phase), z, method="DOP853", rtol=1e-11, atol=1e-12
            )
            z = sol.y[:, -1]
    return z


def _problem(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    start = rng.uniform(-2.0, 2.0, n)
    goal = rng.uniform(-2.0, 2.0, n)
    start[1], goal[1] = rng.uniform(-1.0, 1.0, 2)
    return start, goal


def _check_lands(z: np.ndarray, goal: np.ndarray, start: np.ndarray) -> None:
    n = goal.size
    scale = 1.0 + max(np.max(np.abs(start)), np.max(np.abs(goal)))
    np.testing.assert_allclose(z[:n], goal, rtol=0.0, atol=1e-8 * scale)
    np.testing.assert_allclose(z[n:], 0.0, rtol=0.0, atol=1e-8 * scale)


@pytest.mark.parametrize("profile", ["sinusoid", "min_energy"])
@pytest.mark.parametrize("length", [3, 4, 5, 6])
def test_first_order_sequence_lands(length: int, profile: str) -> None:
    for seed in range(3):
        start, goal = _problem(100 * length + seed, length)
        steps = chain_sequence(1, length, start, goal, 0.8, profile)
        _check_lands(_integrate(1, length, start, steps, profile, 0.7), goal, start)
        assert np.all(np.abs(u1_levels(start, steps)) <= 0.8 * (1.0 + 1e-12))
        assert sum(1 for inp, _ in steps if inp == 1) <= (length - 2) * (length - 1) // 2 + 1


@pytest.mark.parametrize("profile", ["sinusoid", "min_energy", "bang_bang"])
@pytest.mark.parametrize(("order", "ratio"), [(2, 1.0), (2, 0.4), (3, 1.0)])
def test_four_coordinate_sequence_lands(order: int, ratio: float, profile: str) -> None:
    for seed in range(3):
        start, goal = _problem(7 * seed + order, 4)
        level = 0.5 + seed
        steps = chain_sequence(order, 4, start, goal, level, profile, duration_ratio=ratio)
        z = _integrate(order, 4, start, steps, profile, duration=1.3, ratio=ratio)
        _check_lands(z, goal, start)
        assert np.all(np.abs(u1_levels(start, steps)) <= level * (1.0 + 1e-12))
        assert len(steps) <= 11


@pytest.mark.parametrize("profile", ["sinusoid", "min_energy"])
def test_length_three_any_order(profile: str) -> None:
    start, goal = _problem(5, 3)
    for order in (2, 3):
        steps = chain_sequence(order, 3, start, goal, 1.0, profile)
        _check_lands(_integrate(order, 3, start, steps, profile), goal, start)


def test_paper_example_gives_the_paper_steps() -> None:
    steps = chain_sequence(2, 3, [3.0, 0.5, 1.0], [0.0, 0.0, 0.0], 1.0)
    assert steps == ((2, 0.5), (1, -1.0), (2, -1.0), (1, -2.0))


@pytest.mark.parametrize("length", [4, 5, 6])
def test_fewest_phases_lands(length: int) -> None:
    start, goal = _problem(length, length)
    steps = first_order_sequence_fewest_phases(start, goal, spacing=1.5)
    assert sum(1 for inp, _ in steps if inp == 1) <= length - 1
    _check_lands(_integrate(1, length, start, steps, "min_energy"), goal, start)


@pytest.mark.parametrize(
    ("order", "profile"),
    [(o, p) for o in (2, 3) for p in ("sinusoid", "min_energy", "bang_bang")],
)
def test_single_phase_coefficients(order: int, profile: str) -> None:
    c, d, xi3, duration = 0.7, 1.3, -0.4, 0.8
    z = _integrate(order, 4, np.array([0.2, c, xi3, 0.5]), [(1, d)], profile, duration)
    k_res = velocity_residue_coefficient(order, profile)
    q_pos = position_shift_coefficient(order, profile)
    assert z[3] - 0.5 == pytest.approx(xi3 * d + q_pos * c * d * d, abs=1e-9)
    assert z[4 + 3] == pytest.approx(-k_res * c * d * d / duration, abs=1e-9)
    assert z[2] == pytest.approx(xi3 + c * d, abs=1e-10)
    others = np.delete(z[4:], 3)
    np.testing.assert_allclose(others, 0.0, atol=1e-9)


@pytest.mark.parametrize(("order", "length"), [(1, 5), (2, 3), (2, 4), (3, 4)])
def test_closed_form_end_state_of_random_steps(order: int, length: int) -> None:
    rng = np.random.default_rng(order * 10 + length)
    start = rng.uniform(-1.0, 1.0, length)
    steps = [
        (int(i), float(d)) for i, d in zip([2, 1, 2, 1, 1, 2], rng.normal(size=6), strict=True)
    ]
    for profile in ("sinusoid", "min_energy"):
        z = _integrate(order, length, start, steps, profile, duration=0.9, ratio=0.6)
        exact = sequence_end_state(
            order, length, start, steps, profile, duration=0.9, duration_ratio=0.6
        )
        np.testing.assert_allclose(z, exact, rtol=0.0, atol=1e-9)


coord = st.floats(-50.0, 50.0, allow_nan=False)


@given(
    st.integers(3, 7).flatmap(
        lambda n: st.tuples(
            st.lists(coord, min_size=n, max_size=n), st.lists(coord, min_size=n, max_size=n)
        )
    ),
    st.floats(0.05, 5.0),
)
def test_first_order_closed_form_any_problem(
    problem: tuple[list[float], list[float]], level: float
) -> None:
    start, goal = np.array(problem[0]), np.array(problem[1])
    steps = first_order_sequence(start, goal, level)
    end = sequence_end_state(1, start.size, start, steps)
    total = sum(abs(d) for _, d in steps)
    scale = (1.0 + np.max(np.abs(start)) + np.max(np.abs(goal)) + total) ** (start.size - 2)
    np.testing.assert_allclose(end, goal, rtol=0.0, atol=1e-11 * scale)


@given(
    st.tuples(*[coord] * 4),
    st.tuples(*[coord] * 4),
    st.floats(0.05, 5.0),
    st.sampled_from([2, 3]),
    st.floats(0.0, 3.0),
)
def test_four_coordinate_closed_form_any_problem(
    start: tuple[float, ...], goal: tuple[float, ...], level: float, order: int, ratio: float
) -> None:
    steps = four_coordinate_sequence(order, start, goal, level, duration_ratio=ratio)
    end = sequence_end_state(order, 4, start, steps, duration_ratio=ratio)
    total = sum(abs(d) for _, d in steps)
    scale = (1.0 + max(map(abs, start + goal)) + total) ** 2
    np.testing.assert_allclose(end[:4], goal, rtol=0.0, atol=1e-12 * scale)
    assert abs(end[7]) <= 1e-12 * scale


def test_start_equal_goal_needs_nothing_but_xi1_xi2() -> None:
    assert chain_sequence(1, 5, [1, 2, 3, 4, 5], [1, 2, 3, 4, 5]) == ()
    assert chain_sequence(2, 4, [1, 2, 3, 4], [1, 2, 3, 4]) == ()


def test_order_four_pair_leaves_residues() -> None:
    c, d = 0.7, 1.3
    pair = [(2, c), (1, d), (2, -2.0 * c), (1, -d), (2, c)]
    z = _integrate(4, 4, np.zeros(4), pair, "min_energy")
    assert np.max(np.abs(z[4:])) > 1.0


@pytest.mark.parametrize(
    ("order", "length", "profile"),
    [(2, 5, "sinusoid"), (4, 4, "min_energy"), (1, 4, "cubic"), (4, 3, "sinusoid")],
)
def test_unsupported_raises(order: int, length: int, profile: str) -> None:
    with pytest.raises(ValueError, match=r"order|profile"):
        chain_sequence(order, length, np.zeros(length), np.ones(length), 1.0, profile)


@pytest.mark.parametrize("level", [0.0, -1.0, math.inf])
def test_bad_level_raises(level: float) -> None:
    with pytest.raises(ValueError, match="level"):
        chain_sequence(1, 4, np.zeros(4), np.ones(4), level)


def test_bad_shape_raises() -> None:
    with pytest.raises(ValueError, match="goal"):
        chain_sequence(1, 4, np.zeros(4), np.ones(3))


def _shift_exponential(length: int, tail: np.ndarray, d: float) -> np.ndarray:
    """``exp(d N) tail`` with ``N`` the shift ``xi_j <- xi_{j-1}`` on ``(xi2..xin)``, summed
    as the matrix series (``N`` is nilpotent: the series ends at ``N**(length-2)``)."""
    shift = np.eye(length - 1, k=-1)
    total, term = np.eye(length - 1), np.eye(length - 1)
    for m in range(1, length - 1):
        term = term @ shift * d / m
        total = total + term
    return total @ tail


@pytest.mark.parametrize("length", [3, 4, 5, 6, 7, 9, 12])
def test_first_order_end_map_is_the_shift_exponential(length: int) -> None:
    rng = np.random.default_rng(length)
    for _ in range(20):
        start = rng.uniform(-2.0, 2.0, length)
        steps = [
            (int(i), float(d))
            for i, d in zip(rng.integers(1, 3, 9), rng.normal(size=9), strict=True)
        ]
        x = start.copy()
        for inp, d in steps:
            if inp == 2:
                x[1] += d
            else:
                x[1:] = _shift_exponential(length, x[1:], d)
                x[0] += d
        for order in (1, 2) if length == 3 else (1,):
            end = sequence_end_state(order, length, start, steps)
            # a few dozen products of numbers of order 1: rounding only
            np.testing.assert_allclose(end[:length], x, rtol=0.0, atol=1e-11)
            np.testing.assert_array_equal(end[length:], 0.0)


def test_end_map_rejects_a_third_input() -> None:
    for length in (4, 6):
        with pytest.raises(ValueError, match="moving_input must be 1 or 2, got 3"):
            sequence_end_state(1, length, np.zeros(length), [(2, 1.0), (3, 1.0)])


@pytest.mark.parametrize("length", [4, 5, 6, 7])
def test_first_order_stages_use_the_binomial_stencils(length: int) -> None:
    level = 0.7
    start, goal = _problem(length, length)
    steps = first_order_sequence(start, goal, level)
    # the levels, summed back from the u2 steps between them: a few roundings of numbers
    # of order 1
    tol = 1e-14
    levels = u1_levels(start, steps)
    assert abs(levels[-1]) <= tol  # the last phase takes xi1 home at level 0
    levels = levels[:-1]
    moves = [d for inp, d in steps if inp == 1][:-1]
    for q in range(1, length - 1):
        stencil = np.array([(-1) ** (q + i - 1) * math.comb(q - 1, i - 1) for i in range(1, q + 1)])
        delta = level / math.comb(q - 1, (q - 1) // 2)
        stage, levels = levels[:q], levels[q:]
        sign = np.sign(stage[0] * stencil[0])
        np.testing.assert_allclose(stage, sign * delta * stencil, rtol=0.0, atol=tol)
        assert np.max(np.abs(stage)) == pytest.approx(level, abs=tol)
        stage_moves, moves = moves[:q], moves[q:]
        assert max(stage_moves) == min(stage_moves)  # one step length per stage
    assert levels.size == 0
    assert moves == []
