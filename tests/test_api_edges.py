"""The API and CLI edges: the methods listing, plan equality, typed entry points, the CLI
plan table and options, and figures that group an optimal-control grid into one phase."""

from __future__ import annotations

import dataclasses
import inspect
import typing
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import chainedform as cf
from chainedform.cli import main
from chainedform.cli._plan import phase_rows
from chainedform.planners import get_method


@pytest.fixture(autouse=True)
def _close() -> None:
    yield
    plt.close("all")


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def ocp_like(n: int = 5, with_phase: bool = True) -> cf.Plan:
    """A plan shaped like an optimal-control result: ``n`` constant pieces, then a phase
    (built by hand, so no solver is needed)."""
    h = 0.25
    segs: list[object] = [
        cf.PolynomialSegment.constant(k * h, h, (np.sin(k), np.cos(k))) for k in range(n)
    ]
    if with_phase:
        segs.append(cf.Phase(1, n * h, 1.0, 0.5))
    plan = cf.Plan(np.zeros(6), segs, meta={"method": "by hand"})
    return cf.Plan(plan.start, plan.segments, meta={"method": "x", "goal": list(plan.final_state)})


# ----------------------------------------------------------------------- methods()
def test_methods_lists_every_planner_with_the_defaults_of_its_solve_function() -> None:
    table = cf.methods()
    assert table.names == cf.available_methods()
    for row in table:
        spec = get_method(row.name)
        assert {o.name for o in row.options} == set(spec.method_options)
        params = inspect.signature(spec.solve or spec.function).parameters
        for opt in row.options:
            if opt.name in params and params[opt.name].default is not inspect.Parameter.empty:
                assert opt.default == params[opt.name].default
        caps = spec.capabilities
        assert (row.models, row.moving_start, row.moving_goal, row.batch) == (
            caps.models,
            caps.moving_start,
            caps.moving_goal,
            caps.batch,
        )
        assert set(row.bounds) == set(caps.bounds) & set(spec.options)
    assert table["ocp"].option("n_intervals").default == 100
    assert table["state_switching"].option("profile").default == "sinusoid"
    with pytest.raises(KeyError, match="n_intervals"):
        table["ocp"].option("n_coefficients")
    with pytest.raises(KeyError, match="methods: "):
        table["rrt"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        table["ocp"].name = "x"  # type: ignore[misc]


def test_methods_prints_one_line_per_method_and_filters_by_model() -> None:
    table = cf.methods()
    lines = str(table).splitlines()
    assert len(lines) == 2 + len(table)  # header, rule, one line per method
    assert [line.split()[0] for line in lines[2:]] == list(table.names)
    assert repr(table) == str(table)
    model = cf.ChainedForm(order=1, length=5)
    assert cf.methods(model).names == cf.methods_supporting(model)
    assert "methods()" in (cf.plan.__doc__ or "") and "chainedform methods" in cf.plan.__doc__


def test_cli_methods(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "methods")
    assert code == 0 and out.strip() == str(cf.methods())
    code, out, _ = run(capsys, "methods", "--order", "1", "--length", "5", "--summaries")
    model = cf.ChainedForm(order=1, length=5)
    assert code == 0 and "holonomy" not in out
    assert all(name in out for name in cf.methods_supporting(model))
    code, _, err = run(capsys, "methods", "--order", "1")
    assert code == 2 and "--length" in err and len(err.strip().splitlines()) == 1


# --------------------------------------------------------------------- equality
@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"sequence": "two_level", "total_duration": 4.0, "profile": "min_energy"},
        {"method": "min_energy", "total_duration": 4.0},
        {"method": "holonomy"},
        {"method": "murray_sastry", "model": cf.ChainedForm(order=1, length=4)},
    ],
)
def test_a_loaded_plan_equals_the_saved_one(kwargs: dict[str, object], tmp_path: Path) -> None:
    model = kwargs.get("model", cf.SECOND_ORDER)
    assert isinstance(model, cf.ChainedForm)
    start = [3.0, 0.5, 1.0, -0.5][: model.length]
    plan = cf.plan(start, [0.0] * model.length, **kwargs)  # type: ignore[arg-type]
    cf.save_plan(plan, tmp_path / "p.json")
    loaded = cf.load_plan(tmp_path / "p.json")
    assert loaded == plan and plan == loaded and hash(loaded) == hash(plan)
    assert loaded.allclose(plan, rtol=0.0)
    assert cf.plan_from_dict(plan.to_dict()) == plan
    assert loaded != cf.plan([v + 1 for v in start], [0.0] * model.length, **kwargs)  # type: ignore[arg-type]
    assert len({plan, loaded}) == 1


def test_equality_is_exact_and_allclose_is_relative() -> None:
    plan = ocp_like()
    seg = plan.segments[2]
    assert isinstance(seg, cf.PolynomialSegment)
    u1 = seg.u1 * (1.0 + 1e-13)  # a relative change of 1e-13 in one coefficient
    changed = [*plan.segments]
    changed[2] = cf.PolynomialSegment(seg.start, seg.duration, u1, seg.u2)
    other = cf.Plan(plan.start, changed, meta=plan.meta)
    assert other != plan
    assert other.allclose(plan) and plan.allclose(other)  # within the default rtol 1e-12
    assert not other.allclose(plan, rtol=1e-14)
    # atol is in the units of each number: 1e-13 * |u1| < 1e-12 absolute
    assert other.allclose(plan, rtol=0.0, atol=1e-12)
    # Structure must match: one piece fewer, or a different segment kind, is never close.
    assert not cf.Plan(plan.start, plan.segments[:-1], meta=plan.meta).allclose(plan)
    fourier = [cf.FourierSegment.constant(s.start, s.duration, s.inputs(0.0)) for s in changed[:5]]
    assert not cf.Plan(plan.start, [*fourier, plan.segments[5]], meta=plan.meta).allclose(plan)
    # The metadata takes part: the same motion with another goal recorded is another plan.
    assert cf.Plan(plan.start, plan.segments, meta={"method": "x"}) != plan
    assert plan != "plan" and plan != plan.to_dict()
    with pytest.raises(ValueError, match="rtol"):
        plan.allclose(plan, rtol=-1.0)
    with pytest.raises(TypeError, match="other"):
        plan.allclose(plan.to_dict())  # type: ignore[arg-type]


def test_metadata_compares_as_written_to_files() -> None:
    a = cf.Plan(np.zeros(6), [], meta={"max_input": (1.0, 2.0), "n": np.int64(3)})
    b = cf.Plan(np.zeros(6), [], meta={"max_input": [1.0, 2.0], "n": 3})
    assert a == b and hash(a) == hash(b)
    assert cf.Plan(np.zeros(6), [], meta=None) == cf.Plan(np.zeros(6), [], meta={})
    assert cf.Plan(np.zeros(6), [], meta={"flag": True}) != cf.Plan(
        np.zeros(6), [], meta={"flag": 1}
    )


finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(
    st.lists(finite, min_size=1, max_size=6),
    st.lists(finite, min_size=1, max_size=6),
    st.floats(0.01, 100.0),
)
def test_segments_with_arrays_compare_by_value(u1: list[float], u2: list[float], T: float) -> None:
    seg = cf.PolynomialSegment(0.0, T, u1, u2)
    twin = cf.PolynomialSegment.from_dict(seg.to_dict())
    assert twin == seg and hash(twin) == hash(seg) and twin is not seg
    longer = cf.PolynomialSegment(0.0, T, [*u1, 0.0], u2)
    assert longer != seg  # same polynomial, another coefficient shape: another segment
    four = cf.FourierSegment(0.0, T, u1, u2, u2, u1)
    assert cf.FourierSegment.from_dict(four.to_dict()) == four
    assert hash(cf.FourierSegment.from_dict(four.to_dict())) == hash(four)
    assert four != seg


def test_signed_zeros_and_scalar_segments() -> None:
    a = cf.PolynomialSegment(0.0, 1.0, [0.0], [1.0])
    b = cf.PolynomialSegment(0.0, 1.0, [-0.0], [1.0])
    assert a == b and hash(a) == hash(b)
    assert cf.HarmonicSegment(0.0, 1.0, 0.5, 0.2) == cf.HarmonicSegment(0.0, 1.0, 0.5, 0.2)
    assert cf.Phase(1, 0.0, 1.0, 2.0) == cf.Phase(1, 0.0, 1.0, 2.0)
    assert cf.Phase(1, 0.0, 1.0, 2.0) != cf.Phase(1, 0.0, 1.0, 2.0, profile=cf.BangBang())


def test_batch_plans_compare_by_value() -> None:
    rng = np.random.default_rng(3)
    start, goal = rng.normal(size=(8, 3)), np.zeros((8, 3))
    batch = cf.plan(start, goal)
    same = cf.plan(start.copy(), goal)
    assert isinstance(batch, cf.BatchPlan) and batch is not same
    assert batch == same and hash(batch) == hash(same)
    start[3, 1] += 1e-9
    assert cf.plan(start, goal) != batch
    assert batch != batch[0]


# ------------------------------------------------------------------------ typing
def test_plan_is_typed_with_overloads_and_plan_batch_checks_its_input() -> None:
    overloads = typing.get_overloads(cf.plan)
    # A Plan for sequences of numbers, a batch for sequences of sequences, Any for arrays.
    returns = [inspect.signature(f).return_annotation for f in overloads]
    assert returns == ["Plan", "BatchPlan | PolynomialBatchPlan", "Any"]
    assert len(overloads) == 3
    rng = np.random.default_rng(4)
    start = rng.normal(size=(4, 3))
    batch = cf.plan_batch(start, np.zeros(3))
    assert isinstance(batch, cf.BatchPlan) and len(batch) == 4
    np.testing.assert_allclose(batch.final_state, 0.0, atol=1e-12)  # exact flows, rounding only
    with pytest.raises(ValueError, match=r"plan\(\) for one problem"):
        cf.plan_batch([3.0, 0.5, 1.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="one problem at a time"):
        cf.plan_batch(start, np.zeros(3), method="holonomy")


# --------------------------------------------------------------------------- CLI
def test_plan_table_shows_a_run_of_pieces_as_one_row() -> None:
    rows = phase_rows(ocp_like(n=5))
    assert [r[:2] for r in rows] == [("1-5", "u (5 pieces)"), (6, "u1")]
    assert rows[0][2] == 0.0 and rows[0][3] == pytest.approx(1.25)  # 5 pieces of 0.25 s
    assert [r[0] for r in phase_rows(cf.paper_example())] == [1, 2, 3, 4]


def test_cli_plan_option_and_checks_before_planning(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out_json = tmp_path / "p.json"
    code, out, _ = run(
        capsys,
        *("plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--method", "min_energy"),
        *("--total-duration", "4", "--option", "n_coefficients=8", "--json", str(out_json)),
    )
    assert code == 0 and "u (2 pieces)" in out  # one polynomial on two pieces
    assert cf.load_plan(out_json).meta["n_coefficients"] == 8  # type: ignore[index]
    csv = tmp_path / "t.csv"
    code, out, err = run(
        capsys,
        *("plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--csv", str(csv)),
        *("--plot", str(tmp_path / "missing" / "p.png")),
    )
    assert code == 2 and "--plot" in err and out == "" and not csv.exists()
    code, _, err = run(
        capsys, "plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--switch-value", "0"
    )
    assert code == 2 and "--switch-value" in err and "switch_value" not in err
    code, _, err = run(
        capsys,
        *("plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--method", "min-energy"),
    )
    assert code == 2 and "did you mean 'min_energy'?" in err
    code, _, err = run(
        capsys,
        *("plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--method", "min_energy"),
        *("--total-duration", "4", "--option", "n_coefficients=abc"),
    )
    assert code == 2 and "--option n_coefficients must be" in err
    code, out, _ = run(
        capsys, "plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--sequence", "two_level"
    )
    assert code == 0 and "objective None" not in out and "sequence two_level" in out


def test_cli_ocp_plan_is_one_row(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("casadi", reason="the ocp method needs chainedform[ocp]")
    code, out, _ = run(
        capsys,
        *("plan", "--start", "3,0.5,1", "--goal", "0,0,0", "--method", "ocp"),
        *("--total-duration", "4", "--option", "n_intervals=12"),
    )
    assert code == 0 and "1-12" in out and "u (12 pieces)" in out
    assert sum(line.strip().startswith(("1", "2")) for line in out.splitlines()[:4]) == 1


# ----------------------------------------------------------------------- figures
def test_time_series_shows_a_run_of_pieces_as_one_band() -> None:
    plan = ocp_like(n=5)
    art = cf.plot_time_series(plan)
    n_axes = len(art["axes"])
    assert len(art["bands"]) == n_axes  # one band per panel, for the 5 pieces
    assert len(art["switches"]) == n_axes  # one switch: pieces -> phase
    assert [t.get_text() for t in art["labels"][::2]] == ["1: u (5 pieces)", "2: u1"]
    ax, box = art["axes"][0], art["bands"][0].get_window_extent()
    x0, x1 = ax.transData.inverted().transform([[box.x0, 0.0], [box.x1, 0.0]])[:, 0]
    assert (x0, x1) == pytest.approx((0.0, 1.25), abs=1e-6)  # the pieces' span, to pixels


def test_path_numbers_phases_and_labels_start_and_goal() -> None:
    art = cf.plot_path(cf.paper_example())
    assert [t.get_text() for t in art["numbers"]] == ["1", "2", "3", "4"]
    assert [t.get_text() for t in art["annotations"]] == ["start", "goal"]
    legend = [t.get_text() for t in art["axes"].get_legend().get_texts()]
    assert legend == ["start", "goal", "switch"]
    assert art["start"].get_zorder() > art["switches"].get_zorder()  # start stays visible
    grouped = cf.plot_path(ocp_like(n=5))
    assert [t.get_text() for t in grouped["numbers"]] == ["1", "2"]
    xs, _ = grouped["switches"].get_data()
    assert len(xs) == 1  # only where the pieces end and the phase begins


def test_vehicle_figures_label_outlines_and_snapshot_times() -> None:
    from chainedform.vehicles.plotting import draw_vehicle, plot_vehicle_path

    trajectory = cf.plan_vehicle(cf.Hovercraft(), [-1.5, 0.6, 0.0], [0.0, 0.0, 0.0])
    art = draw_vehicle(trajectory, 1.0)
    legend = [t.get_text() for t in art["axes"].get_legend().get_texts()]
    assert legend == ["start pose", "goal pose", "path so far"]
    path = plot_vehicle_path(trajectory)
    labels = [t.get_text() for t in path["times"]]
    # The first phase turns on the spot: its two snapshots share a label.
    assert labels[0] == "0, 1 s" and labels[-1] == "4 s"
    assert "goal" in [t.get_text() for t in path["axes"].get_legend().get_texts()]
