"""Bridges to python-control, CasADi, pandas and SciPy, each round-tripped through the other tool.

Every test that needs an optional library skips, with the extra to install, when it is missing.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import chainedform as cf
from chainedform import interop

PAPER_START = (3.0, 0.5, 1.0)
LONG_CHAIN = cf.ChainedForm(1, 4)


_LIBRARIES = {"control": "python-control", "casadi": "CasADi", "pandas": "pandas"}


def _needs(module: str, extra: str):
    library = _LIBRARIES[module]
    return pytest.importorskip(
        module, reason=f"needs {library}: pip install 'chainedform[{extra}]'"
    )


@pytest.fixture(scope="module")
def paper_plan() -> cf.Plan:
    return cf.plan(PAPER_START, (0, 0, 0))


@pytest.fixture(scope="module")
def long_plan() -> cf.Plan:
    return cf.plan((1.0, 0.2, 0.3, 0.4), (0, 0, 0, 0), model=LONG_CHAIN, method="murray_sastry")


def _sampled_input_plan(plan: cf.Plan, t: np.ndarray, u: np.ndarray) -> cf.Plan:
    """The plan driven by the linear interpolation of the samples ``u`` at ``t``.

    python-control interpolates sampled inputs linearly; each interval is then a
    polynomial segment of degree 1, whose flow we know exactly.
    """
    du = np.diff(u, axis=0)
    segments = [
        cf.PolynomialSegment(t[i], t[i + 1] - t[i], [u[i, 0], du[i, 0]], [u[i, 1], du[i, 1]])
        for i in range(t.size - 1)
    ]
    return cf.Plan(plan.start, segments, model=plan.model)


# --------------------------------------------------------------- input_function
def test_input_function_shapes_and_values(paper_plan: cf.Plan) -> None:
    u = interop.input_function(paper_plan)
    assert u(0.3).shape == (2,)
    np.testing.assert_array_equal(u(0.3), paper_plan.inputs(0.3))
    t = np.linspace(0.0, 4.0, 12).reshape(3, 4)
    assert u(t).shape == (3, 4, 2)
    np.testing.assert_array_equal(u(t), paper_plan.inputs(t))
    np.testing.assert_array_equal(u.breakpoints, paper_plan.breakpoints)


def test_input_function_outside_the_plan(paper_plan: cf.Plan) -> None:
    with pytest.raises(ValueError, match="interval"):
        interop.input_function(paper_plan)(5.0)
    t = np.array([-1.0, 0.5, 5.0])
    zero = interop.input_function(paper_plan, outside="zero")(t)
    np.testing.assert_array_equal(zero[[0, 2]], 0.0)
    np.testing.assert_array_equal(zero[1], paper_plan.inputs(0.5))
    hold = interop.input_function(paper_plan, outside="hold")(t)
    np.testing.assert_array_equal(hold, paper_plan.inputs([0.0, 0.5, 4.0]))
    with pytest.raises(ValueError, match="outside must be one of"):
        interop.input_function(paper_plan, outside="clip")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="plan must be a chainedform Plan"):
        interop.input_function("plan")  # type: ignore[arg-type]


@pytest.mark.parametrize("which", ["paper_plan", "long_plan"])
def test_input_function_drives_solve_ivp_to_the_closed_form(which: str, request) -> None:
    plan = request.getfixturevalue(which)
    u = interop.input_function(plan)
    z = plan.start
    # Restarted at every breakpoint (the inputs jump there); DOP853 at rtol = atol = 1e-12
    # over a few seconds with states of order 1-10 keeps the global error near 1e-10.
    for a, b in zip(u.breakpoints[:-1], u.breakpoints[1:], strict=True):
        sol = solve_ivp(
            lambda t, y: plan.model.rhs(y, u(t)), (a, b), z, method="DOP853", rtol=1e-12, atol=1e-12
        )
        z = sol.y[:, -1]
    np.testing.assert_allclose(z, plan.final_state, rtol=0, atol=1e-9)


# ---------------------------------------------------------------- python-control
@pytest.mark.parametrize("which", ["paper_plan", "long_plan"])
def test_plan_replayed_through_python_control(which: str, request) -> None:
    ct = _needs("control", "control")
    plan = request.getfixturevalue(which)
    system = interop.to_control(plan.model)
    t = np.linspace(plan.t0, plan.t_end, 81)  # evenly spaced, as python-control requires
    u = interop.input_function(plan)(t)
    response = ct.input_output_response(
        system,
        t,
        u.T,
        X0=plan.start,
        solve_ivp_method="DOP853",
        solve_ivp_kwargs={"rtol": 1e-12, "atol": 1e-12},
    )
    end = response.states[:, -1]
    # python-control applies the linear interpolation of the samples, so the exact end
    # state of *that* input is the reference: what remains is its integrator's error.
    # DOP853 holds each step's local error to 1e-12 (1 + |z|); the kinks of the
    # interpolated input (one per sample) cost a few thousand steps, and states of
    # order 10 give a global error of about 1e-9 (measured: 1.0e-9 and 4.5e-10).
    exact_for_samples = _sampled_input_plan(plan, t, u).final_state
    np.testing.assert_allclose(end, exact_for_samples, rtol=0, atol=1e-7)
    # The sampling itself is what separates the replay from the plan: an O(h) input
    # error over the plan (h = duration / 80), far above the integrator's error.
    gap = np.max(np.abs(exact_for_samples - plan.final_state))
    assert 1e-5 < gap < 0.1


def test_to_control_names_and_rhs() -> None:
    _needs("control", "control")
    rng = np.random.default_rng(3)
    for model in (cf.SECOND_ORDER, LONG_CHAIN, cf.ChainedForm(3, 5)):
        system = interop.to_control(model)
        assert system.state_labels == list(model.state_labels)
        assert system.output_labels == list(model.state_labels)
        assert system.input_labels == ["u1", "u2"]
        assert system.isctime()
        z, u = rng.normal(size=model.n_states), rng.normal(size=2)
        np.testing.assert_array_equal(system.dynamics(0.0, z, u), model.rhs(z, u))
        np.testing.assert_array_equal(system.output(0.0, z, u), z)
    assert interop.to_control(LONG_CHAIN, name="car").name == "car"


def test_to_control_of_a_vehicle_is_its_physical_model() -> None:
    _needs("control", "control")
    craft = cf.Hovercraft()
    system = interop.to_control(craft)
    assert system.name == "hovercraft"
    assert system.state_labels == list(craft.state_names)
    assert system.input_labels == ["F", "tau"]
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, f = rng.normal(size=6), rng.normal(size=2)
        np.testing.assert_array_equal(system.dynamics(0.0, q, f), craft.dynamics(q, f))
    # The vehicle's parameters are the system's params: a run may change some of them.
    custom = cf.Hovercraft(inertia=0.1)
    heavy = interop.to_control(custom).dynamics(0.0, q, f, params={"mass": 10.0})
    np.testing.assert_array_equal(heavy, cf.Hovercraft(mass=10.0, inertia=0.1).dynamics(q, f))
    unicycle = interop.to_control(cf.Unicycle())
    assert unicycle.state_labels == ["x", "y", "th"]
    q3 = np.array([0.1, -0.2, 0.3])
    np.testing.assert_array_equal(unicycle.dynamics(0.0, q3, f), cf.Unicycle().dynamics(q3, f))
    with pytest.raises(TypeError, match="ChainedForm or a vehicle"):
        interop.to_control("hovercraft")


def test_plan_response_holds_the_exact_trajectory(paper_plan: cf.Plan) -> None:
    ct = _needs("control", "control")
    response = interop.plan_response(paper_plan)
    assert isinstance(response, ct.TimeResponseData)
    t = paper_plan.time_grid()
    np.testing.assert_array_equal(response.time, t)
    np.testing.assert_array_equal(response.states, paper_plan.states(t).T)
    np.testing.assert_array_equal(response.outputs, paper_plan.states(t).T)
    np.testing.assert_array_equal(response.inputs, paper_plan.inputs(t).T)
    assert response.state_labels == list(paper_plan.model.state_labels)
    assert response.input_labels == ["u1", "u2"]
    few = interop.plan_response(paper_plan, [0.0, 1.5, 4.0])
    np.testing.assert_array_equal(few.states, paper_plan.states([0.0, 1.5, 4.0]).T)
    with pytest.raises(ValueError, match="1-D"):
        interop.plan_response(paper_plan, [[0.0, 1.0]])


# ------------------------------------------------------------------------ CasADi
def _casadi_end_state(ca, plan: cf.Plan) -> np.ndarray:
    """Integrate ``to_casadi(plan.model)`` with CVODES under the plan's polynomial inputs."""
    f = interop.to_casadi(plan.model)
    n_coef = max(max(seg.u1.size, seg.u2.size) for seg in plan.segments)
    z = ca.SX.sym("z", plan.model.n_states)
    tau = ca.SX.sym("tau")
    p = ca.SX.sym("p", 2 * n_coef + 1)  # u1 coefficients, u2 coefficients, duration
    s = tau / p[-1]
    u1 = sum(p[i] * s**i for i in range(n_coef))
    u2 = sum(p[n_coef + i] * s**i for i in range(n_coef))
    dae = {"x": ca.vertcat(z, tau), "p": p, "ode": ca.vertcat(f(z, ca.vertcat(u1, u2)), 1)}
    state = np.asarray(plan.start, dtype=float)
    for seg in plan.segments:
        step = ca.integrator(
            "step", "cvodes", dae, 0.0, seg.duration, {"abstol": 1e-13, "reltol": 1e-13}
        )
        coef = np.zeros(2 * n_coef + 1)
        coef[: seg.u1.size] = seg.u1
        coef[n_coef : n_coef + seg.u2.size] = seg.u2
        coef[-1] = seg.duration
        state = np.asarray(step(x0=np.r_[state, 0.0], p=coef)["xf"]).ravel()[:-1]
    return state


def test_to_casadi_integrated_by_cvodes_matches_the_closed_form() -> None:
    ca = _needs("casadi", "ocp")
    energy_plan = cf.plan(PAPER_START, (0, 0, 0), method="min_energy", total_duration=4.0)
    rng = np.random.default_rng(5)
    pieces = [
        cf.PolynomialSegment(t0, 0.5, rng.normal(size=3), rng.normal(size=2))
        for t0 in (0.0, 0.5, 1.0, 1.5)
    ]
    long_plan = cf.Plan(LONG_CHAIN.state([0.5, -0.3, 0.2, 0.1]), pieces, model=LONG_CHAIN)
    for plan in (energy_plan, long_plan):
        # CVODES at 1e-13 on states of order 1-10 over 2-4 s: error about 1e-11 (measured 3e-11).
        np.testing.assert_allclose(_casadi_end_state(ca, plan), plan.final_state, rtol=0, atol=1e-8)


def test_to_casadi_equals_the_model_rhs() -> None:
    ca = _needs("casadi", "ocp")
    rng = np.random.default_rng(6)
    for model in (cf.SECOND_ORDER, LONG_CHAIN, cf.ChainedForm(3, 5)):
        for symbol in ("SX", "MX"):
            f = interop.to_casadi(model, symbol=symbol)
            assert f.name() == "f" and f.name_in() == ["z", "u"] and f.name_out() == ["zdot"]
            z, u = rng.normal(size=model.n_states), rng.normal(size=2)
            # The same products in the same order: equal to the last bit.
            np.testing.assert_array_equal(np.asarray(f(z, u)).ravel(), model.rhs(z, u))
    batch = interop.to_casadi(cf.SECOND_ORDER).map(4)
    zs, us = rng.normal(size=(4, 6)), rng.normal(size=(4, 2))
    np.testing.assert_array_equal(np.asarray(batch(zs.T, us.T)).T, cf.SECOND_ORDER.rhs(zs, us))
    assert isinstance(interop.to_casadi(cf.SECOND_ORDER)(ca.SX.sym("z", 6), [1, 0]), ca.SX)
    with pytest.raises(TypeError, match="ChainedForm"):
        interop.to_casadi("paper")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="'SX' or 'MX'"):
        interop.to_casadi(cf.SECOND_ORDER, symbol="DM")


# ------------------------------------------------------------------------ pandas
def test_to_dataframe_columns_and_values(paper_plan: cf.Plan, long_plan: cf.Plan) -> None:
    _needs("pandas", "dataframe")
    frame = interop.to_dataframe(paper_plan)
    assert list(frame.columns) == ["t", "xi1", "xi2", "xi3", "xi1'", "xi2'", "xi3'", "u1", "u2"]
    t = paper_plan.time_grid()
    np.testing.assert_array_equal(frame["t"].to_numpy(), t)
    np.testing.assert_array_equal(frame.iloc[:, 1:7].to_numpy(), paper_plan.states(t))
    np.testing.assert_array_equal(frame[["u1", "u2"]].to_numpy(), paper_plan.inputs(t))
    few = interop.to_dataframe(long_plan, [0.0, 1.0, 3.0])
    assert list(few.columns) == ["t", "xi1", "xi2", "xi3", "xi4", "u1", "u2"]
    np.testing.assert_array_equal(few.iloc[:, 1:5].to_numpy(), long_plan.states([0.0, 1.0, 3.0]))
    np.testing.assert_array_equal(few.iloc[1, 5:].to_numpy(), long_plan.inputs(1.0))


# ---------------------------------------------------------------- missing extras
@pytest.mark.parametrize(
    ("module", "extra", "call"),
    [
        ("control", "control", lambda p: interop.to_control(p.model)),
        ("control", "control", lambda p: interop.plan_response(p)),
        ("casadi", "ocp", lambda p: interop.to_casadi(p.model)),
        ("pandas", "dataframe", lambda p: interop.to_dataframe(p)),
    ],
)
def test_a_missing_library_names_its_extra(
    module: str, extra: str, call, paper_plan: cf.Plan, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, module, None)  # makes `import module` fail
    with pytest.raises(ImportError, match=rf"pip install 'chainedform\[{extra}\]'"):
        call(paper_plan)
