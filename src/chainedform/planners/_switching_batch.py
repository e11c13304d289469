"""Private: the state-switching planner's batch path (the paper's five steps, vectorised).

:func:`plan_batch` plans ``N`` problems with equal phases in one call and checks every
problem's landing with the exact displacement algebra (:func:`._switching_check.rest_to_rest_end`
vectorised), naming the problems that miss.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..batch import BatchPlan
from ..errors import NotAtRestError, SolverError
from ..problem import Problem
from ._level_costs import STEP_INPUTS, slot_displacements
from ._switching_options import SwitchingOptions
from ._verify import GOAL_RTOL, status

__all__ = ["plan_batch", "step_displacements"]

#: Problems per chunk of the vectorised step displacements.
_CHUNK = 8192


def step_displacements(start: ArrayLike, goal: ArrayLike, switch_value: float) -> np.ndarray:
    """Displacements of the five steps.

    Parameters
    ----------
    start, goal : array_like, shape (..., 3)
        Positions of the start and goal equilibria.
    switch_value : float
        Level ``c != 0`` that ``xi2`` is switched to.

    Returns
    -------
    ndarray, shape (..., 5)
    """
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    lead = np.broadcast_shapes(start.shape[:-1], goal.shape[:-1])
    start = np.broadcast_to(start, (*lead, 3)).reshape(-1, 3)
    goal = np.broadcast_to(goal, (*lead, 3)).reshape(-1, 3)
    c = float(switch_value)
    # Step-major storage (each step contiguous: fast to fill and to read), filled in chunks
    # whose temporaries stay small (large fresh arrays cost more to allocate than to fill).
    out = np.empty((5, start.shape[0]))
    for lo in range(0, start.shape[0], _CHUNK):
        a, b = start[lo : lo + _CHUNK], goal[lo : lo + _CHUNK]
        slots = slot_displacements(c, 0.0, a[:, 1], b[:, 1], b[:, 0] - a[:, 0], b[:, 2] - a[:, 2])
        for row, value in zip(out[:, lo : lo + _CHUNK], slots, strict=True):
            row[...] = value
    return np.moveaxis(out, 0, -1).reshape(*lead, 5)


#: Problems checked at once by the batch landing check.
_LANDING_CHUNK = 1 << 13


def plan_batch(
    problem: Problem, opts: SwitchingOptions, *, sequence: str, objective: str | None
) -> BatchPlan:
    """Vectorised plans of the paper's sequence with equal phases for ``N`` problems.

    ``batch[i]`` equals the plan of problem ``i`` (a problem whose start is its goal
    has no step). The optimised options differ in structure between problems, so
    they are planned one problem at a time.
    """
    extra = {
        "sequence": sequence != "paper",
        "objective": objective is not None,
        "total_duration": problem.total_duration is not None,
        "max_input": problem.max_input is not None,
        "max_abs_xi2": problem.max_abs_xi2 is not None,
        "switch_value='optimal'": opts.switch_value == "optimal",
    }
    given = [k for k, v in extra.items() if v]
    if given:
        raise ValueError(
            f"batch planning covers the paper's sequence with equal phases; the option(s) "
            f"{', '.join(given)} need one call per problem (plan(start[i], goal[i], ...))"
        )
    if not problem.start_at_rest:
        raise NotAtRestError(
            "start must be at rest (velocities zero) for batch planning; give the 3 "
            "positions per problem"
        )
    c, dur = opts.switch_value, opts.phase_duration
    assert isinstance(c, float) and dur is not None
    p0, pf = problem.start_positions, problem.goal_positions
    disp = step_displacements(p0, pf, c)
    # start = goal (both at rest): steps 2 and 4 vanish and xi2 returns; no step at all
    trivial = disp[:, 1] == 0.0
    if trivial.any():
        trivial &= (disp[:, 3] == 0.0) & (p0[:, 1] == pf[:, 1])
        disp[trivial] = 0.0
    meta = {"method": "state_switching", "switch_value": c, "phase_duration": dur}
    if opts.profile.name != "sinusoid":
        meta["profile"] = opts.profile.name
    # Shared step durations: BatchPlan drops the steps whose displacement is exactly 0,
    # as the scalar planner does.
    # One sum instead of a finiteness test of every entry: with positions and levels in the
    # representable range (abs <= 1e100, abs(c) >= 1e-100) finite displacements cannot add
    # up to an overflow, so the sum is finite exactly when every displacement is.
    if not math.isfinite(float(disp.sum())):
        raise ValueError(
            "the step displacements overflow for some problems; rescale the problems or use a "
            "larger switch_value"
        )
    return BatchPlan._trusted(
        p0,
        STEP_INPUTS,
        (opts.profile,) * 5,
        disp,
        np.full(5, dur),
        meta,
        problem.model,
        _batch_landing(p0, pf, disp, problem.row_scales()),
        pf,
    )


def _batch_landing(
    p0: np.ndarray, pf: np.ndarray, disp: np.ndarray, scales: np.ndarray
) -> dict[str, Any]:
    """The exact end positions of the five steps of every problem (the displacement algebra
    of :func:`._switching_check.rest_to_rest_end`) against the goals: the batch's status
    (largest end error and relative error over the batch), or ``SolverError`` naming the
    problems that miss. ``scales`` are the problems' (:meth:`~chainedform.Problem.row_scales`)."""
    worst_error, worst_relative = 0.0, 0.0
    missed: list[int] = []
    # In chunks that stay in the allocator's cache: fresh large temporaries cost more in
    # page faults than the arithmetic.
    for lo in range(0, len(disp), _LANDING_CHUNK):
        a, b, d = (
            p0[lo : lo + _LANDING_CHUNK],
            pf[lo : lo + _LANDING_CHUNK],
            disp[lo : lo + _LANDING_CHUNK],
        )
        level1 = a[:, 1] + d[:, 0]
        level2 = level1 + d[:, 2]
        miss3 = np.abs(a[:, 2] + level1 * d[:, 1] + level2 * d[:, 3] - b[:, 2])
        miss1 = np.abs(a[:, 0] + d[:, 1] + d[:, 3] - b[:, 0])
        miss2 = np.abs(level2 + d[:, 4] - b[:, 1])
        error = np.maximum(np.maximum(miss1, miss2), miss3)
        relative = error / scales[lo : lo + _LANDING_CHUNK]
        top = float(relative.max(initial=0.0))
        if not top <= GOAL_RTOL:  # NaN included: then find the problems that miss
            missed.extend((np.flatnonzero(~(relative <= GOAL_RTOL)) + lo).tolist())
        worst_error = max(worst_error, float(error.max(initial=0.0)))
        worst_relative = max(worst_relative, top)
    if missed:
        raise SolverError(
            f"the state-switching plans of {len(missed)} problem(s) miss their goals by rounding "
            f"(problems {missed[:10]}{'...' if len(missed) > 10 else ''}): their level is too far "
            "from their xi2; plan them one at a time (plan(start[i], goal[i]) picks a "
            "better-conditioned level)"
        )
    return status(worst_error, worst_relative)
