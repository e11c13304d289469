"""Plan and trajectory files: every malformed file is a PlanFormatError, every valid one
round-trips; the limits on what a file holds; exact peaks of long polynomials in little time."""

from __future__ import annotations

import copy
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import chainedform as cf
from chainedform import _file_checks as fc
from chainedform import _limits as limits
from chainedform import _quasipoly as qp
from chainedform.vehicles import load_trajectory, plan_vehicle, trajectory_from_dict


def _valid_files() -> list[dict[str, Any]]:
    """One plan file of every built-in segment kind, a longer chain and an empty plan."""
    paper = cf.plan([3, 0.5, 1], [0, 0, 0])
    poly = cf.Plan(
        np.zeros(6),
        (
            cf.PolynomialSegment(0.0, 1.0, np.array([1.0, -2.0, 0.5]), np.array([0.0, 1.0])),
            cf.HarmonicSegment(1.0, 2.0, 0.3, -0.2),
            cf.FourierSegment(
                3.0, 1.5, *(np.array(c) for c in ([0.0, 1.0], [0.0, 0.5], [0.2], [0.0, 0.0, 0.1]))
            ),
        ),
        meta={"goal": [0.0] * 6, "note": "mixed"},
    )
    car = cf.plan([1.0, 0.2, 0.3, 0.1], [0, 0, 0, 0], model=cf.ChainedForm(order=1, length=4))
    empty = cf.Plan(np.ones(6), (), t0=2.0)
    return [json.loads(json.dumps(p.to_dict())) for p in (paper, poly, car, empty)]


VALID = _valid_files()

#: Values a mutation puts somewhere in a file: wrong types, bools, extreme and odd numbers.
ODD_VALUES = st.sampled_from(
    [
        True,
        False,
        None,
        "1",
        "abc",
        1.7,
        -1,
        0,
        2,
        1.0,
        -0.0,
        1e308,
        -1e308,
        5e-324,
        1e-300,
        2**53 + 1,
        [],
        {},
        [[1.0, 2.0], [3.0, 4.0]],
        [True, 1.0],
        ["1.0"],
        {"a": 1},
        [[[[[[[[1.0]]]]]]]],
    ]
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to an entry of a JSON tree."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out.extend(_paths(value, (*prefix, key)))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            out.extend(_paths(value, (*prefix, k)))
    return out


def _mutate(data: Any, path: tuple[Any, ...], action: str, value: Any) -> Any:
    data = copy.deepcopy(data)
    parent = data
    for part in path[:-1]:
        parent = parent[part]
    key = path[-1]
    if action == "delete":
        del parent[key]
    elif action == "wrap":  # one more level of nesting: a scalar becomes [scalar]
        parent[key] = [parent[key]]
    else:
        parent[key] = value
    return data


def _round_trips(plan: cf.Plan) -> None:
    text = json.dumps(plan.to_dict())
    again = cf.plan_from_dict(fc.parse_json(text, "again"))
    assert json.dumps(again.to_dict()) == text
    assert again.model == plan.model and len(again) == len(plan)


@settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    index=st.integers(0, len(VALID) - 1),
    choice=st.integers(0, 10**6),
    action=st.sampled_from(["delete", "set", "set", "set", "wrap"]),
    value=ODD_VALUES,
)
def test_mutated_files_load_and_round_trip_or_are_refused(
    index: int, choice: int, action: str, value: Any
) -> None:
    base = VALID[index]
    paths = _paths(base)
    path = paths[choice % len(paths)]
    data = _mutate(base, path, action, value)
    try:
        plan = cf.plan_from_dict(data)
    except cf.PlanFormatError:
        return
    _round_trips(plan)


@pytest.mark.parametrize(
    "literal", ["NaN", "Infinity", "-Infinity", "1e999", "-2e400", "1" + "0" * 400]
)
@pytest.mark.parametrize("key", ["duration", "displacement", "start", "input"])
def test_non_finite_and_huge_literals_are_refused_where_numbers_are_used(
    literal: str, key: str
) -> None:
    text = json.dumps(VALID[0]).replace(f'"{key}": ', f'"{key}": {literal}, "_old": ', 1)
    with pytest.raises(cf.PlanFormatError, match=r"phases\[0\]\.|finite|float range"):
        cf.plan_from_dict(fc.parse_json(text, "f.json"))


def test_non_finite_numbers_in_free_metadata_load_but_not_in_the_goal() -> None:
    text = json.dumps(VALID[1]).replace('"note": "mixed"', '"note": NaN, "big": 1e999')
    plan = cf.plan_from_dict(fc.parse_json(text, "f.json"))
    assert math.isnan(plan.meta["note"]) and plan.meta["big"] == math.inf  # type: ignore[index]
    status = json.dumps(dict(VALID[0], status={"verified": True, "margins": {"u": "NaN"}}))
    assert cf.plan_from_dict(fc.parse_json(status.replace('"NaN"', "NaN"), "f")).status
    bad = json.dumps(VALID[1]).replace('"goal": [0.0,', '"goal": [NaN,', 1)
    with pytest.raises(cf.PlanFormatError, match=r"meta\.goal\[0\] is NaN"):
        cf.plan_from_dict(fc.parse_json(bad, "f.json"))
    for goal in ([0.0] * 5, "0", [True] * 6):
        data = copy.deepcopy(VALID[1])
        data["meta"]["goal"] = goal
        with pytest.raises(cf.PlanFormatError, match=r"meta\.goal"):
            cf.plan_from_dict(data)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("input", 1.7, "input must be 1 or 2, got 1.7"),
        ("input", True, "input must be 1 or 2, got the boolean true"),
        ("input", 2.0, "input must be 1 or 2"),
        ("input", "1", "input must be 1 or 2"),
        ("start", "0", "start must be a number"),
        ("duration", False, "duration must be a number"),
    ],
)
def test_phase_fields_are_typed(key: str, value: Any, match: str) -> None:
    data = copy.deepcopy(VALID[0])
    data["phases"][0][key] = value
    with pytest.raises(cf.PlanFormatError, match=match):
        cf.plan_from_dict(data)


@pytest.mark.parametrize("version", [True, 1.0, "1", None, 2])
def test_only_the_integer_version_is_read(version: Any) -> None:
    data = dict(VALID[0], version=version)
    with pytest.raises(cf.PlanFormatError, match="version"):
        cf.plan_from_dict(data)


def test_coefficient_arrays_are_flat_and_limited() -> None:
    data = copy.deepcopy(VALID[1])
    data["phases"][0]["u1"] = [[1.0, 2.0], [3.0, 4.0]]
    with pytest.raises(cf.PlanFormatError, match=r"phases\[0\]\.u1 must be a flat array"):
        cf.plan_from_dict(data)
    data["phases"][0]["u1"] = [0.0] * (limits.MAX_COEFFICIENTS + 1)
    with pytest.raises(cf.PlanFormatError, match="more than the limit of 4096"):
        cf.plan_from_dict(data)
    data["phases"][0]["u1"] = [0.0] * limits.MAX_COEFFICIENTS  # the limit itself loads
    first = cf.plan_from_dict(data).segments[0]
    assert isinstance(first, cf.PolynomialSegment) and first.u1.size == limits.MAX_COEFFICIENTS
    data = copy.deepcopy(VALID[1])
    data["phases"][2]["u2_sin"] = [0.0] * (limits.MAX_FOURIER_TERMS + 1)
    with pytest.raises(cf.PlanFormatError, match="u2_sin holds 257 numbers"):
        cf.plan_from_dict(data)


def test_segment_and_model_limits() -> None:
    data = copy.deepcopy(VALID[0])
    data["phases"] = data["phases"] * (limits.MAX_SEGMENTS // len(data["phases"]) + 1)
    with pytest.raises(cf.PlanFormatError, match="more than the limit of 100000"):
        cf.plan_from_dict(data)
    data = dict(VALID[0], model={"order": 1000, "length": 1000})
    with pytest.raises(cf.PlanFormatError, match="more than the limit of 1000"):
        cf.plan_from_dict(data)


def test_deep_nesting_and_size(tmp_path: Path) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 200_000 + "]" * 200_000)
    with pytest.raises(cf.PlanFormatError, match="nested too deeply"):
        cf.load_plan(deep)
    nested = copy.deepcopy(VALID[0])
    node = nested["meta"]
    for _ in range(limits.MAX_DEPTH):
        node["x"] = {}
        node = node["x"]
    with pytest.raises(cf.PlanFormatError, match="deeper than 32"):
        cf.plan_from_dict(nested)
    big = tmp_path / "big.json"
    with big.open("wb") as handle:
        handle.truncate(limits.MAX_FILE_BYTES + 1)
    with pytest.raises(cf.PlanFormatError, match="larger than the limit"):
        cf.load_plan(big)
    latin = tmp_path / "latin.json"
    latin.write_bytes(b'{"format": "\xe9"}')
    with pytest.raises(cf.PlanFormatError, match="UTF-8"):
        cf.load_plan(latin)


def _shifted(t0: float, durations: list[float], gap: float = 0.0) -> dict[str, Any]:
    """The paper plan's phases with the given durations from ``t0``; ``gap`` after phase 1."""
    data = copy.deepcopy(VALID[0])
    t = t0
    for k, (phase, dur) in enumerate(zip(data["phases"], durations, strict=False)):
        phase["start"], phase["duration"] = t, dur
        t = t + dur + (gap if k == 1 else 0.0)
    data["phases"] = data["phases"][: len(durations)]
    return data


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    exponent=st.integers(-3, 300),
    duration_exponent=st.integers(-6, 3),
    relative_gap=st.sampled_from([0.0, 1e-12, 1e-6, -1e-6, 1e-3, -0.5]),
)
def test_contiguity_is_relative_to_the_durations_at_any_absolute_time(
    exponent: int, duration_exponent: int, relative_gap: float
) -> None:
    t0, dur = 10.0**exponent, 10.0**duration_exponent
    data = _shifted(t0, [dur] * 4, gap=relative_gap * dur)
    resolved = dur >= limits.MIN_DURATION_SPACINGS * math.ulp(t0 + 4 * dur)
    try:
        plan = cf.plan_from_dict(data)
    except cf.PlanFormatError as exc:
        text = str(exc)
        # Refused: below the time's resolution, or a gap well beyond 1e-9 of the durations.
        assert (not resolved and "resolution" in text) or (
            abs(relative_gap) > limits.CONTIGUITY_RTOL and "contiguous" in text
        ), text
        return
    assert resolved and abs(relative_gap) <= 1e-6
    # The durations agree with the plan's span to the resolution of its times.
    total = sum(seg.duration for seg in plan.segments)
    assert abs(plan.duration - total) <= 1e-5 * total
    _round_trips(plan)


def test_millisecond_phases_at_epoch_times() -> None:
    with pytest.raises(cf.PlanFormatError, match="below the resolution"):
        cf.plan_from_dict(_shifted(1e9, [1e-3] * 4))
    with pytest.raises(cf.PlanFormatError, match="gap of"):
        cf.plan_from_dict(_shifted(1e9, [1.0] * 4, gap=1e-4))
    plan = cf.plan_from_dict(_shifted(1e9, [1.0] * 4))
    assert plan.duration == 4.0


def test_trajectory_files_are_hardened(tmp_path: Path) -> None:
    traj = plan_vehicle("hovercraft", [3.0, 2.0, 0.3], [0.0, 0.0, 0.0])
    data = json.loads(json.dumps(traj.to_dict()))
    assert trajectory_from_dict(data).duration == traj.duration
    cases = [
        (lambda d: d.update(vehicle="hovercraft"), "'vehicle' must be an object"),
        (lambda d: d["vehicle"].update(kind="boat"), "unknown vehicle 'boat'"),
        (lambda d: d["vehicle"]["params"].update(mass=True), "mass must be a number"),
        (lambda d: d["vehicle"]["params"].update(wings=2.0), "wings"),
        (lambda d: d.update(version=1.0), "'version' must be an integer"),
        (lambda d: d.update(max_angle="1"), "max_angle must be a number"),
        (lambda d: d.pop("plan"), "lacks the key 'plan'"),
        (lambda d: d["plan"]["phases"][0].update(input=1.7), r"phases\[0\]\.input"),
        (lambda d: d.update(max_angle=1e-9), "chart|max_angle"),
    ]
    for mutate, match in cases:
        bad = copy.deepcopy(data)
        mutate(bad)
        with pytest.raises(cf.PlanFormatError, match=match):
            trajectory_from_dict(bad)
    bad = copy.deepcopy(data)
    bad["summary"]["duration"] = float("nan")  # ignored when loading
    assert trajectory_from_dict(bad).duration == traj.duration
    path = tmp_path / "t.json"
    path.write_text(json.dumps(data).replace('"max_angle": ', '"max_angle": Infinity, "_": '))
    with pytest.raises(cf.PlanFormatError, match="max_angle is Infinity"):
        load_trajectory(path)


def test_public_functions_check_the_plan_type(tmp_path: Path) -> None:
    batch = cf.plan(np.array([[3, 0.5, 1], [1, 1, 1]]), [0, 0, 0])
    with pytest.raises(TypeError, match=r"save_plan: plan must be a chainedform\.Plan.*BatchPlan"):
        cf.save_plan(batch, tmp_path / "b.json")
    with pytest.raises(TypeError, match="plan must be"):
        cf.save_plan(None, tmp_path / "n.json")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"segments\[0\] must be a segment"):
        cf.Plan(np.zeros(6), ("x",))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="segments must be a sequence"):
        cf.Plan(np.zeros(6), 3)  # type: ignore[arg-type]


# ------------------------------------------------------------------ peaks of long polynomials
@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    n=st.integers(qp._COMPANION_MAX + 1, 120),
    seed=st.integers(0, 2**16),
    magnitude=st.sampled_from([1e-200, 1.0, 1e200]),
)
def test_long_polynomial_peaks_equal_the_companion_roots(
    n: int, seed: int, magnitude: float
) -> None:
    c = np.random.default_rng(seed).normal(size=n) * magnitude
    derivative = np.polynomial.polynomial.polyder(c / magnitude)
    roots = np.polynomial.polynomial.polyroots(derivative)
    points = [0.0, 1.0, *(r.real for r in roots if abs(r.imag) < 1e-9 and 0 < r.real < 1)]
    reference = float(np.max(np.abs(qp.evaluate(c[:, None], 0.0, np.array(points)))))
    # Both evaluate the same polynomial at its critical points; they differ by rounding.
    assert qp.abs_max(c[:, None], 0.0) == pytest.approx(reference, rel=1e-12)


def test_long_trigonometric_peaks_bound_a_dense_grid() -> None:
    rng = np.random.default_rng(3)
    for half in (25, 60):
        c = (rng.normal(size=2 * half + 1) + 1j * rng.normal(size=2 * half + 1))[None, :]
        c = 0.5 * (c + np.conj(c[:, ::-1]))  # a real function
        dense = np.max(np.abs(qp.evaluate(c, 2 * np.pi, np.linspace(0.0, 1.0, 100_001))))
        peak = qp.abs_max(c, 2 * np.pi)
        # The peak is attained at a critical point: never below the grid, barely above.
        assert dense <= peak * (1 + 1e-12) and peak <= dense * (1 + 1e-6)


def test_peak_inputs_of_the_longest_polynomial_a_file_may_hold_is_fast() -> None:
    u1 = np.random.default_rng(0).normal(size=limits.MAX_COEFFICIENTS)
    seg = cf.PolynomialSegment(0.0, 1.0, u1, np.array([1.0]))
    started = time.perf_counter()
    peak = seg.peak_inputs()
    elapsed = time.perf_counter() - started
    grid = np.max(np.abs(qp.evaluate(u1[:, None], 0.0, np.linspace(0.0, 1.0, 200_001))))
    assert grid <= peak[0] * (1 + 1e-12) and peak[1] == 1.0
    # About 0.2 s here (cubic companion roots took minutes); loose for a shared machine.
    assert elapsed < 10.0


_TRAJECTORY: list[dict[str, Any]] = []


def _trajectory_file() -> dict[str, Any]:
    if not _TRAJECTORY:  # planned once, on first use
        traj = plan_vehicle("unicycle", [1.0, 0.5, 0.2], [0.0, 0.0, 0.0])
        _TRAJECTORY.append(json.loads(json.dumps(traj.to_dict())))
    return _TRAJECTORY[0]


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    choice=st.integers(0, 10**6),
    action=st.sampled_from(["delete", "set", "wrap"]),
    value=ODD_VALUES,
)
def test_mutated_trajectory_files_load_or_are_refused(choice: int, action: str, value: Any) -> None:
    base = _trajectory_file()
    paths = [p for p in _paths(base) if p[0] != "summary"]  # the summary is not read
    data = _mutate(base, paths[choice % len(paths)], action, value)
    try:
        traj = trajectory_from_dict(data)
    except cf.PlanFormatError:
        return
    again = trajectory_from_dict(json.loads(json.dumps(traj.to_dict())))
    assert json.dumps(again.to_dict()["plan"]) == json.dumps(traj.to_dict()["plan"])
