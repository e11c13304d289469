"""First-order vehicles end to end: trajectories, limits, re-simulation, files, pictures.

Plans are built by hand from first-order phases (a ``u2`` phase moves ``xi2`` with
``u1 = 0``; a ``u1`` phase moves ``xi1`` with ``xi2`` held), so these tests do not
depend on a planner; the planner tests at the end are skipped while no registered
method plans for the vehicle's chained form.
"""

from __future__ import annotations

import json
import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image
from scipy.optimize import brentq

from chainedform import ChainedForm, Phase, Plan, Sinusoid
from chainedform.errors import ChartError
from chainedform.planners import _registry, methods_supporting
from chainedform.vehicles import (
    KinematicCar,
    Unicycle,
    VehicleTrajectory,
    animate,
    draw_vehicle,
    load_trajectory,
    plan_vehicle,
    plot_vehicle_inputs,
    simulate_vehicle,
)
from chainedform.vehicles.planning import default_method

UNI_MODEL, CAR_MODEL = ChainedForm(1, 3), ChainedForm(1, 4)
# A car whose steering is never the binding limit (phi = atan(L xi2 cos^3 th) stays small).
TOY_CAR = KinematicCar(wheelbase=0.05, max_steering=1.5, width=0.03)


def _sideways(model: ChainedForm, start: np.ndarray, c: float, d: float) -> Plan:
    """Turn (``xi2`` to ``start[1] + c``), drive ``xi1`` by ``d``, turn back, drive back."""
    segs = (
        Phase(2, 0.0, 1.0, c, order=1),
        Phase(1, 1.0, 1.5, d, order=1),
        Phase(2, 2.5, 1.0, -c, order=1),
        Phase(1, 3.5, 1.5, -d, order=1),
    )
    return Plan(np.asarray(start, dtype=float), segs, model=model)


def _p(s: float) -> float:
    """The first-order sinusoid profile ``s - sin(2 pi s) / (2 pi)`` (0 to 1, monotone)."""
    return float(Sinusoid().derivative(np.array([s]), 0, order=1)[0])


# ------------------------------------------------------------ exact trajectories
@pytest.mark.parametrize(
    ("vehicle", "model"), [(Unicycle(), UNI_MODEL), (KinematicCar(), CAR_MODEL)], ids=["uni", "car"]
)
@settings(max_examples=5, deadline=None)
@given(
    c=st.floats(-0.15, 0.15).filter(lambda v: abs(v) > 1e-3),
    d=st.floats(-2.0, 2.0).filter(lambda v: abs(v) > 1e-3),
    x0=st.floats(-3.0, 3.0),
)
def test_physical_resimulation_matches_the_exact_trajectory(vehicle, model, c, d, x0):
    start = np.zeros(model.n_states)
    start[0] = x0
    traj = VehicleTrajectory(vehicle, _sideways(model, start, c, d))
    sim = simulate_vehicle(traj)
    # Open loop on the vehicle's own kinematics at rtol 1e-12 over 5 s of O(1) poses: the
    # exact maps leave integrator error only (measured ~1e-12); 1e-9 leaves margin.
    assert sim.final_error <= 1e-9 and sim.max_deviation <= 1e-9
    assert sim.velocity_error == 0.0  # a first-order state holds no velocities
    np.testing.assert_allclose(traj.final_state, vehicle.from_chained(traj.plan.final_state))
    # The u1 phase at level c moves y by c d (unicycle: xi3 = y; car: xi3 = tan th, then y).
    if vehicle.kind == "unicycle":
        assert traj.final_state[1] == pytest.approx(c * d, abs=1e-12)


def test_car_pose_with_steering_angle_round_trips():
    car = KinematicCar()
    pose = np.array([1.0, -0.5, 0.2, 0.3])
    z = car.to_chained(pose)
    traj = VehicleTrajectory(car, Plan(z, (Phase(1, 0.0, 2.0, 1.0, order=1),), model=CAR_MODEL))
    np.testing.assert_allclose(traj.states(0.0), pose, atol=1e-15)
    # In a u1 phase the curvature xi2 is held, and the steering angle follows the heading:
    # tan(phi) = L xi2 cos^3 th.
    q = traj.states(np.linspace(0.0, 2.0, 9))
    np.testing.assert_allclose(
        np.tan(q[:, 3]), car.wheelbase * z[1] * np.cos(q[:, 2]) ** 3, rtol=1e-13
    )
    assert traj.peak_steering()[0] == pytest.approx(abs(q[:, 3]).max(), rel=1e-9)


# ------------------------------------------------------------------- the limits
def test_steering_limit_names_the_crossing_time():
    """``u2`` phase from rest at heading 0: ``phi = atan(L D p(t / T))``, ``p`` the profile."""
    car = KinematicCar()
    d = 0.5  # atan(2.5 * 0.5) = 51.3 deg, beyond the 34.4 deg lock
    segments = (Phase(2, 0.0, 1.0, d, order=1), Phase(2, 1.0, 1.0, -d, order=1))
    plan = Plan(np.zeros(4), segments, model=CAR_MODEL)
    target = math.tan(car.max_steering) / (car.wheelbase * d)
    t_exit = brentq(lambda s: _p(s) - target, 0.0, 1.0, xtol=1e-15)
    with pytest.raises(ChartError) as info:
        VehicleTrajectory(car, plan)
    message = str(info.value)
    assert f"max_steering = {math.degrees(car.max_steering):.4g} deg" in message
    assert f"at t = {t_exit:.6g} s" in message
    peak = math.degrees(math.atan(car.wheelbase * d))
    assert f"reaches {peak:.4g} deg at t = 1 s" in message
    # The same plan is accepted by a car with a wider lock.
    wide = KinematicCar(max_steering=math.atan(car.wheelbase * d) + 1e-9)
    traj = VehicleTrajectory(wide, plan)
    assert traj.peak_steering() == pytest.approx((math.atan(wide.wheelbase * d), 1.0), rel=1e-9)


def test_steering_exactly_at_the_limit_is_refused():
    car = KinematicCar()
    d = math.tan(car.max_steering) / car.wheelbase  # xi2 ends exactly at the lock
    plan = Plan(np.zeros(4), (Phase(2, 0.0, 1.0, d, order=1),), model=CAR_MODEL)
    with pytest.raises(ChartError, match="steering angle reaches max_steering"):
        VehicleTrajectory(car, plan)
    inside = Plan(np.zeros(4), (Phase(2, 0.0, 1.0, 0.999 * d, order=1),), model=CAR_MODEL)
    VehicleTrajectory(car, inside)


def test_car_heading_is_checked_on_xi3():
    """At curvature ``c`` a ``u1`` phase turns ``tan th = xi3 = c xi1``: exit where it is tan 80."""
    c, d = 0.1, 60.0
    plan = Plan(np.array([0.0, c, 0.0, 0.0]), (Phase(1, 0.0, 2.0, d, order=1),), model=CAR_MODEL)
    t_exit = 2.0 * brentq(lambda s: c * d * _p(s) - math.tan(math.radians(80)), 0, 1, xtol=1e-15)
    with pytest.raises(ChartError, match=rf"leaves the chart at t = {t_exit:.6g} s, where th = 80"):
        VehicleTrajectory(TOY_CAR, plan)
    traj = VehicleTrajectory(TOY_CAR, plan, max_angle=math.radians(81))
    assert traj.peak_angle()[0] == pytest.approx(math.atan(c * d), rel=1e-12)


def test_unicycle_heading_limit_and_poses_outside_the_chart():
    steep = Phase(2, 0.0, 1.0, math.tan(math.radians(85)), order=1)
    plan = Plan(np.zeros(3), (steep,), model=UNI_MODEL)
    with pytest.raises(ChartError, match=r"leaves the chart at t = .* max_angle = 80 deg"):
        VehicleTrajectory(Unicycle(), plan)
    with pytest.raises(ChartError, match=r"^start_pose: th = 1\.5708 rad \(90 deg\)"):
        plan_vehicle("unicycle", (0, 0, 0.5 * math.pi), (1, 0, 0))
    with pytest.raises(ChartError, match=r"^goal_pose: steering angle phi = -0\.6 rad"):
        plan_vehicle("car", (0, 0, 0), (1, 0, 0, -0.6))
    with pytest.raises(ValueError, match=r"start_pose must be one pose \(x, y, th\) or one state"):
        plan_vehicle("unicycle", (0, 0, 0, 0), (1, 0, 0))


def test_plan_of_another_model_is_refused():
    with pytest.raises(ValueError, match=r"not one of the car's chained form"):
        VehicleTrajectory(KinematicCar(), Plan(np.zeros(3), (), model=UNI_MODEL))


# ------------------------------------------------------------- files, pictures
def test_json_and_csv_record_the_model(tmp_path):
    car = KinematicCar(wheelbase=2.0)
    traj = VehicleTrajectory(car, _sideways(CAR_MODEL, np.zeros(4), 0.1, 1.5))
    data = json.loads(traj.save(tmp_path / "car.json").read_text())
    assert data["plan"]["model"] == {"order": 1, "length": 4}
    assert data["summary"]["model"] == {"order": 1, "length": 4}
    assert data["summary"]["peak_steering"]["degrees"] == pytest.approx(
        math.degrees(traj.peak_steering()[0])
    )
    back = load_trajectory(tmp_path / "car.json")
    assert back.vehicle == car and back.plan.model == CAR_MODEL
    t = np.linspace(traj.t0, traj.t_end, 17)
    np.testing.assert_array_equal(back.states(t), traj.states(t))
    csv = traj.write_csv(tmp_path / "car.csv", t=t)
    header = csv.read_text().splitlines()[0].split(",")
    assert header == ["t", "x", "y", "th", "phi", "v", "omega", "z1", "z2", "z3", "z4", "u1", "u2"]
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table[:, 1:5], traj.states(t))
    np.testing.assert_array_equal(table[:, 7:11], traj.chained_states(t))
    uni = VehicleTrajectory(Unicycle(), _sideways(UNI_MODEL, np.zeros(3), 0.3, 1.0))
    assert "peak_steering" not in uni.summary()
    with pytest.raises(TypeError, match="the unicycle has no steering angle"):
        uni.peak_steering()


def test_car_gif_and_frame_are_written(tmp_path):
    traj = VehicleTrajectory(KinematicCar(), _sideways(CAR_MODEL, np.zeros(4), 0.1, 2.0))
    gif = animate(traj, tmp_path / "car.gif", frames=3, dpi=30)
    with Image.open(gif) as im:
        assert im.n_frames == 3 and im.size == (180, 150)
    art = draw_vehicle(traj, 1.7)
    assert "phi =" in art["updater"].time_text.get_text()
    art["axes"].figure.savefig(tmp_path / "frame.png", dpi=40)
    assert (tmp_path / "frame.png").stat().st_size > 1000
    inputs = plot_vehicle_inputs(traj)
    assert len(inputs["lines"]) == 4 and len(inputs["limits"]) == 4  # th and phi, with bands
    plt.close("all")


# ---------------------------------------------------------------- planning
def test_default_method_prefers_state_switching(monkeypatch):
    model = ChainedForm(1, 7)
    supporting = methods_supporting(model)
    if supporting:
        expected = "state_switching" if "state_switching" in supporting else supporting[0]
        assert default_method(model) == expected
    else:
        with pytest.raises(ValueError, match=r"no registered planning method plans for"):
            default_method(model)
    where = "chainedform.planners._registry.methods_supporting"
    monkeypatch.setattr(where, lambda m: ("a", "state_switching"))
    assert default_method(model) == "state_switching"
    monkeypatch.setattr(where, lambda m: ("b", "c"))
    assert default_method(model) == "b"


def test_the_car_never_receives_the_chart_bound(monkeypatch):
    """``max_abs_xi2`` bounds tan(th) only where xi2 = tan(th): the unicycle, not the car."""
    received: list[dict] = []

    def spy(start, goal, **options):
        received.append(dict(options))
        raise RuntimeError("stop")

    monkeypatch.setattr("chainedform.vehicles.planning.plan", spy)
    bounded = _registry.PlannerSpec(
        "test_bounded_first_order",
        spy,
        frozenset({"max_abs_xi2"}),
        capabilities=_registry.Capabilities(
            models=_registry.PAPER_MODEL, bounds=frozenset({"max_abs_xi2"})
        ),
        solve=lambda problem, **o: None,
    )
    monkeypatch.setitem(_registry._METHODS, bounded.name, bounded)
    for kind in ("unicycle", "car"):
        with pytest.raises(RuntimeError, match="stop"):
            plan_vehicle(kind, (0, 0, 0), (1, 1, 0), method=bounded.name, max_angle=1.0)
    assert received[0]["max_abs_xi2"] == pytest.approx(math.tan(1.0), rel=1e-15)
    assert received[0]["model"] == UNI_MODEL
    assert "max_abs_xi2" not in received[1] and received[1]["model"] == CAR_MODEL


poses = st.tuples(st.floats(-2, 2), st.floats(-1, 1), st.floats(-0.8, 0.8))


@pytest.mark.skipif(not methods_supporting(UNI_MODEL), reason="no planner for ChainedForm(1, 3)")
@settings(max_examples=4, deadline=None)
@given(start=poses, goal=poses)
def test_unicycle_planned_and_resimulated(start, goal):
    traj = plan_vehicle(Unicycle(), start, goal)
    np.testing.assert_allclose(traj.states(traj.t0), start, atol=1e-12)
    # The planner checks its end state to 1e-9 of the problem's scale (tan th <= 1.03).
    np.testing.assert_allclose(traj.final_state, goal, atol=1e-8)
    assert simulate_vehicle(traj).final_error <= 1e-6


@pytest.mark.skipif(not methods_supporting(CAR_MODEL), reason="no planner for ChainedForm(1, 4)")
def test_car_planned_and_resimulated():
    start, goal = (0.0, 0.0, 0.0, 0.2), (1.0, 0.3, 0.1, -0.1)
    traj = plan_vehicle(TOY_CAR, start, goal)
    np.testing.assert_allclose(traj.states(traj.t0), start, atol=1e-12)
    np.testing.assert_allclose(traj.final_state, goal, atol=1e-8)
    sim = simulate_vehicle(traj)
    assert sim.final_error <= 1e-6
    assert traj.peak_steering()[0] < TOY_CAR.max_steering
