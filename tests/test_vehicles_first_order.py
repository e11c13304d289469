"""First-order vehicles (unicycle, kinematic car): maps, dynamics, chart, parameters, drawing."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from chainedform.errors import ChartError
from chainedform.model import ChainedForm
from chainedform.vehicles._base import Sketch
from chainedform.vehicles.car import KinematicCar
from chainedform.vehicles.unicycle import Unicycle

CARS = [KinematicCar(), KinematicCar(wheelbase=0.3, max_steering=1.2, width=0.2)]
VEHICLES = [Unicycle(), Unicycle(radius=0.05), *CARS]
IDS = ["unicycle", "unicycle-small", "car", "car-small-wide-lock"]
# Headings up to 1.4 rad (80 deg, the default max_angle): 1/cos^4 is about 1000 there, the
# largest gain of any map below, so rounding of O(1) numbers stays below 1e-12 (1e3 * 1e-16).
MAX_TH = 1.4
# Round-trip tolerance relative to the largest number involved: a few ulps through
# tan/atan/cos/sqrt, amplified by at most ~1e3 (the gain above).
RT_TOL = 1e-12


def _n_states(vehicle) -> int:
    return len(vehicle.state_names)


def _random_states(vehicle, seed: int, n: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """Random states strictly inside the chart and random inputs."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-3.0, 3.0, (n, _n_states(vehicle)))
    q[:, 2] = rng.uniform(-MAX_TH, MAX_TH, n)
    if isinstance(vehicle, KinematicCar):
        q[:, 3] = rng.uniform(-0.99, 0.99, n) * vehicle.max_steering
    f = rng.uniform(-5.0, 5.0, (n, 2))
    return q, f


def _scale(*arrays: np.ndarray) -> float:
    return max(1.0, *(float(np.max(np.abs(a))) for a in arrays))


seeds = st.integers(0, 2**32 - 1)


# --------------------------------------------------------------------------- maps
@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
@given(seed=seeds)
def test_state_and_input_round_trips(vehicle, seed):
    q, f = _random_states(vehicle, seed)
    z = vehicle.to_chained(q)
    assert z.shape == (64, vehicle.model.n_states)
    assert np.max(np.abs(vehicle.from_chained(z) - q)) <= RT_TOL * _scale(q)
    u = vehicle.inputs_to_chained(q, f)
    assert np.max(np.abs(vehicle.inputs_from_chained(z, u) - f)) <= RT_TOL * _scale(f, u)
    # The other way round: chained states and inputs -> physical -> chained.
    rng = np.random.default_rng(seed + 1)
    u2 = rng.uniform(-5.0, 5.0, (64, 2))
    q2 = vehicle.from_chained(z)
    f2 = vehicle.inputs_from_chained(z, u2)
    assert np.max(np.abs(vehicle.to_chained(q2) - z)) <= RT_TOL * _scale(z)
    u2_back = vehicle.inputs_to_chained(q2, f2)
    assert np.max(np.abs(u2_back - u2)) <= RT_TOL * _scale(u2, f2, _drift(vehicle, q2, f2))


def _drift(vehicle, q: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The car's steering-free term of u2, ``3 v sin(th) tan^2(phi) / (L^2 cos^4 th)``.

    ``u2 -> omega -> u2`` subtracts and adds it back, so rounding there is relative to it
    (up to ~1e6 for a 0.3 m wheelbase at 80 deg heading and 69 deg steering).
    """
    if not isinstance(vehicle, KinematicCar):
        return np.zeros(1)
    th, phi = q[..., 2], q[..., 3]
    return 3 * f[..., 0] * np.sin(th) * np.tan(phi) ** 2 / (vehicle.wheelbase**2 * np.cos(th) ** 4)


@given(z=st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3))
def test_unicycle_from_chained_is_defined_everywhere(z):
    v = Unicycle()
    q = v.from_chained(z)
    assert abs(q[2]) < 0.5 * math.pi
    # tan(atan(x)) near the chart edge: an ulp of th is amplified by 1 + x^2, a relative
    # error of about x * 2e-16 <= 2e-13 for |x| <= 1e3.
    np.testing.assert_allclose(v.to_chained(q), z, rtol=1e-12, atol=1e-12)


@given(
    x=st.floats(-100, 100),
    y=st.floats(-100, 100),
    th=st.floats(-MAX_TH, MAX_TH),
    frac=st.floats(-0.999, 0.999),
    v=st.floats(-10, 10),
    omega=st.floats(-10, 10),
)
def test_car_single_state_round_trips(x, y, th, frac, v, omega):
    car = KinematicCar()
    q = np.array([x, y, th, frac * car.max_steering])
    z = car.to_chained(q)
    assert z.shape == (4,)
    # Positions up to 100 m: absolute error is a few ulps of 100.
    np.testing.assert_allclose(car.from_chained(z), q, rtol=RT_TOL, atol=1e-13)
    f = np.array([v, omega])
    u = car.inputs_to_chained(q, f)
    np.testing.assert_allclose(car.inputs_from_chained(z, u), f, rtol=0, atol=RT_TOL * _scale(u))


def test_maps_match_the_formulas():
    uni = Unicycle()
    th = 0.3
    np.testing.assert_allclose(uni.to_chained([1.0, 2.0, th]), [1.0, math.tan(th), 2.0])
    np.testing.assert_allclose(
        uni.inputs_to_chained([1.0, 2.0, th], [2.0, 0.5]),
        [2.0 * math.cos(th), 0.5 / math.cos(th) ** 2],
    )
    np.testing.assert_allclose(
        uni.dynamics([0, 0, th], [2.0, 0.5]), [2 * 0.9553365, 2 * 0.2955202, 0.5], rtol=1e-7
    )

    car = KinematicCar(wheelbase=2.0)
    th, phi, v, om = 0.4, -0.2, 1.5, 0.3
    c = math.cos(th)
    np.testing.assert_allclose(
        car.to_chained([1.0, 2.0, th, phi]),
        [1.0, math.tan(phi) / (2.0 * c**3), math.tan(th), 2.0],
    )
    u2 = om / (2.0 * c**3 * math.cos(phi) ** 2) + 3 * v * math.sin(th) * math.tan(phi) ** 2 / (
        4.0 * c**4
    )
    np.testing.assert_allclose(
        car.inputs_to_chained([1.0, 2.0, th, phi], [v, om]), [v * c, u2], rtol=1e-14
    )
    np.testing.assert_allclose(
        car.dynamics([0, 0, th, phi], [v, om]),
        [v * c, v * math.sin(th), v * math.tan(phi) / 2.0, om],
        rtol=1e-14,
    )
    assert car.steering_angle(car.to_chained([1.0, 2.0, th, phi])) == pytest.approx(phi, abs=1e-15)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_maps_are_vectorised_and_broadcast(vehicle):
    n = _n_states(vehicle)
    q, f = _random_states(vehicle, 5, 10)
    q = q.reshape(2, 5, n)
    z = vehicle.to_chained(q)
    assert z.shape == (2, 5, n)
    assert vehicle.from_chained(z).shape == (2, 5, n)
    assert vehicle.dynamics(q, f[0]).shape == (2, 5, n)
    u = vehicle.inputs_to_chained(q, f[0])  # one input for every state
    assert u.shape == (2, 5, 2)
    np.testing.assert_allclose(u[1, 3], vehicle.inputs_to_chained(q[1, 3], f[0]), rtol=1e-15)
    assert vehicle.inputs_from_chained(z, u).shape == (2, 5, 2)
    assert vehicle.trace_point(q).shape == (2, 5, 2)


# ------------------------------------------------------------------- dynamics
@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
@given(seed=seeds)
def test_chained_dynamics_reproduced_from_physical(vehicle, seed):
    """Complex-step derivative of the state map along the physical flow equals model.rhs.

    ``d/dt to_chained(q(t)) = J(q) dynamics(q, f)`` by complex step (exact to rounding,
    independent of the hand-written input formulas), compared with the chained
    right-hand side under the mapped inputs ``u = inputs_to_chained(q, f)``.
    """
    q, f = _random_states(vehicle, seed)
    q_dot = vehicle.dynamics(q, f)
    h = 1e-30
    jvp = np.imag(vehicle._to_chained(q + 1j * h * q_dot)) / h
    z, u = vehicle.to_chained(q), vehicle.inputs_to_chained(q, f)
    expected = vehicle.model.rhs(z, u)
    # Rounding only; values up to ~1e4 near 80 deg (1/cos^4 gains), so relative 1e-12.
    assert np.max(np.abs(jvp - expected)) <= 1e-12 * _scale(expected)
    assert np.max(np.abs(vehicle.chained_velocities(q, q_dot) - jvp)) <= 1e-12 * _scale(jvp)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_finite_differences_of_the_public_map(vehicle):
    """Central differences of ``to_chained`` along the flow (no complex arithmetic)."""
    q, f = _random_states(vehicle, 3, 32)
    q[:, 2] *= 0.5  # keep away from the chart edge so the stencil stays inside
    if isinstance(vehicle, KinematicCar):
        q[:, 3] *= 0.5
    q_dot = vehicle.dynamics(q, f)
    h = 1e-5
    fd = (vehicle.to_chained(q + h * q_dot) - vehicle.to_chained(q - h * q_dot)) / (2 * h)
    expected = vehicle.model.rhs(vehicle.to_chained(q), vehicle.inputs_to_chained(q, f))
    # Truncation error h^2 |z'''| / 6 with |z'''| up to ~1e2 here: about 2e-9; rounding 1e-11.
    assert np.max(np.abs(fd - expected)) <= 1e-7 * _scale(expected)


def _chained_inputs(t: float) -> np.ndarray:
    return np.array([1.0 + 0.5 * math.cos(t), 0.3 * math.sin(2.0 * t) - 0.1])


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_physical_simulation_matches_the_chained_model(vehicle):
    """solve_ivp of the physical dynamics under inputs_from_chained equals the chained flow."""
    model = vehicle.model
    n = model.n_states
    z0 = np.zeros(n)
    z0[: n - 1] = np.linspace(0.2, -0.3, n - 1)
    if isinstance(vehicle, KinematicCar):
        z0[1] = 0.02  # small curvature: phi stays well inside the steering limit
    t_eval = np.linspace(0.0, 3.0, 31)
    opts = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-13, "t_eval": t_eval}
    scale_u = 0.1 if isinstance(vehicle, KinematicCar) else 1.0

    def u_of(t: float) -> np.ndarray:
        u = _chained_inputs(t)
        u[1] *= scale_u
        return u

    chained = solve_ivp(lambda t, z: model.rhs(z, u_of(t)), (0.0, 3.0), z0, **opts)
    physical = solve_ivp(
        lambda t, q: vehicle.dynamics(
            q, vehicle.inputs_from_chained(vehicle._to_chained(q), u_of(t))
        ),
        (0.0, 3.0),
        vehicle.from_chained(z0),
        **opts,
    )
    assert chained.success and physical.success
    q_exact = vehicle.from_chained(chained.y.T)
    assert np.all(vehicle.in_chart(q_exact))
    assert np.max(np.abs(q_exact[:, 2])) > 0.1  # the heading really turns
    # Two independent integrations at rtol 1e-12 over 3 s of O(1) states: agree to ~1e-10.
    assert np.max(np.abs(physical.y.T - q_exact)) <= 1e-9

    # And the other way: physical inputs given, chained inputs from inputs_to_chained.
    def f_of(t: float) -> np.ndarray:
        return np.array([1.2 + 0.3 * math.sin(t), 0.2 * scale_u * math.cos(1.5 * t)])

    q0 = vehicle.from_chained(z0)
    physical = solve_ivp(lambda t, q: vehicle.dynamics(q, f_of(t)), (0.0, 3.0), q0, **opts)
    chained = solve_ivp(
        lambda t, z: model.rhs(z, vehicle.inputs_to_chained(vehicle.from_chained(z), f_of(t))),
        (0.0, 3.0),
        vehicle.to_chained(q0),
        **opts,
    )
    assert chained.success and physical.success
    assert np.max(np.abs(vehicle.to_chained(physical.y.T) - chained.y.T)) <= 1e-9


# ---------------------------------------------------------------------- chart
@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
@pytest.mark.parametrize("th", [0.5 * math.pi, -0.5 * math.pi, math.radians(100.0), 4.0])
def test_heading_outside_the_chart_is_refused(vehicle, th):
    q = np.zeros(_n_states(vehicle))
    q[2] = th
    with pytest.raises(ChartError, match=r"^q: heading th = .* outside the chart"):
        vehicle.to_chained(q)
    with pytest.raises(ChartError, match=r"^q: heading"):
        vehicle.inputs_to_chained(q, np.zeros(2))
    with pytest.raises(ChartError, match=r"^start: heading"):
        vehicle.check_state(np.stack([np.zeros_like(q), q]), "start")
    assert not vehicle.in_chart(q)
    q[2] = math.nextafter(0.5 * math.pi, 0.0)  # just inside: accepted
    assert np.all(np.isfinite(vehicle.to_chained(q)))


@pytest.mark.parametrize("car", CARS, ids=["car", "car-small-wide-lock"])
@pytest.mark.parametrize("frac", [1.0, -1.0, 1.5])
def test_steering_at_or_beyond_its_limit_is_refused(car, frac):
    q = np.array([0.0, 0.0, 0.2, frac * car.max_steering])
    with pytest.raises(ChartError, match=r"^q: steering angle phi = .* max_steering"):
        car.to_chained(q)
    with pytest.raises(ChartError, match=r"^goal: steering angle"):
        car.check_state(q, "goal")
    with pytest.raises(ChartError, match=r"^q: steering"):
        car.inputs_to_chained(q, [1.0, 0.0])
    assert not car.in_chart(q)
    q[3] = math.nextafter(car.max_steering, 0.0) * math.copysign(1.0, frac)
    assert car.in_chart(q)
    assert np.all(np.isfinite(car.to_chained(q)))


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_bad_shapes_and_values_are_refused(vehicle):
    n = _n_states(vehicle)
    with pytest.raises(ValueError, match=rf"q must have shape \(\.\.\., {n}\)"):
        vehicle.to_chained(np.zeros(n + 1))
    with pytest.raises(ValueError, match=rf"z must have shape \(\.\.\., {n}\)"):
        vehicle.from_chained(np.zeros(6))
    with pytest.raises(ValueError, match=r"f must have shape \(\.\.\., 2\)"):
        vehicle.inputs_to_chained(np.zeros(n), np.zeros(3))
    with pytest.raises(ValueError, match=r"u must have shape \(\.\.\., 2\)"):
        vehicle.inputs_from_chained(np.zeros(n), 1.0)
    with pytest.raises(ValueError, match="q must contain only finite"):
        vehicle.to_chained(np.full(n, math.nan))
    with pytest.raises(TypeError, match="z must be an array of real numbers"):
        vehicle.from_chained(["a"] * n)


# ----------------------------------------------------------------- parameters
@pytest.mark.parametrize(
    ("factory", "kwargs", "error", "match"),
    [
        (Unicycle, {"radius": 0.0}, ValueError, r"Unicycle\.radius must be positive"),
        (Unicycle, {"radius": math.inf}, ValueError, r"Unicycle\.radius must be finite"),
        (Unicycle, {"radius": "big"}, TypeError, r"Unicycle\.radius must be a real number"),
        (KinematicCar, {"wheelbase": -2.5}, ValueError, r"KinematicCar\.wheelbase must be pos"),
        (KinematicCar, {"wheelbase": math.nan}, ValueError, r"KinematicCar\.wheelbase must be fin"),
        (KinematicCar, {"wheelbase": True}, TypeError, r"KinematicCar\.wheelbase must be a real"),
        (KinematicCar, {"max_steering": 0.0}, ValueError, r"KinematicCar\.max_steering must lie"),
        (KinematicCar, {"max_steering": -0.3}, ValueError, r"KinematicCar\.max_steering must lie"),
        (KinematicCar, {"max_steering": 0.5 * math.pi}, ValueError, r"max_steering must lie"),
        (KinematicCar, {"max_steering": 34.0}, ValueError, r"max_steering .* in radians"),
        (KinematicCar, {"max_steering": None}, TypeError, r"KinematicCar\.max_steering must be"),
        (KinematicCar, {"width": 0.0}, ValueError, r"KinematicCar\.width must be positive"),
    ],
)
def test_non_physical_parameters_are_refused(factory, kwargs, error, match):
    with pytest.raises(error, match=match):
        factory(**kwargs)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_parameters_model_and_metadata(vehicle):
    assert type(vehicle)(**vehicle.params()) == vehicle
    assert all(isinstance(v, float) for v in vehicle.params().values())
    with pytest.raises(dataclasses.FrozenInstanceError):
        vehicle.radius = 1.0  # type: ignore[misc]
    order, length = (1, 3) if isinstance(vehicle, Unicycle) else (1, 4)
    assert vehicle.model == ChainedForm(order, length)
    assert len(vehicle.state_names) == len(vehicle.state_units) == _n_states(vehicle)
    assert vehicle.state_names[:3] == ("x", "y", "th")
    assert len(vehicle.input_names) == len(vehicle.input_units) == 2
    assert vehicle.kind == ("unicycle" if isinstance(vehicle, Unicycle) else "car")
    assert vehicle.size > 0
    # The heading coordinate is where the class says it is.
    q, _ = _random_states(vehicle, 1, 8)
    z = vehicle.to_chained(q)
    np.testing.assert_allclose(z[:, vehicle.heading_index], vehicle.chart_sign * np.tan(q[:, 2]))


# -------------------------------------------------------------------- drawing
@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_sketch(vehicle):
    q, _ = _random_states(vehicle, 2, 1)
    sketch = vehicle.sketch(q[0])
    assert isinstance(sketch, Sketch)
    for part in (*sketch.bodies, *sketch.lines, sketch.points):
        assert part.ndim == 2 and part.shape[1] == 2 and np.all(np.isfinite(part))
    assert {g.input for g in sketch.glyphs} == {0, 1}
    for g in sketch.glyphs:
        assert np.linalg.norm(g.direction) == pytest.approx(1.0)
    box = sketch.extent()
    x, y = vehicle.trace_point(q[0])
    assert box[0] <= x <= box[1] and box[2] <= y <= box[3]
    assert box[1] - box[0] <= 3.0 * vehicle.size + 2.0 * getattr(vehicle, "width", 0.0)


def test_unicycle_nose_points_along_the_heading():
    v = Unicycle(radius=0.5)
    th = 0.7
    sketch = v.sketch([1.0, -1.0, th])
    tip = sketch.bodies[1][0]
    np.testing.assert_allclose(tip, [1.0 + 0.5 * math.cos(th), -1.0 + 0.5 * math.sin(th)])


def test_car_front_wheels_turn_by_the_steering_angle():
    car = KinematicCar()
    th, phi = 0.3, -0.4
    sketch = car.sketch([0.0, 0.0, th, phi])
    _hull, rear_r, rear_l, front_r, front_l = sketch.bodies
    for tyre, angle in ((rear_r, th), (rear_l, th), (front_r, th + phi), (front_l, th + phi)):
        edge = tyre[1] - tyre[0]
        assert math.atan2(edge[1], edge[0]) == pytest.approx(angle, abs=1e-12)
    # Front wheels sit one wheelbase ahead of the rear axle along the heading.
    front_centre = 0.5 * (front_r.mean(axis=0) + front_l.mean(axis=0))
    np.testing.assert_allclose(front_centre, car.wheelbase * np.array([math.cos(th), math.sin(th)]))
    assert sketch.glyphs[1].rotary
