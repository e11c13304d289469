"""The core CLI: reproduce, plan, simulate; bad input gives one line and exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import chainedform as cf
from cli_runner import run


def test_reproduce_prints_the_table_and_writes_the_figure(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    fig = tmp_path / "paper.png"
    code, out, _ = run(
        capsys, "reproduce", "--out", str(fig), "--path-out", str(tmp_path / "p.png")
    )
    assert code == 0
    assert "MISMATCH" not in out and "all 29 values match the paper" in out
    for text in ("a1 (on u2)", "xi3(t=2)", "energy", "final error", "123.370055"):
        assert text in out
    assert fig.stat().st_size > 10_000 and (tmp_path / "p.png").exists()


def test_plan_prints_phases_and_exports(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    files = {k: tmp_path / f"p.{k}" for k in ("json", "csv", "png")}
    code, out, _ = run(
        capsys,
        "plan",
        "--start",
        "3,0.5,1",
        "--goal",
        "0,0,0",
        "--json",
        str(files["json"]),
        "--csv",
        str(files["csv"]),
        "--plot",
        str(files["png"]),
    )
    assert code == 0
    lines = out.splitlines()
    assert lines[0].split() == [
        "step",
        "input",
        "start",
        "[s]",
        "duration",
        "[s]",
        "displacement",
        "amplitude",
    ]
    assert lines[2].split()[:5] == ["1", "u2", "0", "1", "0.5"]
    assert "end error (closed form) 0.000e+00" in out
    assert all(f.exists() for f in files.values())
    loaded = cf.load_plan(files["json"])
    np.testing.assert_allclose(loaded.final_state, 0.0, atol=1e-15)


def test_plan_options_and_negative_numbers(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(
        capsys,
        "plan",
        "--start",
        "-1,-2,-3",
        "--goal",
        "1,2,3,0,0,0",
        "--switch-value",
        "-0.5",
        "--phase-duration",
        "2",
    )
    assert code == 0, out
    assert "duration 10 s" in out


def test_simulate_reports_the_deviation(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = cf.save_plan(cf.paper_example(), tmp_path / "paper.json")
    code, out, _ = run(capsys, "simulate", str(path))
    assert code == 0
    dev = float(out.split("max deviation from the exact trajectory")[1].split()[0])
    assert dev < 1e-9


@pytest.mark.parametrize(
    "args",
    [
        ("plan", "--start", "1,nan,0", "--goal", "0,0,0"),
        ("plan", "--start", "1,2", "--goal", "0,0,0"),
        ("plan", "--start", "1,x,0", "--goal", "0,0,0"),
        ("plan", "--start", "1,0,0,0,1,0", "--goal", "0,0,0"),
        ("plan", "--start", "1,0,0", "--goal", "0,0,0", "--switch-value", "0"),
        ("plan", "--start", "1,0,0", "--goal", "0,0,0", "--phase-duration", "-1"),
        ("plan", "--start", "1,0,0", "--goal", "0,0,0", "--method", "nope"),
        ("plan", "--goal", "0,0,0"),
        ("simulate", "does-not-exist.json"),
        ("frobnicate",),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], args: tuple[str, ...]
) -> None:
    code, _, err = run(capsys, *args)
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and "error" in err


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("{oops", "not valid JSON"),
        (
            json.dumps({"format": "chainedform.plan", "version": 99, "start": [], "phases": []}),
            "unsupported plan version 99",
        ),
        (json.dumps({"format": "x"}), "not a chainedform plan"),
    ],
)
def test_bad_plan_files(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, content: str, match: str
) -> None:
    path = tmp_path / "bad.json"
    path.write_text(content)
    code, _, err = run(capsys, "simulate", str(path))
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1


def test_console_script_exit_code(tmp_path: Path) -> None:
    """The installed entry point itself: a real process, exit code 2, no traceback."""
    script = Path(sys.executable).with_name("chainedform")
    for command in ([str(script)], [sys.executable, "-m", "chainedform"]):
        proc = subprocess.run(
            [*command, "plan", "--start", "1,inf,0", "--goal", "0,0,0"],
            capture_output=True,
            text=True,
            check=False,
        )
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.count("\n") == 1 and "finite" in proc.stderr
