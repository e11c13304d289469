"""Kinematic car: python-control's ``flatsys`` against chainedform's planners.

python-control plans the rear-axle kinematic car through its flat output, the
rear-axle position ``(x, y)`` (its example ``kincar-flatsys.py`` and the
``control.flatsys`` documentation): states ``(x, y, th)``, inputs speed ``v`` and
steering angle ``delta``, wheelbase 3 m. chainedform plans the same car as
``KinematicCar`` (states ``(x, y, th, phi)``, inputs ``v`` and steering rate) in
its chained form ``(1, 4)``, from pose to pose with straight wheels at both ends
(the car is kinematic: every pose is a rest state, and the speed may jump at the
ends, so no end speed is imposed).

Two problem sets, the same machine, one run:

* the documentation's lane change, ``(0, -2, 0)`` to ``(100, 2, 0)`` in 10 s, which
  flatsys solves with both ends driving at 10 m/s (its own problem, with its own
  bases and cost variants) and, for contrast, with speed 0 at both ends;
* seeded random parking problems (see :func:`parking_cases`).

Per run: planning time, end error after simulating the physical car (flatsys:
its inputs integrated with ``solve_ivp``, DOP853, rtol 1e-10; chainedform:
``simulate_vehicle``), peak steering angle and speed, and failures (exceptions,
steering at or beyond the car's limit, relative end error above 1e-6).

python-control is imported lazily: without it the script says so and exits 0.
Prints the tables and writes ``docs/flatsys_comparison.md``. Run::

    .venv/bin/python benchmarks/vs_flatsys.py           # full: 30 parking problems
    .venv/bin/python benchmarks/vs_flatsys.py --quick   # tiny (or CHAINEDFORM_BENCH_QUICK=1)

The quick mode writes no file unless ``--out`` is given.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from _common_models import (
    failure_summary,
    fmt,
    fmt_seconds,
    is_quick,
    machine_line,
    markdown_table,
    median,
    run_guarded,
)
from scipy.integrate import solve_ivp

import chainedform as cf
from chainedform.vehicles import KinematicCar, plan_vehicle, simulate_vehicle

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "flatsys_comparison.md"

#: Wheelbase (m) of python-control's example car, used by every method.
WHEELBASE = 3.0
CAR = KinematicCar(wheelbase=WHEELBASE)
#: Steering limit (rad) every method must stay below: ``KinematicCar``'s default lock.
MAX_STEERING = CAR.max_steering
#: Relative end error above which a run fails (error / max(1 m, travel)).
END_TOLERANCE = 1e-6
#: Times at which the peaks are sampled (plus every switching time of our plans).
N_GRID = 501
#: Right-hand-side evaluations after which the flatsys simulation gives up.
MAX_RHS = 20_000
#: Speed (m/s) at both ends of the flatsys "rolling" variant of the parking problems.
ROLL_SPEED = 1.0
#: Planning time budget passed to ``time_call``: calls faster than this are repeated.
TIMING = {"budget": 0.02, "max_repeats": 50}


@dataclass(frozen=True)
class Case:
    """One problem: rest poses ``(x, y, th)`` (m, m, rad), duration (s), flatsys end speed.

    ``end_speed`` is the speed flatsys is asked for at both ends of its own version
    of the problem (the documentation's lane change drives at 10 m/s); chainedform
    plans from pose to pose with straight wheels and leaves the end speeds free.
    """

    name: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    duration: float
    end_speed: float = 0.0

    @property
    def travel(self) -> float:
        """``max(1, abs(dx), abs(dy))`` in m: the scale of the relative end error."""
        d = np.subtract(self.goal[:2], self.start[:2])
        return float(max(1.0, *np.abs(d)))

    @property
    def ahead(self) -> float:
        """Goal offset in m along the start's heading (negative: behind)."""
        c, s = math.cos(self.start[2]), math.sin(self.start[2])
        return c * (self.goal[0] - self.start[0]) + s * (self.goal[1] - self.start[1])


LANE_CHANGE = Case("lane change", (0.0, -2.0, 0.0), (100.0, 2.0, 0.0), 10.0, end_speed=10.0)


def parking_cases(count: int, seed: int) -> list[Case]:
    """Random parallel-parking offsets between poses with straight wheels, 10 s each.

    Start ``x0, y0 ~ U[-1, 1]`` m, ``th0 ~ U[-0.2, 0.2]`` rad. In the start's frame
    the goal lies ``abs(dx) ~ U[4, 16]`` m ahead or behind (equally likely) and one
    lane to either side, ``abs(dy) ~ U[2, 3]`` m, with a heading change
    ``U[-0.1, 0.1]`` rad. Seeded by ``numpy.random.default_rng(seed)``.
    """
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        x0, y0 = rng.uniform(-1.0, 1.0, 2)
        th0 = rng.uniform(-0.2, 0.2)
        dx = rng.choice([-1.0, 1.0]) * rng.uniform(4.0, 16.0)
        dy = rng.choice([-1.0, 1.0]) * rng.uniform(2.0, 3.0)
        dth = rng.uniform(-0.1, 0.1)
        c, s = math.cos(th0), math.sin(th0)
        goal = (x0 + c * dx - s * dy, y0 + s * dx + c * dy, th0 + dth)
        out.append(Case(f"parking {i}", (x0, y0, th0), goal, 10.0, end_speed=ROLL_SPEED))
    return out


@dataclass(frozen=True)
class Run:
    """One method on one problem."""

    method: str
    seconds: float = math.nan
    chained_seconds: float = math.nan  # chainedform: the cf.plan call inside plan_vehicle
    duration: float = math.nan
    end_error: float = math.nan  # max abs over (x, y, th, phi), m and rad
    peak_phi: float = math.nan  # rad
    peak_v: float = math.nan  # m/s
    failure: str | None = None


def _end_error(final: np.ndarray, case: Case) -> float:
    """``max abs`` of the end's ``(x, y, th, phi)`` minus the goal (heading wrapped)."""
    goal = np.array([*case.goal, 0.0])
    diff = np.asarray(final, dtype=np.float64) - goal
    diff[2] = (diff[2] + math.pi) % (2.0 * math.pi) - math.pi
    return float(np.max(np.abs(diff)))


def _judge(run: Run, case: Case) -> Run:
    """Add the steering and end-error failures to a run that planned."""
    if run.failure is not None:
        return run
    failure = None
    if not run.peak_phi < MAX_STEERING:
        failure = "steering beyond limit"
    elif not math.isfinite(run.end_error):
        failure = "simulation failed"
    elif run.end_error / case.travel > END_TOLERANCE:
        failure = "end error"
    return Run(**{**run.__dict__, "failure": failure})


# ------------------------------------------------------------------ chainedform
def steering_bound() -> float:
    """``max_abs_xi2`` that keeps ``abs(phi)`` below 0.99 of the lock.

    ``abs(tan phi) = L abs(xi2) cos^3(th) <= L abs(xi2)``.
    """
    return 0.99 * math.tan(MAX_STEERING) / WHEELBASE


def default_options(method: str, case: Case) -> dict[str, Any]:
    """The case's duration where the method takes one; otherwise its defaults."""
    return (
        {"total_duration": case.duration}
        if "total_duration" in cf.get_method(method).options
        else {}
    )


def steering_options(method: str, case: Case) -> dict[str, Any]:
    """Only the steering bound ``max_abs_xi2`` (equal phases of the default duration:
    state switching on chains longer than three coordinates has no time split)."""
    return {"max_abs_xi2": steering_bound()}


#: Excursion ``a / w`` (m) of ``xi1 = x`` in every sinusoidal Murray-Sastry stage of
#: the tuned row: the larger it is, the smaller the ``u2`` amplitude (and the steering)
#: each stage needs, and the faster the car drives.
MS_EXCURSION = 4.5


def murray_sastry_tuned(method: str, case: Case) -> dict[str, Any]:
    """Three stages sharing the case's duration, ``a = 2 pi MS_EXCURSION / T``."""
    stage = case.duration / 3.0  # stage 1 (x, xi2), then one stage each for xi3, xi4
    return {
        "convention": "fixed_u1",
        "stage_duration": stage,
        "u1_amplitude": 2.0 * math.pi * MS_EXCURSION / stage,
    }


@dataclass(frozen=True)
class OurConfig:
    """A chainedform method and how its options are chosen for a case."""

    label: str
    method: str
    options: Callable[[str, Case], dict[str, Any]]


OUR_CONFIGS = (
    OurConfig("state_switching (max_abs_xi2 from the lock)", "state_switching", steering_options),
    OurConfig("murray_sastry", "murray_sastry", default_options),
    OurConfig(
        f"murray_sastry (fixed_u1, x excursion {MS_EXCURSION:g} m)",
        "murray_sastry",
        murray_sastry_tuned,
    ),
    OurConfig("min_energy", "min_energy", default_options),
)


def run_ours(config: OurConfig, case: Case) -> Run:
    """``plan_vehicle`` on the car (timed), peaks on a grid, ``simulate_vehicle``."""
    opts = config.options(config.method, case)
    start, goal = (*case.start, 0.0), (*case.goal, 0.0)
    out = run_guarded(
        lambda: plan_vehicle(CAR, start, goal, method=config.method, **opts), **TIMING
    )
    if not out.ok:
        return Run(config.label, failure=out.error)
    traj = out.value
    z0, zf = CAR.to_chained(start), CAR.to_chained(goal)
    inner = run_guarded(
        lambda: cf.plan(z0, zf, model=CAR.model, method=config.method, **opts), **TIMING
    )
    _, q, f = traj.sample(N_GRID)
    sim = run_guarded(lambda: simulate_vehicle(traj).final_state, budget=0.0)
    run = Run(
        config.label,
        seconds=out.seconds,
        chained_seconds=inner.seconds,
        duration=float(traj.duration),
        end_error=_end_error(sim.value, case) if sim.ok else math.nan,
        peak_phi=float(np.max(np.abs(q[:, 3]))),
        peak_v=float(np.max(np.abs(f[:, 0]))),
    )
    return _judge(run, case)


# ------------------------------------------------------------ python-control side
def car_flat_flag(
    x: np.ndarray, u: np.ndarray, params: dict[str, Any] | None = None
) -> list[np.ndarray]:
    """Flat flag of the car: ``(x, x', x'')`` and ``(y, y', y'')`` of the rear axle.

    With ``v' = 0`` (as in python-control's example): ``x' = v cos th``,
    ``y' = v sin th``, ``x'' = -v th' sin th``, ``y'' = v th' cos th`` and
    ``th' = v tan(delta) / L``.
    """
    length = (params or {}).get("wheelbase", WHEELBASE)
    th, v = x[2], u[0]
    rate = v * math.tan(u[1]) / length
    c, s = math.cos(th), math.sin(th)
    return [np.array([x[0], v * c, -v * rate * s]), np.array([x[1], v * s, v * rate * c])]


def car_from_flag(
    zflag: Sequence[np.ndarray], params: dict[str, Any] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """State and input from the flat flag, as the example does it.

    ``th = atan2(y', x')`` (the car drives forward), ``v = x' cos th + y' sin th``
    and ``tan(delta) = L (y'' cos th - x'' sin th) / v^2`` (``L`` times the
    curvature), evaluated as ``atan2``, so ``delta -> +-pi/2`` where ``v -> 0``.
    """
    length = (params or {}).get("wheelbase", WHEELBASE)
    zx, zy = zflag
    th = math.atan2(zy[1], zx[1])
    c, s = math.cos(th), math.sin(th)
    v = zx[1] * c + zy[1] * s
    delta = math.atan2(length * (zy[2] * c - zx[2] * s), v * v)
    return np.array([zx[0], zy[0], th]), np.array([v, delta])


def car_rhs(
    t: float, x: np.ndarray, u: np.ndarray, params: dict[str, Any] | None = None
) -> np.ndarray:
    """``(v cos th, v sin th, v tan(delta) / L)``: the example's car kinematics."""
    length = (params or {}).get("wheelbase", WHEELBASE)
    return np.array([u[0] * math.cos(x[2]), u[0] * math.sin(x[2]), u[0] * math.tan(u[1]) / length])


@dataclass(frozen=True)
class FlatVariant:
    """One way of calling ``flatsys.point_to_point``.

    ``ends`` is ``"own"`` (the case's ``end_speed`` at both ends, flatsys' own
    problem), ``"rest"`` (speed 0) or ``"rolling"`` (``ROLL_SPEED``, forward or
    backward towards the goal); ``options(ctl, system, case, x_goal, u_goal)``
    returns the keyword arguments (time points, basis, cost, constraints).
    """

    label: str
    ends: str
    options: Callable[..., dict[str, Any]]


def _plain(ctl: Any, system: Any, case: Case, xf: Any, uf: Any) -> dict[str, Any]:
    return {"timepts": case.duration}


def _poly6(ctl: Any, system: Any, case: Case, xf: Any, uf: Any) -> dict[str, Any]:
    return {"timepts": case.duration, "basis": ctl.flatsys.PolyFamily(6)}


def _example_cost(ctl: Any, system: Any, xf: Any, uf: Any) -> Any:
    # The example's integral cost: lateral error and inputs around the goal.
    return ctl.optimal.quadratic_cost(
        system, np.diag([0.0, 0.1, 0.0]), np.diag([0.1, 1.0]), x0=xf, u0=uf
    )


def _cost(ctl: Any, system: Any, case: Case, xf: Any, uf: Any) -> dict[str, Any]:
    return {
        "timepts": np.linspace(0.0, case.duration, 10),
        "basis": ctl.flatsys.PolyFamily(8),
        "cost": _example_cost(ctl, system, xf, uf),
    }


def _cost_lane_limits(ctl: Any, system: Any, case: Case, xf: Any, uf: Any) -> dict[str, Any]:
    # The example's third approach: 8..12 m/s, steering within 0.1 rad, B-splines.
    return {
        "timepts": np.linspace(0.0, case.duration, 10),
        "basis": ctl.flatsys.BSplineFamily([0.0, case.duration / 2, case.duration], 6),
        "cost": _example_cost(ctl, system, xf, uf),
        "constraints": [ctl.optimal.input_range_constraint(system, [8.0, -0.1], [12.0, 0.1])],
    }


def _cost_steering_limit(ctl: Any, system: Any, case: Case, xf: Any, uf: Any) -> dict[str, Any]:
    # The same cost, with the car's steering lock as an input constraint.
    lock = 0.99 * MAX_STEERING
    return {
        "timepts": np.linspace(0.0, case.duration, 10),
        "basis": ctl.flatsys.PolyFamily(8),
        "cost": _example_cost(ctl, system, xf, uf),
        "constraints": [ctl.optimal.input_range_constraint(system, [-10.0, -lock], [10.0, lock])],
    }


LANE_VARIANTS = (
    FlatVariant("flatsys, default basis, 10 m/s ends", "own", _plain),
    FlatVariant("flatsys, PolyFamily(6), 10 m/s ends", "own", _poly6),
    FlatVariant("flatsys + cost, PolyFamily(8), 10 m/s ends", "own", _cost),
    FlatVariant("flatsys + cost + input range, B-splines, 10 m/s ends", "own", _cost_lane_limits),
    FlatVariant("flatsys, default basis, ends at rest", "rest", _plain),
)
PARKING_VARIANTS = (
    FlatVariant("flatsys, default basis, ends at rest", "rest", _plain),
    FlatVariant(f"flatsys, default basis, ends rolling at {ROLL_SPEED:g} m/s", "rolling", _plain),
    FlatVariant(
        f"flatsys + cost + steering limit, PolyFamily(8), ends rolling at {ROLL_SPEED:g} m/s",
        "rolling",
        _cost_steering_limit,
    ),
)


class _TooManySteps(RuntimeError):
    pass


def _simulate_flat(traj: Any, case: Case) -> np.ndarray:
    """Integrate the car under the trajectory's inputs; end ``(x, y, th, delta(T))``."""
    count = 0

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        nonlocal count
        count += 1
        if count > MAX_RHS:
            raise _TooManySteps
        return car_rhs(t, x, traj.eval([t])[1][:, 0])

    sol = solve_ivp(
        rhs, (0.0, case.duration), np.array(case.start), method="DOP853", rtol=1e-10, atol=1e-12
    )
    if not sol.success:
        raise RuntimeError(sol.message)
    delta_end = traj.eval([case.duration])[1][1, 0]
    return np.array([*sol.y[:, -1], delta_end])


def run_flatsys(ctl: ModuleType, system: Any, variant: FlatVariant, case: Case) -> Run:
    """``point_to_point`` (timed), peaks on a grid, simulation of the car."""
    speed = {"own": case.end_speed, "rest": 0.0}.get(variant.ends)
    if speed is None:  # rolling towards the goal, forward or backward
        speed = math.copysign(ROLL_SPEED, case.ahead)
    u0 = uf = [speed, 0.0]
    kwargs = variant.options(ctl, system, case, list(case.goal), uf)
    timepts = kwargs.pop("timepts")

    def call() -> Any:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # failures show in traj.success and below
            return ctl.flatsys.point_to_point(
                system, timepts, list(case.start), u0, list(case.goal), uf, **kwargs
            )

    out = run_guarded(call, **TIMING)
    if not out.ok:
        return Run(variant.label, failure=out.error)
    traj = out.value
    _, ud = traj.eval(np.linspace(0.0, case.duration, N_GRID))
    run = Run(
        variant.label,
        seconds=out.seconds,
        duration=case.duration,
        peak_phi=float(np.max(np.abs(ud[1]))),
        peak_v=float(np.max(np.abs(ud[0]))),
    )
    if getattr(traj, "success", True) is False:
        return Run(**{**run.__dict__, "failure": "optimizer failed"})
    if run.peak_phi >= 0.5 * math.pi - 1e-9:  # delta = +-90 deg: tan(delta) infinite
        return Run(**{**run.__dict__, "failure": "steering singular (90 deg)"})
    sim = run_guarded(lambda: _simulate_flat(traj, case), budget=0.0)
    if sim.ok:
        run = Run(**{**run.__dict__, "end_error": _end_error(sim.value, case)})
    return _judge(run, case)


def flat_system(ctl: ModuleType) -> Any:
    """The car as a ``control.flatsys.FlatSystem``, built as in python-control's example."""
    return ctl.flatsys.FlatSystem(
        car_flat_flag,
        car_from_flag,
        car_rhs,
        inputs=("v", "delta"),
        outputs=("x", "y", "theta"),
        states=("x", "y", "theta"),
    )


# ---------------------------------------------------------------------- tables
def lane_table(runs: Sequence[Run], ends: Sequence[str]) -> str:
    rows = [
        [
            r.method,
            e,
            fmt_seconds(r.seconds),
            fmt_seconds(r.chained_seconds),
            fmt(r.duration),
            fmt(r.end_error, 2),
            fmt(r.peak_phi),
            fmt(r.peak_v),
            r.failure or "ok",
        ]
        for r, e in zip(runs, ends, strict=True)
    ]
    return markdown_table(
        (
            "method",
            "end speeds",
            "plan time",
            "chained plan",
            "duration [s]",
            "end error [m, rad]",
            "peak abs(phi) [rad]",
            "peak abs(v) [m/s]",
            "result",
        ),
        rows,
    )


def parking_table(groups: dict[str, list[Run]]) -> str:
    rows = []
    for name, runs in groups.items():
        fails = [r.failure for r in runs if r.failure is not None]
        planned = [r for r in runs if math.isfinite(r.seconds)]
        rows.append(
            [
                name,
                f"{len(runs) - len(fails)} / {len(runs)}",
                failure_summary(fails),
                fmt_seconds(median([r.seconds for r in planned])),
                fmt_seconds(median([r.chained_seconds for r in planned])),
                fmt(median([r.end_error for r in planned]), 2),
                fmt(
                    max(
                        (r.end_error for r in planned if math.isfinite(r.end_error)),
                        default=math.nan,
                    ),
                    2,
                ),
                fmt(median([r.peak_phi for r in planned])),
                fmt(max((r.peak_phi for r in planned), default=math.nan)),
                fmt(median([r.peak_v for r in planned])),
            ]
        )
    return markdown_table(
        (
            "method",
            "ok / problems",
            "failures",
            "plan time median",
            "chained plan median",
            "end error median [m, rad]",
            "end error max",
            "peak abs(phi) median [rad]",
            "peak abs(phi) max",
            "peak abs(v) median [m/s]",
        ),
        rows,
    )


def _ours_available() -> tuple[list[OurConfig], list[str]]:
    """Configurations whose method plans the car's chained form now, and missing methods."""
    present: list[OurConfig] = []
    missing: list[str] = []
    for config in OUR_CONFIGS:
        m = config.method
        if m in cf.available_methods() and CAR.model in cf.get_method(m).capabilities.models:
            present.append(config)
        elif m not in missing:
            missing.append(m)
    return present, missing


def _reached(run: Run, case: Case) -> bool:
    return math.isfinite(run.end_error) and run.end_error / case.travel <= END_TOLERANCE


def findings(groups: dict[str, list[Run]], cases: Sequence[Case]) -> list[str]:
    """Sentences computed from the parking runs (no hand-written numbers)."""
    lines = []
    behind = [i for i, c in enumerate(cases) if c.ahead < 0]
    ahead = [i for i, c in enumerate(cases) if c.ahead >= 0]
    rolling = PARKING_VARIANTS[1].label
    if rolling in groups:
        runs = groups[rolling]
        hit_b = sum(_reached(runs[i], cases[i]) for i in behind)
        hit_a = sum(_reached(runs[i], cases[i]) for i in ahead)
        lines.append(
            f"- flatsys with rolling ends reached the goal pose (steering lock aside) on "
            f"{hit_a} of the {len(ahead)} problems whose goal lies ahead and on {hit_b} of the "
            f"{len(behind)} whose goal lies behind."
        )
    limited = PARKING_VARIANTS[2].label
    if limited in groups:
        over = sum(r.failure == "steering beyond limit" for r in groups[limited])
        lines.append(
            f"- flatsys' steering constraint holds at its 10 time points only: on {over} of "
            f"{len(cases)} problems its optimizer reported success while `abs(delta)` passed "
            "the lock between them."
        )
    for label, runs in groups.items():
        if label.startswith("flatsys"):
            continue
        lock = sum(r.failure == "ChartError" for r in runs)
        ok = sum(r.failure is None for r in runs)
        lines.append(
            f"- {label}: {ok} of {len(runs)} planned within the lock"
            + (f"; {lock} refused because the plan would pass it (`ChartError`)." if lock else ".")
        )
    return lines


def document(
    lane: str,
    parking: str,
    found: list[str],
    missing: list[str],
    count: int,
    seed: int,
    wall: float,
    ctl_version: str,
) -> str:
    absent = (
        f"\n{', '.join(missing)} did not plan for this car's chained form when this page was "
        "generated, so it is not in the tables.\n"
        if missing
        else ""
    )
    found_text = "\n".join(found)
    return f"""# Kinematic car: python-control's flatsys and chainedform

python-control (`control.flatsys`, version {ctl_version}) plans the rear-axle kinematic car
through its flat output, the position `(x, y)` of the rear axle: a polynomial (or B-spline)
flat output is fitted to the end conditions, and the states and inputs follow from it.
chainedform plans the same car (`KinematicCar(wheelbase={WHEELBASE:g})`) in its chained
form `ChainedForm(order=1, length=4)` and maps the exact plan back. The car is kinematic:
every pose is a rest state and the speed may jump at the ends, so chainedform plans from
pose to pose with straight wheels (`phi = 0`) at both ends and imposes no end speed.
Both sides use the same wheelbase, {WHEELBASE:g} m, and the same steering lock,
`max_steering = {MAX_STEERING:g}` rad ({math.degrees(MAX_STEERING):.1f} deg).

The flatsys system is built as in python-control's kinematic-car example: states
`(x, y, th)`, inputs speed `v` and steering angle `delta`, flat flag with `v' = 0` at the
ends, heading `th = atan2(y', x')` and `tan(delta) = L * curvature`. Our car has the
steering angle `phi` as a state and the steering rate as its input; for comparison,
flatsys' `delta` plays the part of `phi`.

## How it is measured

- Plan time: wall time of `flatsys.point_to_point` or of `plan_vehicle` (which maps the
  poses, plans, and checks the heading and the steering along the whole plan),
  `time.perf_counter`; calls under 20 ms are repeated and averaged. "Chained plan" is the
  `cf.plan` call inside `plan_vehicle` alone, timed the same way.
- End error: the largest of `abs(x - x_goal)`, `abs(y - y_goal)`, `abs(th - th_goal)` and
  `abs(phi)` at the end (m and rad), after simulating the car open loop under the planned
  inputs: for flatsys its `(v, delta)` integrated with `solve_ivp` (DOP853, rtol 1e-10) on
  its car model, for chainedform `simulate_vehicle` (the physical car, DOP853, rtol 1e-12).
- Peaks: `abs(phi)` (flatsys: `abs(delta)`) and `abs(v)` on {N_GRID} evenly spaced times
  (chainedform: plus every switching time).
- A run fails when planning raises (listed by exception class; chainedform's
  `plan_vehicle` raises `ChartError` for a plan that would reach the steering lock), when
  flatsys' optimizer reports failure, when the steering reaches the lock (for flatsys,
  `abs(delta)` reaching 90 deg is reported as singular: the model's `tan(delta)` is infinite
  there), or when the end error exceeds {END_TOLERANCE:g} times `max(1 m, travel)`.
- chainedform methods run with their defaults, and with the problem's duration where they
  take one (`total_duration`, here `min_energy`). State switching gets
  `max_abs_xi2 = 0.99 tan(max_steering) / L`, which keeps `abs(phi)` below the lock
  (`abs(tan phi) = L abs(xi2) cos^3(th)`), and keeps its default equal phases of 1 s (on
  this chain it has no time split, so its duration is its own). The second `murray_sastry`
  row chooses its amplitudes: three stages of a third of the duration each,
  `convention="fixed_u1"` and `u1_amplitude = 2 pi {MS_EXCURSION:g} m / stage_duration`, so
  that `x` swings by {MS_EXCURSION:g} m in every sinusoidal stage; the wider the swing, the
  smaller the steering each stage needs.
{absent}
## The lane change of python-control's documentation

From `(x, y, th) = (0, -2, 0)` to `(100, 2, 0)` in 10 s. flatsys' own problem drives at
10 m/s at both ends ("v = 10 m/s"); the flatsys row "v = 0" asks for speed 0 at both
ends instead; chainedform leaves the end speeds free ("v free"). Every method ends with
straight wheels. flatsys runs with its default basis (a polynomial of
`2 (states + inputs) = 10` terms), with the example's `PolyFamily(6)`, with the example's
integral cost (lateral error and inputs around the goal; `PolyFamily(8)`, 10 time points)
and with that cost plus the example's input range (8 to 12 m/s, `abs(delta) <= 0.1` rad;
B-splines of degree 6 on two intervals).

{lane}

## Random parking problems

{count} problems (seed {seed}): start `x0, y0 ~ U[-1, 1]` m, `th0 ~ U[-0.2, 0.2]` rad; in the
start's frame the goal lies `abs(dx) ~ U[4, 16]` m ahead or behind (equally likely) and one
lane to either side, `abs(dy) ~ U[2, 3]` m, with heading change `U[-0.1, 0.1]` rad; straight
wheels at both ends, 10 s. flatsys needs an end speed: "ends at rest" asks for 0, "ends
rolling" for {ROLL_SPEED:g} m/s at both ends, forward or backward towards the goal; the
constrained row adds the steering lock as an input range (`abs(delta) <= 0.99
max_steering`, `abs(v) <= 10` m/s) to the example's cost.

{parking}

## Reading the results

- At speed 0 the flat output `(x, y)` and its first two derivatives say nothing about the
  heading, and the example's maps give `delta = +-90 deg` there: with these maps flatsys
  cannot plan a motion that starts or ends at speed 0. Rolling ends restore the heading,
  but the maps take `th = atan2(y', x')`, so a motion that backs up comes out turned by
  180 deg. chainedform's coordinates `(x, tan(phi) / (L cos^3 th), tan th, y)` hold the
  heading and the steering angle of every pose at any speed, so no end speed is chosen.
{found_text}

Measured on {machine_line()}; the whole run took {wall:.0f} s. Regenerate with
`python benchmarks/vs_flatsys.py`.
"""


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny run (one parking problem)")
    parser.add_argument("--problems", type=int, default=None, help="parking problems")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help=f"Markdown file (default {DOC})")
    args = parser.parse_args(argv)
    try:  # optional dependency: pip install 'chainedform[control]'
        import control
        import control.flatsys
        import control.optimal
    except ImportError:
        print("python-control is not installed (pip install 'chainedform[control]'); skipped")
        return 0
    quick = is_quick(args.quick)
    count = args.problems or (1 if quick else 30)
    t0 = time.perf_counter()
    system = flat_system(control)
    ours, missing = _ours_available()
    if missing:
        print(f"not planning for {CAR.model} yet: {', '.join(missing)}")

    lane_variants = LANE_VARIANTS[:1] + LANE_VARIANTS[-1:] if quick else LANE_VARIANTS
    lane_runs = [run_flatsys(control, system, v, LANE_CHANGE) for v in lane_variants]
    lane_runs += [run_ours(c, LANE_CHANGE) for c in ours]
    ends = [("v = 10 m/s" if v.ends == "own" else "v = 0") for v in lane_variants]
    ends += ["v free"] * len(ours)
    lane = lane_table(lane_runs, ends)
    print(lane, flush=True)

    cases = parking_cases(count, args.seed)
    variants = PARKING_VARIANTS[1:2] if quick else PARKING_VARIANTS
    groups: dict[str, list[Run]] = {v.label: [] for v in variants}
    groups.update({c.label: [] for c in ours})
    for case in cases:
        for v in variants:
            groups[v.label].append(run_flatsys(control, system, v, case))
        for c in ours:
            groups[c.label].append(run_ours(c, case))
    parking = parking_table(groups)
    wall = time.perf_counter() - t0
    print()
    print(parking)
    found = findings(groups, cases)
    print("\n".join(found))
    print(f"\n{machine_line()}, python-control {control.__version__}; {wall:.0f} s")
    out = args.out if args.out is not None else (None if quick else DOC)
    if out is not None:
        text = document(lane, parking, found, missing, count, args.seed, wall, control.__version__)
        out.write_text(text, encoding="utf-8")
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
