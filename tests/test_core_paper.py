"""The paper's numerical example, reproduced exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

import chainedform as cf
from chainedform.paper import (
    PAPER_AMPLITUDES,
    PAPER_ENERGY,
    PAPER_INPUTS,
    PAPER_PEAKS,
    PAPER_POSITIONS,
    compare_with_paper,
    paper_input_law,
)

TWO_PI = 2 * math.pi


@pytest.fixture(scope="module")
def paper_plan() -> cf.Plan:
    return cf.paper_example()


def test_four_phases_with_the_papers_inputs_and_amplitudes(paper_plan: cf.Plan) -> None:
    assert len(paper_plan) == 4  # step 5 has nothing to do and is dropped
    assert [s.input for s in paper_plan.segments] == [2, 1, 2, 1]
    amps = [s.amplitude for s in paper_plan.segments]
    # Exact: amplitudes are D / (2 pi) with D in {0.5, -1, -1, -2}.
    np.testing.assert_allclose(amps, np.array([0.5, -1, -1, -2]) / TWO_PI, rtol=0, atol=1e-15)
    assert PAPER_INPUTS == (2, 1, 2, 1)
    np.testing.assert_allclose(amps, PAPER_AMPLITUDES, rtol=0, atol=1e-15)


def test_positions_and_rest_at_every_switch(paper_plan: cf.Plan) -> None:
    times = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    z = paper_plan.states(times)
    np.testing.assert_allclose(z[0], [3, 0.5, 1, 0, 0, 0], atol=1e-15)
    for k, t in enumerate(times[1:], start=1):
        np.testing.assert_allclose(z[k, :3], PAPER_POSITIONS[t], atol=1e-14)
        np.testing.assert_allclose(z[k, 3:], 0.0, atol=1e-14)
    np.testing.assert_array_equal(paper_plan.switch_times, [1.0, 2.0, 3.0])


def test_energy_and_peaks(paper_plan: cf.Plan) -> None:
    assert paper_plan.energy() == pytest.approx(2 * math.pi**2 * 6.25, rel=1e-15)
    assert PAPER_ENERGY == pytest.approx(123.370055013617, rel=1e-12)
    np.testing.assert_allclose(paper_plan.peak_inputs(), [4 * math.pi, 2 * math.pi], rtol=1e-15)
    np.testing.assert_allclose(PAPER_PEAKS, [4 * math.pi, 2 * math.pi])


def test_our_inputs_equal_the_papers_literal_law(paper_plan: cf.Plan) -> None:
    t = np.linspace(0.0, 4.0, 4001)
    # Same formula up to rounding of sin at shifted arguments (phase-local vs absolute time).
    np.testing.assert_allclose(paper_plan.inputs(t), paper_input_law(t), rtol=0, atol=1e-12)


def test_every_comparison_row_matches() -> None:
    rows = compare_with_paper()
    assert len(rows) >= 25
    worst = max(rows, key=lambda r: r.difference)
    # Closed-form rows agree to rounding; the integration row to the integrator's 1e-11 rtol.
    assert worst.difference <= 1e-9, worst
