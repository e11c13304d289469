"""Animation, figures and the ``chainedform vehicle`` command."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from chainedform import get_method
from chainedform.cli import main
from chainedform.vehicles import (
    animate,
    draw_vehicle,
    load_trajectory,
    plan_vehicle,
    plot_vehicle_inputs,
    plot_vehicle_path,
)
from chainedform.vehicles.animation import frame_times

# Whether the state-switching planner takes the chart bound itself (then it refuses steep c).
_BOUNDED = "max_abs_xi2" in get_method("state_switching").options


@pytest.fixture(scope="module")
def hover():
    return plan_vehicle("hovercraft", (-1.0, 0.4, 0.2), (0, 0, 0), phase_duration=0.5)


def test_gif_has_the_expected_frames(tmp_path, hover):
    path = animate(hover, tmp_path / "h.gif", frames=4, dpi=40)
    assert path.stat().st_size > 1000
    with Image.open(path) as im:
        assert im.n_frames == 4
        assert im.size == (240, 200)  # figsize (6, 5) in at 40 dpi


def test_default_frame_count_is_real_time(hover):
    times = frame_times(hover, fps=10)
    assert times.size == int(np.ceil(10 * hover.duration)) + 1
    assert times[0] == hover.t0 and times[-1] == hover.t_end
    with pytest.raises(ValueError, match="frames must be an integer >= 2"):
        frame_times(hover, frames=1)


def test_animation_formats(tmp_path, hover, monkeypatch):
    with pytest.raises(ValueError, match=r"must end in \.gif or \.mp4"):
        animate(hover, tmp_path / "h.avi", frames=2)
    monkeypatch.setattr("shutil.which", lambda name: None)
    with pytest.raises(FileNotFoundError, match="ffmpeg"):
        animate(hover, tmp_path / "h.mp4", frames=2)


@pytest.mark.parametrize("kind", ["hovercraft", "ppr", "pvtol"])
def test_figures_return_their_artists(kind):
    traj = plan_vehicle(kind, (0.5, -0.3, 0.1), (0, 0, 0))
    art = draw_vehicle(traj, 1.7)
    assert len(art["vehicle"]) >= 4 and len(art["ghosts"]) >= 2
    shafts = [a for a in art["vehicle"] if hasattr(a, "get_xydata")]
    assert shafts
    inputs = plot_vehicle_inputs(traj)
    assert len(inputs["lines"]) == 3 and len(inputs["limits"]) == 2
    assert len(inputs["switches"]) == 3 * (len(traj.plan) - 1)
    path = plot_vehicle_path(traj, snapshots=3)
    xy = path["path"].get_xydata()
    np.testing.assert_allclose(xy[-1], traj.vehicle.trace_point(traj.final_state), atol=1e-12)
    plt.close("all")


def test_cli_plans_resimulates_and_writes(tmp_path, capsys):
    out = tmp_path / "a.gif"
    code = main(
        [
            "vehicle",
            "pvtol",
            "--start",
            "-1,0.5,10",
            "--degrees",
            "--goal",
            "0,0,0",
            "--eps",
            "0.2",
            "--phase-duration",
            "0.5",
            "--animate",
            str(out),
            "--frames",
            "3",
            "--json",
            str(tmp_path / "a.json"),
            "--csv",
            str(tmp_path / "a.csv"),
            "--plot",
            str(tmp_path / "a.png"),
            "--frame",
            str(tmp_path / "f.png"),
        ]
    )
    text = capsys.readouterr().out
    assert code == 0
    assert "v1" in text and "m/s^2" in text and "end-pose error: position" in text
    with Image.open(out) as im:
        assert im.n_frames == 3
    traj = load_trajectory(tmp_path / "a.json")
    assert traj.vehicle.eps == 0.2
    np.testing.assert_allclose(traj.start_pose, [-1, 0.5, np.radians(10)], atol=1e-15)
    assert (tmp_path / "a.png").stat().st_size > 0 and (tmp_path / "f.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ppr", "--start", "0,0,0", "--goal", "1,0,0", "--d", "0"], "PPRArm.d must be non-zero"),
        (["hovercraft", "--start", "0,0,0", "--goal", "1,0,0", "--mass", "-1"], "mass"),
        (["pvtol", "--start", "0,0,1.5", "--goal", "1,0,0"], "exceeds max_angle"),
        (
            ["hovercraft", "--start", "0,0,0", "--goal", "1,1,0", "--switch-value", "20"]
            + (["--option", "max_abs_xi2=100"] if _BOUNDED else []),
            "leaves the chart at t =",
        ),
        (["hovercraft", "--start", "0,0,0", "--goal", "1,1,0", "--option", "x=1"], "unknown"),
        (["hovercraft", "--start", "0,0,0", "--goal", "1,0,0", "--animate", "a.txt"], ".gif"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["vehicle", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
