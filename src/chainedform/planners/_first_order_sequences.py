"""Private: state-switching sequences for the chained form of order 1 and any length.

A sequence is a tuple of steps ``(moving_input, displacement)`` (see
:mod:`._chain_sequences`).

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

The steps depend on the positions and the level scale only, not on the profiles or the
durations of the phases.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_float_array, finite_float, positive_float
from ._chain_end import Step, _positions

__all__ = [
    "first_order_sequence",
    "first_order_sequence_fewest_phases",
    "first_order_steps",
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
    factorial = _factorials(n)
    powers = [d1**m for m in range(n - 2)]
    negated = [-v for v in start]
    target = [0.0] * (n - 1)
    size = [0.0] * (n - 1)
    for p in range(1, n - 1):
        terms = [goal[p + 1]]
        for m in range(p):
            terms.append(negated[p + 1 - m] * powers[m] / factorial[m])
        scale = factorial[p]
        target[p] = scale * math.fsum(terms)
        size[p] = scale * sum(map(abs, terms))
    return target, size


@lru_cache(maxsize=32)
def _factorials(n: int) -> tuple[float, ...]:
    """``0!, 1!, ..., (n-2)!`` as floats (what the arithmetic converts the integers to)."""
    return tuple(float(math.factorial(m)) for m in range(n - 1))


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
    append = steps.append
    xi2 = a[1]
    r = b[0] - a[0]
    # Every u2 step below follows a u1 step (or starts the plan), so none merges with
    # the one before it: a level change is appended as it is.
    for q, middle, factorial, root, stencil, later in _stages(n):
        need = target[q]
        if abs(need) <= _NEGLIGIBLE * size[q]:
            continue
        toward = -1.0 if r > 0.0 else 1.0
        delta = math.copysign(c / middle, need * toward**q)
        h = toward * (abs(need) / (abs(delta) * factorial)) ** root
        for weight in stencil:
            lev = delta * weight
            r_next = r + h
            for p in later:
                contribution = lev * (r**p - r_next**p)
                target[p] -= contribution
                size[p] += abs(contribution)
            r = r_next
            move = lev - xi2
            if move != 0.0:
                append((2, move))
            xi2 = lev
            append((1, -h))
    if r != 0.0:
        if xi2 != 0.0:
            append((2, -xi2))
        xi2 = 0.0
        append((1, r))
    move = b[1] - xi2
    if move != 0.0:
        append((2, move))
    return tuple(steps)


@lru_cache(maxsize=32)
def _stages(n: int) -> tuple[tuple[int, float, float, float, tuple[float, ...], range], ...]:
    """Per stage ``q = 1..n-2`` of :func:`first_order_steps`: ``q``, the middle binomial
    ``C(q-1, (q-1)//2)``, ``q!``, ``1/q``, the stencil ``(-1)**(q+i-1) C(q-1, i-1)``
    (``i = 1..q``) and the later moments ``q+1..n-2`` a stage's phases change (as floats:
    the same numbers the arithmetic would convert the integers to)."""
    return tuple(
        (
            q,
            float(math.comb(q - 1, (q - 1) // 2)),
            float(math.factorial(q)),
            1.0 / q,
            tuple(float((-1) ** (q + i - 1) * math.comb(q - 1, i - 1)) for i in range(1, q + 1)),
            range(q + 1, n - 1),
        )
        for q in range(1, n - 1)
    )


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
