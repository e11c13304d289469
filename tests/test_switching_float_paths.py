"""The scalar paths of state switching compute exactly what their array formulas give.

One plan is planned on Python floats (a handful of numbers: faster than numpy), so these
functions must agree bit for bit with the array expressions they stand for: the time
splits of :mod:`chainedform.planners._timing` (numpy takes ``x**0.5`` as ``sqrt(x)``
and sums five numbers left to right), the end error of
:func:`chainedform.planners._verify.end_error` (``max abs``, NaN wherever it is), and the
checked-argument forms of the level sequences and their end map.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from chainedform.planners import _timing
from chainedform.planners._chain_end import end_state, sequence_end_state
from chainedform.planners._chain_sequences import (
    first_order_sequence,
    first_order_steps,
    four_coordinate_sequence,
    four_coordinate_steps,
)
from chainedform.planners._level_costs import STEP_INPUTS
from chainedform.planners._verify import end_error

ORDERS = (1, 2, 3, 4)


def _slots(rng: np.random.Generator) -> list[float]:
    disp = (rng.uniform(-1, 1, 5) * 10.0 ** rng.uniform(-6, 6, 5)).tolist()
    for i in rng.choice(5, size=int(rng.integers(0, 3)), replace=False):
        disp[i] = 0.0  # dropped slots
    return disp


@pytest.mark.parametrize("order", ORDERS)
def test_time_splits_equal_their_array_formulas(order: int) -> None:
    rng = np.random.default_rng(order)
    e = 1.0 / order
    for _ in range(500):
        disp = _slots(rng)
        arr = np.array(disp)
        total = float(rng.uniform(0.5, 20.0))
        u = (float(rng.uniform(0.1, 10.0)), float(rng.uniform(0.1, 10.0)))
        bounds = np.array([u[i - 1] for i in STEP_INPUTS])
        a = np.abs(arr) ** e
        s = float(a.sum())
        assert _timing.energy_split(disp, total, order) == tuple((total * a / s).tolist())
        b = (np.abs(arr) / bounds) ** e
        expect = tuple((total * b / float(b.sum())).tolist())
        assert _timing.peak_split(disp, total, STEP_INPUTS, u, order) == expect
        c = float(rng.uniform(1.0, 3.0))
        expect = tuple(((c * np.abs(arr) / bounds) ** e).tolist())
        assert _timing.min_time_split(disp, STEP_INPUTS, u, c, order) == expect
        assert _timing.sum_in_order(a.tolist()) == s


def test_the_end_error_is_the_largest_difference_and_keeps_nan() -> None:
    rng = np.random.default_rng(0)
    for n in (3, 6, 12):
        for _ in range(200):
            end, goal = rng.normal(size=n), rng.normal(size=n)
            assert end_error(end.tolist(), goal.tolist()) == float(np.max(np.abs(end - goal)))
        for i in range(n):
            end = np.zeros(n)
            end[i] = math.nan
            assert math.isnan(end_error(end.tolist(), [1.0] * n))
    assert end_error([0.0, -0.0], [0.0, 0.0]) == 0.0
    assert end_error([math.inf, 0.0], [0.0, 0.0]) == math.inf


@pytest.mark.parametrize("length", (3, 4, 5, 6))
def test_checked_sequences_and_end_map_equal_the_public_ones(length: int) -> None:
    rng = np.random.default_rng(length)
    for _ in range(50):
        start, goal = rng.uniform(-10, 10, (2, length)).tolist()
        level = float(rng.uniform(0.2, 3.0))
        steps = first_order_steps(start, goal, level)
        assert steps == first_order_sequence(np.array(start), np.array(goal), level)
        got = end_state(1, list(start), steps, "sinusoid", 1.0, 1.0)
        np.testing.assert_array_equal(got, sequence_end_state(1, length, start, steps))
        if length == 4:
            for order in (2, 3):
                steps = four_coordinate_steps(order, start, goal, level, "min_energy", 1.0)
                public = four_coordinate_sequence(order, start, goal, level, "min_energy")
                assert steps == public
                got = end_state(order, list(start), steps, "min_energy", 0.7, 1.0)
                expect = sequence_end_state(
                    order, 4, start, steps, "min_energy", duration=0.7, duration_ratio=1.0
                )
                np.testing.assert_array_equal(got, expect)
