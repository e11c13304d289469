"""The robustness campaign: runs, records, summaries, files, Dask."""

from __future__ import annotations

import math

import numpy as np
import pytest

from chainedform.tracking import TVLQR, Replanning
from chainedform.tracking.campaign import (
    CONTROLLERS,
    RunRecord,
    Scenario,
    Uncertainty,
    run_robustness,
    run_scenario,
    sample_perturbation,
)
from chainedform.tracking.report import RobustnessResult

UNICYCLE = Scenario("unicycle", "state_switching", (0.0, 0.0, 0.0), (0.5, 0.2, 0.0),
                    {"phase_duration": 0.5})  # fmt: skip
KWARGS = {"seed": 3, "uncertainty": Uncertainty(), "tracking": TVLQR(),
          "replanning": Replanning(budget=3)}  # fmt: skip


@pytest.fixture(scope="module")
def records():
    return run_scenario(UNICYCLE, [0, 1], **KWARGS)


def test_each_run_has_the_four_controllers(records):
    assert len(records) == 8
    for run in (0, 1):
        mine = {r.controller: r for r in records if r.run == run}
        assert set(mine) == set(CONTROLLERS)
        assert all(r.status == "ok" for r in mine.values())
        # The first two are the first plans of the last two: same state at the plan's end.
        assert mine["open loop"].n_replans == mine["TV-LQR"].n_replans == 0
        assert mine["TV-LQR + replanning"].end_error < mine["open loop"].end_error
        assert mine["open loop"].peak_ratio_1 == pytest.approx(1.0, abs=1e-9)


def test_runs_are_reproducible_and_independent_of_chunking(records):
    again = run_scenario(UNICYCLE, [1], **KWARGS)
    first = [r for r in records if r.run == 1]
    for a, b in zip(first, again, strict=True):
        assert (a.controller, a.end_error, a.n_replans) == (b.controller, b.end_error, b.n_replans)


def test_sampled_perturbations_stay_in_their_ranges():
    traj = UNICYCLE.trajectory()
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = sample_perturbation(traj, Uncertainty(parameter_spread=0.2), rng)
        assert all(0.8 <= g <= 1.2 for g in p.input_gain)  # the unicycle: actuator gains
        force = np.asarray(p.force)
        assert math.hypot(*force[:2]) == pytest.approx(0.02 * traj.peak_inputs()[0])
    p = sample_perturbation(traj, Uncertainty(force_fraction=0.1), rng, force_scale=3.0)
    assert math.hypot(*np.asarray(p.force)[:2]) == pytest.approx(0.3)
    with pytest.raises(ValueError, match="force_scale must be positive"):
        Scenario("unicycle", "state_switching", (0, 0, 0), (1, 0, 0), {}, -1.0)


def test_a_scenario_that_cannot_be_planned_fails_every_run():
    bad = Scenario("hovercraft", "state_switching", (0.0, 0.0, 1.5), (0.0, 0.0, 0.0))
    out = run_scenario(bad, [0, 1], **KWARGS)
    assert len(out) == 8 and all(r.status == "failure" for r in out)
    assert "planning failed" in out[0].reason


def _record(controller: str, run: int, error: float, status: str = "ok") -> RunRecord:
    return RunRecord("hovercraft", "min_energy", controller, run, status, "", "finished",
                     error, error, 0.0, 0.0, 1.0, 1.2, 2, 8.0, 0.1)  # fmt: skip


def test_summaries_markdown_and_files(tmp_path):
    scenario = Scenario("hovercraft", "min_energy", (0, 0, 0), (1, 0, 0))
    recs = []
    for run in range(4):
        recs += [
            _record(CONTROLLERS[0], run, 1.0 + run),
            _record(CONTROLLERS[1], run, 0.1),
            _record(CONTROLLERS[2], run, 1e-3),
            _record(CONTROLLERS[3], run, 1e-5),
        ]
    recs.append(_record(CONTROLLERS[3], 4, math.nan, status="failure"))
    settings = {
        "replanning": {"tolerance": 1e-4},
        "scenarios": [{"vehicle": "hovercraft", "method": "min_energy", "start": [0, 0, 0],
                       "goal": [1, 0, 0], "options": {}}],
    }  # fmt: skip
    result = RobustnessResult((scenario,), tuple(recs), settings)
    rows = {s.controller: s for s in result.summaries()}
    assert rows[CONTROLLERS[0]].end_median == pytest.approx(2.5)
    assert rows[CONTROLLERS[3]].failures == 1 and rows[CONTROLLERS[3]].converged == 1.0
    assert rows[CONTROLLERS[2]].converged == 0.0
    assert result.improvement()["hovercraft / min_energy"] == pytest.approx(2.5e5)
    table = result.to_markdown()
    assert table.count("\n") == 5 and "| hovercraft | min_energy | TV-LQR + replanning |" in table
    paths = result.write(tmp_path)
    assert {"summary", "runs", "settings", "end_errors"} <= set(paths)
    assert paths["runs"].read_text().count("\n") == len(recs) + 1
    assert paths["end_errors"].stat().st_size > 1000
    back = RobustnessResult.load(tmp_path)
    assert back.scenarios == result.scenarios
    for a, b in zip(back.records, result.records, strict=True):
        assert (a.controller, a.run, a.status, a.n_replans) == (
            b.controller, b.run, b.status, b.n_replans
        )  # fmt: skip
        assert a.end_error == b.end_error or (math.isnan(a.end_error) and math.isnan(b.end_error))


def test_campaign_on_dask():
    pytest.importorskip("dask.distributed")
    result = run_robustness(
        [UNICYCLE], n_runs=2, chunk=1, n_workers=1, progress=False,
        replanning=Replanning(budget=2),
    )  # fmt: skip
    assert len(result.records) == 8
    assert [r.controller for r in result.records[::2]] == list(CONTROLLERS)
    assert result.settings["n_runs"] == 2 and "local cluster" in result.settings["scheduler"]
