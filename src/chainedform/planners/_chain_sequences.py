"""State-switching sequences for chained forms longer than three coordinates.

A sequence is a tuple of steps ``(moving_input, displacement)``: step ``(2, e)``
is a rest-to-rest ``u2`` phase that moves ``xi2`` by ``e`` (``u1 = 0``), step
``(1, d)`` a rest-to-rest ``u1`` phase that moves ``xi1`` by ``d`` (``u2 = 0``,
so ``xi2`` is held at its current value, the *level* of the phase). A phase of
duration ``T`` moving a channel by ``D`` uses the input ``D p^(k)(tau / T) / T**k``
along a rest-to-rest profile ``p`` of the chain's order ``k``.

Order 1, any length: :mod:`._first_order_sequences` (finite-difference stencils of
the levels, one stage per coordinate).

Orders 2 and 3, length 4 (:func:`four_coordinate_sequence`). A ``u1`` phase at
level ``c`` moving ``xi1`` by ``d`` from rest moves ``xi3`` by ``c d`` and leaves
``xi4`` with the velocity ``-K c d**2 / T`` (``K`` =
:func:`velocity_residue_coefficient`; every other derivative comes back to
rest). Two ``u1`` phases at levels ``c, -c`` with displacements ``d, -d``
cancel it and move ``xi3`` by ``2 c d``, ``xi4`` by ``-(1 + K (1 + rho)) c d**2``;
two at levels ``-c, c`` with displacements ``h, h`` cancel it and move ``xi1``
by ``2 h``, ``xi4`` by ``2 xi3 h + (K (1 + rho) - 1) c h**2`` (``rho`` = duration
of the ``u2`` phase in between over that of a ``u1`` phase; ``K > 1`` for every
rest-to-rest profile, so the coefficient is positive). A phase at level 0 moves
``xi4`` by ``xi3 d`` and leaves no velocity. The end map does not depend on
the time scale as long as every ``u1`` phase lasts ``T`` and every ``u2``
phase ``rho T``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from numpy.typing import ArrayLike

from .._validation import finite_float
from ._chain_end import (
    PROFILES,
    Step,
    _check_profile,
    _positions,
    position_shift_coefficient,
    sequence_end_state,
    u1_levels,
    velocity_residue_coefficient,
)
from ._first_order_sequences import (
    _NEGLIGIBLE,
    _close_u2,
    _level,
    first_order_sequence,
    first_order_sequence_fewest_phases,
    first_order_steps,
)

__all__ = [
    "PROFILES",
    "Step",
    "chain_sequence",
    "first_order_sequence",
    "first_order_sequence_fewest_phases",
    "first_order_steps",
    "four_coordinate_sequence",
    "four_coordinate_steps",
    "position_shift_coefficient",
    "sequence_end_state",
    "u1_levels",
    "velocity_residue_coefficient",
]


def _four_steps(
    x0: Sequence[float],
    xf: Sequence[float],
    b: float,
    c: float,
    pair_gain: float,
    adjust_gain: float,
) -> list[Step]:
    g1 = float(xf[0] - x0[0])
    g3 = float(xf[2] - x0[2])
    remaining = float(xf[3] - x0[3] - xf[2] * g1)
    size = abs(xf[3]) + abs(x0[3]) + abs(xf[2] * g1)
    steps: list[Step] = []
    xi2 = float(x0[1])
    if g3 != 0.0:
        d = g3 / (2.0 * b)
        xi2 = _close_u2(steps, xi2, b)
        steps.append((1, d))
        xi2 = _close_u2(steps, xi2, -b)
        steps.append((1, -d))
        remaining += pair_gain * g3 * g3 / (4.0 * b)
        size += pair_gain * g3 * g3 / (4.0 * abs(b))
    h = 0.0
    if abs(remaining) > _NEGLIGIBLE * size:
        s = math.copysign(c, remaining)
        h = math.copysign(math.sqrt(abs(remaining) / (c * adjust_gain)), g1 if g1 else 1.0)
        xi2 = _close_u2(steps, xi2, -s)
        steps.append((1, h))
        xi2 = _close_u2(steps, xi2, s)
        steps.append((1, h))
    last = g1 - 2.0 * h
    if last != 0.0:
        xi2 = _close_u2(steps, xi2, 0.0)
        steps.append((1, last))
    _close_u2(steps, xi2, float(xf[1]))
    return steps


def _travel(steps: Sequence[Step]) -> float:
    return sum(abs(d) for inp, d in steps if inp == 1)


def four_coordinate_sequence(
    order: int,
    start: ArrayLike,
    goal: ArrayLike,
    level: float = 1.0,
    profile: str = "sinusoid",
    *,
    duration_ratio: float = 1.0,
) -> tuple[Step, ...]:
    """Rest-to-rest steps for the chain of length 4 at order 2 or 3.

    With ``K`` = :func:`velocity_residue_coefficient`, ``rho`` the duration
    ratio, ``G1 = xi1_f - xi1_0``, ``G3 = xi3_f - xi3_0`` and
    ``X = xi4_f - xi4_0 - xi3_f G1``:

    1. a cancelling pair (levels ``b, -b``, displacements ``d, -d``,
       ``d = G3 / (2 b)``) sets ``xi3`` and moves ``xi4`` by
       ``-(1 + K (1 + rho)) G3**2 / (4 b)``, with ``b = -c sign(X)``;
    2. if ``xi4`` still misses by ``R``, a pair at levels ``-s, s``
       (``s = c sign(R)``) with displacements ``h, h``,
       ``h**2 = abs(R) / (c (K (1 + rho) - 1))``, ``h`` of the sign of ``G1``;
    3. a phase at level 0 takes ``xi1`` to its goal, then ``xi2`` goes to its goal.

    When ``b* = -(1 + K (1 + rho)) G3**2 / (4 X)`` is within ``c``, the pair at
    ``b*`` alone fixes ``xi4`` (no step 2); of the two sequences the one with the
    shorter ``xi1`` travel is returned. At most 5 ``u1`` and 6 ``u2`` phases;
    always solvable for ``c > 0``.

    Parameters
    ----------
    order : int
        2 or 3.
    start, goal : array_like, shape (4,)
        Rest positions ``xi1..xi4``.
    level : float, default 1.0
        Bound ``c > 0`` on ``abs(xi2)`` during every ``u1`` phase.
    profile : str, default "sinusoid"
        Profile of every phase, one of :data:`PROFILES`.
    duration_ratio : float, default 1.0
        ``rho``: every ``u1`` phase must last the same ``T`` and every ``u2``
        phase ``rho T``; then the end state does not depend on ``T``.

    Returns
    -------
    tuple of (int, float)
        The steps ``(moving_input, displacement)``; zero steps are left out.
    """
    if order not in (2, 3):
        raise ValueError(
            f"four_coordinate_sequence needs order 2 or 3, got {order!r}; from order 4 on "
            "a u1 phase also leaves higher derivatives of xi4 that a two-phase pair cannot cancel"
        )
    x0 = _positions(start, "start", 4)
    xf = _positions(goal, "goal", 4)
    c = _level(level)
    rho = finite_float(duration_ratio, "duration_ratio")
    if rho < 0.0:
        raise ValueError(f"duration_ratio must be >= 0, got {rho!r}")
    return four_coordinate_steps(order, x0.tolist(), xf.tolist(), c, profile, rho)


def four_coordinate_steps(
    order: int, x0: list[float], xf: list[float], c: float, profile: str, rho: float
) -> tuple[Step, ...]:
    """:func:`four_coordinate_sequence` for checked arguments (positions as Python floats)."""
    k_res = velocity_residue_coefficient(order, profile)
    pair_gain = 1.0 + k_res * (1.0 + rho)
    adjust_gain = k_res * (1.0 + rho) - 1.0
    g3 = float(xf[2] - x0[2])
    x_need = float(xf[3] - x0[3] - xf[2] * (xf[0] - x0[0]))
    steps = _four_steps(x0, xf, math.copysign(c, -x_need), c, pair_gain, adjust_gain)
    b_star = -pair_gain * g3 * g3 / (4.0 * x_need) if x_need != 0.0 else math.inf
    if 0.0 < abs(b_star) <= c:
        alone = _four_steps(x0, xf, b_star, c, pair_gain, adjust_gain)
        if _travel(alone) < _travel(steps):
            steps = alone
    return tuple(steps)


def chain_sequence(
    order: int,
    length: int,
    start: ArrayLike,
    goal: ArrayLike,
    level: float = 1.0,
    profile: str = "sinusoid",
    *,
    duration_ratio: float = 1.0,
) -> tuple[Step, ...]:
    """State-switching steps from rest at ``start`` to rest at ``goal``.

    Supported: order 1 with any length (:func:`first_order_sequence`), length 3
    with any order (the same construction), and length 4 with order 2 or 3
    (:func:`four_coordinate_sequence`).

    Parameters
    ----------
    order, length : int
        Order ``k >= 1`` and length ``n >= 3`` of the chained form.
    start, goal : array_like, shape (length,)
        Rest positions ``xi1..xin``.
    level : float, default 1.0
        Bound ``c > 0`` on ``abs(xi2)`` during every ``u1`` phase.
    profile : str, default "sinusoid"
        Profile of every phase (the order-1 and length-3 sequences do not depend on it).
    duration_ratio : float, default 1.0
        Length 4, order 2 or 3 only: duration of every ``u2`` phase over that of
        every ``u1`` phase, all ``u1`` phases lasting the same.

    Returns
    -------
    tuple of (int, float)
        The steps ``(moving_input, displacement)``.

    Raises
    ------
    ValueError
        For an unsupported ``(order, length)``, a bad profile or bad arguments.
    """
    if type(order) is not int or order < 1 or type(length) is not int or length < 3:
        raise ValueError(f"need integers order >= 1 and length >= 3, got {order!r}, {length!r}")
    _check_profile(order, profile)
    if order == 1 or length == 3:
        return first_order_sequence(
            _positions(start, "start", length), _positions(goal, "goal", length), level
        )
    if length == 4 and order in (2, 3):
        return four_coordinate_sequence(
            order, start, goal, level, profile, duration_ratio=duration_ratio
        )
    raise ValueError(
        f"no state-switching sequence for order {order} and length {length}: supported are "
        "order 1 (any length), length 3 (any order) and length 4 with order 2 or 3"
    )
