"""Dense exact evaluation: the compiled real form, the batch windows, the flow cache."""

from __future__ import annotations

import math

import numpy as np
import pytest

import chainedform as cf
from chainedform import _quasipoly as qp
from chainedform.segments import single_input_flow
from chainedform.simulate import simulate


def _direct(c: np.ndarray, w: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``Re sum c[m, j] x**m exp(i (j - J) w x)`` term by term, and the sum of the terms'
    magnitudes (the scale of the rounding of any evaluation)."""
    m, f = c.shape
    half = (f - 1) // 2
    powers = x[:, None] ** np.arange(m)  # (S, M)
    phases = np.exp(1j * w * np.outer(x, np.arange(f) - half))  # (S, F)
    terms = powers[:, :, None] * phases[:, None, :] * c
    return terms.sum(axis=(1, 2)).real, np.abs(terms).sum(axis=(1, 2))


@pytest.mark.parametrize("half", [0, 1, 2, 7, 12])
def test_evaluate_matches_the_defining_sum_for_many_harmonics(half: int) -> None:
    rng = np.random.default_rng(half)
    c = rng.normal(size=(4, 2 * half + 1)) + 1j * rng.normal(size=(4, 2 * half + 1))
    w = 2.0 * math.pi * 1.3
    x = np.linspace(0.0, 1.0, 1001)
    value, size = _direct(c, w, x)
    got = qp.evaluate(c, w, x)
    assert np.all(np.abs(got - value) <= 1e-14 * size.max())


def test_evaluate_rows_skips_zero_terms_without_changing_values() -> None:
    rng = np.random.default_rng(1)
    c = np.zeros((3, 3, 5), dtype=complex)
    c[0, 0, 2] = 2.0  # a constant
    c[1, 2, 3], c[1, 2, 1] = 0.5 - 0.25j, 0.5 + 0.25j  # x**2 (cos + 0.5 sin)
    c[2] = rng.normal(size=(3, 5))
    x = rng.uniform(0.0, 1.0, 77)
    rows = qp.evaluate_rows(c, 2.0 * math.pi, x)
    for r in range(3):
        np.testing.assert_allclose(rows[r], _direct(c[r], 2.0 * math.pi, x)[0], atol=1e-14)
    np.testing.assert_array_equal(rows[0], 2.0)


def test_a_flat_start_stays_flat_to_full_relative_precision() -> None:
    # f = cos(w x) - 1 and g = x sin(w x) vanish at 0 like x**2: evaluating them from their
    # real form keeps every digit there (cos(w x) - 1 computed directly would keep none).
    w = 2.0 * math.pi
    c = np.zeros((2, 2, 3), dtype=complex)
    c[0, 0] = [0.5, -1.0, 0.5]
    c[1, 1] = [0.5j, 0.0, -0.5j]
    x = np.array([0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.3])
    got = qp.evaluate(c, w, x)
    assert got[0, 0] == 0.0 and got[1, 0] == 0.0
    np.testing.assert_allclose(got[0], -2.0 * np.sin(0.5 * w * x) ** 2, rtol=1e-14, atol=0)
    np.testing.assert_allclose(got[1], x * np.sin(w * x), rtol=1e-14, atol=0)


def test_evaluate_broadcasts_per_row_points() -> None:
    rng = np.random.default_rng(2)
    c = rng.normal(size=(4, 3, 3)) + 1j * rng.normal(size=(4, 3, 3))
    x = rng.uniform(0.0, 1.0, (4, 9))
    got = qp.evaluate(c, 3.0, x)
    for r in range(4):
        np.testing.assert_allclose(got[r], _direct(c[r], 3.0, x[r])[0], atol=1e-13)


def _ragged_batch(model: cf.ChainedForm, profile: cf.Profile, n: int = 120) -> cf.BatchPlan:
    rng = np.random.default_rng(model.n_states)
    steps = 5
    disp = rng.uniform(-2.0, 2.0, (n, steps)) * (rng.random((n, steps)) > 0.25)
    return cf.BatchPlan(
        rng.uniform(-1.0, 1.0, (n, model.n_states)),
        tuple(1 + k % 2 for k in range(steps)),
        (profile,) * steps,
        disp,
        rng.uniform(0.3, 2.0, (n, steps)),
        model=model,
    )


#: Models and profiles of the batch tests: every order, chains of length 3 and 4.
BATCH_CASES = [
    (cf.SECOND_ORDER, cf.Sinusoid()),
    (cf.ChainedForm(1, 4), cf.Sinusoid()),
    (cf.ChainedForm(3, 4), cf.Sinusoid()),
    (cf.ChainedForm(3, 3), cf.BangBang()),
    (cf.ChainedForm(2, 4), cf.MinimumEnergy()),
]


@pytest.mark.parametrize(("model", "profile"), BATCH_CASES, ids=str)
def test_batch_states_on_ragged_windows_equal_each_plan(
    model: cf.ChainedForm, profile: cf.Profile
) -> None:
    batch = _ragged_batch(model, profile)
    longest = float(batch.duration.max())
    rng = np.random.default_rng(5)
    shared = np.linspace(0.0, longest, 61)
    own = rng.uniform(0.0, longest, (len(batch), 17))  # unsorted, per problem
    for t in (shared, shared[::-1].copy(), own):
        states = batch.states(t)
        grid = np.broadcast_to(t, (len(batch), t.shape[-1]))
        for i in range(0, len(batch), 7):
            plan = batch[i]
            inside = grid[i] <= plan.duration
            ref = plan.states(grid[i][inside])
            scale = max(1.0, float(np.abs(ref).max()))
            np.testing.assert_allclose(states[i][inside], ref, rtol=0, atol=1e-12 * scale)
            # after its own end a problem drifts with zero input from its final state
            late = grid[i][~inside] - plan.duration
            z = plan.final_state
            n, k = model.length, model.order
            drift = np.repeat(z[None, :], late.size, axis=0)
            for d in range(k - 1):
                for e in range(d + 1, k):
                    drift[:, d * n : (d + 1) * n] += (
                        z[e * n : (e + 1) * n] * late[:, None] ** (e - d) / math.factorial(e - d)
                    )
            np.testing.assert_allclose(states[i][~inside], drift, rtol=0, atol=1e-12 * scale)


def test_batch_states_match_an_integrator_on_a_ragged_batch() -> None:
    batch = _ragged_batch(cf.ChainedForm(1, 4), cf.Sinusoid(), n=6)
    t = np.linspace(0.0, float(batch.duration.min()), 25)
    states = batch.states(t)
    for i in range(len(batch)):
        sim = simulate(batch[i], t_eval=t, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(states[i], sim.states, atol=1e-8)


def test_repeated_evaluation_uses_the_right_start_state() -> None:
    # The compiled flows are reused per (segment, model, start state): a segment
    # evaluated from two starts in turn gives each start's own flow.
    seg = cf.Phase(1, 0.0, 1.5, 0.8)
    z_a, z_b = np.arange(6.0) * 0.1, -np.arange(6.0) * 0.2
    tau = np.linspace(0.0, 1.5, 11)
    first_a, first_b = seg.flow(z_a, tau), seg.flow(z_b, tau)
    for _ in range(2):
        np.testing.assert_array_equal(seg.flow(z_a, tau), first_a)
        np.testing.assert_array_equal(seg.flow(z_b, tau), first_b)
    fresh = cf.Phase(1, 0.0, 1.5, 0.8)
    np.testing.assert_array_equal(fresh.flow(z_b, tau), first_b)
    # xi2 moves only with its own velocity during a u1 phase
    np.testing.assert_allclose(first_a[:, 1], z_a[1] + z_a[4] * tau, rtol=0, atol=1e-15)


def _states_per_plan(batch: cf.BatchPlan | cf.PolynomialBatchPlan, t: np.ndarray) -> None:
    """Every problem's row of ``batch.states(t)`` against its own plan (1e-12 of the scale:
    the same closed form, summed in another order)."""
    states = batch.states(t)
    grid = np.broadcast_to(t, (len(batch), t.shape[-1]))
    for i in range(len(batch)):
        plan = batch[i]
        inside = grid[i] <= plan.duration
        ref = plan.states(grid[i][inside])
        scale = max(1.0, float(np.abs(ref).max(initial=0.0)))
        np.testing.assert_allclose(states[i][inside], ref, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize(("model", "profile"), BATCH_CASES, ids=str)
def test_batch_states_with_shared_durations_equal_each_plan(
    model: cf.ChainedForm, profile: cf.Profile
) -> None:
    # One grid and one duration per step: every problem of a window has the same local
    # times (evaluated once for all); a dropped step in a few problems shifts their windows.
    rng = np.random.default_rng(11)
    n, steps = 90, 5
    disp = rng.uniform(-2.0, 2.0, (n, steps))
    disp[::9, 2] = 0.0
    batch = cf.BatchPlan(
        rng.uniform(-1.0, 1.0, (n, model.n_states)),
        tuple(1 + k % 2 for k in range(steps)),
        (profile,) * steps,
        disp,
        rng.uniform(0.3, 2.0, steps),
        model=model,
    )
    shared = np.linspace(0.0, float(batch.duration.max()), 73)
    dense = np.linspace(0.0, float(batch.duration.max()), 1001)  # many times per step
    for t in (shared, shared[::-1].copy(), shared[rng.permutation(shared.size)], dense):
        _states_per_plan(batch, t)


def test_single_input_flow_writes_into_a_strided_out() -> None:
    rng = np.random.default_rng(3)
    z0 = rng.normal(size=(3, 4, 6))
    disp, dur = rng.normal(size=(3, 4)), rng.uniform(0.5, 2.0, (3, 4))
    tau = dur[..., None] * np.linspace(0.0, 1.0, 7)
    expected = single_input_flow(1, disp, dur, cf.Sinusoid(), z0, tau)
    big = np.zeros((3, 5, 9, 6))
    got = single_input_flow(1, disp, dur, cf.Sinusoid(), z0, tau, out=big[:, :4, 1:8])
    assert got.base is not None
    np.testing.assert_array_equal(big[:, :4, 1:8], expected)
    assert not big[:, 4].any() and not big[:, :, 0].any() and not big[:, :, 8].any()
    # one row of local times shared by every problem (one duration): many times, and
    # few (evaluated another way), into a strided time axis too
    for moving, n_times in ((2, 300), (1, 200), (1, 7), (1, 2)):
        grid = np.linspace(0.0, 1.5, n_times)
        shared = single_input_flow(moving, disp, 1.5, cf.Sinusoid(), z0, grid)
        rows = single_input_flow(
            moving, disp, np.full((3, 4), 1.5), cf.Sinusoid(), z0, np.tile(grid, (3, 4, 1))
        )
        np.testing.assert_allclose(shared, rows, rtol=0, atol=1e-14 * np.abs(rows).max())
        big = np.zeros((3, 4, 2 * n_times, 6))
        single_input_flow(moving, disp, 1.5, cf.Sinusoid(), z0, grid, out=big[:, :, ::2])
        np.testing.assert_array_equal(big[:, :, ::2], shared)
        assert not big[:, :, 1::2].any()


@pytest.mark.parametrize("model", [cf.SECOND_ORDER, cf.ChainedForm(1, 3)], ids=str)
def test_polynomial_batch_states_equal_each_plan(model: cf.ChainedForm) -> None:
    rng = np.random.default_rng(4)
    n = 12
    z0 = np.zeros((n, model.n_states))
    z0[:, :3] = rng.uniform(-2.0, 2.0, (n, 3))
    zf = np.zeros((n, model.n_states))
    zf[:, :3] = rng.uniform(-2.0, 2.0, (n, 3))
    zf[1] = z0[1]  # an empty plan
    batch = cf.plan(z0, zf, method="min_energy", model=model)
    assert isinstance(batch, cf.PolynomialBatchPlan)
    T = batch.total_duration
    shared = np.linspace(0.0, T, 41)
    for t in (shared, rng.uniform(0.0, T, 23), rng.uniform(0.0, T, (n, 17))):
        _states_per_plan(batch, t)
