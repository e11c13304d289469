"""Private: the five slot displacements of a two-level plan and their weighted cost.

See :mod:`chainedform.planners._levels` for the derivation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray

__all__ = ["INPUTS", "MAX_DISPLACEMENT", "LevelChoice", "cost", "displacements"]

#: Moving input of the five slots of the two-level form.
INPUTS = (2, 1, 2, 1, 2)

_GRID = 97
# normalised search grid on [-1, 1], denser near 0 (the fixed level, where the u1 terms
# vary like 1 / sqrt(|s1 - s2|))
_UNIT_GRID = np.concatenate(
    [
        -(np.linspace(0.0, 1.0, _GRID // 2 + 1) ** 2)[::-1],
        np.linspace(0.0, 1.0, _GRID // 2 + 1)[1:] ** 2,
    ]
)
#: Largest displacement accepted in a phase; beyond it durations and energies overflow.
MAX_DISPLACEMENT = 1e100
_KEEP = 2


@dataclass(frozen=True)
class LevelChoice:
    """Levels ``(s1, s2)`` and the five slot displacements they give (zeros are dropped later)."""

    s1: float
    s2: float
    displacements: tuple[float, float, float, float, float]
    cost: float


def displacements(
    s1: FloatArray | float,
    s2: FloatArray | float,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
) -> FloatArray:
    """Slot displacements for levels ``s1 != s2`` (vectorised), shape ``s1.shape + (5,)``."""
    s1 = np.asarray(s1, dtype=np.float64)
    s2 = np.asarray(s2, dtype=np.float64)
    h = s1 - s2
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        d1 = (d3_total - s2 * d1_total) / h
        return np.stack([s1 - x2, d1, s2 - s1, d1_total - d1, g2 - s2], axis=-1)


def cost(disp: FloatArray, w1: float, w2: float) -> FloatArray:
    """``sum w_i sqrt(abs(D_i))`` over the last axis (``inf`` where undefined)."""
    with np.errstate(invalid="ignore", over="ignore"):
        a = np.sqrt(np.abs(disp))
        out = w2 * (a[..., 0] + a[..., 2] + a[..., 4]) + w1 * (a[..., 1] + a[..., 3])
    # displacements beyond MAX_DISPLACEMENT (levels nearly equal) count as inadmissible
    ok = np.isfinite(out) & np.all(np.abs(disp) <= MAX_DISPLACEMENT, axis=-1)
    return np.where(ok, out, np.inf)


def _slot_displacements(
    s1: float, s2: float, x2: float, g2: float, d1_total: float, d3_total: float
) -> tuple[float, float, float, float, float]:
    """The five slot displacements for levels ``(s1, s2)`` in plain floats."""
    if s1 == s2:
        # single level: valid only when D3 = s D1 (callers guarantee it)
        return (s1 - x2, d1_total, 0.0, 0.0, g2 - s1)
    d1 = (d3_total - s2 * d1_total) / (s1 - s2)
    if s2 == 0.0:
        d1 = d3_total / s1  # bit-identical to the paper's step 2
    return (s1 - x2, d1, s2 - s1, d1_total - d1, g2 - s2)


def _scalar_choice(
    s1: float,
    s2: float,
    x2: float,
    g2: float,
    d1_total: float,
    d3_total: float,
    w1: float,
    w2: float,
) -> LevelChoice:
    disp = _slot_displacements(s1, s2, x2, g2, d1_total, d3_total)
    return LevelChoice(float(s1), float(s2), disp, _disp_cost(disp, w1, w2))


def _disp_cost(disp: tuple[float, ...], w1: float, w2: float) -> float:
    """Scalar :func:`cost` of one displacement 5-tuple (pure Python: no array overhead)."""
    a0, a1, a2, a3, a4 = abs(disp[0]), abs(disp[1]), abs(disp[2]), abs(disp[3]), abs(disp[4])
    big = MAX_DISPLACEMENT
    if not (a0 <= big and a1 <= big and a2 <= big and a3 <= big and a4 <= big):
        return math.inf
    sq = math.sqrt
    return w2 * (sq(a0) + sq(a2) + sq(a4)) + w1 * (sq(a1) + sq(a3))
