"""Sinusoidal steering of first-order chains, checked by integrating the model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from chainedform.model import ChainedForm
from chainedform.planners._murray_sastry_math import (
    Convention,
    HarmonicStage,
    constant_stage_end,
    end_positions,
    stage_amplitudes,
    stage_shift,
)


def _integrate(start: np.ndarray, stages: tuple[HarmonicStage, ...]) -> np.ndarray:
    model = ChainedForm(1, start.size)
    z = np.array(start, dtype=float)
    for stage in stages:

        def rhs(t: float, z: np.ndarray, stage: HarmonicStage = stage) -> np.ndarray:
            return model.rhs(z, stage.inputs(t))

        z = solve_ivp(rhs, (0.0, stage.duration), z, method="DOP853", rtol=1e-11, atol=1e-12).y[
            :, -1
        ]
    return z


@pytest.mark.parametrize("convention", ["fixed_u1", "balanced"])
@pytest.mark.parametrize("length", [3, 4, 5, 6])
def test_stages_reach_the_goal(length: int, convention: Convention) -> None:
    rng = np.random.default_rng(10 * length + len(convention))
    for _ in range(3):
        start = rng.uniform(-1.0, 1.0, length)
        goal = rng.uniform(-1.0, 1.0, length)
        durations = rng.uniform(0.5, 2.0, length - 1)
        a = 2.0 * math.pi / durations.min()
        stages = stage_amplitudes(
            start, goal, duration=durations, u1_amplitude=a, convention=convention
        )
        assert [s.stage for s in stages] == [1, *range(3, length + 1)]
        scale = 1.0 + max(np.abs(start).max(), np.abs(goal).max())
        np.testing.assert_allclose(_integrate(start, stages), goal, rtol=0.0, atol=1e-8 * scale)


@pytest.mark.parametrize("length", [4, 6])
def test_stage_shift_matches_integration_from_any_state(length: int) -> None:
    rng = np.random.default_rng(length)
    for stage in range(3, length + 1):
        a, b, period = rng.uniform(0.5, 2.0, 3)
        coef = {k: np.zeros(length - 1) for k in ("u1_cos", "u1_sin", "u2_cos", "u2_sin")}
        coef["u1_sin"][1] = a
        coef["u2_cos"][stage - 2] = b
        start = rng.uniform(-1.0, 1.0, length)
        z = _integrate(start, (HarmonicStage(stage, period, **coef),))
        np.testing.assert_allclose(
            z - start, stage_shift(length, stage, a, b, period), rtol=0.0, atol=1e-9
        )


def test_classic_values() -> None:
    a, b, period = 0.7, 1.3, 1.1
    w = 2.0 * math.pi / period
    shift = stage_shift(5, 3, a, b, period)
    assert shift[2] == pytest.approx(math.pi * a * b / w**2)
    assert shift[3] == pytest.approx(-math.pi * a * a * b / w**3)
    for j in (3, 4, 5):
        q = j - 2
        value = stage_shift(5, j, a, b, period)[j - 1]
        assert value == pytest.approx(
            2.0 * math.pi * (a / (2.0 * w)) ** q * b / (math.factorial(q) * w)
        )


def test_constant_stage_matches_integration() -> None:
    start = np.array([0.3, -0.2, 0.5, 1.0, -0.7])
    coef = {k: np.zeros(4) for k in ("u1_cos", "u1_sin", "u2_cos", "u2_sin")}
    coef["u1_cos"][0], coef["u2_cos"][0] = 1.5 / 0.8, -0.9 / 0.8
    z = _integrate(start, (HarmonicStage(1, 0.8, **coef),))
    np.testing.assert_allclose(z, constant_stage_end(start, 1.5, -0.9), atol=1e-10)


coord = st.floats(-10.0, 10.0, allow_nan=False)


@given(st.integers(3, 8).flatmap(lambda n: st.lists(coord, min_size=2 * n, max_size=2 * n)))
def test_closed_form_lands_any_problem(values: list[float]) -> None:
    n = len(values) // 2
    start, goal = np.array(values[:n]), np.array(values[n:])
    stages = stage_amplitudes(start, goal, convention="balanced")
    scale = (1.0 + np.abs(values).max()) ** (n - 1)
    np.testing.assert_allclose(end_positions(start, stages), goal, rtol=0.0, atol=1e-12 * scale)


def test_inputs_shape_and_values() -> None:
    stages = stage_amplitudes([0, 0, 0, 0], [0, 0, 0, 1.0], duration=2.0, u1_amplitude=0.5)
    (stage,) = stages
    tau = np.linspace(0.0, 2.0, 7)
    u = stage.inputs(tau)
    assert u.shape == (7, 2)
    np.testing.assert_allclose(u[:, 0], 0.5 * np.sin(math.pi * tau), atol=1e-15)
    np.testing.assert_allclose(u[:, 1], stage.u2_cos[2] * np.cos(2.0 * math.pi * tau), atol=1e-12)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="u1_amplitude"):
        stage_amplitudes([0, 0, 0], [1, 1, 1], u1_amplitude=0.0)
    with pytest.raises(ValueError, match="convention"):
        stage_amplitudes([0, 0, 0], [1, 1, 1], convention="other")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="duration"):
        stage_amplitudes([0, 0, 0], [1, 1, 1], duration=[1.0])
    with pytest.raises(ValueError, match="goal"):
        stage_amplitudes([0, 0, 0], [1, 1])
    with pytest.raises(ValueError, match="stage"):
        stage_shift(4, 5, 1.0, 1.0, 1.0)
