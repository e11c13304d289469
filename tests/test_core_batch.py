"""Batch planning: vectorised, equal to scalar plans problem by problem."""

from __future__ import annotations

import numpy as np
import pytest

import chainedform as cf


@pytest.fixture(scope="module")
def problems() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(42)
    start = rng.uniform(-10, 10, size=(200, 3))
    goal = rng.uniform(-10, 10, size=(200, 3))
    start[:20, 1] = 1.0  # step 1 empty
    goal[20:40, 2] = start[20:40, 2]  # step 2 empty
    goal[40:60, 1] = 0.0  # step 5 empty
    return start, goal


def test_batch_equals_scalar(problems: tuple[np.ndarray, np.ndarray]) -> None:
    start, goal = problems
    batch = cf.plan(start, goal, phase_duration=0.7, switch_value=-1.5)
    assert isinstance(batch, cf.BatchPlan) and len(batch) == 200
    t = np.linspace(0, 3.5, 31)
    states = batch.states(t)
    inputs = batch.inputs(t)
    assert states.shape == (200, 31, 6) and inputs.shape == (200, 31, 2)
    energy = batch.energy()
    peaks = batch.peak_inputs()
    for i in range(200):
        single = cf.plan(start[i], goal[i], phase_duration=0.7, switch_value=-1.5)
        from_batch = batch[i]
        assert len(from_batch) == len(single)
        for a, b in zip(from_batch.segments, single.segments, strict=True):
            assert (a.input, a.start, a.duration, a.displacement) == (
                b.input,
                b.start,
                b.duration,
                b.displacement,
            )
        ti = t[t <= single.duration]
        np.testing.assert_allclose(states[i, : ti.size], single.states(ti), rtol=0, atol=1e-12)
        np.testing.assert_allclose(inputs[i, : ti.size], single.inputs(ti), rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.final_state[i], single.final_state, atol=1e-12)
        assert energy[i] == pytest.approx(single.energy(), rel=1e-14)
        np.testing.assert_allclose(peaks[i], single.peak_inputs(), rtol=1e-14)
        np.testing.assert_allclose(batch.duration[i], single.duration, rtol=1e-15)


def test_batch_lands_on_goals(problems: tuple[np.ndarray, np.ndarray]) -> None:
    start, goal = problems
    batch = cf.plan(start, goal)
    np.testing.assert_allclose(batch.final_state[:, :3], goal, atol=1e-12)
    np.testing.assert_allclose(batch.final_state[:, 3:], 0.0, atol=1e-12)
    np.testing.assert_allclose(batch.boundary_states[:, -1], batch.final_state, atol=1e-13)


def test_batch_broadcasts_a_single_goal_and_accepts_rest_states() -> None:
    start = np.zeros((5, 6))
    start[:, 0] = np.arange(5)
    batch = cf.plan(start, [0, 0, 0])
    assert len(batch) == 5
    np.testing.assert_allclose(batch.final_state, 0.0, atol=1e-14)


def test_after_its_end_a_problem_rests(problems: tuple[np.ndarray, np.ndarray]) -> None:
    start, goal = problems
    batch = cf.plan(start[55:70], goal[55:70])
    assert batch.duration.min() < batch.duration.max()
    t = np.array([batch.duration.max()])
    np.testing.assert_allclose(batch.states(t)[:, 0], batch.final_state, atol=1e-12)
    np.testing.assert_array_equal(batch.inputs(t)[batch.duration < t[0]], 0.0)


def test_batch_per_problem_times_and_errors(problems: tuple[np.ndarray, np.ndarray]) -> None:
    start, goal = problems
    batch = cf.plan(start[:3], goal[:3])
    t = np.stack([np.linspace(0, d, 4) for d in batch.duration])
    assert batch.states(t).shape == (3, 4, 6)
    with pytest.raises(ValueError, match="times must lie"):
        batch.states([-1.0])
    with pytest.raises(ValueError, match="t must have shape"):
        batch.states(np.zeros((2, 2)))
    with pytest.raises(IndexError):
        batch[3]
    with pytest.raises(TypeError):
        batch[0.5]  # type: ignore[index]


def test_batch_rejects_moving_starts_and_bad_shapes() -> None:
    with pytest.raises(cf.NotAtRestError, match="start must be at rest"):
        cf.plan(np.ones((3, 6)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="shape"):
        cf.plan(np.ones((3, 4)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        cf.plan(np.full((3, 3), np.nan), np.zeros((3, 3)))
