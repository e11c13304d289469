"""Holonomy-extraction planner (reconstruction) and the harmonic segment it uses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

import chainedform as cf
from chainedform.harmonic import HarmonicSegment
from chainedform.planners.holonomy import pair_amplitudes

# simulate() integrates at rtol 1e-11 / atol 1e-12; states here are O(1-10), so closed
# forms and the integrator agree to ~1e-10; 1e-8 leaves room without hiding errors.
SIM_TOL = 1e-8


def _one_segment_plan(seg: HarmonicSegment, z0: np.ndarray) -> cf.Plan:
    return cf.Plan(z0, (seg,))


def test_harmonic_flow_matches_integration_from_any_state():
    rng = np.random.default_rng(3)
    for _ in range(4):
        z0 = rng.normal(size=6)
        seg = HarmonicSegment(0.0, float(rng.uniform(0.5, 2.0)), *rng.normal(size=2))
        sim = cf.simulate(_one_segment_plan(seg, z0))
        assert sim.max_deviation < SIM_TOL


@settings(max_examples=30, deadline=None)
@given(
    z0=st.lists(st.floats(-2, 2), min_size=6, max_size=6),
    a1=st.floats(-1, 1),
    a2=st.floats(-1, 1),
    T=st.floats(0.3, 3.0),
)
def test_one_period_identities(z0, a1, a2, T):
    """MATH.md section 7, extended to moving starts: over one period ``T = 2 pi / w``."""
    z0 = np.array(z0)
    x1, x2, x3, v1, v2, v3 = z0
    seg = HarmonicSegment(0.0, T, a1, a2)
    w = 2 * math.pi / T
    zT = seg.flow(z0, np.array(T))
    scale = 1.0 + abs(a1) * (1 + abs(a2) + abs(x2) + abs(v2) * T) * w * w
    np.testing.assert_allclose(zT[[0, 1]], [x1 + v1 * T, x2 + v2 * T], atol=1e-12 * scale)
    np.testing.assert_allclose(zT[[3, 4]], [v1, v2], atol=1e-12 * scale)
    # delta xi3' = -pi a1 a2 w and delta xi3 = xi3'(0) T - pi^2 a1 a2 (- 2 a1 xi2'(0) T),
    # whatever xi2(0).
    assert zT[5] - v3 == pytest.approx(-math.pi * a1 * a2 * w, abs=1e-12 * scale)
    expected = v3 * T - math.pi**2 * a1 * a2 - 2 * a1 * v2 * T
    assert zT[2] - x3 == pytest.approx(expected, abs=1e-12 * scale)


def test_identities_against_the_integrator():
    a1, a2, T = 0.3, -0.7, 1.3
    for x2 in (-2.0, 0.0, 1.5):
        z0 = np.array([0.5, x2, -1.0, 0.0, 0.0, 0.0])
        sim = cf.simulate(_one_segment_plan(HarmonicSegment(0.0, T, a1, a2), z0))
        w = 2 * math.pi / T
        np.testing.assert_allclose(sim.final_state[[0, 1, 3, 4]], z0[[0, 1, 3, 4]], atol=1e-9)
        assert sim.final_state[5] == pytest.approx(-math.pi * a1 * a2 * w, abs=1e-9)
        assert sim.final_state[2] - z0[2] == pytest.approx(-(math.pi**2) * a1 * a2, abs=1e-9)


def test_two_pairs_cancel_the_velocity():
    a1, a2, T = 0.4, 0.25, 0.8
    z0 = np.array([1.0, -0.6, 2.0, 0.0, 0.0, 0.0])
    plan = cf.Plan(z0, (HarmonicSegment(0.0, T, a1, a2), HarmonicSegment(T, T, -a1, a2)))
    zf = plan.final_state
    np.testing.assert_allclose(zf[[0, 1, 3, 4, 5]], z0[[0, 1, 3, 4, 5]], atol=1e-13)
    assert zf[2] - z0[2] == pytest.approx(-2 * math.pi**2 * a1 * a2, rel=1e-13)
    assert cf.simulate(plan).max_deviation < SIM_TOL


def test_harmonic_energy_peaks_and_round_trip():
    seg = HarmonicSegment(0.5, 1.7, 0.3, -0.8)
    val, _ = quad(lambda t: float(np.sum(seg.inputs(t) ** 2)), 0.0, 1.7, epsabs=1e-13, limit=200)
    assert seg.energy() == pytest.approx(val, rel=1e-12)
    dense = np.abs(seg.inputs(np.linspace(0.0, 1.7, 2001))).max(axis=0)
    np.testing.assert_allclose(seg.peak_inputs(), dense, rtol=1e-12)
    back = cf.plan_from_dict(cf.plan_to_dict(cf.Plan(np.zeros(6), (seg,))))
    assert back.segments[0] == seg


def test_paper_example_lands_and_is_labelled():
    plan = cf.plan((3.0, 0.5, 1.0), (0.0, 0.0, 0.0), method="holonomy")
    kinds = [s.kind for s in plan.segments]
    assert kinds == ["rest_to_rest", "rest_to_rest", "harmonic", "harmonic"]
    np.testing.assert_allclose(plan.final_state, 0.0, atol=1e-14)
    sim = cf.simulate(plan)
    assert sim.final_error < SIM_TOL and sim.max_deviation < SIM_TOL
    # xi3 moves by xi2(0) * D1 = -1.5 in the u1 phase; the pairs do the remaining 0.5.
    assert plan.meta["xi3_displacement"] == pytest.approx(0.5)
    assert "reconstruction" in cf.get_method("holonomy").summary
    assert "reconstruction" in (cf.planners.holonomy.__doc__ or "")


equilibrium = st.tuples(st.floats(-3, 3), st.floats(-1.5, 1.5), st.floats(-3, 3))


@settings(max_examples=30, deadline=None)
@given(
    start=equilibrium,
    goal=equilibrium,
    amplitude=st.one_of(st.none(), st.floats(0.05, 1.0), st.floats(-1.0, -0.05)),
)
def test_random_problems_land_on_the_goal(start, goal, amplitude):
    plan = cf.plan(start, goal, method="holonomy", xi2_amplitude=amplitude)
    scale = 1.0 + max(abs(v) for v in (*start, *goal))
    np.testing.assert_allclose(plan.final_state, [*goal, 0, 0, 0], atol=1e-10 * scale**2)
    pairs = [s for s in plan.segments if isinstance(s, HarmonicSegment)]
    if pairs:
        a2 = pairs[0].a2
        assert pairs[1].a1 == -pairs[0].a1 and pairs[1].a2 == a2
        # During the pairs xi2 sweeps [xi2_f, xi2_f + 2 a2].
        t = np.linspace(pairs[0].start, pairs[1].end, 201)
        xi2 = plan.states(t)[:, 1]
        lo, hi = sorted((goal[1], goal[1] + 2 * a2))
        assert np.all(xi2 >= lo - 1e-12 * scale) and np.all(xi2 <= hi + 1e-12 * scale)


def test_simulated_random_problem_lands():
    plan = cf.plan((-1.0, 1.2, 2.0), (2.0, -0.4, -1.5), method="holonomy", pair_duration=0.7)
    sim = cf.simulate(plan)
    assert sim.final_error < SIM_TOL and sim.max_deviation < SIM_TOL


def test_default_amplitude_minimises_pair_energy():
    d3 = 0.8
    a1, a2 = pair_amplitudes(d3, 0.0)
    assert abs(a1) == pytest.approx(abs(a2)) and a2 > 0
    assert -2 * math.pi**2 * a1 * a2 == pytest.approx(d3)

    def energy(b2: float) -> float:
        b1 = -d3 / (2 * math.pi**2 * b2)
        return 2 * HarmonicSegment(0.0, 1.0, b1, b2).energy()

    best = energy(a2)
    assert all(energy(a2 * f) > best for f in (0.8, 0.95, 1.05, 1.25))
    # xi2 above zero: the sweep heads down.
    assert pair_amplitudes(d3, 0.7)[1] < 0


def test_nothing_to_do_gives_an_empty_plan():
    plan = cf.plan((1.0, 2.0, 3.0), (1.0, 2.0, 3.0), method="holonomy")
    assert len(plan.segments) == 0 and plan.energy() == 0.0


@pytest.mark.parametrize(
    ("kwargs", "exc"),
    [
        ({"xi2_amplitude": 0.0}, ValueError),
        ({"pair_duration": -1.0}, ValueError),
        ({"phase_duration": 0.0}, ValueError),
        ({"xi2_amplitude": "big"}, TypeError),
        ({"switch_value": 1.0}, TypeError),
    ],
)
def test_bad_options(kwargs, exc):
    with pytest.raises(exc):
        cf.plan((0, 0, 0), (1, 1, 1), method="holonomy", **kwargs)


def test_moving_states_are_refused():
    with pytest.raises(cf.NotAtRestError):
        cf.plan((0, 0, 0, 0.1, 0, 0), (1, 1, 1), method="holonomy")
