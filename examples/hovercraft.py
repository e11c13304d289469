"""Park a hovercraft sideways: plan in physical coordinates, re-simulate, animate.

A 5.15 kg hovercraft waits at rest 1.5 m behind and 0.6 m beside its berth,
pointing along the quay; it must end at rest in the berth with the same heading.
It can only push along its hull and turn, so moving sideways needs the chained
form's state switching: turn to -26.6 deg (xi2 = -0.5), glide forward
and sideways, turn back, glide into the berth, stop.

Run from ``examples/``; writes ``out/hovercraft_parking.gif`` and
``out/hovercraft_inputs.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from chainedform.vehicles import (
    Hovercraft,
    animate,
    plan_vehicle,
    plot_vehicle_inputs,
    simulate_vehicle,
)

OUT = Path("out")


def main() -> None:
    OUT.mkdir(exist_ok=True)
    craft = Hovercraft()  # m = 5.15 kg, J = 0.047 kg m^2, hull 0.6 m x 0.4 m
    start, berth = (-1.5, 0.6, 0.0), (0.0, 0.0, 0.0)
    traj = plan_vehicle(craft, start, berth, phase_duration=2.0, switch_value=-0.5)

    peaks, times = traj.peak_inputs(), traj.peak_input_times()
    print(f"{craft!r}: {len(traj.plan)} phases, {traj.duration:g} s")
    for name, unit, p, t in zip(craft.input_names, craft.input_units, peaks, times, strict=True):
        print(f"  peak |{name}| = {p:.4g} {unit} at t = {t:.3f} s")
    angle, _ = traj.peak_angle()
    print(f"  largest heading {math.degrees(angle):.1f} deg")

    sim = simulate_vehicle(traj)
    print(
        f"physical re-simulation: end position error {sim.position_error:.2e} m, "
        f"heading error {sim.angle_error:.2e} rad, velocity error {sim.velocity_error:.2e}"
    )
    assert sim.final_error < 1e-6, "re-simulation did not reach the berth"

    art = plot_vehicle_inputs(traj)
    art["figure"].savefig(OUT / "hovercraft_inputs.png", dpi=90)
    plt.close(art["figure"])
    gif = animate(traj, OUT / "hovercraft_parking.gif", frames=25, fps=4, dpi=60)
    print(f"wrote {gif} and {OUT / 'hovercraft_inputs.png'}")


if __name__ == "__main__":
    main()
