"""Bad input to the tracking tools: clear exceptions naming the argument; the CLI's one line."""

from __future__ import annotations

import numpy as np
import pytest

import chainedform as cf
import chainedform.cli as cli
from chainedform.cli import _robustness, _track
from chainedform.tracking import (
    TVLQR,
    OpenLoop,
    Perturbation,
    Replanning,
    simulate_closed_loop,
)
from chainedform.tracking.campaign import Uncertainty, run_robustness
from chainedform.vehicles import PPRArm, Unicycle, plan_vehicle


@pytest.fixture(scope="module")
def hover():
    return plan_vehicle("hovercraft", (-0.4, 0.15, 0.0), (0, 0, 0), phase_duration=0.6)


@pytest.mark.parametrize(
    ("make", "error", "message"),
    [
        (lambda: TVLQR(R=0.0), ValueError, "R must be positive definite"),
        (lambda: TVLQR(Q=[[1.0, 1.0], [0.0, 1.0]]), ValueError, "Q must be symmetric"),
        (lambda: TVLQR(Q=np.diag([1.0, -2.0])), ValueError, "Q must be positive semidefinite"),
        (lambda: TVLQR(Qf=-1.0), ValueError, "Qf must be positive semidefinite"),
        (lambda: TVLQR(saturation=(1.0, -1.0)), ValueError, "saturation"),
        (lambda: OpenLoop(saturation="big"), TypeError, "saturation"),
        (lambda: Perturbation(measurement_noise=-1e-3), ValueError, "measurement_noise"),
        (lambda: Perturbation(force_std=[-1.0, 0.0]), ValueError, "force_std"),
        (lambda: Perturbation(parameters={"mass": 0.0}), ValueError, "parameters"),
        (lambda: Perturbation(input_gain=(1.0, 2.0, 3.0)), ValueError, "input_gain"),
        (lambda: Perturbation(force_until="later"), ValueError, "force_until"),
        (lambda: Perturbation(force_interval=0.0), ValueError, "force_interval"),
        (lambda: Replanning(budget=0), ValueError, "budget must be an integer >= 1"),
        (lambda: Replanning(budget=1.5), TypeError, "budget"),
        (lambda: Replanning(tolerance=0.0), ValueError, "tolerance"),
        (lambda: Replanning(error_threshold=-1.0), ValueError, "error_threshold"),
        (lambda: Replanning("rrt"), ValueError, "unknown method 'rrt'"),
        (lambda: Replanning(options={"n_intervals": 4}), TypeError, "options"),
        (lambda: Replanning("holonomy", duration=2.0), ValueError, "duration"),
        (
            lambda: Replanning("ocp", options={"total_duration": 3.0}, duration=2.0),
            ValueError,
            "duration",
        ),
        (lambda: Uncertainty(parameter_spread=1.0), ValueError, "parameter_spread"),
        (lambda: Uncertainty(measurement_noise=1e-3), ValueError, "sample_time"),
    ],
)
def test_values_validate_themselves(make, error, message):
    with pytest.raises(error, match=message):
        make()


def test_simulation_arguments_are_checked(hover):
    with pytest.raises(ValueError, match="vehicle: the plan drives"):
        simulate_closed_loop(hover.plan, vehicle=Unicycle())
    with pytest.raises(ValueError, match="vehicle: the trajectory already has its vehicle"):
        simulate_closed_loop(hover, vehicle=PPRArm())
    with pytest.raises(ValueError, match="measurement_noise needs a sampled controller"):
        simulate_closed_loop(hover, perturbation=Perturbation(measurement_noise=1e-4))
    with pytest.raises(ValueError, match="parameters: the hovercraft has no parameter"):
        simulate_closed_loop(hover, perturbation=Perturbation(parameters={"m1": 1.1}))
    with pytest.raises(ValueError, match="parameters: a plan without a vehicle"):
        simulate_closed_loop(hover.plan, perturbation=Perturbation(parameters={"mass": 1.1}))
    with pytest.raises(ValueError, match="force must have 3 entries"):
        simulate_closed_loop(hover, perturbation=Perturbation(force=[1.0, 0.0]))
    with pytest.raises(ValueError, match="initial_error must have 6 entries"):
        simulate_closed_loop(hover, perturbation=Perturbation(initial_error=[0.1]))
    with pytest.raises(ValueError, match="sample_time must be positive"):
        simulate_closed_loop(hover, sample_time=0.0)
    with pytest.raises(ValueError, match="solver must be one of"):
        simulate_closed_loop(hover, solver="Euler")
    with pytest.raises(TypeError, match="controller must be a controller design"):
        simulate_closed_loop(hover, "tvlqr")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="target must be"):
        simulate_closed_loop([0, 0, 0])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="coordinates='physical' needs a vehicle"):
        simulate_closed_loop(cf.plan([1, 0, 0], [0, 0, 0]), TVLQR(coordinates="physical"))
    with pytest.raises(ValueError, match="replanning: the campaign replans only"):
        run_robustness(replanning=Replanning(on_switch=True), progress=False)


@pytest.fixture()
def main(monkeypatch):
    extra = [m for m in (_track, _robustness) if m not in cli._SUBCOMMANDS]
    monkeypatch.setattr(cli, "_SUBCOMMANDS", [*cli._SUBCOMMANDS, *extra])
    return cli.main


HOVER = ["--vehicle", "hovercraft", "--start", "-0.4,0.15,0", "--goal", "0,0,0",
         "--phase-duration", "0.6"]  # fmt: skip


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--r", "0"], "--r: R must be positive definite"),
        (["--q", "1,-1,1,1,1,1"], "--q: Q must be positive semidefinite"),
        (["--q", "1,2"], "Q has 2 diagonal entries"),
        (["--noise", "-1", "--sample-time", "0.1"], "--noise: measurement_noise must be >= 0"),
        (["--replan", "min_energy", "--budget", "0"], "--budget: budget must be"),
        (["--param", "mas=1.2"], "--param: parameters: the hovercraft has no parameter"),
        (["--force-until", "soon"], "--force-until must be plan, always or a time"),
        (["--plot", "out.pdf"], "--plot must end in .png"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_2(main, capsys, extra, message):
    assert main(["track", *HOVER, *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_cli_track_prints_open_and_closed_loop(main, capsys, tmp_path):
    plot = tmp_path / "t.png"
    code = main(
        ["track", *HOVER, "--param", "mass=1.2", "--force", "0,0.1,0", "--replan",
         "min_energy", "--plot", str(plot), "--rtol", "1e-8", "--atol", "1e-10"]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0, out
    assert "open loop:" in out and "TV-LQR + replanning (min_energy)" in out
    assert "stopped: converged" in out
    assert plot.stat().st_size > 1000


def test_cli_track_reads_a_saved_trajectory_and_a_plan(main, capsys, tmp_path, hover):
    path = hover.save(tmp_path / "h.json")
    assert main(["track", str(path), "--controller", "open-loop"]) == 0
    assert "Hovercraft" in capsys.readouterr().out
    plan_file = cf.save_plan(cf.plan([0.5, 0.1, -0.2], [0, 0, 0]), tmp_path / "p.json")
    assert main(["track", str(plan_file), "--input-gain", "0.9"]) == 0
    assert "plan of ChainedForm(order=2, length=3)" in capsys.readouterr().out
    assert main(["track", str(plan_file), "--vehicle", "ppr"]) == 2
