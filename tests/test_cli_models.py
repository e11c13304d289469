"""The CLI on chained forms of any order and length, and on the first-order vehicles.

Run in-process through ``chainedform.cli.main``; every bad input gives one line on
stderr and exit code 2.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import chainedform as cf
from chainedform import ChainedForm
from chainedform.cli._common import parse_option, state_from_numbers
from chainedform.planners import methods_supporting
from chainedform.vehicles import load_trajectory
from chainedform.vehicles.planning import default_method
from cli_runner import run

UNI, CAR = ChainedForm(1, 3), ChainedForm(1, 4)
needs_uni = pytest.mark.skipif(not methods_supporting(UNI), reason="no planner for (1, 3)")
# The CLI plumbing on the car's chained form is tested with the closed-form anchor planner of
# first-order chains (it never fails between rest states), whatever the default planner is.
ANCHOR = "murray_sastry"
needs_anchor = pytest.mark.skipif(
    ANCHOR not in methods_supporting(CAR), reason=f"{ANCHOR} does not plan for (1, 4)"
)


def _number(out: str, after: str) -> float:
    return float(out.split(after)[1].split()[0])


# ------------------------------------------------------------------ plan / simulate
@needs_anchor
def test_plan_and_simulate_a_first_order_chain(capsys, tmp_path):
    path = tmp_path / "p.json"
    code, out, err = run(
        capsys,
        "plan",
        "--method",
        ANCHOR,
        "--order",
        "1",
        "--length",
        "4",
        "--start",
        "0,0,0,0",
        "--goal",
        "1,0,-0.2,0.3",
        "--json",
        str(path),
        "--csv",
        str(tmp_path / "p.csv"),
    )
    assert code == 0, err
    assert f"model {CAR}, method {ANCHOR}" in out
    # Planners certify their end state to 1e-9 of the problem's scale.
    assert _number(out, "end error (closed form)") <= 1e-9
    data = json.loads(path.read_text())
    assert data["model"] == {"order": 1, "length": 4}
    header = (tmp_path / "p.csv").read_text().splitlines()[0]
    assert header == "t,z1,z2,z3,z4,u1,u2"

    code, out, err = run(capsys, "simulate", str(path))
    assert code == 0, err
    assert f"plan of {CAR}" in out
    # solve_ivp at rtol 1e-11 against the exact flow: integrator error only.
    assert _number(out, "max deviation from the exact trajectory") <= 1e-8
    assert run(capsys, "simulate", str(path), "--order", "1", "--length", "4")[0] == 0

    code, _, err = run(capsys, "simulate", str(path), "--length", "3")
    assert code == 2 and err.count("\n") == 1
    assert f"holds a plan of {CAR}" in err and "leave --order and --length out" in err


def test_paper_files_keep_their_format_and_check_the_model(capsys, tmp_path):
    path = tmp_path / "paper.json"
    code, _, _ = run(capsys, "plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--json", str(path))
    assert code == 0
    assert "model" not in json.loads(path.read_text())  # the paper's system: no model key
    assert run(capsys, "simulate", str(path), "--order", "2", "--length", "3")[0] == 0
    code, _, err = run(capsys, "simulate", str(path), "--order", "1")
    assert code == 2 and "ChainedForm(order=1, length=3)" in err and err.count("\n") == 1
    # Explicit paper flags give the same plan as the defaults.
    code, out, _ = run(
        capsys, "plan", "--order", "2", "--length", "3", "--start", "3,0.5,1", "--goal", "0,0,0"
    )
    assert code == 0 and "duration 4 s, energy 123.370055" in out and "model" not in out


def test_generic_option_equals_the_dedicated_flag(capsys):
    base = ("plan", "--start", "1,0.2,-1", "--goal", "0,0,0")
    code, dedicated, _ = run(capsys, *base, "--switch-value", "-0.5", "--phase-duration", "2")
    assert code == 0
    code, generic, _ = run(
        capsys, *base, "--option", "switch_value=-0.5", "--option", "phase-duration=2"
    )
    assert code == 0 and generic == dedicated


def test_option_values_are_typed():
    assert parse_option("n_intervals=400") == ("n_intervals", 400)
    assert parse_option("switch_value=-0.5") == ("switch_value", -0.5)
    assert parse_option("max-input=1,2") == ("max_input", (1.0, 2.0))
    assert parse_option("warm_start=False") == ("warm_start", False)
    assert parse_option("profile=bang_bang") == ("profile", "bang_bang")


def test_states_take_positions_or_full_states():
    model = ChainedForm(2, 4)
    assert state_from_numbers([1, 2, 3, 4], "--start", model) == [1, 2, 3, 4]
    assert len(state_from_numbers(list(range(8)), "--start", model)) == 8
    with pytest.raises(ValueError, match=r"--goal: .* needs 4 numbers \(positions\) or 8 \(a fu"):
        state_from_numbers([1, 2, 3], "--goal", model)
    with pytest.raises(ValueError, match=r"--start: ChainedForm\(order=1, length=5\) needs 5 n"):
        state_from_numbers([1, 2, 3, 4], "--start", ChainedForm(1, 5))


def _malformed(tmp_path: Path, model: object) -> str:
    data = cf.paper_example().to_dict()
    data["model"] = model
    path = tmp_path / "bad_model.json"
    path.write_text(json.dumps(data))
    return str(path)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("plan", "--order", "0", "--start", "0,0,0", "--goal", "1,0,0"), "--order 0 --length 3"),
        (("plan", "--length", "2", "--start", "0,0", "--goal", "1,0"), "length must be an integ"),
        (("plan", "--order", "x", "--start", "0,0,0", "--goal", "1,0,0"), "invalid int value"),
        (
            ("plan", "--order", "1", "--length", "4", "--start", "0,0,0", "--goal", "1,0,0,1"),
            "--start: ChainedForm(order=1, length=4) needs 4 numbers, got 3",
        ),
        (
            ("plan", "--length", "4", "--start", "0,0,0,0", "--goal", "1,0,0,1,0"),
            "--goal: ChainedForm(order=2, length=4) needs 4 numbers (positions) or 8",
        ),
        (("plan", "--start", "0,0,0", "--goal", "1,0,0", "--option", "model=x"), "--order/--len"),
        (
            (
                "plan",
                "--start",
                "0,0,0",
                "--goal",
                "1,0,0",
                "--option",
                "switch_value=1",
                "--switch-value",
                "2",
            ),
            "given twice",
        ),
        (("plan", "--start", "0,0,0", "--goal", "1,0,0", "--option", "oops"), "name=value"),
    ],
)
def test_bad_model_input_is_one_line_and_exit_2(capsys, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *args)
    assert code == 2
    assert message in err and err.count("\n") == 1, err
    assert "Traceback" not in err and not out


def test_unsupported_model_names_the_methods_that_support_it(capsys):
    model = ChainedForm(1, 3)
    args = ("plan", "--order", "1", "--start", "0,0,0", "--goal", "1,0,1", "--method", "holonomy")
    code, _, err = run(capsys, *args)
    assert code == 2 and err.count("\n") == 1
    names = ", ".join(methods_supporting(model)) or "none"
    assert f"does not plan for {model}" in err and f"methods for this model: {names}" in err


@pytest.mark.parametrize(
    "model",
    [{"order": 0, "length": 3}, {"order": 1}, "order 1", {"order": 1, "length": 3, "x": 1}],
)
def test_malformed_model_key_in_a_file(capsys, tmp_path, model):
    code, _, err = run(capsys, "simulate", _malformed(tmp_path, model))
    assert code == 2 and "malformed 'model' entry" in err and err.count("\n") == 1


# -------------------------------------------------------------------- vehicles
@needs_uni
def test_vehicle_unicycle(capsys, tmp_path):
    files = {k: tmp_path / f"u.{k}" for k in ("json", "csv", "png")}
    code, out, err = run(
        capsys,
        "vehicle",
        "unicycle",
        "--start",
        "-1,0.5,10",
        "--goal",
        "0,0,0",
        "--degrees",
        "--json",
        str(files["json"]),
        "--csv",
        str(files["csv"]),
        "--frame",
        str(files["png"]),
    )
    assert code == 0, err
    assert f"chained form {UNI}" in out and f"plan: {default_method(UNI)}" in out
    assert "rad/s" in out and "velocity" not in out
    # Exact maps: the physical re-simulation shows integrator error only (rtol 1e-12).
    assert _number(out, "end-pose error: position") <= 1e-9
    traj = load_trajectory(files["json"])
    np.testing.assert_allclose(traj.start_pose, [-1, 0.5, np.radians(10)], atol=1e-15)
    assert traj.plan.model == UNI
    assert files["csv"].read_text().startswith("t,x,y,th,v,w,z1,z2,z3,u1,u2\n")
    assert files["png"].stat().st_size > 1000


@needs_anchor
def test_vehicle_car_with_steering_and_gif(capsys, tmp_path):
    gif = tmp_path / "car.gif"
    code, out, err = run(
        capsys,
        "vehicle",
        "car",
        "--method",
        ANCHOR,
        "--wheelbase",
        "0.3",
        "--width",
        "0.2",
        "--start",
        "0,0,0,5",
        "--goal",
        "1,0.2,0",
        "--degrees",
        "--animate",
        str(gif),
        "--frames",
        "3",
        "--json",
        str(tmp_path / "car.json"),
    )
    assert code == 0, err
    assert "KinematicCar(wheelbase=0.3" in out and f"plan: {ANCHOR}" in out and "omega" in out
    assert "peak |phi|" in out and "(max_steering 34.3775 deg)" in out
    assert _number(out, "end-pose error: position") <= 1e-9
    with Image.open(gif) as im:
        assert im.n_frames == 3
    traj = load_trajectory(tmp_path / "car.json")
    assert traj.vehicle.wheelbase == 0.3
    np.testing.assert_allclose(traj.states(traj.t0), [0, 0, 0, np.radians(5)], atol=1e-15)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["car", "--start", "0,0,0,0.6", "--goal", "1,0,0"], "start_pose: steering angle phi"),
        (["car", "--start", "0,0,0", "--goal", "1,0,0,-40", "--degrees"], "goal_pose: steering"),
        (["car", "--start", "0,0,0", "--goal", "1,0,0", "--max-steering", "2"], "max_steering"),
        (["unicycle", "--start", "0,0,90", "--goal", "1,0,0", "--degrees"], "(90 deg)"),
        (["unicycle", "--start", "0,0,0,1", "--goal", "1,0,0"], "one state of 3 numbers"),
        (["unicycle", "--start", "0,0,0", "--goal", "1,0,0", "--option", "nope=1"], "unknown"),
        (["car", "--start", "0,0,0", "--goal", "0,1,0", "--method", "holonomy"], "does not plan"),
    ],
)
def test_vehicle_bad_input_is_one_line_exit_2(capsys, argv, message):
    code, _, err = run(capsys, "vehicle", *argv)
    assert code == 2
    assert message in err and err.count("\n") == 1, err
    assert "Traceback" not in err


@needs_anchor
def test_car_steering_beyond_the_limit_along_the_plan(capsys):
    """A 2.5 m car moved 1 m sideways over a short stretch must steer past its lock."""
    args = ("car", "--start", "0,0,0", "--goal", "1,1,0", "--method", ANCHOR)
    code, _, err = run(capsys, "vehicle", *args)
    assert code == 2 and err.count("\n") == 1
    assert "steering angle reaches max_steering = 34.38 deg at t = " in err


def test_plot_works_on_every_model(capsys, tmp_path):
    target = tmp_path / "first_order.png"
    code, _, err = run(
        capsys,
        "plan",
        "--order",
        "1",
        "--start",
        "0,0,0",
        "--goal",
        "1,0.5,0.2",
        "--plot",
        str(target),
    )
    assert code == 0, err
    assert target.stat().st_size > 0
