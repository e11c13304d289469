"""Planning in physical coordinates, the chart check, peaks, export, physical re-simulation."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chainedform import Phase, Plan, get_method
from chainedform.errors import ChartError, NotAtRestError
from chainedform.planners import _registry
from chainedform.vehicles import (
    PVTOL,
    Hovercraft,
    PPRArm,
    VehicleTrajectory,
    load_trajectory,
    plan_vehicle,
    simulate_vehicle,
)
from chainedform.vehicles.chart import chart_exit

VEHICLES = [Hovercraft(), PPRArm(), PVTOL()]
IDS = ["hovercraft", "ppr", "pvtol"]

coord = st.floats(-2.0, 2.0, allow_nan=False)
angle = st.floats(-1.2, 1.2, allow_nan=False)  # within the default 80 deg
pose = st.tuples(coord, coord, angle)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
@settings(max_examples=4)
@given(start=pose, goal=pose)
def test_physical_resimulation_reaches_the_goal(vehicle, start, goal):
    traj = plan_vehicle(vehicle, start, goal, phase_duration=1.5)
    # Exact trajectory: the maps are exact, so start and end are the poses to rounding.
    np.testing.assert_allclose(traj.states(traj.t0), [*start, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(traj.final_state, [*goal, 0, 0, 0], atol=1e-11)
    sim = simulate_vehicle(traj)
    # Open loop with exact maps: only integrator error (rtol 1e-11) remains; the issue asks 1e-6.
    assert sim.final_error <= 1e-6
    assert sim.max_deviation <= 1e-6
    assert sim.position_error <= 1e-6 and sim.angle_error <= 1e-6 and sim.velocity_error <= 1e-6


def test_resimulation_with_a_bang_bang_profile_restarts_inside_phases():
    traj = plan_vehicle(PPRArm(), (0.3, -0.2, 0.2), (0, 0, -0.3), profile="bang_bang")
    sim = simulate_vehicle(traj, t_eval=np.linspace(traj.t0, traj.t_end, 41))
    assert sim.t.shape == (41,) and sim.states.shape == (41, 6)
    # Piecewise-constant chained inputs, smooth pieces: integrator level again.
    assert sim.final_error <= 1e-6


def test_rest_poses_map_to_chained_equilibria():
    traj = plan_vehicle(PVTOL(), (1.0, 2.0, 0.3), (0.0, 0.0, -0.2))
    assert np.all(traj.plan.start[3:] == 0.0)
    assert np.all(np.abs(traj.plan.final_state[3:]) <= 1e-12)
    np.testing.assert_allclose(traj.goal_pose, [0.0, 0.0, -0.2], atol=1e-15)
    np.testing.assert_allclose(traj.start_pose, [1.0, 2.0, 0.3], atol=1e-15)


def test_hovercraft_thrust_peak_is_exact():
    """In a u1 phase th is constant, so F = m u1 / cos th and its peak is known in closed form."""
    craft = Hovercraft()
    c = 0.7
    traj = plan_vehicle(craft, (1.0, 0.5, 0.3), (0, 0, 0), switch_value=c, phase_duration=1.2)
    expected = 0.0
    for seg, z0 in zip(traj.plan.segments, traj.plan.boundary_states, strict=False):
        if seg.input == 1:
            expected = max(expected, craft.mass * seg.peak_inputs()[0] / math.cos(math.atan(z0[1])))
    # Peak search refines a sampled maximum to ~1e-12 s; the value is then exact to rounding.
    assert traj.peak_inputs()[0] == pytest.approx(expected, rel=1e-10)
    _, _, f = traj.sample(4001)
    assert np.all(np.abs(f) <= traj.peak_inputs() * (1 + 1e-12))
    assert np.max(np.abs(f[:, 1])) >= traj.peak_inputs()[1] * (1 - 1e-5)


def test_peak_angle_equals_switch_angle():
    traj = plan_vehicle(PPRArm(), (0, 0, 0.2), (0.5, 0.5, 0.0), switch_value=math.tan(0.9))
    value, _ = traj.peak_angle()
    assert value == pytest.approx(0.9, rel=1e-12)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_chart_check_fires_on_a_planned_excursion(vehicle):
    steep = math.tan(math.radians(85))
    # Where the planner takes the bound it refuses the switch value itself ...
    if "max_abs_xi2" in get_method("state_switching").options:
        with pytest.raises(ValueError, match="max_abs_xi2"):
            plan_vehicle(vehicle, (0, 0, 0), (1, 1, 0), switch_value=steep)
    # ... and with the planner's bound lifted, the trajectory check still fires.
    loose = {"max_abs_xi2": 100.0} if "max_abs_xi2" in get_method("state_switching").options else {}
    with pytest.raises(ChartError, match=r"leaves the chart at t = [0-9.]+ s.*deg"):
        plan_vehicle(vehicle, (0, 0, 0), (1, 1, 0), switch_value=steep, **loose)
    # the same plan passes with a larger max_angle
    plan_vehicle(vehicle, (0, 0, 0), (1, 1, 0), switch_value=steep, max_angle=1.5, **loose)


def test_chart_check_fires_on_a_constructed_plan_and_names_the_time():
    """A u2 phase from xi2 = 0 to tan(85 deg): the exit time solves D p(s) = tan(80 deg)."""
    d = math.tan(math.radians(85))
    plan = Plan(np.zeros(6), (Phase(2, 0.0, 2.0, d), Phase(2, 2.0, 2.0, -d)))
    bound = math.tan(math.radians(80))
    t_exit, x_exit, t_peak, x_peak = chart_exit(plan, bound)
    assert x_exit == pytest.approx(bound, rel=1e-12)
    assert float(plan.states(t_exit)[1]) == pytest.approx(bound, rel=1e-12)
    assert float(plan.states(t_exit - 1e-6)[1]) < bound
    assert t_peak == pytest.approx(2.0, abs=1e-9) and x_peak == pytest.approx(d, rel=1e-12)
    with pytest.raises(ChartError, match=f"t = {t_exit:.6g} s, where th = 80 deg"):
        VehicleTrajectory(Hovercraft(), plan)
    with pytest.raises(ChartError, match="th = -80 deg"):  # PVTOL: xi2 = -tan th
        VehicleTrajectory(PVTOL(), plan)
    # narrow excursion between samples is still found
    spike = Plan(np.zeros(6), (Phase(2, 0.0, 1.0, 1.0), Phase(2, 1.0, 1e-3, 5.0)))
    assert chart_exit(spike, 5.5) is not None


def test_poses_outside_the_chart_and_moving_poses_are_refused():
    with pytest.raises(ChartError, match=r"start_pose: th = 1\.5 rad"):
        plan_vehicle(Hovercraft(), (0, 0, 1.5), (0, 0, 0))
    with pytest.raises(ChartError, match="goal_pose"):
        plan_vehicle("ppr", (0, 0, 0), (0, 0, -2.0), max_angle=1.2)
    with pytest.raises(NotAtRestError):
        plan_vehicle("pvtol", (0, 0, 0, 1, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="max_angle must lie strictly between 0 and pi/2"):
        plan_vehicle("pvtol", (0, 0, 0), (1, 0, 0), max_angle=90.0)
    with pytest.raises(TypeError, match="unknown option"):
        plan_vehicle("hovercraft", (0, 0, 0), (1, 0, 0), speed=3)


def test_chart_bound_is_passed_only_where_the_planner_takes_it(monkeypatch):
    received = {}

    def bounded(start, goal, **options):
        received.update(options)
        base = {k: v for k, v in options.items() if k != "max_abs_xi2"}
        return get_method("state_switching").function(start, goal, **base)

    spec = _registry.PlannerSpec("test_bounded", bounded, frozenset({"max_abs_xi2"}))
    monkeypatch.setitem(_registry._METHODS, "test_bounded", spec)
    plan_vehicle("hovercraft", (0, 0, 0), (1, 1, 0), method="test_bounded", max_angle=1.0)
    assert received["max_abs_xi2"] == pytest.approx(math.tan(1.0), rel=1e-15)
    received.clear()
    plan_vehicle(
        "hovercraft", (0, 0, 0), (1, 1, 0), method="test_bounded", max_abs_xi2=0.5
    )  # the caller's value wins
    assert received["max_abs_xi2"] == 0.5
    if "max_abs_xi2" not in get_method("state_switching").options:
        plan_vehicle("hovercraft", (0, 0, 0), (1, 1, 0))  # no unknown-option error


def test_json_and_csv_round_trip(tmp_path):
    traj = plan_vehicle(PPRArm(m1=3.0), (0.2, 0.1, 0.3), (-0.4, 0.5, -0.1), phase_duration=0.8)
    path = traj.save(tmp_path / "arm.json")
    data = json.loads(path.read_text())
    assert data["format"] == "chainedform.vehicle_trajectory" and data["version"] == 1
    assert data["plan"]["format"] == "chainedform.plan"
    assert data["summary"]["peak_inputs"]["F1"]["unit"] == "N"
    back = load_trajectory(path)
    assert back.vehicle == traj.vehicle and back.max_angle == traj.max_angle
    t = np.linspace(traj.t0, traj.t_end, 33)
    np.testing.assert_array_equal(back.states(t), traj.states(t))
    csv = traj.write_csv(tmp_path / "arm.csv", t=t)
    header = csv.read_text().splitlines()[0].split(",")
    assert header == list(traj.csv_columns())
    assert header[:9] == ["t", "x", "y", "th", "x_dot", "y_dot", "th_dot", "F1", "F2"]
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table[:, 1:7], traj.states(t))
    np.testing.assert_array_equal(table[:, 7:9], traj.inputs(t))
    np.testing.assert_array_equal(table[:, 9:15], traj.chained_states(t))
    np.testing.assert_array_equal(table[:, 15:], traj.chained_inputs(t))


def test_trajectory_rejects_bad_arguments():
    with pytest.raises(TypeError, match=r"must implement chainedform\.vehicles\.Vehicle"):
        VehicleTrajectory("hovercraft", Plan(np.zeros(6), ()))
    with pytest.raises(TypeError, match=r"plan must be a chainedform\.Plan"):
        VehicleTrajectory(Hovercraft(), {"start": [0] * 6})
    traj = plan_vehicle("hovercraft", (0, 0, 0), (1, 0, 0))
    with pytest.raises(ValueError, match="t_eval must be non-empty and within"):
        simulate_vehicle(traj, t_eval=[traj.t_end + 1.0])
