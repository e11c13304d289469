"""Options of the state-switching planner: validation, combinations, metadata, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

import chainedform as cf
from chainedform.cli import main

P0, PF = (3.0, 0.5, 1.0), (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"sequence": "five"}, ValueError, "unknown sequence 'five'; choose one of paper"),
        ({"objective": "speed"}, ValueError, "unknown objective 'speed'"),
        ({"total_duration": 4.0, "phase_duration": 1.0}, ValueError, "not both"),
        ({"objective": "time"}, ValueError, r"objective='time' needs max_input"),
        ({"objective": "time", "max_input": 1.0, "total_duration": 3.0}, ValueError, "drop total"),
        ({"objective": "energy"}, ValueError, r"needs total_duration=T"),
        ({"objective": "peak", "phase_duration": 1.0}, ValueError, r"needs total_duration"),
        ({"total_duration": -1.0}, ValueError, "total_duration must be positive"),
        ({"max_input": (1.0, 0.0)}, ValueError, r"max_input\[1\] \(U2\) must be positive"),
        ({"max_input": (1.0, 2.0, 3.0)}, ValueError, "max_input must be a pair"),
        ({"max_input": "fast"}, TypeError, "max_input must be a pair"),
        ({"max_abs_xi2": 0.0}, ValueError, "max_abs_xi2 must be positive"),
        ({"switch_value": "best"}, TypeError, "switch_value must be a real number"),
        ({"sequence": "two_level", "switch_value": 2.0}, ValueError, "applies to sequence='paper'"),
        ({"profile": "cubic"}, ValueError, "unknown profile 'cubic'"),
        ({"switch_value": 1.0, "max_abs_xi2": 0.6}, cf.InfeasibleError, r"max_abs_xi2 >= 1\.0"),
        ({"phase_duration": 0.5, "max_input": 1.0}, cf.InfeasibleError, "smallest phase_duration"),
    ],
)
def test_bad_option_combinations(kwargs: dict, exc: type, match: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(exc, match=match):
        cf.plan(P0, PF, **kwargs)


def test_the_smallest_phase_duration_in_the_message_works() -> None:
    with pytest.raises(cf.InfeasibleError) as info:
        cf.plan(P0, PF, phase_duration=0.5, max_input=1.0)
    need = float(str(info.value).split("works is ")[1].split(" s")[0])
    plan = cf.plan(P0, PF, phase_duration=need, max_input=1.0)
    assert np.max(plan.peak_inputs()) == pytest.approx(1.0, rel=1e-12)


def test_option_inference_and_metadata() -> None:
    assert cf.plan(P0, PF, total_duration=4.0).meta["objective"] == "energy"
    timed = cf.plan(P0, PF, max_input=(2.0, 1.0))
    assert timed.meta["objective"] == "time" and timed.meta["max_input"] == [2.0, 1.0]
    equal = cf.plan(P0, PF, sequence="two_level")
    assert equal.meta["objective"] is None and equal.meta["phase_duration"] == 1.0
    assert all(s.duration == 1.0 for s in equal.segments)
    spec = cf.get_method("state_switching")
    assert {"sequence", "objective", "total_duration", "max_input", "max_abs_xi2"} <= spec.options


def test_batches_refuse_the_optimised_options() -> None:
    starts = np.zeros((3, 3))
    goals = np.ones((3, 3))
    assert len(cf.plan(starts, goals, profile="min_energy")) == 3
    with pytest.raises(ValueError, match="sequence, total_duration need one call per problem"):
        cf.plan(starts, goals, sequence="two_level", total_duration=2.0)


def test_time_objective_is_the_sum_of_bound_limited_phases() -> None:
    plan = cf.plan(P0, PF, sequence="two_level", max_input=(1.0, 1.0), profile="bang_bang")
    expected = sum(cf.min_duration("bang_bang", s.displacement, 1.0) for s in plan.segments)
    assert plan.duration == pytest.approx(expected, rel=1e-12)


# ------------------------------------------------------------------ CLI
def test_cli_plan_with_the_new_options(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "p.json"
    code = main(
        [
            "plan",
            "--start",
            "3,0.5,1",
            "--goal",
            "0,0,0",
            "--sequence",
            "two_level",
            "--total-duration",
            "4",
            "--profile",
            "min_energy",
            "--json",
            str(out),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "energy 10.2276" in text and "levels of xi2" in text
    plan = cf.load_plan(out)
    assert plan.meta["profile"] == "min_energy" and plan.energy() == pytest.approx(
        10.2276, rel=1e-4
    )


def test_cli_moving_start_with_bounds(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "m.json"
    code = main(
        [
            "plan",
            "--start",
            "1,0.3,2,0.5,-0.7,1.2",
            "--goal",
            "0,0,0",
            "--sequence",
            "two_level",
            "--max-input",
            "1,2",
            "--max-abs-xi2",
            "1",
            "--json",
            str(out),
        ]
    )
    assert code == 0
    plan = cf.load_plan(out)
    assert np.all(plan.peak_inputs() <= np.array([1.0, 2.0]) * (1 + 1e-9))
    assert "objective time" in capsys.readouterr().out


def test_cli_optimal_switch_value_and_objective(capsys) -> None:  # type: ignore[no-untyped-def]
    code = main(
        [
            "plan",
            "--start",
            "3,0.5,1",
            "--goal",
            "0,0,0",
            "--optimal-switch-value",
            "--objective",
            "peak",
            "--total-duration",
            "4",
        ]
    )
    assert code == 0
    assert "levels of xi2 0.3333333333, 0" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--objective", "time"], "needs --max-input"),
        (["--max-input", "1,1", "--total-duration", "1"], "give --total-duration >="),
        (["--start", "0,0,0,1,0,0"], "sequence='two_level'"),
        (["--max-input", "1,2,3"], "expected 1 or 2 numbers"),
        (["--switch-value", "2", "--optimal-switch-value"], "not both"),
    ],
)
def test_cli_errors_are_one_line(extra: list[str], match: str, capsys) -> None:  # type: ignore[no-untyped-def]
    args = ["plan", "--start", "3,0.5,1", "--goal", "0,0,0"]
    if extra[0] == "--start":
        args = ["plan", *extra, "--goal", "0,0,0"]
    else:
        args += extra
    with pytest.raises(SystemExit) if "numbers" in match else _no_raise():
        code = main(args)
        assert code == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1


class _no_raise:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> bool:
        return False


def test_plan_files_keep_the_options_as_metadata(tmp_path) -> None:  # type: ignore[no-untyped-def]
    plan = cf.plan(P0, PF, sequence="four_phase", max_input=(1, 1), max_abs_xi2=0.8)
    data = json.loads(cf.save_plan(plan, tmp_path / "q.json").read_text())
    assert data["version"] == 1
    meta = data["meta"]
    assert meta["sequence"] == "four_phase" and meta["max_abs_xi2"] == 0.8
    assert meta["levels"] == pytest.approx(plan.meta["levels"])
