"""The per-model benchmark and the flatsys comparison run end to end in their tiny mode."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import chainedform as cf

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


def _load(name: str, monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    """Import ``benchmarks/<name>.py`` as a module (its helpers sit beside it)."""
    monkeypatch.syspath_prepend(str(BENCH))
    spec = importlib.util.spec_from_file_location(f"_bench_{name}", BENCH / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_models_benchmark_quick(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    models = _load("models", monkeypatch)
    out = tmp_path / "models.md"
    assert models.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    # One row per declared (model, method, configuration), whatever is registered now.
    for order, length in models.MODELS:
        model = cf.ChainedForm(order=order, length=length)
        for method in cf.available_methods():
            if model not in cf.get_method(method).capabilities.models:
                continue
            for options in models.configs(method):
                name = models.label(method, options)
                row = f"| ({order}, {length}) | {name} |"
                refused = f"`{name}` on ({order}, {length}) is not measured"
                assert (row in text) != (refused in text)
    assert "paper model, scalar plan" in text
    assert "target" not in text  # the user-facing page lists measurements only
    assert "target" in capsys.readouterr().out


def test_models_problems_are_seeded_and_in_range(monkeypatch: pytest.MonkeyPatch) -> None:
    models = _load("models", monkeypatch)
    model = cf.ChainedForm(order=1, length=5)
    first = models.problems(model, 4, seed=3)
    assert first == models.problems(model, 4, seed=3)
    values = np.array(first)
    assert values.shape == (4, 2, 5)
    assert np.all((values >= models.LOW) & (values <= models.HIGH))


def test_flat_maps_invert_each_other(monkeypatch: pytest.MonkeyPatch) -> None:
    """The flatsys car's flag and its inverse agree (forward driving, v' = 0)."""
    pytest.importorskip("control")
    vs = _load("vs_flatsys", monkeypatch)
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = np.array([*rng.uniform(-5, 5, 2), rng.uniform(-3.0, 3.0)])
        u = np.array([rng.uniform(0.5, 10.0), rng.uniform(-1.2, 1.2)])
        state, inputs = vs.car_from_flag(vs.car_flat_flag(x, u))
        np.testing.assert_allclose(state, x, rtol=0, atol=1e-12)  # angles within one branch
        np.testing.assert_allclose(inputs, u, rtol=0, atol=1e-12)


def test_vs_flatsys_quick(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("control")
    vs = _load("vs_flatsys", monkeypatch)
    out = tmp_path / "flatsys.md"
    assert vs.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "## The lane change" in text and "## Random parking problems" in text
    lane = {line.split(" | ")[0].lstrip("| "): line for line in text.splitlines() if "|" in line}
    # flatsys' own example is solved; at speed 0 the same flat maps give delta = +-90 deg,
    # which is reported without integrating the infinite tan(delta) (end error "-").
    assert lane["flatsys, default basis, 10 m/s ends"].endswith("| ok |")
    rest = lane["flatsys, default basis, ends at rest"].split(" | ")
    assert rest[-1] == "steering singular (90 deg) |"
    assert rest[5] == "-" and math.isclose(float(rest[6]), 0.5 * math.pi, rel_tol=1e-3)


def test_min_time_benchmark_quick(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("casadi")
    bench = _load("min_time", monkeypatch)
    out = tmp_path / "min_time.md"
    assert bench.main(["--problems", "1", "--intervals", "20", "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "| paper | paper |" in text and "## Measurements" in text
    assert "target" not in text  # the user-facing page lists measurements only
