"""Rest-to-rest profiles: exact shapes, coefficients, bounds, and every consumer of a plan."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

import chainedform as cf
from chainedform.profiles import BangBang, MinimumEnergy, Sinusoid

PROFILES = [Sinusoid(), MinimumEnergy(), BangBang()]
IDS = [p.name for p in PROFILES]


def _kinks(profile: cf.Profile) -> list[float]:
    return [float(s) for s in getattr(profile, "discontinuities", ())]


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
def test_rest_to_rest_shape(profile: cf.Profile) -> None:
    ends = np.array([0.0, 1.0])
    np.testing.assert_allclose(profile.position(ends), [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(profile.velocity(ends), [0.0, 0.0], atol=1e-15)
    # Monotone (p' >= 0): a u2 phase never overshoots its levels, so bounds on xi2 hold.
    s = np.linspace(0.0, 1.0, 2001)
    assert np.all(profile.velocity(s) >= -1e-15)


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
def test_derivatives_and_antiderivative(profile: cf.Profile) -> None:
    # p' and p'' against quadrature of the next derivative (exact up to quad's 1e-12).
    pts = _kinks(profile)
    for s in (0.13, 0.37, 0.5, 0.71, 0.96):
        p_from_v = quad(lambda r: float(profile.velocity(r)), 0.0, s, points=pts, epsabs=1e-13)[0]
        v_from_a = quad(lambda r: float(profile.acceleration(r)), 0.0, s, points=pts)[0]
        int_p = quad(lambda r: float(profile.position(r)), 0.0, s, points=pts, epsabs=1e-13)[0]
        assert float(profile.position(s)) == pytest.approx(p_from_v, abs=1e-12)
        assert float(profile.velocity(s)) == pytest.approx(v_from_a, abs=1e-11)
        assert float(profile.integral(s)) == pytest.approx(int_p, abs=1e-12)


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
def test_energy_and_peak_coefficients(profile: cf.Profile) -> None:
    pts = _kinks(profile)
    energy = quad(lambda r: float(profile.acceleration(r)) ** 2, 0.0, 1.0, points=pts)[0]
    assert profile.energy_coefficient == pytest.approx(energy, rel=1e-12)
    s = np.linspace(0.0, 1.0, 100_001)
    # Dense sampling reaches the peak to O(h^2) for the sinusoid, exactly for the others.
    assert profile.peak_coefficient == pytest.approx(
        np.max(np.abs(profile.acceleration(s))), rel=1e-9
    )


def test_known_coefficients() -> None:
    assert (MinimumEnergy().energy_coefficient, MinimumEnergy().peak_coefficient) == (12.0, 6.0)
    assert (BangBang().energy_coefficient, BangBang().peak_coefficient) == (16.0, 4.0)
    assert Sinusoid().energy_coefficient == pytest.approx(2 * math.pi**2, rel=1e-15)
    # The minimum-energy profile is the least-energy rest-to-rest motion: lowest coefficient.
    assert MinimumEnergy().energy_coefficient < min(p.energy_coefficient for p in PROFILES[::2])
    # The bang-bang profile is time-optimal under a bound: lowest peak coefficient.
    assert BangBang().peak_coefficient < min(p.peak_coefficient for p in PROFILES[:2])


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
@pytest.mark.parametrize(("disp", "bound"), [(1.0, 1.0), (-2.5, 0.3), (0.04, 7.0)])
def test_min_duration_meets_the_bound(profile: cf.Profile, disp: float, bound: float) -> None:
    t_min = cf.min_duration(profile, disp, bound)
    phase = cf.Phase(2, 0.0, t_min, disp, profile)
    assert phase.peak_inputs()[1] == pytest.approx(bound, rel=1e-12)
    tau = np.linspace(0.0, t_min, 20_001)
    assert np.max(np.abs(phase.inputs(tau)[:, 1])) <= bound * (1 + 1e-12)
    # Any shorter phase violates the bound.
    shorter = cf.Phase(2, 0.0, 0.999 * t_min, disp, profile)
    assert shorter.peak_inputs()[1] > bound
    if profile.name == "bang_bang":
        assert t_min == pytest.approx(2.0 * math.sqrt(abs(disp) / bound), rel=1e-15)


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
def test_phases_match_integration_from_moving_states(profile: cf.Profile) -> None:
    z0 = np.array([0.3, -0.7, 1.1, 0.4, -0.25, 0.6])
    segs = [
        cf.Phase(1, 0.0, 0.8, 1.7, profile),
        cf.Phase(2, 0.8, 1.3, -0.9, profile),
        cf.Phase(1, 2.1, 0.6, -2.2, profile),
    ]
    plan = cf.Plan(z0, segs)
    result = cf.simulate(plan)
    # Integration at rtol 1e-11 with restarts at every switch and kink: agreement to 1e-8.
    assert result.max_deviation is not None and result.max_deviation < 1e-8
    exact_energy = sum(profile.energy_coefficient * s.displacement**2 / s.duration**3 for s in segs)
    assert plan.energy() == pytest.approx(exact_energy, rel=1e-14)
    t = plan.time_grid(20_001)
    sampled = np.max(np.abs(plan.inputs(t)), axis=0)
    np.testing.assert_allclose(sampled, plan.peak_inputs(), rtol=1e-6)


def test_bang_bang_exposes_its_switch_to_the_simulator() -> None:
    phase = cf.Phase(1, 0.0, 2.0, 1.0, BangBang())
    assert phase.input_discontinuities() == (1.0,)
    u = phase.inputs(np.array([0.999, 1.0]))[:, 0]
    assert u[0] == pytest.approx(1.0) and u[1] == pytest.approx(-1.0)  # right-continuous


@pytest.mark.parametrize("name", ["sinusoid", "min_energy", "bang_bang"])
def test_plans_files_csv_and_plots_handle_every_profile(name: str, tmp_path) -> None:  # type: ignore[no-untyped-def]
    plan = cf.plan(
        (1.0, -0.4, 2.0), (-1.0, 0.6, 0.5), sequence="two_level", total_duration=3.0, profile=name
    )
    path = cf.save_plan(plan, tmp_path / "p.json")
    data = json.loads(path.read_text())
    assert {ph["profile"] for ph in data["phases"]} == {name}
    back = cf.load_plan(path)
    t = plan.time_grid(301)
    np.testing.assert_array_equal(back.states(t), plan.states(t))
    assert back.meta == plan.meta
    csv = cf.write_csv(plan, tmp_path / "p.csv", n=101)
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, 1:7], plan.states(table[:, 0]), rtol=0, atol=1e-15)
    art = cf.plot_time_series(plan)
    assert len(art["lines"]) == 8
    import matplotlib.pyplot as plt

    plt.close(art["figure"])


def test_profile_registry() -> None:
    assert {"sinusoid", "min_energy", "bang_bang"} <= set(cf.available_profiles())
    assert isinstance(cf.get_profile({"name": "bang_bang"}), BangBang)
    with pytest.raises(ValueError, match="bad parameters for profile 'min_energy'"):
        cf.get_profile({"name": "min_energy", "order": 3})
    with pytest.raises(ValueError, match="unknown profile 'cubicle'"):
        cf.get_profile("cubicle")
    assert MinimumEnergy().amplitude(2.0) == 12.0 and BangBang().amplitude(-1.0) == -4.0
