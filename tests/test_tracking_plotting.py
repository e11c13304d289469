"""Figures and animations of closed-loop runs."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest
from PIL import Image

import chainedform as cf
from chainedform.tracking import (
    TVLQR,
    OpenLoop,
    Perturbation,
    Replanning,
    animate_closed_loop,
    plot_tracking,
    plot_tracking_error,
    simulate_closed_loop,
)
from chainedform.vehicles import plan_vehicle


@pytest.fixture(scope="module")
def runs():
    traj = plan_vehicle("hovercraft", (-0.4, 0.15, 0.0), (0, 0, 0), phase_duration=0.6)
    pert = Perturbation(parameters={"mass": 1.2})
    fast = {"rtol": 1e-8, "atol": 1e-10}
    closed = simulate_closed_loop(traj, TVLQR(), perturbation=pert, replanning=Replanning(), **fast)
    return closed, simulate_closed_loop(traj, OpenLoop(), perturbation=pert, **fast)


def test_figures_return_their_artists(runs):
    closed, open_loop = runs
    fig, (a, b) = plt.subplots(1, 2)
    art = plot_tracking(closed, a, open_loop=open_loop)
    assert {"reference", "path", "events", "open_loop"} <= set(art)
    assert len(art["events"]) == closed.n_replans
    err = plot_tracking_error(closed, b)
    assert len(err["events"]) == closed.n_replans and err["ax"] is b
    plt.close(fig)
    plan = cf.plan([0.5, 0.1, -0.2], [0, 0, 0])
    art = plot_tracking(simulate_closed_loop(plan, OpenLoop()))
    assert art["ax"].get_xlabel() == "xi1"
    plt.close("all")


def test_animation_of_a_vehicle_run(tmp_path, runs):
    closed, _ = runs
    path = animate_closed_loop(closed, tmp_path / "run.gif", frames=3, dpi=30)
    with Image.open(path) as im:
        assert im.n_frames == 3
    with pytest.raises(ValueError, match=r"must end in \.gif or \.mp4"):
        animate_closed_loop(closed, tmp_path / "run.avi")
    with pytest.raises(ValueError, match="frames must be an integer >= 2"):
        animate_closed_loop(closed, tmp_path / "run.gif", frames=1)
    plan_run = simulate_closed_loop(cf.plan([0.5, 0.1, -0.2], [0, 0, 0]), OpenLoop())
    with pytest.raises(TypeError, match="needs a vehicle run"):
        animate_closed_loop(plan_run, tmp_path / "run.gif")
