"""Plan files and CSV: exact round trips, schema, independent re-integration, refusals."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import odeint

import chainedform as cf


@pytest.fixture()
def plan() -> cf.Plan:
    return cf.plan([3.1, -0.7, 2.3], [-1.2, 0.4, -0.9], switch_value=-0.8, phase_duration=1.3)


def test_json_schema(plan: cf.Plan, tmp_path: Path) -> None:
    path = cf.save_plan(plan, tmp_path / "p.json")
    data = json.loads(path.read_text())
    assert data["format"] == "chainedform.plan" and data["version"] == 1
    assert data["start"] == [3.1, -0.7, 2.3, 0.0, 0.0, 0.0]
    assert len(data["phases"]) == 5
    for ph in data["phases"]:
        assert {"input", "start", "duration", "displacement", "profile"} <= set(ph)
        assert ph["profile"] == "sinusoid" and ph["input"] in (1, 2)
    assert data["meta"]["method"] == "state_switching"


def test_json_round_trip_is_exact(plan: cf.Plan, tmp_path: Path) -> None:
    again = cf.load_plan(cf.save_plan(plan, tmp_path / "p.json"))
    assert cf.plan_to_dict(again) == cf.plan_to_dict(plan)
    t = plan.time_grid(97)
    np.testing.assert_array_equal(again.states(t), plan.states(t))
    np.testing.assert_array_equal(again.inputs(t), plan.inputs(t))


def test_phase_without_kind_reads_as_rest_to_rest(plan: cf.Plan) -> None:
    data = cf.plan_to_dict(plan)
    for ph in data["phases"]:
        del ph["kind"]
    np.testing.assert_array_equal(cf.plan_from_dict(data).final_state, plan.final_state)


def test_json_integrated_by_an_independent_solver_lands_on_the_goal(
    plan: cf.Plan, tmp_path: Path
) -> None:
    """Read the file with json only and integrate its documented input law with LSODA."""
    data = json.loads(cf.save_plan(plan, tmp_path / "p.json").read_text())
    z = np.array(data["start"], dtype=float)
    for ph in data["phases"]:
        t0, dur, disp, moving = ph["start"], ph["duration"], ph["displacement"], ph["input"]

        def rhs(y: np.ndarray, t: float, t0=t0, dur=dur, disp=disp, moving=moving) -> list[float]:
            u = disp / dur**2 * 2 * math.pi * math.sin(2 * math.pi * (t - t0) / dur)
            u1, u2 = (u, 0.0) if moving == 1 else (0.0, u)
            return [y[3], y[4], y[5], u1, u2, y[1] * u1]

        z = odeint(rhs, z, [t0, t0 + dur], rtol=1e-12, atol=1e-12)[-1]
    # LSODA at 1e-12 over five phases: end error around 1e-10.
    np.testing.assert_allclose(z, [-1.2, 0.4, -0.9, 0, 0, 0], atol=1e-8)


def test_csv_columns_and_values(plan: cf.Plan, tmp_path: Path) -> None:
    path = cf.write_csv(plan, tmp_path / "p.csv", n=51)
    with path.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "z1", "z2", "z3", "z4", "z5", "z6", "u1", "u2"]
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(table[:, 1:7], plan.states(table[:, 0]))
    np.testing.assert_array_equal(table[:, 7:], plan.inputs(table[:, 0]))
    assert set(plan.breakpoints) <= set(table[:, 0])


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda d: d.update(format="other"), "not a chainedform plan"),
        (lambda d: d.update(version=2), "unsupported plan version 2"),
        (lambda d: d.pop("phases"), "lacks the key 'phases'"),
        (lambda d: d.update(start=[1, 2]), "start must have shape"),
        (lambda d: d["phases"][0].pop("duration"), "lacks the key 'duration'"),
        (lambda d: d["phases"][0].update(duration=-1.0), "duration must be positive"),
        (lambda d: d["phases"][0].update(kind="warp"), "unknown segment kind 'warp'"),
        (lambda d: d["phases"][0].update(profile="zigzag"), "unknown profile 'zigzag'"),
        (lambda d: d.update(phases="x"), "'phases' must be a list"),
    ],
)
def test_malformed_files_are_refused(plan: cf.Plan, mutate, match: str) -> None:  # type: ignore[no-untyped-def]
    data = cf.plan_to_dict(plan)
    mutate(data)
    with pytest.raises(cf.PlanFormatError, match=match):
        cf.plan_from_dict(data)


def test_not_json(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(cf.PlanFormatError, match="not valid JSON"):
        cf.load_plan(bad)
    with pytest.raises(cf.PlanFormatError, match="JSON object"):
        cf.plan_from_dict([1, 2])
