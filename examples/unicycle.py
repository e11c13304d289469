"""Move a differential-drive robot sideways: plan its pose, re-simulate it, animate it.

A small robot (a kinematic unicycle: forward speed ``v`` and turn rate ``w``,
no side slip) stands at the origin facing along x and must end 0.5 m to its
left, 1 m further on, facing the same way. It cannot move sideways, so the
plan turns, drives, turns back. The pose maps exactly to the first-order
chained form ``(x, tan th, y)``, so the planned speeds and turn rates give the
goal pose exactly; the re-simulation integrates ``x' = v cos th,
y' = v sin th, th' = w`` itself.

Run from ``examples/``; writes ``out/unicycle.gif``.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from chainedform.vehicles import Unicycle, animate, plan_vehicle, simulate_vehicle
from chainedform.vehicles.planning import default_method

OUT = Path("out")


def main() -> None:
    OUT.mkdir(exist_ok=True)
    robot = Unicycle(radius=0.15)
    start, goal = (0.0, 0.0, 0.0), (1.0, 0.5, 0.0)
    traj = plan_vehicle(robot, start, goal)  # the default planner of ChainedForm(1, 3)
    print(
        f"{robot!r}: {default_method(robot.model)}, {len(traj.plan)} segments, {traj.duration:g} s"
    )
    peaks, times = traj.peak_inputs(), traj.peak_input_times()
    for name, unit, p, t in zip(robot.input_names, robot.input_units, peaks, times, strict=True):
        print(f"  peak |{name}| = {p:.4g} {unit} at t = {t:.3f} s")
    angle, t_angle = traj.peak_angle()
    print(f"  largest heading {math.degrees(angle):.1f} deg at t = {t_angle:.3f} s")

    sim = simulate_vehicle(traj)
    print(
        f"physical re-simulation: end position error {sim.position_error:.2e} m, "
        f"heading error {sim.angle_error:.2e} rad"
    )
    assert sim.final_error < 1e-6, "re-simulation did not reach the goal pose"
    gif = animate(traj, OUT / "unicycle.gif", frames=20, fps=8, dpi=60)
    print(f"wrote {gif}")


if __name__ == "__main__":
    main()
