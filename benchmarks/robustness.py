"""Closed-loop robustness: tracking and replanning under model errors and disturbances.

Writes ``docs/robustness.md`` with the measured tables and the figures
``docs/figures/tracking_hovercraft.png`` and ``docs/figures/robustness_end_errors.png``;
campaign outputs go to ``benchmarks/out/robustness/``. Sections:

1. the linearisation against central differences, and TV-LQR on the nominal model
   against the plan;
2. the hovercraft parking manoeuvre of the README and the PPR arm on the same problem,
   with every mass and inertia +20 % and a constant sideways force of 2 % of the peak
   thrust while the plan runs (and, for the hovercraft, a force that never stops);
3. which planner to replan with (min_energy, ocp, state switching from a moving start);
4. a sampled controller with measurement noise;
5. the Monte Carlo campaign on Dask (every default scenario, four controllers).

Usage::

    .venv/bin/python benchmarks/robustness.py            # full: 200 runs per scenario
    .venv/bin/python benchmarks/robustness.py --quick    # tiny (or CHAINEDFORM_BENCH_QUICK=1)

The quick mode writes its report to ``benchmarks/out/robustness/robustness.md`` only.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import chainedform as cf
from chainedform.tracking import (
    TVLQR,
    OpenLoop,
    Perturbation,
    Replanning,
    chained_jacobians,
    finite_difference_jacobians,
    plan_jacobians,
    simulate_closed_loop,
    vehicle_jacobians,
)
from chainedform.tracking.campaign import (
    CONTROLLERS,
    Uncertainty,
    default_scenarios,
    run_robustness,
)
from chainedform.tracking.plotting import plot_tracking, plot_tracking_error
from chainedform.vehicles import plan_vehicle

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "robustness.md"
FIGURES = ROOT / "docs" / "figures"
OUT = ROOT / "benchmarks" / "out" / "robustness"
QUICK_ENV = "CHAINEDFORM_BENCH_QUICK"

START, GOAL = (-1.5, 0.6, 0.0), (0.0, 0.0, 0.0)
README: dict[str, Any] = {"phase_duration": 2.0, "switch_value": -0.5}
PARAMETERS = {"hovercraft": ("mass", "inertia"), "ppr": ("m1", "m2", "m3", "inertia3")}
TARGET_POSITION, TARGET_ANGLE, TARGET_VELOCITY, TARGET_PEAK = 1e-3, 1e-3, 1e-3, 1.5


def _g(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.2e}"


def _table(head: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


# --------------------------------------------------------------------- section 1
def linearisation() -> tuple[str, dict[str, float]]:
    """Exact Jacobians against central differences; TV-LQR on the nominal models."""
    rng = np.random.default_rng(0)
    rows = []
    worst = 0.0
    for order, length in ((1, 3), (1, 4), (2, 3), (2, 5), (3, 4)):
        model = cf.ChainedForm(order=order, length=length)
        z = rng.normal(size=(200, model.n_states))
        u = rng.normal(size=(200, 2))
        a, b = chained_jacobians(model, z, u)
        a_fd, b_fd = finite_difference_jacobians(model.rhs, z, u)
        err = max(float(np.abs(a - a_fd).max()), float(np.abs(b - b_fd).max()))
        worst = max(worst, err)
        rows.append([f"chained form ({order}, {length}), 200 random points", _g(err)])
    traj = plan_vehicle("hovercraft", START, GOAL, **README)
    t = np.linspace(0.0, traj.duration, 101)
    a, b = plan_jacobians(traj, t)
    z, u = traj.plan.states(t), traj.plan.inputs(t)
    a_fd, b_fd = finite_difference_jacobians(traj.plan.model.rhs, z, u)
    err = max(float(np.abs(a - a_fd).max()), float(np.abs(b - b_fd).max()))
    worst = max(worst, err)
    rows.append(["hovercraft plan, chained, 101 times", _g(err)])
    for kind in ("hovercraft", "ppr"):
        tr = plan_vehicle(kind, START, GOAL, **README)
        q, f = tr.states(t), tr.inputs(t)
        a1, b1 = vehicle_jacobians(tr.vehicle, q, f)
        a2, b2 = vehicle_jacobians(tr.vehicle, q, f, step=1e-4)  # a coarser step, same answer
        err = max(float(np.abs(a1 - a2).max()), float(np.abs(b1 - b2).max()))
        rows.append([f"{kind} physical model, steps 6e-6 vs 1e-4 (O(h^2) error)", _g(err)])
    nominal = []
    figures = {"jacobian": worst}
    for kind in ("hovercraft", "ppr"):
        tr = plan_vehicle(kind, START, GOAL, **README)
        for design in (TVLQR(), TVLQR(coordinates="physical", R=[1e-2, 1e2])):
            tic = time.perf_counter()
            res = simulate_closed_loop(tr, design)
            dev = float(np.max(np.abs(res.states - tr.states(res.t))))
            figures[f"nominal_{kind}_{design.coordinates}"] = dev
            nominal.append(
                [
                    kind,
                    design.coordinates,
                    _g(dev),
                    _g(res.end_error),
                    f"{time.perf_counter() - tic:.2f}",
                ]
            )
    text = (
        "Largest difference between the exact Jacobians and central differences "
        "(`finite_difference_jacobians`, relative step 6e-6):\n\n"
        + _table(["where", "max abs difference"], rows)
        + "\n\nTV-LQR on the nominal vehicle, no errors (solve_ivp DOP853, rtol 1e-10): the "
        "largest deviation of the executed state from the plan over the whole motion:\n\n"
        + _table(["vehicle", "coordinates", "max deviation", "end error", "time [s]"], nominal)
    )
    return text, figures


# --------------------------------------------------------------------- section 2
def _target_perturbation(kind: str, traj: Any, until: Any = "plan") -> Perturbation:
    force = (0.0, 0.02 * float(traj.peak_inputs()[0]), 0.0)
    return Perturbation(
        parameters={p: 1.2 for p in PARAMETERS[kind]}, force=force, force_until=until
    )


def targets() -> tuple[str, dict[str, Any]]:
    """The two worked examples, every controller, with the figures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = []
    found: dict[str, Any] = {}
    for kind in ("hovercraft", "ppr"):
        traj = plan_vehicle(kind, START, GOAL, **README)
        pert = _target_perturbation(kind, traj)
        peaks = traj.peak_inputs()
        runs = {
            "open loop": simulate_closed_loop(traj, OpenLoop(), perturbation=pert),
            "TV-LQR": simulate_closed_loop(traj, TVLQR(), perturbation=pert),
            "replanning": simulate_closed_loop(
                traj, OpenLoop(), perturbation=pert, replanning=Replanning(budget=8)
            ),
            "TV-LQR + replanning": simulate_closed_loop(
                traj, TVLQR(), perturbation=pert, replanning=Replanning()
            ),
        }
        for label, res in runs.items():
            ratio = res.peak_inputs / peaks
            rows.append(
                [
                    kind,
                    label,
                    res.stop_reason,
                    _g(res.position_error),
                    _g(res.angle_error or 0.0),
                    _g(res.velocity_error),
                    f"{ratio[0]:.3f}, {ratio[1]:.3f}",
                    res.n_replans,
                ]
            )
        found[kind] = runs
        if kind == "hovercraft":
            fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.8))
            plot_tracking(runs["TV-LQR + replanning"], left, open_loop=runs["open loop"])
            left.set_title("hovercraft, mass and inertia +20 %, 2 % sideways force")
            plot_tracking_error(runs["TV-LQR + replanning"], right)
            right.set_title("TV-LQR + replanning (min_energy)")
            fig.tight_layout()
            found["figure"] = fig
    # The disturbance never stops: the hovercraft cannot hold a sideways force at rest.
    traj = plan_vehicle("hovercraft", START, GOAL, **README)
    forever = simulate_closed_loop(
        traj,
        TVLQR(),
        perturbation=_target_perturbation("hovercraft", traj, until="always"),
        replanning=Replanning(budget=8),
    )
    found["forever"] = forever
    text = _table(
        [
            "vehicle",
            "controller",
            "stop",
            "position error [m]",
            "angle error [rad]",
            "velocity error",
            "peak inputs / open loop",
            "replans",
        ],
        rows,
    )
    return text, found


# --------------------------------------------------------------------- section 3
def replanners() -> str:
    """Replanning the hovercraft example with each moving-start planner."""
    traj = plan_vehicle("hovercraft", START, GOAL, **README)
    pert = _target_perturbation("hovercraft", traj)
    peaks = traj.peak_inputs()
    chained_peaks = tuple(float(v) for v in traj.plan.peak_inputs())
    rows = []
    for label, policy in (
        ("min_energy, 8 s", Replanning("min_energy", budget=6)),
        ("ocp, 8 s", Replanning("ocp", budget=6)),
        (
            "state_switching two_level, max_input = plan peaks",
            Replanning(
                "state_switching",
                options={"sequence": "two_level", "max_input": chained_peaks},
                budget=6,
            ),
        ),
        (
            "state_switching two_level, 8 s",
            Replanning("state_switching", options={"sequence": "two_level"}, budget=6),
        ),
    ):
        tic = time.perf_counter()
        res = simulate_closed_loop(
            traj, TVLQR(), perturbation=pert, replanning=policy, rtol=1e-8, atol=1e-10
        )
        ratio = res.peak_inputs / peaks
        errors = " -> ".join(f"{e.error:.1e}" for e in res.events)
        rows.append(
            [
                label,
                res.stop_reason,
                _g(res.end_error),
                f"{ratio[0]:.2f}, {ratio[1]:.2f}",
                errors or "-",
                f"{time.perf_counter() - tic:.1f}",
            ]
        )
    return _table(
        [
            "replanning planner",
            "stop",
            "end error",
            "peak inputs / open loop",
            "measured error at each replan",
            "time [s]",
        ],
        rows,
    )


# --------------------------------------------------------------------- section 4
def noise(seeds: int) -> str:
    """A sampled controller (20 Hz) with measurement noise on the hovercraft example."""
    traj = plan_vehicle("hovercraft", START, GOAL, **README)
    rows = []
    for sigma in (0.0, 1e-6, 1e-5, 1e-4):
        pert = Perturbation(
            parameters={"mass": 1.2, "inertia": 1.2},
            force=(0.0, 0.02 * float(traj.peak_inputs()[0]), 0.0),
            measurement_noise=sigma,
        )
        ends, stops = [], []
        for seed in range(seeds):
            res = simulate_closed_loop(
                traj,
                TVLQR(),
                perturbation=pert,
                replanning=Replanning(budget=6),
                sample_time=0.05,
                seed=seed,
                rtol=1e-8,
                atol=1e-10,
            )
            ends.append(res.end_error)
            stops.append(res.stop_reason)
        rows.append(
            [
                f"{sigma:g}",
                seeds,
                _g(float(np.median(ends))),
                _g(float(np.max(ends))),
                f"{stops.count('converged')} / {seeds}",
            ]
        )
    return _table(
        ["noise std (every component)", "seeds", "median end error", "largest", "converged"],
        rows,
    )


# --------------------------------------------------------------------- section 5
def findings(campaign: Any) -> str:
    """Per vehicle, each controller's median end error for every planner (from the table)."""
    table = {(x.vehicle, x.method, x.controller): x for x in campaign.summaries()}
    lines = []
    vehicles = dict.fromkeys(s.vehicle for s in campaign.scenarios)
    for vehicle in vehicles:
        methods = [s.method for s in campaign.scenarios if s.vehicle == vehicle]
        parts = []
        for controller in CONTROLLERS:
            cells = []
            for m in methods:
                x = table[(vehicle, m, controller)]
                cell = f"{m} {_g(x.end_median)}"
                if x.failures:
                    cell += f" ({x.failures} failed)"
                if "replanning" in controller and math.isfinite(x.converged):
                    cell += f", {100 * x.converged:.0f} % within tolerance"
                cells.append(cell)
            parts.append(f"{controller}: " + "; ".join(cells))
        peaks = ", ".join(
            f"{m} {table[(vehicle, m, CONTROLLERS[3])].peak_ratio_p95:.2f}" for m in methods
        )
        lines.append(
            f"- **{vehicle}** (median end error) " + " | ".join(parts)
            + f" | p95 peak input over the plan's own peak with TV-LQR + replanning: {peaks}."
        )  # fmt: skip
    return "\n".join(lines)


# --------------------------------------------------------------------- report
def _machine() -> str:
    return (
        f"Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, "
        f"{os.cpu_count()} cores (shared machine)"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny campaign (4 runs per scenario)")
    parser.add_argument("--runs", type=int, default=None, help="runs per scenario (200)")
    parser.add_argument("--workers", type=int, default=2, help="Dask workers (2)")
    parser.add_argument("--docs", action="store_true", help="write docs/ even in quick mode")
    args = parser.parse_args(argv)
    quick = args.quick or os.environ.get(QUICK_ENV, "").strip() not in ("", "0")
    runs = args.runs if args.runs is not None else (4 if quick else 200)
    write_docs = args.docs or not quick
    OUT.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()

    tic = time.perf_counter()
    lin_text, _ = linearisation()
    t_lin = time.perf_counter() - tic
    print(lin_text, "\n", flush=True)

    tic = time.perf_counter()
    target_text, found = targets()
    t_targets = time.perf_counter() - tic
    print(target_text, "\n", flush=True)

    tic = time.perf_counter()
    replan_text = replanners()
    t_replan = time.perf_counter() - tic
    print(replan_text, "\n", flush=True)

    tic = time.perf_counter()
    noise_text = noise(2 if quick else 10)
    t_noise = time.perf_counter() - tic
    print(noise_text, "\n", flush=True)

    tic = time.perf_counter()
    campaign = run_robustness(
        default_scenarios(),
        n_runs=runs,
        seed=0,
        n_workers=args.workers,
        progress=sys.stderr.isatty(),
    )
    t_campaign = time.perf_counter() - tic
    paths = campaign.write(OUT)
    table = campaign.to_markdown()
    print(table, "\n", flush=True)
    improvement = campaign.improvement()
    found_text = findings(campaign)

    tic = time.perf_counter()
    params_runs = 3 if quick else 50
    params_only = run_robustness(
        [s for s in default_scenarios() if s.vehicle in ("hovercraft", "ppr")],
        n_runs=params_runs,
        seed=1,
        uncertainty=Uncertainty(force_fraction=0.0),
        n_workers=args.workers,
        progress=sys.stderr.isatty(),
    )
    t_params = time.perf_counter() - tic
    params_text = params_only.to_markdown()
    params_found = findings(params_only)
    print(params_text, "\n", flush=True)

    hover, ppr, forever = found["hovercraft"], found["ppr"], found["forever"]
    checks = []
    for kind, runs_of in (("hovercraft", hover), ("PPR arm", ppr)):
        best = runs_of["TV-LQR + replanning"]
        ratio = float(np.max(best.peak_inputs / runs_of["open loop"].peak_inputs))
        met = (
            best.position_error <= TARGET_POSITION
            and (best.angle_error or 0.0) <= TARGET_ANGLE
            and best.velocity_error <= TARGET_VELOCITY
            and ratio <= TARGET_PEAK
        )
        checks.append(
            f"- {kind}: open-loop end error {runs_of['open loop'].end_error:.3g} "
            f"(position {runs_of['open loop'].position_error:.3g} m); TV-LQR alone "
            f"{runs_of['TV-LQR'].end_error:.3g}; TV-LQR + replanning: position "
            f"{best.position_error:.2e} m, angle {best.angle_error:.2e} rad, velocities "
            f"{best.velocity_error:.2e}, inputs {ratio:.3f}x the open-loop peaks after "
            f"{best.n_replans} replans: {'within' if met else 'NOT within'} 1e-3 m, 1e-3 rad, "
            f"1e-3 and 1.5x."
        )
    ratios = ", ".join(f"{k}: {v:.3g}x" for k, v in improvement.items())
    worst_ratio = min(improvement.values())
    total = time.perf_counter() - started
    fig = found["figure"]
    if write_docs:
        FIGURES.mkdir(parents=True, exist_ok=True)
        fig.savefig(FIGURES / "tracking_hovercraft.png", dpi=100)
        import matplotlib.pyplot as plt

        from chainedform.tracking.plotting import plot_end_errors

        art = plot_end_errors(campaign)
        art["figure"].savefig(FIGURES / "robustness_end_errors.png", dpi=90)
        plt.close("all")
    settings = campaign.settings
    doc = f"""# Robustness of the planners in closed loop: measured

Made by `benchmarks/robustness.py` ({"quick mode, " if quick else ""}{runs} runs per scenario,
{_machine()}; total {total:.0f} s: linearisation {t_lin:.0f} s, worked examples
{t_targets:.0f} s, replanners {t_replan:.0f} s, noise {t_noise:.0f} s, campaigns
{t_campaign:.0f} s and {t_params:.0f} s on {settings["scheduler"]}). How to use the tools is in
[tracking.md](tracking.md).

## 1. Linearisation and nominal tracking

{lin_text}

## 2. Worked examples: hovercraft parking and the PPR arm

The README's hovercraft manoeuvre (`plan_vehicle("hovercraft", (-1.5, 0.6, 0), (0, 0, 0),
phase_duration=2, switch_value=-0.5)`, 8 s) and the same problem for the PPR arm, executed on
the physical model with every mass and inertia +20 % and a constant world-frame force of 2 %
of the planned peak thrust along +y (sideways to the hull) while the plan runs. TV-LQR:
`TVLQR()` (Q = 100, R = 1, chained coordinates); replanning: `Replanning()` (min_energy over the
plan's 8 s from the measured state at the end of each plan, tolerance 1e-4, at most 5 replans;
8 for replanning alone). Peak inputs are the largest commanded physical inputs (N, N m) over
those of the plan.

{target_text}

{chr(10).join(checks)}

If the force never stops (`force_until="always"`), the hovercraft cannot hold it at rest: it
can only push along its hull, so a sideways force needs a heading change and thrust, and at
the goal it drifts away again. TV-LQR with replanning then stops with
`{forever.stop_reason}` after {forever.n_replans} replans, measured end errors
{" -> ".join(f"{e.error:.2e}" for e in forever.events)}, final end error
{forever.end_error:.2e} (position {forever.position_error:.2e} m): every replan ends where
the force has pushed the craft during its own last seconds.

![tracking](figures/tracking_hovercraft.png)

## 3. Which planner to replan with

The same hovercraft run, TV-LQR, replanning with each planner that accepts a moving start.

{replan_text}

State switching from a moving start first brakes: the velocity `(xi1', xi3')` can only be
stopped at the level `xi2 = xi3'/xi1'`, which is the direction of the drift, however small the
drift. The replans therefore turn the hull by large angles for tiny errors: with free timing
they converge at inputs far above the plan's peaks; bounded to the plan's peaks they stall.
The optimal planners scale with the error (inputs like its square root), so each replan
removes a fixed share of what is left.

## 4. A sampled controller with measurement noise

The hovercraft run with a controller sampling at 20 Hz (feedforward continuous, the
correction held between samples) and Gaussian noise on every measured state component.

{noise_text}

## 5. Monte Carlo campaign

Scenarios: the problem of section 2 for the hovercraft and the PPR arm with state switching
(as above), `min_energy` and `ocp` over the same 8 s; the PVTOL with state switching; the
unicycle (0, 0, 0) to (1, 0.5, 0) with state switching; the car (0, 0, 0, 0) to
(4, -0.5, 0, 0) with `murray_sastry` (`fixed_u1`, `u1_amplitude=8`). Each run draws every
parameter of the vehicle (hovercraft mass and inertia; arm m1, m2, m3, I3; PVTOL eps; car
wheelbase; unicycle: both actuator gains) uniformly within +-20 % and a constant force of 2 %
of the state-switching plan's peak first input (the same force for every planner of a
vehicle: 0.217 N for the hovercraft, 0.170 N for the arm, 0.105 m/s^2 for the PVTOL; for
the kinematic vehicles 2 % of the plan's peak speed, as a slip velocity) in a random direction
of the plane, acting while the first plan runs; seed 0, {runs} runs per scenario, each with
the four controllers. Errors
are the largest end-state component (m, rad, m/s, rad/s). "Within tolerance" is the share of
runs whose end error is at most 1e-4. Statistics are over the runs that did not fail; a run
fails when the measured state leaves the chart (`abs(th) >= 90 deg`, or the car's steering
lock), the integration fails or a replan cannot be made.

{table}

Open-loop median end error over the TV-LQR + replanning one: {ratios} (smallest
{worst_ratio:.3g}x).

{found_text}

![end errors](figures/robustness_end_errors.png)

## 6. Parameter errors alone

The hovercraft and arm scenarios of section 5 without the force (parameters within +-20 %
only; seed 1, {params_runs} runs per scenario): how much of each plan's error is the model's.

{params_text}

{params_found}
"""
    report = DOC if write_docs else OUT / "robustness.md"
    report.write_text(doc, encoding="utf-8")
    print("\n".join(checks))
    written = ", ".join(map(str, [report, *paths.values()]))
    print(f"smallest improvement {worst_ratio:.3g}x; written {written}")
    print(f"total {total:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
