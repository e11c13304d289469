"""Exact evaluation on every chained form: the quasi-polynomial engine against solve_ivp.

Every segment kind (rest-to-rest phases with each profile, polynomial, harmonic and
Fourier segments) is flowed exactly on chains of order 1..3 and length 3..6 from
random (moving) states, and compared with an independent integration of the
model's right-hand side under the segment's input law.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainedform as cf
from chainedform import _quasipoly as qp

MODELS = [cf.ChainedForm(k, n) for k in (1, 2, 3) for n in (3, 4, 5, 6)]
#: Integration at rtol 1e-12 against the closed form; long chains multiply the state
#: magnitudes (xi_n is of degree ~n in the amplitudes), so the check is relative to the
#: largest state magnitude seen on the segment.
SIM_RTOL = 1e-9


def _segments(model: cf.ChainedForm, rng: np.random.Generator) -> list[cf.Segment]:
    k = model.order
    out: list[cf.Segment] = []
    for name in ("sinusoid", "min_energy", "bang_bang"):
        profile = cf.get_profile(name)
        if profile.supports(k):
            out.append(cf.Phase(1, 0.0, rng.uniform(0.5, 2.0), rng.normal(), profile, order=k))
            out.append(cf.Phase(2, 0.0, rng.uniform(0.5, 2.0), rng.normal(), profile, order=k))
    out.append(
        cf.PolynomialSegment(0.0, rng.uniform(0.5, 2.0), rng.normal(size=3), rng.normal(size=4))
    )
    out.append(cf.HarmonicSegment(0.0, rng.uniform(0.5, 2.0), rng.normal(), rng.normal()))
    out.append(
        cf.FourierSegment(
            0.0,
            rng.uniform(0.5, 2.0),
            rng.normal(size=3),
            rng.normal(size=3),
            rng.normal(size=2),
            rng.normal(size=4),
        )
    )
    return out


def _check_against_integration(seg: cf.Segment, model: cf.ChainedForm, z0: np.ndarray) -> None:
    plan = cf.Plan(z0, (seg,), model=model)
    result = cf.simulate(plan, rtol=1e-12, atol=1e-13)
    magnitude = max(1.0, float(np.max(np.abs(result.states))))
    assert result.max_deviation is not None
    assert result.max_deviation <= SIM_RTOL * magnitude, (seg, model, result.max_deviation)


@pytest.mark.parametrize("model", MODELS, ids=str)
def test_every_segment_kind_flows_exactly_on_every_model(model: cf.ChainedForm) -> None:
    rng = np.random.default_rng(model.order * 100 + model.length)
    for seg in _segments(model, rng):
        z0 = rng.normal(size=model.n_states) * 0.5
        _check_against_integration(seg, model, z0)


@settings(max_examples=25, deadline=None)
@given(
    order=st.integers(1, 3),
    length=st.integers(3, 6),
    seed=st.integers(0, 2**32 - 1),
)
def test_random_multi_segment_plans_match_integration(order: int, length: int, seed: int) -> None:
    model = cf.ChainedForm(order, length)
    rng = np.random.default_rng(seed)
    segs = _segments(model, rng)
    picks = rng.choice(len(segs), size=3, replace=False)
    chained, t = [], 0.0
    for i in picks:
        seg = segs[int(i)]
        moved = seg.shifted(t) if hasattr(seg, "shifted") else seg
        chained.append(moved)
        t += seg.duration
    plan = cf.Plan(rng.normal(size=model.n_states) * 0.5, tuple(chained), model=model)
    result = cf.simulate(plan, rtol=1e-12, atol=1e-13)
    magnitude = max(1.0, float(np.max(np.abs(result.states))))
    assert result.max_deviation is not None and result.max_deviation <= SIM_RTOL * magnitude
    np.testing.assert_allclose(
        plan.states(plan.t_end), plan.final_state, rtol=0, atol=1e-12 * magnitude
    )


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("name", ["sinusoid", "min_energy", "bang_bang"])
def test_profile_coefficients_match_the_reference_table(order: int, name: str) -> None:
    # Energy c D^2/T^(2k-1) and peak c |D|/T^k of one phase (the reference table of profiles).
    table = {
        "sinusoid": ((1.5, 2.0), (2 * math.pi**2, 2 * math.pi), (8 * math.pi**4, 4 * math.pi**2)),
        "min_energy": ((1.0, 1.0), (12.0, 6.0), (720.0, 60.0)),
        "bang_bang": ((1.0, 1.0), (16.0, 4.0), (1024.0, 32.0)),
    }
    profile = cf.get_profile(name)
    energy, peak = table[name][order - 1]
    assert profile.energy_coefficient_at(order) == pytest.approx(energy, rel=1e-12)
    assert profile.peak_coefficient_at(order) == pytest.approx(peak, rel=1e-12)
    s = np.linspace(0.0, 1.0, 20_001)
    assert profile.derivative(s, order, order=order).__abs__().max() == pytest.approx(
        peak, rel=1e-6
    )
    for d in range(1, order):  # the first k-1 derivatives rest at both ends
        np.testing.assert_allclose(
            profile.derivative(np.array([0.0, 1.0]), d, order=order), 0, atol=1e-12
        )
    np.testing.assert_allclose(
        profile.derivative(np.array([0.0, 1.0]), 0, order=order), [0, 1], atol=1e-14
    )


def test_phase_energy_and_peaks_are_exact_on_higher_orders() -> None:
    for order in (1, 2, 3):
        phase = cf.Phase(1, 0.0, 1.7, -0.8, cf.MinimumEnergy(), order=order)
        t = np.linspace(0.0, 1.7, 200_001)
        u = phase.inputs(t)[:, 0]
        assert phase.energy() == pytest.approx(np.trapezoid(u * u, t), rel=1e-8)
        assert phase.peak_inputs()[0] == pytest.approx(np.abs(u).max(), rel=1e-9)


def test_sinusoid_refuses_orders_it_does_not_rest_at() -> None:
    with pytest.raises(ValueError, match="min_energy"):
        cf.Phase(1, 0.0, 1.0, 1.0, cf.Sinusoid(), order=4)
    cf.Phase(1, 0.0, 1.0, 1.0, cf.MinimumEnergy(), order=5)  # exists for every order


def test_plan_refuses_phases_of_another_order() -> None:
    with pytest.raises(ValueError, match="order=1"):
        cf.Plan(np.zeros(3), (cf.Phase(1, 0.0, 1.0, 1.0),), model=cf.ChainedForm(1, 3))


def test_quasipolynomial_peak_of_a_trigonometric_sum_is_exact() -> None:
    c = np.zeros((1, 5), dtype=complex)
    c[0, 3], c[0, 1] = 0.5 * (1.3 - 0.7j), 0.5 * (1.3 + 0.7j)  # 1.3 cos + 0.7 sin
    c[0, 4], c[0, 0] = 0.5 * 0.4, 0.5 * 0.4  # + 0.4 cos(2 t)
    x = np.linspace(0, 1, 400_001)
    sampled = np.abs(qp.evaluate(c, 2 * math.pi, x)).max()
    assert qp.abs_max(c, 2 * math.pi) == pytest.approx(sampled, rel=1e-10)


# ----------------------------------------------------------------------------- files
@pytest.mark.parametrize("model", [cf.ChainedForm(1, 4), cf.ChainedForm(3, 3)], ids=str)
def test_plan_files_record_the_model_and_round_trip(model: cf.ChainedForm, tmp_path) -> None:  # type: ignore[no-untyped-def]
    seg = cf.Phase(2, 0.0, 1.0, 0.3, cf.MinimumEnergy(), order=model.order)
    goal = {"goal": [0.0] * model.n_states}
    plan = cf.Plan(np.arange(model.n_states) * 0.1, (seg,), model=model, meta=goal)
    path = cf.save_plan(plan, tmp_path / "p.json")
    data = json.loads(path.read_text())
    assert data["model"] == {"order": model.order, "length": model.length}
    back = cf.load_plan(path)
    assert back.model == model
    np.testing.assert_array_equal(back.final_state, plan.final_state)
    cf.write_csv(plan, tmp_path / "p.csv", n=5)
    header = (tmp_path / "p.csv").read_text().splitlines()[0].split(",")
    assert header == ["t", *(f"z{i + 1}" for i in range(model.n_states)), "u1", "u2"]


def test_paper_files_have_no_model_key_and_read_as_before() -> None:
    data = cf.plan_to_dict(cf.plan([3, 0.5, 1], [0, 0, 0]))
    assert "model" not in data and data["version"] == 1
    assert cf.plan_from_dict(data).model == cf.SECOND_ORDER


@pytest.mark.parametrize(
    ("entry", "match"),
    [
        ({"order": 0, "length": 3}, "order must be an integer >= 1"),
        ({"order": 1, "length": 2}, "length must be an integer >= 3"),
        ({"order": 1.5, "length": 3}, "order must be an integer"),
        ({"order": 1}, "exactly the keys"),
        ([1, 3], "exactly the keys"),
        ({"order": True, "length": 3}, "order must be an integer"),
    ],
)
def test_malformed_model_keys_are_refused(entry: object, match: str) -> None:
    data = cf.plan_to_dict(cf.plan([3, 0.5, 1], [0, 0, 0]))
    data["model"] = entry
    with pytest.raises(cf.PlanFormatError, match=match):
        cf.plan_from_dict(data)


def test_a_file_whose_start_does_not_fit_its_model_is_refused() -> None:
    data = cf.plan_to_dict(cf.plan([3, 0.5, 1], [0, 0, 0]))
    data["model"] = {"order": 1, "length": 4}
    with pytest.raises(cf.PlanFormatError, match=r"shape \(4,\)"):
        cf.plan_from_dict(data)


# ----------------------------------------------------------------------- bad input
def test_models_validate_order_and_length() -> None:
    with pytest.raises(ValueError, match="order must be an integer >= 1"):
        cf.ChainedForm(0, 3)
    with pytest.raises(ValueError, match="length must be an integer >= 3"):
        cf.ChainedForm(1, 2)
    with pytest.raises(TypeError, match="order must be an integer"):
        cf.ChainedForm(True, 3)  # type: ignore[arg-type]


def test_wrong_state_length_says_what_the_model_needs() -> None:
    car = cf.ChainedForm(1, 4)
    with pytest.raises(ValueError, match=r"start must have shape \(\.\.\., 4\)"):
        cf.plan([0, 0, 0], [1, 1, 1, 1], model=car, method="murray_sastry")
    third = cf.ChainedForm(3, 3)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\) \(positions\) or \(\.\.\., 9\)"):
        cf.plan(np.zeros(6), np.zeros(3), model=third, method="min_energy")


def test_model_must_be_a_chained_form() -> None:
    with pytest.raises(TypeError, match=r"model must be a chainedform\.ChainedForm"):
        cf.plan([0, 0, 0], [1, 1, 1], model=(1, 3))  # type: ignore[arg-type]
