"""Bad input to the library: each gets a clear exception naming the argument."""

from __future__ import annotations

import math

import numpy as np
import pytest

import chainedform as cf


@pytest.mark.parametrize(
    ("start", "goal", "kwargs", "exc", "match"),
    [
        ([0, math.nan, 0], [0, 0, 0], {}, ValueError, "start must contain only finite"),
        ([0, 0, 0], [math.inf, 0, 0], {}, ValueError, "goal must contain only finite"),
        ([0, 0], [0, 0, 0], {}, ValueError, r"start must have shape \(\.\.\., 3\)"),
        ([0, 0, 0], [0, 0, 0, 0], {}, ValueError, r"goal must have shape"),
        ([0, 0, 0, 1, 0, 0], [0, 0, 0], {}, cf.NotAtRestError, "start must be at rest"),
        ([0, 0, 0], [1, 0, 0, 0, 0, 0.5], {}, cf.NotAtRestError, "goal must be at rest"),
        ([0, 0, 0], [1, 1, 1], {"switch_value": 0.0}, ValueError, "switch_value must be non-zero"),
        (
            [0, 0, 0],
            [1, 1, 1],
            {"phase_duration": 0},
            ValueError,
            "phase_duration must be positive",
        ),
        ([0, 0, 0], [1, 1, 1], {"phase_duration": -2.0}, ValueError, "phase_duration must be pos"),
        (
            [0, 0, 0],
            [1, 1, 1],
            {"phase_duration": math.nan},
            ValueError,
            "phase_duration must be f",
        ),
        ([0, 0, 0], [1, 1, 1], {"switch_value": "1"}, TypeError, "switch_value must be a real"),
        ([0, 0, 0], [1, 1, 1], {"bogus": 1}, TypeError, "unknown option.*bogus"),
        ([0, 0, 0], [1, 1, 1], {"method": "nope"}, ValueError, "unknown method 'nope'"),
        (["a", 0, 0], [1, 1, 1], {}, TypeError, "start must be an array of real numbers"),
    ],
)
def test_bad_planning_input(start, goal, kwargs, exc, match) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(exc, match=match):
        cf.plan(start, goal, **kwargs)


def test_not_at_rest_says_what_to_do() -> None:
    with pytest.raises(cf.NotAtRestError, match="give the 3 positions only"):
        cf.plan([0, 0, 0, 0, 0.1, 0], [0, 0, 0])


def test_errors_subclass_builtins() -> None:
    assert issubclass(cf.NotAtRestError, ValueError)
    assert issubclass(cf.PlanFormatError, ValueError)
    assert issubclass(cf.InfeasibleError, ValueError)
    assert issubclass(cf.ChartError, ValueError)
    assert issubclass(cf.SolverError, RuntimeError)


def test_options_are_keyword_only() -> None:
    with pytest.raises(TypeError):
        cf.plan([0, 0, 0], [1, 1, 1], "state_switching")  # type: ignore[misc]


def test_simulate_bad_input() -> None:
    plan = cf.paper_example()
    with pytest.raises(ValueError, match="z0 must have shape"):
        cf.simulate(plan, z0=np.zeros(5))
    with pytest.raises(ValueError, match="t_eval must be non-empty and within"):
        cf.simulate(plan, t_eval=[5.0])
    with pytest.raises(ValueError, match="needs z0 and t_span"):
        cf.simulate(lambda t: [0.0, 0.0])
    with pytest.raises(TypeError, match="source must be a Plan"):
        cf.simulate(3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rtol must be positive"):
        cf.simulate(plan, rtol=0.0)


def test_failed_solve_raises() -> None:
    def broken(t: float) -> list[float]:
        return [math.nan if t > 0.5 else 0.0, 0.0]

    with pytest.raises(cf.SolverError, match=r"solve_ivp \(DOP853\) failed on \[0, 1\] s"):
        cf.simulate(broken, np.zeros(6), t_span=(0.0, 1.0))
