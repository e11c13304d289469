"""The command line never claims what it did not do: output paths are checked before any
work, errors are one line naming the flag, warnings never reach stderr, checks exit 1."""

from __future__ import annotations

import contextlib
import copy
import io
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainedform as cf
from chainedform import cli
from chainedform.cli import _plan
from chainedform.cli import main as cli_main
from cli_runner import run

PLAN = ("plan", "--start", "3,0.5,1", "--goal", "0,0,0")
VEHICLE = ("vehicle", "hovercraft", "--start", "1,1,0", "--goal", "0,0,0")
TRACK = ("track", "--start", "3,0.5,1", "--goal", "0,0,0")

#: (command, flag, a good file name for it): every output file of every subcommand.
OUTPUTS = [
    (PLAN, "--json", "p.json"),
    (PLAN, "--csv", "p.csv"),
    (PLAN, "--plot", "p.png"),
    (("reproduce",), "--out", "r.png"),
    (("reproduce",), "--path-out", "r.pdf"),
    (VEHICLE, "--json", "v.json"),
    (VEHICLE, "--csv", "v.csv"),
    (VEHICLE, "--plot", "v.png"),
    (VEHICLE, "--path-plot", "v.svg"),
    (VEHICLE, "--frame", "v.png"),
    (VEHICLE, "--animate", "v.gif"),
    (TRACK, "--plot", "t.png"),
    (TRACK, "--animate", "t.gif"),
]


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and "Warning" not in err
    return lines[0]


@pytest.mark.parametrize(("command", "flag", "good"), OUTPUTS)
@pytest.mark.parametrize("kind", ["directory", "no extension", "other extension", "no parent"])
def test_bad_output_paths_are_refused_before_any_work(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    command: tuple[str, ...],
    flag: str,
    good: str,
    kind: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "somedir").mkdir()
    path = {
        "directory": "somedir",
        "no extension": "figure",
        "other extension": "out.xyz",
        "no parent": f"missing/{good}",
    }[kind]
    code, out, err = run(capsys, *command, flag, path)
    line = one_line(err)
    assert code == 2 and flag in line, line
    assert out == ""  # refused before planning: nothing printed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["somedir"]  # nothing written
    assert not any((tmp_path / "somedir").iterdir())


@pytest.mark.parametrize("command", [("compare",), ("robustness",)])
def test_output_directories_must_not_be_files(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, command: tuple[str, ...]
) -> None:
    target = tmp_path / "a_file"
    target.write_text("x")
    code, out, err = run(capsys, *command, "--out", str(target))
    assert code == 2 and "--out" in one_line(err) and out == ""


def test_two_flags_naming_one_file_are_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    same = str(tmp_path / "same.png")
    code, out, err = run(capsys, *VEHICLE, "--plot", same, "--frame", same)
    assert code == 2 and "--plot and --frame" in one_line(err) and out == ""


def test_files_are_written_exactly_where_asked(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    names = {"--json": "a.json", "--csv": "b.csv", "--plot": "c.pdf"}
    args = [item for flag, name in names.items() for item in (flag, str(tmp_path / name))]
    code, out, _ = run(capsys, *PLAN, *args)
    assert code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names.values())
    for name in names.values():
        assert f"written to {tmp_path / name}" in out


def test_warnings_never_reach_stderr(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def noisy(args: object) -> int:
        warnings.warn("something odd", RuntimeWarning, stacklevel=1)
        np.log(np.zeros(1))  # numpy's divide-by-zero warning
        np.array([1e308]) * 10.0  # and its overflow warning
        raise ValueError("max_input must be positive, got -1")

    monkeypatch.setattr(_plan, "run", noisy)
    code, out, err = run(capsys, *PLAN)
    line = one_line(err)
    assert code == 2 and "--max-input must be positive" in line and out == ""
    with warnings.catch_warnings():  # the filters are restored after the command
        warnings.simplefilter("error")
        with pytest.raises(RuntimeWarning):
            warnings.warn("back", RuntimeWarning, stacklevel=1)


def test_an_unexpected_exception_is_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(args: object) -> int:
        raise KeyError("oops")

    monkeypatch.setattr(_plan, "run", broken)
    monkeypatch.delenv("CHAINEDFORM_TRACEBACK", raising=False)
    code, _, err = run(capsys, *PLAN)
    assert code == 2 and "internal error: KeyError" in one_line(err)


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        ((*PLAN, "--max-input", "-1"), "--max-input"),
        ((*PLAN, "--switch-value", "1e300"), "chainedform plan: error"),
        (("plan", "--start", "1_0,0,0", "--goal", "0,0,0"), "--start"),
        (("plan", "--start", "1e999,0,0", "--goal", "0,0,0"), "--start"),
        (("compare", "--seed", "-1"), "--seed must be an integer >= 0"),
        (("compare", "--problems", "5", "--workers", "0"), "--workers"),
        (("robustness", "--runs", "0"), "--runs"),
        ((*VEHICLE, "--animate", "a.gif", "--fps", "1e12"), "--fps"),
        ((*VEHICLE, "--animate", "a.gif", "--frames", "1000000"), "--frames"),
        ((*TRACK, "--seed", "-1"), "--seed"),
    ],
)
def test_bad_values_are_one_line_naming_the_flag(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    args: tuple[str, ...],
    flag: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *args)
    assert code == 2 and flag in one_line(err)
    assert not any(tmp_path.iterdir())


def test_animation_frame_counts_are_bounded() -> None:
    from chainedform.vehicles import plan_vehicle
    from chainedform.vehicles.animation import frame_times

    traj = plan_vehicle("hovercraft", [1.0, 1.0, 0.0], [0.0, 0.0, 0.0])
    assert frame_times(traj, fps=20.0).size == round(20.0 * traj.duration) + 1
    with pytest.raises(ValueError, match="more than the limit of 10000"):
        frame_times(traj, fps=1e12)
    with pytest.raises(ValueError, match="at most 10000"):
        frame_times(traj, frames=10**9)


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    return cf.plan_to_dict(cf.plan([3, 0.5, 1], [0, 0, 0]))


def _write(tmp_path: Path, data: object, text: str | None = None) -> str:
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data) if text is None else text)
    return str(path)


def test_simulate_reports_its_tolerance_and_exits_1_beyond_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, plan_file: dict[str, object]
) -> None:
    code, out, _ = run(capsys, "simulate", _write(tmp_path, plan_file))
    assert code == 0 and "tolerance 1e-06" in out and "ok: within the tolerance" in out
    missed = copy.deepcopy(plan_file)
    missed["phases"][0]["displacement"] *= 1.7  # type: ignore[index]
    code, out, _ = run(capsys, "simulate", _write(tmp_path, missed))
    assert code == 1 and "FAILED" in out


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda t: t.replace('"input": 1', '"input": 1.7', 1), "input must be 1 or 2"),
        (lambda t: t.replace('"input": 1', '"input": true', 1), "input must be 1 or 2"),
        (lambda t: t.replace('"goal": [0.0', '"goal": [NaN', 1), "meta.goal[0] is NaN"),
        (lambda t: t.replace('"duration": 1.0', '"duration": Infinity', 1), "Infinity"),
        (lambda t: t.replace('"duration": 1.0', '"duration": 1' + "0" * 400, 1), "float"),
        (lambda t: t.replace('"version": 1', '"version": 1.0', 1), "version"),
        (lambda t: "[" * 100_000 + "]" * 100_000, "nested too deeply"),
    ],
)
def test_simulate_of_malformed_files_is_one_line_exit_2(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    plan_file: dict[str, object],
    edit: object,
    match: str,
) -> None:
    text = edit(json.dumps(plan_file))  # type: ignore[operator]
    code, out, err = run(capsys, "simulate", _write(tmp_path, None, text))
    assert code == 2 and match in one_line(err) and out == ""


def test_plan_exits_1_without_writing_when_the_plan_misses_its_goal(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import chainedform.planners as planners

    wrong = cf.plan([3, 0.5, 1], [1, 1, 1])
    monkeypatch.setattr(planners, "plan", lambda *a, **k: wrong)
    target = tmp_path / "p.json"
    code, out, _ = run(capsys, *PLAN, "--json", str(target))
    assert code == 1 and "FAILED" in out and not target.exists()


def test_the_error_type_list_covers_solver_and_numerical_failures() -> None:
    for exc in (cf.SolverError, cf.InfeasibleError, cf.PlanFormatError, OverflowError):
        assert issubclass(exc, cli._REPORTED)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    flag=st.sampled_from(
        [
            "--switch-value",
            "--phase-duration",
            "--total-duration",
            "--max-input",
            "--max-abs-xi2",
            "--order",
            "--profile",
            "--sequence",
            "--objective",
        ]
    ),
    value=st.sampled_from(
        ["nan", "inf", "-1", "0", "1e300", "1e-300", "abc", "", "1,2", "5e-324", "true", "2"]
    ),
)
def test_planning_flags_give_a_result_or_one_line(flag: str, value: str) -> None:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli_main([*PLAN, f"{flag}={value}"])
        except SystemExit as exc:
            code = int(exc.code or 0)
    lines = err.getvalue().strip().splitlines()
    if code == 2:
        assert len(lines) == 1 and "Traceback" not in lines[0], err.getvalue()
    else:  # a plan: it reached the goal (0) or the check said it did not (1); stderr silent
        assert code in (0, 1) and lines == [], err.getvalue()
        assert ("FAILED" in out.getvalue()) == (code == 1)
