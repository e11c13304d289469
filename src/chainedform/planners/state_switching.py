"""The paper's state-switching planner (Ito, "State-Switching Control of the
Second-Order Chained Form System", basic maneuver of five steps).

With switching value ``c != 0`` (the paper takes ``c = 1``), from rest at
``(xi1_0, xi2_0, xi3_0)`` to rest at ``(xi1_f, xi2_f, xi3_f)``:

==== ===== ================================== =====================================
step input displacement                       effect
==== ===== ================================== =====================================
1    u2    ``c - xi2_0``                      ``xi2 -> c``
2    u1    ``(xi3_f - xi3_0) / c``            ``xi3`` reaches its goal, ``xi1`` moves along
3    u2    ``-c``                             ``xi2 -> 0``
4    u1    ``xi1_f - xi1_0 - (xi3_f - xi3_0) / c`` ``xi1`` reaches its goal, ``xi3`` frozen
5    u2    ``xi2_f``                          ``xi2`` reaches its goal
==== ===== ================================== =====================================

While ``u2 = 0`` at ``xi2 = c`` from rest, ``xi3 - c xi1`` is constant, which
is why step 2 moves ``xi3`` by ``c`` times ``xi1``'s displacement; at ``xi2 = 0``
step 4 leaves ``xi3`` alone. Steps whose displacement is exactly zero are
dropped (the paper's example has four).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import equilibrium_positions, nonzero_float, positive_float
from ..batch import BatchPlan
from ..plans import Plan
from ..profiles import Profile, get_profile
from ..segments import Phase
from ._registry import register_method

__all__ = ["STEP_INPUTS", "state_switching", "state_switching_batch", "step_displacements"]

#: Moving input of each of the five steps.
STEP_INPUTS = (2, 1, 2, 1, 2)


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
    c = float(switch_value)
    d3 = (goal[..., 2] - start[..., 2]) / c
    lead = np.broadcast_shapes(start.shape[:-1], goal.shape[:-1])
    out = np.empty((*lead, 5))
    out[..., 0] = c - start[..., 1]
    out[..., 1] = d3
    out[..., 2] = -c
    out[..., 3] = goal[..., 0] - start[..., 0] - d3
    out[..., 4] = goal[..., 1]
    return out


def _options(
    switch_value: float, phase_duration: float, profile: Profile | str
) -> tuple[float, float, Profile]:
    return (
        nonzero_float(switch_value, "switch_value"),
        positive_float(phase_duration, "phase_duration"),
        get_profile(profile),
    )


def state_switching(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    switch_value: float = 1.0,
    phase_duration: float = 1.0,
    profile: Profile | str = "sinusoid",
) -> Plan:
    """The paper's five-step state-switching plan between two equilibria.

    Parameters
    ----------
    start, goal : array_like, shape (3,) or (6,)
        Positions ``(xi1, xi2, xi3)``, or full states whose velocities are zero.
    switch_value : float, default 1.0
        Level ``c != 0`` of ``xi2`` during step 2.
    phase_duration : float, default 1.0
        Duration of every step in s.
    profile : Profile or str, default "sinusoid"
        Rest-to-rest profile of every step.

    Returns
    -------
    Plan
        Up to five :class:`~chainedform.segments.Phase` segments starting at t = 0.

    Raises
    ------
    NotAtRestError
        If a 6-vector has non-zero velocities.
    ValueError, TypeError
        For non-finite numbers, wrong shapes, ``switch_value = 0`` or a
        non-positive ``phase_duration``.
    """
    c, dur, prof = _options(switch_value, phase_duration, profile)
    p0 = equilibrium_positions(start, "start")
    pf = equilibrium_positions(goal, "goal")
    if p0.ndim != 1 or pf.ndim != 1:
        raise ValueError("start and goal must be single equilibria here; use plan() for batches")
    x1, x2, x3 = float(p0[0]), float(p0[1]), float(p0[2])
    g1, g2, g3 = float(pf[0]), float(pf[1]), float(pf[2])
    d3 = (g3 - x3) / c
    displacements = (c - x2, d3, -c, g1 - x1 - d3, g2)
    segments = []
    t = 0.0
    for moving, disp in zip(STEP_INPUTS, displacements, strict=True):
        if disp != 0.0:
            segments.append(Phase(moving, t, dur, disp, prof))
            t += dur
    meta: dict[str, Any] = {
        "method": "state_switching",
        "switch_value": c,
        "phase_duration": dur,
        "goal": [g1, g2, g3, 0.0, 0.0, 0.0],
    }
    return Plan(np.array([x1, x2, x3, 0.0, 0.0, 0.0]), tuple(segments), meta=meta)


def state_switching_batch(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    switch_value: float = 1.0,
    phase_duration: float = 1.0,
    profile: Profile | str = "sinusoid",
) -> BatchPlan:
    """Vectorised :func:`state_switching` for ``N`` problems.

    Parameters
    ----------
    start, goal : array_like, shape (N, 3) or (N, 6); one of them may be a single equilibrium
    switch_value, phase_duration, profile
        As in :func:`state_switching`, shared by all problems.

    Returns
    -------
    BatchPlan
        ``batch[i]`` equals ``state_switching(start[i], goal[i], ...)``.
    """
    c, dur, prof = _options(switch_value, phase_duration, profile)
    p0 = equilibrium_positions(start, "start")
    pf = equilibrium_positions(goal, "goal")
    p0, pf = np.atleast_2d(p0), np.atleast_2d(pf)
    if p0.ndim != 2 or pf.ndim != 2:
        raise ValueError(
            f"batch start and goal must have shape (N, 3) or (N, 6), got {p0.shape} and {pf.shape}"
        )
    p0, pf = np.broadcast_arrays(p0, pf)
    disp = step_displacements(p0, pf, c)
    durations = np.where(disp != 0.0, dur, 0.0)
    z0 = np.zeros((p0.shape[0], 6))
    z0[:, :3] = p0
    meta = {"method": "state_switching", "switch_value": c, "phase_duration": dur}
    return BatchPlan(z0, STEP_INPUTS, (prof,) * 5, disp, durations, meta=meta)


register_method(
    "state_switching",
    state_switching,
    options={"switch_value", "phase_duration", "profile"},
    batch=state_switching_batch,
    summary="the paper's five-step state switching (xi2 -> c, xi3, xi2 -> 0, xi1, xi2)",
)
