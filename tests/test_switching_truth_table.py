"""The truth table of the state-switching options, combination by combination.

Every combination of ``sequence x objective x switch_value x phase_duration x
total_duration x max_input x max_abs_xi2`` on chains of order 1, 2 and 3 is either
refused with the documented message (the first rule it breaks, in the order of
``docs/state_switching.md``), or accepted, and then the plan means what the table
says: its timing (equal phases, optimal split over ``total_duration``, shortest
time), its levels (given or chosen for that timing), its bounds. An infeasible
request must name the fix, and the fix must work. A start equal to the goal gives
the empty plan for every accepted combination.
"""

from __future__ import annotations

import itertools
import math
import re
from typing import Any

import numpy as np
import pytest

import chainedform as cf

SEQUENCES = ("paper", "two_level", "four_phase", "three_phase")
OBJECTIVES = (None, "energy", "peak", "time")
SWITCH_VALUES = (None, 0.7, "optimal")
PHASE_DURATIONS = (None, 1.5)
TOTAL_DURATIONS = (None, 6.0)
MAX_INPUTS = (None, (2.0, 3.0))
MAX_ABS_XI2 = (None, 1.2)
START, GOAL = (1.0, 0.3, -0.5), (-0.8, -0.4, 0.6)
#: Closed form against the goal and against the bounds: rounding only.
RTOL = 1e-9

Expected = tuple[str, Any, Any]


def expected(
    seq: str,
    obj: str | None,
    sv: float | str | None,
    pd: float | None,
    td: float | None,
    mi: tuple[float, float] | None,
) -> Expected:
    """The table: ``("error", type, message)`` or ``("plan", timing, levels)``."""
    if pd is not None and td is not None:
        return ("error", ValueError, "not both")
    timing = obj
    if obj is None:
        timing = (
            "energy" if td is not None else ("time" if mi is not None and pd is None else "equal")
        )
    if timing == "time":
        if mi is None:
            return ("error", ValueError, "objective='time' needs max_input")
        if td is not None or pd is not None:
            return ("error", ValueError, "chooses the durations itself")
    if timing in ("energy", "peak") and td is None:
        return ("error", ValueError, f"objective='{timing}' needs total_duration")
    if seq != "paper" and sv is not None:
        return ("error", ValueError, "applies to sequence='paper' only")
    levels = "given" if seq == "paper" and sv != "optimal" else "chosen"
    return ("plan", timing, levels)


def _options(**kwargs: Any) -> dict[str, Any]:
    return {k: v for k, v in kwargs.items() if v is not None}


COMBINATIONS = list(
    itertools.product(
        SEQUENCES, OBJECTIVES, SWITCH_VALUES, PHASE_DURATIONS, TOTAL_DURATIONS, MAX_INPUTS
    )
)


def _equal_phase_energy(model: cf.ChainedForm, levels: tuple[float, float], dur: float) -> float:
    """Energy of the two-level plan with these levels and equal phases (closed form)."""
    from chainedform.planners._level_costs import single_level_displacements, slot_displacements

    x2, g2 = START[1], GOAL[1]
    d1, d3 = GOAL[0] - START[0], GOAL[2] - START[2]
    s1, s2 = levels
    if s1 == s2:
        disp = single_level_displacements(s1, x2, g2, d1)
    else:
        disp = slot_displacements(s1, s2, x2, g2, d1, d3)
    k = model.order
    e = cf.Sinusoid().energy_coefficient_at(k)
    return e * sum(d * d for d in disp) / dur ** (2 * k - 1)


def _check_meaning(
    plan: cf.Plan, model: cf.ChainedForm, case: tuple[Any, ...], timing: str, levels: str
) -> None:
    seq, _, sv, pd, td, mi, bx = case
    k = model.order
    goal = model.state(GOAL)
    scale = max(1.0, float(np.max(np.abs(plan.boundary_states))))
    np.testing.assert_allclose(plan.final_state, goal, rtol=0, atol=RTOL * scale)
    meta = plan.meta
    assert meta is not None and meta["method"] == "state_switching"
    assert meta.get("objective") == (None if timing == "equal" else timing)
    phases = plan.segments
    assert phases and all(isinstance(s, cf.Phase) and s.order == k for s in phases)
    prof = cf.Sinusoid()
    peak_c = prof.peak_coefficient_at(k)
    # timing
    if timing == "equal":
        assert all(s.duration == (pd or 1.0) for s in phases)
    elif timing == "time":
        for s in phases:  # every phase at its bound: the shortest for its displacement
            assert float(np.max(s.peak_inputs())) == pytest.approx(mi[s.input - 1], rel=RTOL)
    else:
        assert plan.duration == pytest.approx(td, rel=1e-12)
        if timing == "energy" and mi is None:
            # the optimal split: energy c S**(2k) / T**(2k - 1), S = sum abs(D)**(1/k)
            s = sum(abs(p.displacement) ** (1.0 / k) for p in phases)
            closed = prof.energy_coefficient_at(k) * s ** (2 * k) / td ** (2 * k - 1)
            assert plan.energy() == pytest.approx(closed, rel=1e-12)
        if timing == "peak":
            u = (1.0, 1.0) if mi is None else mi
            ratios = [float(np.max(p.peak_inputs())) / u[p.input - 1] for p in phases]
            np.testing.assert_allclose(ratios, max(ratios), rtol=1e-9)
    # levels
    if levels == "given":
        c = 1.0 if sv is None else sv
        assert meta["switch_value"] == c
    elif seq == "three_phase":
        assert meta["levels"] == [START[1], GOAL[1]]
    if levels == "chosen" and timing == "equal":
        # the levels chosen for equal phases give the plan at least the energy of the
        # family's fixed members with the same phase duration
        dur = pd or 1.0
        assert plan.energy() == pytest.approx(
            _equal_phase_energy(model, tuple(meta["levels"]), dur), rel=1e-12
        )
        paper = [(1.0, 0.0), (0.7, 0.0), (-0.5, 0.0)]
        four = [(START[1], GOAL[1]), (START[1], 1.0), (START[1], 0.0), (-1.0, GOAL[1])]
        members = {"paper": paper, "four_phase": four, "two_level": paper + four}.get(seq, [])
        for member in members:
            if bx is None or max(map(abs, member)) <= bx:
                assert plan.energy() <= _equal_phase_energy(model, member, dur) * (1 + 1e-12)
    # bounds, on the exact peaks and on the levels visited
    if mi is not None:
        assert np.all(plan.peak_inputs() <= np.array(mi) * (1 + RTOL))
        assert peak_c > 0
    if bx is not None:
        t = plan.time_grid(401)
        assert np.max(np.abs(plan.states(t)[:, 1])) <= bx * (1 + RTOL)


def _fix(exc: cf.InfeasibleError, kwargs: dict[str, Any]) -> dict[str, Any]:
    """The option change an infeasibility message proposes."""
    text = str(exc)
    if "smallest phase_duration that works is" in text:
        need = float(re.search(r"works is ([0-9.e+-]+) s", text).group(1))  # type: ignore[union-attr]
        return {**kwargs, "phase_duration": need}
    if "give total_duration >=" in text:
        need = float(text.rsplit(">= ", 1)[1])
        return {**kwargs, "total_duration": need * (1 + 1e-12)}
    raise AssertionError(f"an infeasibility without a fix: {text}")


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("bx", MAX_ABS_XI2, ids=["no_xi2_bound", "xi2_bound"])
def test_every_combination_is_refused_or_means_what_the_table_says(
    order: int, bx: float | None
) -> None:
    model = cf.ChainedForm(order, 3)
    counts = {"error": 0, "plan": 0, "infeasible": 0}
    for seq, obj, sv, pd, td, mi in COMBINATIONS:
        case = (seq, obj, sv, pd, td, mi, bx)
        kwargs = _options(
            sequence=seq,
            objective=obj,
            switch_value=sv,
            phase_duration=pd,
            total_duration=td,
            max_input=mi,
            max_abs_xi2=bx,
        )
        kind, a, b = expected(seq, obj, sv, pd, td, mi)
        if kind == "error":
            counts["error"] += 1
            with pytest.raises(a, match=re.escape(b)):
                cf.plan(START, GOAL, model=model, **kwargs)
            # the same refusal when there is nothing to do: options are checked first
            with pytest.raises(a, match=re.escape(b)):
                cf.plan(START, START, model=model, **kwargs)
            continue
        try:
            plan = cf.plan(START, GOAL, model=model, **kwargs)
        except cf.InfeasibleError as exc:
            counts["infeasible"] += 1
            assert mi is not None, f"{case}: only the input bounds can be infeasible here"
            kwargs = _fix(exc, kwargs)
            plan = cf.plan(START, GOAL, model=model, **kwargs)
            case = (
                seq,
                obj,
                sv,
                kwargs.get("phase_duration"),
                kwargs.get("total_duration"),
                mi,
                bx,
            )
        counts["plan"] += 1
        _check_meaning(plan, model, case, a, b)
        empty = cf.plan(START, START, model=model, **kwargs)
        assert empty.segments == () and empty.duration == 0.0
        np.testing.assert_array_equal(empty.final_state, model.state(START))
    # the table itself: refusals, plans and infeasible requests all occur
    assert counts["error"] and counts["plan"] and counts["infeasible"]


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"sequence": "five"}, ValueError, "unknown sequence 'five'; choose one of paper"),
        ({"objective": "speed"}, ValueError, "unknown objective 'speed'"),
        ({"switch_value": "best"}, TypeError, "switch_value must be a real number"),
        ({"switch_value": 0.0}, ValueError, "switch_value must be non-zero"),
        ({"switch_value": True}, TypeError, "switch_value must be a real number"),
        ({"phase_duration": True}, TypeError, "phase_duration must be a real number"),
        ({"phase_duration": math.nan}, ValueError, "phase_duration must be finite"),
        ({"profile": "cubic"}, ValueError, "unknown profile 'cubic'"),
        ({"switch_value": 1.0, "max_abs_xi2": 0.6}, cf.InfeasibleError, r"max_abs_xi2 >= 1.0"),
        ({"sequence": "three_phase"}, ValueError, "needs xi2 to differ"),
    ],
)
def test_refused_values(kwargs: dict[str, Any], exc: type, match: str) -> None:
    goal = (0.0, START[1], 0.0) if kwargs.get("sequence") == "three_phase" else GOAL
    with pytest.raises(exc, match=re.escape(match)):
        cf.plan(START, goal, **kwargs)


def test_options_of_a_trivial_problem_are_still_checked_but_its_bounds_on_the_path_are_not() -> (
    None
):
    # A given switch value outside max_abs_xi2 is only a problem for a plan that switches.
    assert cf.plan(START, START, switch_value=1.0, max_abs_xi2=0.6).segments == ()
    # xi2 itself outside the bound is refused, with the bound that works.
    with pytest.raises(cf.InfeasibleError, match=r"max_abs_xi2=0\.3"):
        cf.plan(START, START, max_abs_xi2=0.2)
    with pytest.raises(ValueError, match="not both"):
        cf.plan(START, START, phase_duration=1.0, total_duration=2.0)


def test_profiles_must_support_the_order() -> None:
    model = cf.ChainedForm(4, 3)
    with pytest.raises(ValueError, match="profile='min_energy'"):
        cf.plan(START, GOAL, model=model)
    plan = cf.plan(START, GOAL, model=model, profile="min_energy")
    # the exact flow of order 4 sums polynomial terms of size ~1e3: rounding ~1e-11
    np.testing.assert_allclose(plan.final_state, model.state(GOAL), rtol=0, atol=RTOL)


def test_optimal_switch_value_with_equal_phases_is_best_for_the_plan_returned() -> None:
    # The paper's example: equal phases of 1 s. A grid over c (the plan's energy is
    # 2 pi**2 sum D_i**2 for unit phases) is the reference.
    p0, pf = (3.0, 0.5, 1.0), (0.0, 0.0, 0.0)
    plan = cf.plan(p0, pf, switch_value="optimal")
    c_grid = np.linspace(0.05, 3.0, 59_001)
    d3, d1 = pf[2] - p0[2], pf[0] - p0[0]
    f = (c_grid - p0[1]) ** 2 + (d3 / c_grid) ** 2 + c_grid**2 + (d1 - d3 / c_grid) ** 2
    grid_energy = 2 * math.pi**2 * float(np.min(f))
    assert plan.energy() <= grid_energy * (1 + 1e-9)
    assert plan.energy() == pytest.approx(grid_energy, rel=1e-6)
    # ... far below the level chosen for the optimal split (c = 1/3, 180.4) and the paper's
    # c = 1 (123.4, one phase fewer)
    assert plan.energy() < 100.0 and all(s.duration == 1.0 for s in plan.segments)
