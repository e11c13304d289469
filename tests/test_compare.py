"""The comparison campaign: problems, method variants, runs, report, and Dask end to end."""

from __future__ import annotations

import csv
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainedform as cf
from chainedform.cli import main
from chainedform.compare import (
    CampaignResult,
    MethodVariant,
    Problem,
    RunRecord,
    check_variant,
    default_variants,
    make_problems,
    paper_problem,
    parse_variant,
    plot_energy_ratios,
    plot_time_vs_ratio,
    run_campaign,
    run_problem,
    variant_options,
)

# A small OCP grid keeps the end-to-end runs fast; the transcription is exact at any N.
FAST_OCP = "ocp:n_intervals=20"

needs_casadi = pytest.mark.skipif(
    importlib.util.find_spec("casadi") is None,
    reason="needs CasADi: pip install 'chainedform[ocp]'",
)
needs_dask = pytest.mark.skipif(
    importlib.util.find_spec("distributed") is None,
    reason="needs Dask: pip install 'chainedform[distributed]'",
)


def _methods() -> list[str]:
    """The default campaign's variants, with the OCP baseline on a coarse grid."""
    return [FAST_OCP if v.label == "ocp" else v.label for v in default_variants()]


def test_default_variants_cover_every_registered_method() -> None:
    # The campaign plans the paper's system: every method that declares it takes part, unless
    # it cannot run with its defaults (it needs an option the campaign does not give).
    paper = [
        m for m in cf.available_methods() if cf.SECOND_ORDER in cf.get_method(m).capabilities.models
    ]
    runnable = []
    for name in paper:
        try:
            check_variant(MethodVariant(name), paper_problem())
        except ValueError:
            continue
        runnable.append(name)
    assert {"state_switching", "min_energy", "holonomy"} <= set(runnable)
    labels = [v.label for v in default_variants()]
    assert {v.method for v in default_variants()} <= set(paper)
    for name in runnable:
        assert name in labels
    assert len(set(labels)) == len(labels)


# --------------------------------------------------------------------------- problems
def test_problems_are_seeded_and_start_with_the_paper() -> None:
    a = make_problems(30, seed=5)
    b = make_problems(30, seed=5)
    c = make_problems(30, seed=6)
    assert len(a) == 31 and a[0].kind == "paper"
    assert [p.index for p in a] == list(range(31))
    assert all(
        np.array_equal(p.start, q.start) and np.array_equal(p.goal, q.goal)
        for p, q in zip(a, b, strict=True)
    )
    assert not np.array_equal(a[1].start, c[1].start)
    kinds = {p.kind for p in a[1:]}
    assert kinds == {"rest", "moving"}
    for p in a:
        assert np.all(p.goal[3:] == 0) and p.duration == 4.0
        assert p.at_rest == (p.kind != "moving")
    assert np.array_equal(a[0].start, [3.0, 0.5, 1.0, 0, 0, 0]) and not np.any(a[0].goal)
    assert len(make_problems(3, include_paper=False)) == 3
    assert all(p.kind == "rest" for p in make_problems(10, moving_fraction=0.0)[1:])


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"n": -1}, ValueError),
        ({"n": 2.5}, ValueError),
        ({"n": 2, "seed": "x"}, TypeError),
        ({"n": 2, "duration": 0.0}, ValueError),
        ({"n": 2, "moving_fraction": 1.5}, ValueError),
    ],
)
def test_bad_problem_options(kwargs: dict[str, object], error: type[Exception]) -> None:
    with pytest.raises(error):
        make_problems(**kwargs)  # type: ignore[arg-type]


def test_problem_validation() -> None:
    with pytest.raises(ValueError, match="equilibrium"):
        Problem(0, "rest", np.zeros(6), [0, 0, 0, 1, 0, 0], 1.0)
    with pytest.raises(ValueError, match="kind"):
        Problem(0, "fast", np.zeros(6), np.zeros(6), 1.0)
    with pytest.raises(ValueError, match="shape"):
        Problem(0, "rest", np.zeros(3), np.zeros(6), 1.0)


# --------------------------------------------------------------------------- variants
def test_parse_variant() -> None:
    v = parse_variant("ocp:n_intervals=40,max_input=(5, 6),objective='energy'")
    assert v.method == "ocp"
    assert v.options == {"n_intervals": 40, "max_input": (5, 6), "objective": "energy"}
    assert v.label == "ocp:n_intervals=40,max_input=(5, 6),objective='energy'"
    assert parse_variant("state_switching").options == {}
    assert MethodVariant("ocp", {"n_intervals": 7}).label == "ocp:n_intervals=7"
    with pytest.raises(ValueError, match="unknown method"):
        parse_variant("nope")
    with pytest.raises(ValueError, match="key=value"):
        parse_variant("ocp:n_intervals")
    with pytest.raises(ValueError, match="unknown option"):
        parse_variant("ocp:horizon=3")
    with pytest.raises(ValueError, match="non-empty"):
        parse_variant(" ")


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    st.floats(0.5, 10.0),
)
def test_every_method_gets_the_problem_duration(
    start: list[float], goal: list[float], T: float
) -> None:
    # Methods with piece durations get equal pieces summing to T; the others total_duration=T.
    problem = Problem(1, "rest", [*start, 0, 0, 0], [*goal, 0, 0, 0], T)
    for variant in default_variants():
        if variant.method == "ocp":
            continue  # slow to plan; its options are checked below
        if variant.method == "min_time":
            continue  # its duration is the result (the shortest under its input bounds)
        options = variant_options(variant, problem)
        try:
            result = cf.plan(problem.start, problem.goal, method=variant.method, **options)
        except cf.SolverError:
            continue  # a planner's own failure is campaign data, not this test's subject
        if result.segments:  # a problem with nothing to do has no phases
            assert result.duration == pytest.approx(T, rel=1e-12), variant.label
    assert variant_options(parse_variant("ocp"), problem)["total_duration"] == T
    # With an objective, a method that also accepts total_duration gets T there.
    if "objective" in cf.get_method("state_switching").options:
        opt = parse_variant("state_switching:sequence='two_level',objective='energy'")
        assert variant_options(opt, problem) == {
            "sequence": "two_level",
            "objective": "energy",
            "total_duration": T,
        }
    # Options fixed in the variant win.
    assert (
        variant_options(parse_variant("ocp:total_duration=1.5"), problem)["total_duration"] == 1.5
    )


# --------------------------------------------------------------------------- one problem
@needs_casadi
def test_run_problem_statuses() -> None:
    paper = paper_problem()
    moving = Problem(1, "moving", [0, 0, 0, 0.5, 0, 0], [1, 1, 1, 0, 0, 0], 4.0)
    variants = [
        parse_variant("state_switching"),
        parse_variant(FAST_OCP),
        parse_variant("ocp:n_intervals=20,solver_options={'max_iter': 1}"),
    ]
    ss, ocp, bad = run_problem(paper, variants)
    assert ss.status == "ok" and ss.reason == ""
    # The paper's plan: energy 2 pi^2 * 6.25 (exact), four phases of 1 s.
    assert ss.energy == pytest.approx(2 * math.pi**2 * 6.25, rel=1e-12)
    assert ss.n_segments == 4 and ss.duration == pytest.approx(4.0)
    assert (ss.peak_u1, ss.peak_u2) == pytest.approx((4 * math.pi, 2 * math.pi), rel=1e-12)
    # Closed form lands exactly; the independent simulator agrees to its tolerance (1e-9).
    assert ss.end_error < 1e-12 and ss.sim_end_error < 1e-9
    assert ocp.status == "ok" and ocp.energy < ss.energy / 30 and ocp.sim_end_error < 1e-9
    assert ocp.plan_time > 0 and ocp.n_segments == 20
    assert bad.status == "failure" and "SolverError" in bad.reason
    assert math.isnan(bad.energy)
    # A moving start: state switching refuses it (unsupported), the OCP baseline plans it.
    ss_m, ocp_m, _ = run_problem(moving, variants)
    assert ss_m.status == "unsupported" and "NotAtRestError" in ss_m.reason
    assert ocp_m.status == "ok" and ocp_m.sim_end_error < 1e-9


def test_missed_goal_is_a_failure() -> None:
    # An end tolerance below the simulator's own accuracy turns every plan into a miss.
    (rec,) = run_problem(paper_problem(), [parse_variant("state_switching")], end_tolerance=1e-30)
    assert rec.status == "failure" and "misses the goal" in rec.reason
    assert math.isfinite(rec.energy)


# --------------------------------------------------------------------------- report
def _rec(problem: int, method: str, status: str, energy: float, t: float = 1e-3) -> RunRecord:
    return RunRecord(
        problem,
        "rest",
        method,
        status,
        "" if status == "ok" else "why",
        t,
        energy,
        1.0,
        1.0,
        2.0,
        0.0,
        1e-12,
        1,
    )


def _synthetic() -> CampaignResult:
    problems = tuple(
        Problem(i, "rest", [i, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], 1.0) for i in range(3)
    )
    records = (
        _rec(0, "a", "ok", 2.0),
        _rec(0, "b", "ok", 4.0, 1.0),
        _rec(1, "a", "ok", 3.0),
        _rec(1, "b", "ok", 3.0, 2.0),
        _rec(2, "a", "failure", math.nan),
        _rec(2, "b", "ok", 5.0, 3.0),
    )
    return CampaignResult(problems, ("a", "b"), records, {"seed": 0})


def test_ratios_and_summaries() -> None:
    result = _synthetic()
    assert result.best_energy() == {0: 2.0, 1: 3.0, 2: 5.0}
    ratios = result.energy_ratios()
    assert np.array_equal(ratios["a"], [1.0, 1.0])
    assert np.array_equal(ratios["b"], [2.0, 1.0, 1.0])
    a, b = result.summaries()
    assert (a.attempted, a.ok, a.failures, a.unsupported) == (3, 2, 1, 0)
    assert a.near_optimal == 1.0 and b.near_optimal == pytest.approx(2 / 3)
    assert b.ratio_max == 2.0 and b.ratio_median == 1.0
    assert b.time_median == 2.0
    assert result.failure_reasons() == {"a": [("why", 1)]}
    table = result.to_markdown()
    assert table.count("\n| a |") == 1 and "| b | 3 / 3 |" in table and "a (1x): why" in table


def test_csv_and_plots(tmp_path: Path) -> None:
    result = _synthetic()
    path = result.write_csv(tmp_path / "runs.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6
    assert [float(r["energy_ratio"]) for r in rows if r["status"] == "ok"] == [1, 2, 1, 1, 1]
    assert float(rows[1]["plan_time"]) == 1.0
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2)
    art = plot_energy_ratios(result, ax=ax1)
    assert art["ax"] is ax1 and set(art["lines"]) == {"a", "b"}
    assert np.array_equal(art["lines"]["b"].get_xdata(), [0.0, 0.0, 0.0, 1.0])
    pts = plot_time_vs_ratio(result, ax=ax2)
    assert pts["ax"] is ax2 and len(pts["points"]["b"].get_offsets()) == 3
    plt.close(fig)


def test_campaign_argument_checks() -> None:
    problems = make_problems(1)
    with pytest.raises(TypeError, match="problems"):
        run_campaign([], progress=False)
    with pytest.raises(ValueError, match="distinct labels"):
        run_campaign(problems, ["ocp", "ocp"], progress=False)
    with pytest.raises(TypeError, match="sequence"):
        run_campaign(problems, "ocp", progress=False)
    with pytest.raises(ValueError, match="repeats"):
        run_campaign(problems, ["ocp"], repeats=0, progress=False)


# --------------------------------------------------------------------------- Dask end to end
def _check_campaign(result: CampaignResult, n_problems: int) -> None:
    methods = _methods()
    assert result.methods == tuple(methods)
    assert len(result.records) == n_problems * len(methods)
    best = result.best_energy()
    for r in result.records:
        assert r.status in ("ok", "unsupported"), r.reason
        if r.status == "ok":
            # Every accepted plan is confirmed by the independent simulator.
            assert r.sim_end_error <= 1e-6 and r.plan_time > 0
            assert r.energy >= best[r.problem]
        if r.method == "state_switching":
            assert (r.status == "unsupported") == (r.kind == "moving")
    for ratios in result.energy_ratios().values():
        assert np.all(ratios >= 1.0)
    # On the paper's example the OCP optimum is far below the paper's 123.4.
    paper = {r.method: r.energy for r in result.records if r.kind == "paper"}
    assert paper["state_switching"] == pytest.approx(123.37005501361698, rel=1e-12)
    assert paper[FAST_OCP] < 4.0


@needs_dask
@needs_casadi
def test_cli_runs_on_a_local_cluster(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cmp"
    code = main(
        [
            "compare",
            "--problems",
            "3",
            "--seed",
            "2",
            "--moving-fraction",
            "0.5",
            "--methods",
            *_methods(),
            "--out",
            str(out),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "| state_switching |" in text and "local cluster (2 workers" in text
    for name in ("summary.md", "runs.csv", "energy_ratio.png", "time_vs_ratio.png"):
        assert (out / name).stat().st_size > 0
    with (out / "runs.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 * len(_methods())
    assert {r["kind"] for r in rows} >= {"paper"}
    assert all(r["status"] in ("ok", "unsupported") for r in rows), [r["reason"] for r in rows]
    assert min(float(r["energy_ratio"]) for r in rows if r["status"] == "ok") == 1.0


@needs_dask
@needs_casadi
def test_existing_scheduler_same_code_path() -> None:
    from dask.distributed import LocalCluster

    problems = make_problems(2, seed=11, moving_fraction=0.5)
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        result = run_campaign(problems, _methods(), scheduler=cluster.scheduler_address)
    assert result.settings["scheduler"].startswith("scheduler tcp://")
    _check_campaign(result, len(problems))


def test_cli_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", "--methods", "nope", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown method 'nope'" in err


@needs_casadi
def test_warm_start_by_method_name() -> None:
    # The OCP baseline warm-started from the paper's plan finds the worse local minimum (8.2185).
    variant = parse_variant("ocp:warm_start='state_switching'")
    options = variant_options(variant, paper_problem())
    assert isinstance(options["warm_start"], cf.Plan)
    (rec,) = run_problem(paper_problem(), [variant])
    assert rec.status == "ok" and rec.energy == pytest.approx(8.2185000861, rel=1e-8)


def test_heavy_dependencies_are_lazy() -> None:
    # Importing the library, the campaign and the CLI must not import CasADi, Dask, tqdm or
    # python-control.
    import subprocess
    import sys

    code = (
        "import sys, chainedform, chainedform.compare, chainedform.cli; "
        "print(sorted(m for m in ('casadi', 'dask', 'distributed', 'tqdm', 'control') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# --------------------------------------------------------------------------- refused up front
def test_bad_variant_refused_before_the_campaign_starts(monkeypatch: pytest.MonkeyPatch) -> None:
    import chainedform.compare as compare

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("the campaign started")

    monkeypatch.setattr(compare, "run_tasks", never)
    problems = make_problems(1)
    cases = [
        ("ocp:n_intervals=abc", "'ocp:n_intervals=abc': n_intervals must be an integer"),
        ("state_switching:sequence='bogus'", "unknown sequence 'bogus'"),
        ("min_energy:n_coefficients=2", "n_coefficients must be between"),
    ]
    if importlib.util.find_spec("control") is not None:  # the baseline needs the extra
        cases += [
            ("control_ocp:n_points=2", "n_points must be an integer >= 3"),
            ('control_ocp:warm_start="state_switching:switch_value=0"', "switch_value"),
        ]
    for text, match in cases:
        with pytest.raises(ValueError, match=match):
            run_campaign(problems, [text], progress=False)


def test_cli_refuses_a_bad_option_value(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", "--methods", "ocp:n_intervals=abc", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "n_intervals" in err


def test_variant_values_may_quote_commas() -> None:
    text = "control_ocp:warm_start=\"state_switching:sequence='two_level',objective='energy'\""
    v = parse_variant(text)
    assert v.options == {"warm_start": "state_switching:sequence='two_level',objective='energy'"}
    assert parse_variant("ocp:n_intervals=3").options == {"n_intervals": 3}
    with pytest.raises(ValueError, match="baselines from other libraries: control_ocp"):
        parse_variant("controll_ocp")


# --------------------------------------------------------------------------- python-control
needs_control = pytest.mark.skipif(
    importlib.util.find_spec("control") is None,
    reason="needs python-control: pip install 'chainedform[control]'",
)


@needs_control
def test_control_ocp_from_its_default_guess_fails_and_is_counted() -> None:
    # python-control's default initial guess (zero inputs) gives SLSQP a singular subproblem on
    # this system: the run is a failure with python-control's own message, not an exception.
    (rec,) = run_problem(paper_problem(), [parse_variant("control_ocp:n_points=7")])
    assert rec.status == "failure"
    assert rec.reason.startswith("SolverError: solve_ocp did not converge")


@needs_control
def test_control_ocp_warm_started_plan_is_its_linear_inputs() -> None:
    import control as ct

    from chainedform.compare import plan_variant
    from chainedform.interop import to_control

    variant = parse_variant("control_ocp:n_points=7,warm_start='min_energy'")
    problem = paper_problem()
    plan = plan_variant(variant, problem)
    times = np.linspace(0.0, 4.0, 7)
    assert len(plan.segments) == 6 and plan.breakpoints == pytest.approx(times, abs=1e-15)
    # Inputs are linear between the time points: midpoints are the mean of the ends.
    u = plan.inputs(times[:-1])
    mid = plan.inputs(0.5 * (times[:-1] + times[1:]))
    ends = np.vstack([u[1:], plan.segments[-1].inputs(np.array([plan.segments[-1].duration]))])
    np.testing.assert_allclose(mid, 0.5 * (u + ends), rtol=1e-12, atol=1e-12)
    # The exact flow of those inputs is what python-control's own simulator computes from the
    # same (linearly interpolated) inputs, to its integrator's accuracy.
    fine = np.union1d(np.linspace(0.0, 4.0, 401), times)  # every kink is a sample
    resp = ct.input_output_response(
        to_control(cf.SECOND_ORDER),
        fine,
        plan.inputs(fine).T,
        plan.start,
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12, "max_step": 0.01},
    )
    np.testing.assert_allclose(resp.states[:, -1], plan.final_state, atol=1e-6)
    # Its 7-point collocation misses the goal under the exact dynamics: the campaign says so.
    (rec,) = run_problem(problem, [variant])
    assert rec.status == "failure" and "misses the goal" in rec.reason
    assert rec.energy == pytest.approx(plan.energy(), rel=1e-12)


def test_missing_python_control_is_refused_up_front(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Without the extra, asking for the python-control baseline stops before any work, with
    # the install line (the CLI: one line, exit 2).
    import chainedform.compare._baselines as baselines

    def missing() -> None:
        raise ImportError("control_ocp needs python-control; install it with: pip install x")

    monkeypatch.setattr(baselines, "_control_problem", missing)
    with pytest.raises(ImportError, match="needs python-control"):
        run_campaign(make_problems(1), ["control_ocp"], progress=False)
    assert main(["compare", "--methods", "control_ocp", "--no-progress"]) == 2
    assert "needs python-control" in capsys.readouterr().err
