"""Parallel-park a car: plan rear-axle pose and steering, check the lock, re-simulate.

A car (wheelbase 2.5 m, steering lock 0.6 rad = 34.4 deg) stands at rest with
straight wheels; the parking space is 4 m ahead and 0.5 m to the right. The
car's pose ``(x, y, th)`` and steering angle ``phi`` map exactly to the
first-order chained form of length 4, ``(x, tan(phi) / (L cos^3 th), tan th, y)``,
and its inputs (rear-axle speed ``v``, steering rate ``omega``) to the chained
inputs. A plan is accepted only if ``abs(phi)`` stays below the lock and the
heading within 80 deg all along (checked on the exact trajectory).

Murray and Sastry's sinusoidal steering is used here: with the default
amplitudes this manoeuvre needs more than the lock (the check refuses it, as
printed); a larger forward amplitude ``u1_amplitude`` needs less steering.

Run from ``examples/``; writes ``out/car_parking.gif`` and ``out/car_inputs.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from chainedform.errors import ChartError
from chainedform.vehicles import (
    KinematicCar,
    animate,
    plan_vehicle,
    plot_vehicle_inputs,
    simulate_vehicle,
)

OUT = Path("out")


def main() -> None:
    OUT.mkdir(exist_ok=True)
    car = KinematicCar()  # L = 2.5 m, max_steering = 0.6 rad
    start, space = (0.0, 0.0, 0.0, 0.0), (4.0, -0.5, 0.0, 0.0)  # (x, y, th, phi)
    try:
        plan_vehicle(car, start, space, method="murray_sastry")
    except ChartError as exc:
        print(f"default amplitudes refused: {exc}")
    traj = plan_vehicle(
        car, start, space, method="murray_sastry", convention="fixed_u1", u1_amplitude=8.0
    )
    print(f"{car!r}: {len(traj.plan)} stages, {traj.duration:g} s")
    peaks, times = traj.peak_inputs(), traj.peak_input_times()
    for name, unit, p, t in zip(car.input_names, car.input_units, peaks, times, strict=True):
        print(f"  peak |{name}| = {p:.4g} {unit} at t = {t:.3f} s")
    phi, t_phi = traj.peak_steering()
    print(
        f"  largest steering angle {math.degrees(phi):.1f} deg at t = {t_phi:.3f} s "
        f"(lock {math.degrees(car.max_steering):.1f} deg)"
    )
    angle, _ = traj.peak_angle()
    print(f"  largest heading {math.degrees(angle):.1f} deg")

    sim = simulate_vehicle(traj)
    print(
        f"physical re-simulation: end position error {sim.position_error:.2e} m, "
        f"heading error {sim.angle_error:.2e} rad, end state error {sim.final_error:.2e}"
    )
    assert sim.final_error < 1e-6, "re-simulation did not reach the parking space"

    art = plot_vehicle_inputs(traj)
    art["figure"].savefig(OUT / "car_inputs.png", dpi=90)
    plt.close(art["figure"])
    gif = animate(traj, OUT / "car_parking.gif", frames=25, fps=10, dpi=60)
    print(f"wrote {gif} and {OUT / 'car_inputs.png'}")


if __name__ == "__main__":
    main()
