"""Private: the five slot displacements of a two-level plan and their weighted cost.

Rest to rest, with ``D1 = xi1_f - xi1_0`` and ``D3 = xi3_f - xi3_0``, the
two-level form moves ``xi2`` through the levels ``x2 -> s1 -> s2 -> g2`` with
``u2`` phases and moves ``xi1`` by ``d1`` at ``xi2 = s1`` and by ``d2`` at
``xi2 = s2`` with ``u1`` phases. At a level ``s`` held from rest,
``(xi3 - s xi1)^(k) = 0`` on a chain of any order ``k``, so ``xi3`` moves by ``s``
times the displacement of ``xi1``::

    d1 + d2 = D1,   s1 d1 + s2 d2 = D3   =>   d1 = (D3 - s2 D1) / (s1 - s2)

and the five slots (inputs :data:`STEP_INPUTS`) move by
``(s1 - x2, d1, s2 - s1, d2, g2 - s2)``; the paper's five steps are
``(s1, s2) = (c, 0)``. A phase of displacement ``D`` costs ``abs(D)**(1/k)``
in every objective with an optimal time split (see :mod:`._timing`), so a plan
costs ``J = sum_i w_i abs(D_i)**(1/k)``.

:func:`slot_displacements` and :func:`weighted_cost` use arithmetic operators
only, so the same code serves one plan (floats), a batch of plans and a search
grid (arrays).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from .._validation import FloatArray

__all__ = [
    "MAX_DISPLACEMENT",
    "STEP_INPUTS",
    "LevelChoice",
    "LevelProblem",
    "admissible_cost",
    "cost",
    "displacements",
    "magnitude_cost",
    "single_level_displacements",
    "slot_displacements",
    "weighted_cost",
]

#: Moving input of the five slots (the paper's five steps): ``u2, u1, u2, u1, u2``.
STEP_INPUTS = (2, 1, 2, 1, 2)
#: Largest displacement accepted in a phase; beyond it durations and energies overflow.
MAX_DISPLACEMENT = 1e100

Slots = tuple[float, float, float, float, float]


class LevelChoice(NamedTuple):
    """Levels ``(s1, s2)``, the five slot displacements they give and their cost.

    ``cost`` is the figure the choice minimised (``J`` of :func:`weighted_cost`, or
    the equal-phase energy figure of :mod:`._switching_equal`). Zero slots are
    dropped when the phases are built.
    """

    s1: float
    s2: float
    displacements: Slots
    cost: float


def slot_displacements(s1: Any, s2: Any, x2: Any, g2: Any, d1_total: Any, d3_total: Any) -> Any:
    """The five slot displacements for levels ``s1 != s2``.

    Floats or arrays (broadcast); returns a 5-tuple of the same kind. With
    ``s2 = 0`` this is the paper's step list exactly: ``d1 = D3 / c``.
    """
    gap = s1 - s2
    if isinstance(gap, float) and gap == 0.0:  # levels rounding merged: inadmissible
        return (math.inf, math.inf, math.inf, math.inf, math.inf)
    if type(s2) is float and s2 == 0.0:  # the paper's second level: the same numbers, fewer
        # operations (x - 0.0 * y == x and x - 0.0 == x for the finite values planned)
        d1 = d3_total / gap
        return (s1 - x2, d1, -s1, d1_total - d1, g2)
    d1 = (d3_total - s2 * d1_total) / gap
    return (s1 - x2, d1, s2 - s1, d1_total - d1, g2 - s2)


def single_level_displacements(
    level: float, x2: float, g2: float, d1_total: float, *, split: bool = False
) -> Slots:
    """Slots of a plan at the single level ``s1 = s2 = level`` (needs ``D3 = level D1``).

    ``split=False``: one ``u1`` phase of ``D1``; ``split=True``: two of ``D1 / 2``
    (cheaper with equal phases).
    """
    if split:
        half = 0.5 * d1_total
        return (level - x2, half, 0.0, d1_total - half, g2 - level)
    return (level - x2, d1_total, 0.0, 0.0, g2 - level)


def magnitude_cost(mags: Any, w1: float, w2: float, order: int) -> Any:
    """``J = w2 (a0 + a2 + a4) + w1 (a1 + a3)`` with ``a_i = mags_i**(1/order)``.

    ``mags`` are the five ``abs(D_i)``: floats, arrays, or one array stacked on its first
    axis; the result has their kind.
    """
    e = 1.0 / order
    if type(mags) is tuple:  # five numbers (the scalar searches: the common call)
        m0, m1, m2, m3, m4 = mags
        return w2 * (m0**e + m2**e + m4**e) + w1 * (m1**e + m3**e)
    a0, a1, a2, a3, a4 = mags**e  # stacked (5, ...): one power for all five
    # w2 (a0 + a2 + a4) + w1 (a1 + a3), in place: the same operations in the same order
    out = a0 + a2
    out += a4
    out *= w2
    u1 = a1 + a3
    u1 *= w1
    out += u1
    return out


def weighted_cost(disp: Any, w1: float, w2: float, order: int) -> Any:
    """``J`` of five displacements (floats or arrays): :func:`magnitude_cost` of ``abs(D_i)``."""
    d0, d1, d2, d3, d4 = disp
    return magnitude_cost((abs(d0), abs(d1), abs(d2), abs(d3), abs(d4)), w1, w2, order)


def admissible_cost(disp: Slots, w1: float, w2: float, order: int) -> float:
    """``J`` of five displacements (floats), ``inf`` when one exceeds ``MAX_DISPLACEMENT``."""
    d0, d1, d2, d3, d4 = disp
    mags = (abs(d0), abs(d1), abs(d2), abs(d3), abs(d4))
    if max(mags) <= MAX_DISPLACEMENT:  # NaN fails too
        return magnitude_cost(mags, w1, w2, order)
    return math.inf


class LevelProblem(NamedTuple):
    """A choice of levels to make: ``xi2`` at the start (``x2``) and the goal (``g2``),
    the required changes ``D1`` of ``xi1`` and ``D3`` of ``xi3``, the weights of the
    ``u1`` and ``u2`` phases in ``J`` and the chain's order ``k``."""

    x2: float
    g2: float
    d1_total: float
    d3_total: float
    w1: float = 1.0
    w2: float = 1.0
    order: int = 2

    def cost(self, s1: float, s2: float) -> float:
        """``J`` at levels ``s1 != s2``; ``inf`` at the pole ``s1 == s2`` or when
        inadmissible."""
        if s1 == s2:
            return math.inf
        x2, g2, d1_total, d3_total, w1, w2, order = self
        disp = slot_displacements(s1, s2, x2, g2, d1_total, d3_total)
        return admissible_cost(disp, w1, w2, order)

    def choice(self, s1: float, s2: float) -> LevelChoice:
        """The :class:`LevelChoice` of levels ``(s1, s2)`` and its ``J``.

        ``s1 == s2`` is the single level (one ``u1`` phase; the caller guarantees
        ``D3 = s1 D1`` or ``D1 = D3 = 0``).
        """
        x2, g2, d1_total, d3_total, w1, w2, order = self
        if s1 == s2:
            disp = single_level_displacements(s1, x2, g2, d1_total)
        else:
            disp = slot_displacements(s1, s2, x2, g2, d1_total, d3_total)
        return LevelChoice(float(s1), float(s2), disp, admissible_cost(disp, w1, w2, order))

    def grid(self, s1: FloatArray, s2: FloatArray) -> FloatArray:
        """``J`` on arrays of levels (``inf`` at the pole ``s1 == s2`` and where
        inadmissible)."""
        x2, g2, d1_total, d3_total, w1, w2, order = self
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            # one stacked array: one power and one admissibility test for all five slots
            mags = np.array(slot_displacements(s1, s2, x2, g2, d1_total, d3_total))
            np.abs(mags, out=mags)
            # the pole s1 == s2 divides by zero: its inf or NaN u1 slots fail the comparison
            ok = np.maximum.reduce(mags) <= MAX_DISPLACEMENT
            values = magnitude_cost(mags, w1, w2, order)
        return np.where(ok, values, np.inf)


def displacements(
    s1: FloatArray | float,
    s2: FloatArray | float,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
) -> FloatArray:
    """Slot displacements for levels ``s1 != s2`` as one array, shape ``s1.shape + (5,)``."""
    a1 = np.asarray(s1, dtype=np.float64)
    a2 = np.asarray(s2, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        slots = slot_displacements(a1, a2, x2, g2, d1_total, d3_total)
        return np.stack(np.broadcast_arrays(*slots), axis=-1)


def cost(disp: FloatArray, w1: float, w2: float, order: int = 2) -> FloatArray:
    """``J`` of stacked displacements ``(..., 5)`` (``inf`` where undefined or inadmissible)."""
    disp = np.asarray(disp, dtype=np.float64)
    slots = np.moveaxis(disp, -1, 0)
    with np.errstate(invalid="ignore", over="ignore"):
        values = weighted_cost(slots, w1, w2, order)
    ok = np.isfinite(values) & np.all(np.abs(disp) <= MAX_DISPLACEMENT, axis=-1)
    return np.where(ok, values, np.inf)
