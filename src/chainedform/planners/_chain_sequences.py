"""State-switching sequences for chained forms longer than three coordinates.

A sequence is a tuple of steps ``(moving_input, displacement)``: step ``(2, e)``
is a rest-to-rest ``u2`` phase that moves ``xi2`` by ``e`` (``u1 = 0``), step
``(1, d)`` a rest-to-rest ``u1`` phase that moves ``xi1`` by ``d`` (``u2 = 0``,
so ``xi2`` is held at its current value, the *level* of the phase). A phase of
duration ``T`` moving a channel by ``D`` uses the input ``D p^(k)(tau / T) / T**k``
along a rest-to-rest profile ``p`` of the chain's order ``k``.

Order 1, any length ``n`` (:func:`first_order_sequence`). Along a ``u1`` phase
``d xi_j = xi_{j-1} d xi1``, so with ``r = xi1_goal - xi1`` (the distance still
to go) every plan built of such phases ends at

    xi_j = sum_{m=0}^{j-3} xi_{j-m}(0) D1**m / m!
           + (1 / (j-2)!) sum_phases c (r_from**(j-2) - r_to**(j-2)),

``D1 = xi1_goal - xi1(0)``, whatever the time profile. Matching the goal is a
moment problem in the levels ``c`` and the points ``r``. Stage ``q``
(``q = 1..n-2``) runs ``q`` phases of equal step ``h`` at levels
``delta (-1)**(q+i-1) C(q-1, i-1)``, ``i = 1..q``: the ``q``-th finite
difference of ``r**p``, which is zero for ``p < q`` and ``q! h**q`` for
``p = q``. So stage ``q`` leaves the end values of ``xi3..xi_{q+1}`` alone and
moves that of ``xi_{q+2}`` by ``delta h**q``: ``h = (G_q / delta)**(1/q)`` in
closed form, ``G_q`` being what ``xi_{q+2}`` still lacks, for any level scale
(the sign of ``delta`` makes the root real). A last phase at level 0 takes
``xi1`` to its goal (phases at level 0 do not enter the sums).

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

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_float_array, finite_float, positive_float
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


#: Below this fraction of its size a remaining moment counts as zero (rounding only).
_NEGLIGIBLE = 1e-13


def _level(level: float) -> float:
    return positive_float(level, "level")


def _close_u2(steps: list[Step], xi2: float, target: float) -> float:
    move = target - xi2
    if move != 0.0:
        if steps and steps[-1][0] == 2:
            merged = steps[-1][1] + move
            steps.pop()
            if merged != 0.0:
                steps.append((2, merged))
        else:
            steps.append((2, move))
    return target


def _moment_targets(start: list[float], goal: list[float]) -> tuple[list[float], list[float]]:
    """Python floats in and out (a few numbers: Python beats numpy here)."""
    n = len(start)
    d1 = goal[0] - start[0]
    target = [0.0] * (n - 1)
    size = [0.0] * (n - 1)
    for p in range(1, n - 1):
        terms = [goal[p + 1]]
        terms += [-start[p + 1 - m] * d1**m / math.factorial(m) for m in range(p)]
        target[p] = math.factorial(p) * math.fsum(terms)
        size[p] = math.factorial(p) * sum(abs(t) for t in terms)
    return target, size


def first_order_sequence(start: ArrayLike, goal: ArrayLike, level: float = 1.0) -> tuple[Step, ...]:
    """Steps from ``start`` to ``goal`` by finite-difference level stencils.

    For the chained form of order 1 and any length ``n >= 3`` (at order 1 every
    state is at rest); for length 3 the steps also serve every order, since a
    ``u1`` phase at ``xi2 = c`` moves ``xi3`` by ``c`` times its displacement
    and leaves all derivatives at rest. Stage ``q = 1..n-2`` sets ``xi_{q+2}``
    with ``q`` ``u1`` phases of one step length, at levels ``delta`` times
    ``(-1)**(q+i-1) C(q-1, i-1)``; a last ``u1`` phase at level 0 brings ``xi1``
    to its goal, then ``xi2`` goes to its goal. Length 3 gives the paper's
    five-step maneuver. With ``S = (n-2)(n-1)/2``: at most ``S + 1`` ``u1``
    phases and ``S + 2`` ``u2`` phases.

    Parameters
    ----------
    start, goal : array_like, shape (n,)
        Positions ``xi1..xin``.
    level : float, default 1.0
        Bound ``c > 0`` on ``abs(xi2)`` during every ``u1`` phase (the switching
        value); stage ``q`` uses ``abs(delta) = c / C(q-1, (q-1)//2)``. The
        ``xi1`` displacements scale as ``c**(-1/q)``.

    Returns
    -------
    tuple of (int, float)
        The steps ``(moving_input, displacement)``; zero steps are left out.
        The end positions do not depend on the profiles or the durations.
    """
    x0 = as_float_array(start, "start")
    if x0.ndim != 1 or x0.size < 3:
        raise ValueError(f"start must have shape (n,) with n >= 3, got {x0.shape}")
    n = x0.size
    xf = _positions(goal, "goal", n)
    return first_order_steps(x0.tolist(), xf.tolist(), _level(level))


def first_order_steps(a: list[float], b: list[float], c: float) -> tuple[Step, ...]:
    """:func:`first_order_sequence` for checked arguments: positions ``a`` and ``b`` (Python
    floats, ``n >= 3`` each) and the level ``c > 0``."""
    n = len(a)
    target, size = _moment_targets(a, b)
    steps: list[Step] = []
    xi2 = a[1]
    r = b[0] - a[0]
    for q in range(1, n - 1):
        need = target[q]
        if abs(need) <= _NEGLIGIBLE * size[q]:
            continue
        toward = -1.0 if r > 0.0 else 1.0
        delta = math.copysign(c / math.comb(q - 1, (q - 1) // 2), need * toward**q)
        h = toward * (abs(need) / (abs(delta) * math.factorial(q))) ** (1.0 / q)
        for i in range(1, q + 1):
            lev = delta * (-1) ** (q + i - 1) * math.comb(q - 1, i - 1)
            r_next = r + h
            for p in range(q + 1, n - 1):  # a few numbers: Python beats numpy here
                contribution = lev * (r**p - r_next**p)
                target[p] -= contribution
                size[p] += abs(contribution)
            xi2 = _close_u2(steps, xi2, lev)
            steps.append((1, -h))
            r = r_next
    if r != 0.0:
        xi2 = _close_u2(steps, xi2, 0.0)
        steps.append((1, r))
    _close_u2(steps, xi2, b[1])
    return tuple(steps)


def first_order_sequence_fewest_phases(
    start: ArrayLike, goal: ArrayLike, spacing: float
) -> tuple[Step, ...]:
    """Steps with ``n - 1`` ``u1`` phases whose levels solve a Vandermonde system.

    Order 1, length ``n >= 3``. The ``u1`` phases end at the points
    ``r_i = spacing (n-1-i)/(n-2)`` (``i = 1..n-2``) and then ``r = 0``, with
    ``r = xi1_goal - xi1``; the first runs at ``xi2(0)``, the others at levels
    found from the moment equations, linear in the level jumps with the
    matrix ``r_i**p`` (``p = 1..n-2``), nonsingular because the ``r_i`` are
    distinct and non-zero. ``2 n - 2`` phases at most, but the levels are
    whatever the problem needs (they grow like ``spacing**(-(n-2))``).

    Parameters
    ----------
    start, goal : array_like, shape (n,)
        Positions ``xi1..xin``.
    spacing : float
        Non-zero ``xi1`` distance before the goal at which the second phase
        starts (same unit as ``xi1``).

    Returns
    -------
    tuple of (int, float)
        The steps ``(moving_input, displacement)``; zero steps are left out.
    """
    x0 = as_float_array(start, "start")
    if x0.ndim != 1 or x0.size < 3:
        raise ValueError(f"start must have shape (n,) with n >= 3, got {x0.shape}")
    n = x0.size
    xf = _positions(goal, "goal", n)
    rho = finite_float(spacing, "spacing")
    if rho == 0.0:
        raise ValueError("spacing must be non-zero")
    target = np.array(_moment_targets(x0.tolist(), xf.tolist())[0])
    r0 = float(xf[0] - x0[0])
    points = rho * np.arange(n - 2, 0, -1) / (n - 2)
    powers = np.arange(1, n - 1)
    rhs = target[1:] - x0[1] * r0**powers
    jumps = np.linalg.solve(points[None, :] ** powers[:, None], rhs)
    levels = x0[1] + np.cumsum(jumps)
    steps: list[Step] = []
    xi2 = float(x0[1])
    ends = np.append(points, 0.0)
    r = r0
    for lev, r_next in zip(np.concatenate(([x0[1]], levels)), ends, strict=True):
        xi2 = _close_u2(steps, xi2, float(lev))
        if r_next != r:
            steps.append((1, float(r - r_next)))
        r = float(r_next)
    _close_u2(steps, xi2, float(xf[1]))
    return tuple(steps)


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
