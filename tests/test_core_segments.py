"""Profiles and segments: exact flows against integration, energy and peaks against quadrature."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

import chainedform as cf
from chainedform.segments import single_input_flow

finite = st.floats(-5, 5, allow_nan=False)


def test_sinusoid_shape_identities() -> None:
    p = cf.Sinusoid()
    s = np.linspace(0, 1, 1001)
    assert p.position(0.0) == 0.0 and p.position(1.0) == pytest.approx(1.0, abs=1e-16)
    assert p.velocity(0.0) == 0.0 and abs(p.velocity(1.0)) < 1e-15
    # p' and p'' are the derivatives of p and p' (central differences, h = 1e-6: error ~1e-11).
    h = 1e-6
    inner = s[1:-1]
    np.testing.assert_allclose(
        (p.position(inner + h) - p.position(inner - h)) / (2 * h), p.velocity(inner), atol=1e-8
    )
    np.testing.assert_allclose(
        (p.velocity(inner + h) - p.velocity(inner - h)) / (2 * h), p.acceleration(inner), atol=1e-7
    )
    # P is the antiderivative of p.
    for x in (0.25, 0.5, 1.0):
        assert p.integral(x) == pytest.approx(quad(p.position, 0, x, epsabs=1e-14)[0], abs=1e-13)
    energy = quad(lambda x: p.acceleration(x) ** 2, 0, 1, epsabs=1e-13)[0]
    assert p.energy_coefficient == pytest.approx(energy, rel=1e-12)
    assert p.peak_coefficient == pytest.approx(np.max(np.abs(p.acceleration(s))), rel=1e-6)
    assert p.amplitude(2 * math.pi) == pytest.approx(1.0)


def test_profile_registry() -> None:
    assert "sinusoid" in cf.available_profiles()
    assert isinstance(cf.get_profile("sinusoid"), cf.Sinusoid)
    assert isinstance(cf.get_profile({"name": "sinusoid"}), cf.Sinusoid)
    with pytest.raises(ValueError, match="unknown profile 'nope'"):
        cf.get_profile("nope")
    with pytest.raises(TypeError, match="profile must be"):
        cf.get_profile(3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="already registered"):
        cf.register_profile("sinusoid", cf.Sinusoid)


def test_min_duration_respects_the_bound() -> None:
    t_min = cf.min_duration("sinusoid", 2.0, 3.0)
    assert t_min == pytest.approx(math.sqrt(2 * math.pi * 2.0 / 3.0))
    ph = cf.Phase(1, 0.0, t_min, 2.0)
    assert ph.peak_inputs()[0] == pytest.approx(3.0, rel=1e-14)
    with pytest.raises(ValueError, match="max_input must be positive"):
        cf.min_duration("sinusoid", 1.0, 0.0)


@given(
    moving=st.sampled_from([1, 2]),
    z0=st.lists(finite, min_size=6, max_size=6),
    disp=finite,
    dur=st.floats(0.2, 5.0),
)
def test_phase_flow_from_any_state_matches_integration(
    moving: int, z0: list[float], disp: float, dur: float
) -> None:
    ph = cf.Phase(moving, 0.0, dur, disp)
    plan = cf.Plan(z0, [ph])
    sim = cf.simulate(plan, t_eval=np.linspace(0, dur, 41))
    scale = 1 + np.max(np.abs(plan.states(sim.t)))
    # DOP853 at rtol 1e-11 on a smooth piece: global error well below 1e-8 of the scale.
    assert sim.max_deviation is not None and sim.max_deviation <= 1e-8 * scale


def test_phase_velocity_returns_and_displacement() -> None:
    ph = cf.Phase(2, 0.0, 2.0, 1.5)
    z = ph.flow([0, 0.3, 0, 0, 0.2, 0], np.array([0.0, 2.0]))
    assert z.shape == (2, 6)
    np.testing.assert_allclose(z[1, 1], 0.3 + 0.2 * 2.0 + 1.5, atol=1e-15)
    np.testing.assert_allclose(z[1, 4], 0.2, atol=1e-15)


def test_single_input_flow_broadcasts_over_a_batch() -> None:
    rng = np.random.default_rng(1)
    z0 = rng.normal(size=(7, 6))
    disp = rng.normal(size=7)
    dur = rng.uniform(0.5, 2.0, size=7)
    tau = dur[:, None] * np.linspace(0, 1, 5)
    out = single_input_flow(1, disp, dur, cf.Sinusoid(), z0, tau)
    assert out.shape == (7, 5, 6)
    for i in range(7):
        np.testing.assert_allclose(out[i], cf.Phase(1, 0, dur[i], disp[i]).flow(z0[i], tau[i]))


def test_phase_energy_and_peak_against_quadrature() -> None:
    ph = cf.Phase(1, 0.5, 1.7, -2.3)
    energy = quad(lambda t: float(np.sum(ph.inputs(t) ** 2)), 0, 1.7, epsabs=1e-13)[0]
    assert ph.energy() == pytest.approx(energy, rel=1e-11)
    grid = np.linspace(0, 1.7, 20001)
    assert ph.peak_inputs()[0] == pytest.approx(np.max(np.abs(ph.inputs(grid)[:, 0])), rel=1e-7)
    assert ph.peak_inputs()[1] == 0.0


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"input": 3}, ValueError, "input must be 1 or 2"),
        ({"duration": 0.0}, ValueError, "duration must be positive"),
        ({"duration": -1.0}, ValueError, "duration must be positive"),
        ({"displacement": math.nan}, ValueError, "displacement must be finite"),
        ({"start": math.inf}, ValueError, "start must be finite"),
        ({"displacement": "x"}, TypeError, "displacement must be a real number"),
        ({"profile": object()}, TypeError, "profile must implement"),
    ],
)
def test_bad_phase(kwargs: dict[str, object], exc: type[Exception], match: str) -> None:
    args: dict[str, object] = {"input": 1, "start": 0.0, "duration": 1.0, "displacement": 1.0}
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        cf.Phase(**args)  # type: ignore[arg-type]


def test_polynomial_segment_flow_energy_and_peak() -> None:
    seg = cf.PolynomialSegment(0.0, 2.0, [1.0, -2.0, 0.5], [0.3, 1.0, -4.0, 2.0])
    const = cf.PolynomialSegment.constant(2.0, 1.0, (0.5, -1.0))
    plan = cf.Plan([1, 0.5, -1, 0.2, 0.1, -0.3], [seg, const])
    sim = cf.simulate(plan)
    assert sim.max_deviation is not None and sim.max_deviation < 1e-9
    energy = sum(
        quad(lambda t: float(np.sum(plan.inputs(t) ** 2)), a, b, epsabs=1e-13)[0]
        for a, b in [(0, 2), (2, 3)]
    )
    assert plan.energy() == pytest.approx(energy, rel=1e-11)
    grid = np.linspace(0, 2, 200001)
    np.testing.assert_allclose(
        seg.peak_inputs(), np.max(np.abs(seg.inputs(grid)), axis=0), rtol=1e-8
    )
    again = cf.plan_from_dict(cf.plan_to_dict(plan))
    np.testing.assert_array_equal(again.states(sim.t), plan.states(sim.t))
