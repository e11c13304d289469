"""Private: the two-parameter family of rest-to-rest minimum-time problems, and its table.

With unit input bounds, a rest-to-rest problem of the paper's chain from positions
``a`` to ``b`` is, up to symmetries that map bang-bang inputs to bang-bang inputs, one of a
two-parameter family:

* translations of ``xi1`` and ``xi3`` and the shift ``xi2 -> xi2 - c``,
  ``xi3 -> xi3 - c xi1`` with ``c = (a2 + b2) / 2`` leave the inputs unchanged, so the
  problem is ``(D1, D2, E) = (b1 - a1, b2 - a2, b3 - a3 - c (b1 - a1))``;
* ``xi1 -> -xi1`` (``u1 -> -u1``) maps it to ``(-D1, D2, -E)``; ``xi2 -> -xi2``
  (``u2 -> -u2``) to ``(D1, -D2, -E)``; time reversal (start and goal swapped, inputs
  played backwards) to ``(-D1, -D2, -E)``: some composition makes all three ``>= 0``;
* stretching time by ``lambda`` keeps the bounds when positions scale by ``lambda**2``
  (``xi1``, ``xi2``) and ``lambda**4`` (``xi3``): with ``r = D1 + D2 + sqrt(E)`` the
  canonical problem is ``(p, q, (1 - p - q)**2)``, ``p = D1 / r``, ``q = D2 / r``, whose
  minimum time is ``T_c``; the original takes ``T_c sqrt(r)``.

The table (:mod:`._min_time_data`) holds, on the triangular grid ``p = i / N``,
``q = j / N`` (``i + j <= N``), the best bang-bang solution a multi-start search found
(:mod:`._min_time_build`), with both inputs in the structure :func:`canonical_switching`.
:func:`guesses` turns the solutions at the corners of the grid cell holding a problem
into starting points for that problem, exact solutions up to the cell's interpolation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray
from ..model import SECOND_ORDER
from ._min_time_flow import Switching

__all__ = [
    "Guess",
    "Reduction",
    "canonical_problem",
    "canonical_switching",
    "guesses",
    "neighbour_guesses",
    "node_index",
    "reduce",
    "to_problem",
]

#: Switching times per input in the canonical structure.
SWITCHES = 4


def canonical_switching(sign2: float) -> Switching:
    """``u1`` arcs ``(+, -, +, -, +)``, ``u2`` arcs starting with ``sign2``, alternating."""
    one = tuple(float((-1) ** i) for i in range(SWITCHES + 1))
    return Switching(one, tuple(sign2 * v for v in one))


@dataclass(frozen=True)
class Reduction:
    """Where a rest-to-rest problem sits in the family, and how to map solutions back.

    Attributes
    ----------
    p, q : float
        Coordinates in the triangle ``p, q >= 0``, ``p + q <= 1``.
    r : float
        Size ``D1 + D2 + sqrt(E)`` of the canonical problem (after the sign changes).
    flip1, flip2, reverse : bool
        The symmetries taking the problem to its canonical form.
    """

    p: float
    q: float
    r: float
    flip1: bool
    flip2: bool
    reverse: bool


def reduce(a: FloatArray, b: FloatArray) -> Reduction | None:
    """The family coordinates of unit-bound positions ``a -> b``; ``None`` if they coincide
    in ``(D1, D2, E)`` (nothing for the table to say)."""
    d1 = float(b[0] - a[0])
    d2 = float(b[1] - a[1])
    e = float(b[2] - a[2] - 0.5 * (a[1] + b[1]) * d1)
    for reverse in (False, True):
        for flip1 in (False, True):
            for flip2 in (False, True):
                s = -1.0 if reverse else 1.0
                x = s * d1 * (-1.0 if flip1 else 1.0)
                y = s * d2 * (-1.0 if flip2 else 1.0)
                z = s * e * (-1.0 if flip1 else 1.0) * (-1.0 if flip2 else 1.0)
                if x >= 0.0 and y >= 0.0 and z >= 0.0:
                    r = x + y + math.sqrt(z)
                    if not r > 0.0:
                        return None
                    return Reduction(x / r, y / r, r, flip1, flip2, reverse)
    raise AssertionError("unreachable: some sign change makes all three non-negative")


@dataclass(frozen=True)
class Guess:
    """A starting point: a structure and ``theta`` (s) in the problem's own frame."""

    switching: Switching
    theta: FloatArray


def to_problem(reduction: Reduction, sign2: float, fractions: FloatArray, duration: float) -> Guess:
    """A canonical solution (``u2`` starting with ``sign2``, switching times as fractions of
    the canonical duration) mapped to the problem of ``reduction``."""
    base = canonical_switching(sign2)
    v1 = np.asarray(base.values1)
    v2 = np.asarray(base.values2)
    f1 = np.asarray(fractions[:SWITCHES], dtype=np.float64)
    f2 = np.asarray(fractions[SWITCHES:], dtype=np.float64)
    if reduction.flip1:
        v1 = -v1
    if reduction.flip2:
        v2 = -v2
    if reduction.reverse:
        v1, v2 = v1[::-1], v2[::-1]
        f1, f2 = 1.0 - f1[::-1], 1.0 - f2[::-1]
    T = duration * math.sqrt(reduction.r)
    switching = Switching(tuple(v1.tolist()), tuple(v2.tolist()))
    return Guess(switching, np.concatenate([np.sort(f1) * T, np.sort(f2) * T, [T]]))


def canonical_problem(p: float, q: float) -> tuple[FloatArray, FloatArray]:
    """Unit-bound start and goal states of the family member ``(p, q)``."""
    s = 1.0 - p - q
    return (
        SECOND_ORDER.state([0.0, -0.5 * q, 0.0]),
        SECOND_ORDER.state([p, 0.5 * q, s * s]),
    )


def _cell(p: float, q: float, n: int) -> list[tuple[int, int]]:
    """Grid nodes ``(i, j)`` at the corners of the grid triangle holding ``(p, q)``."""
    x, y = min(max(p * n, 0.0), n), min(max(q * n, 0.0), n)
    i, j = min(int(x), n - 1), min(int(y), n - 1)
    while i + j > n - 1:
        if i > 0:
            i -= 1
        else:
            j -= 1
    if (x - i) + (y - j) <= 1.0:
        return [(i, j), (i + 1, j), (i, j + 1)]
    return [(i + 1, j + 1), (i + 1, j), (i, j + 1)]


def node_index(i: int, j: int, n: int) -> int:
    """Position of node ``(i, j)`` in the table (rows of constant ``i``, ``j = 0..n - i``)."""
    return i * (n + 1) - i * (i - 1) // 2 + j


def table_entries(p: float, q: float) -> list[tuple[float, float, float, FloatArray, float]]:
    """``(p_node, q_node, sign2, fractions, T_c)`` of the table's solutions at the corners of
    the cell holding ``(p, q)``, nearest first."""
    from ._min_time_data import DIVISIONS, NODES

    n = DIVISIONS
    corners = sorted(_cell(p, q, n), key=lambda c: (c[0] / n - p) ** 2 + (c[1] / n - q) ** 2)
    out = []
    for i, j in corners:
        sign2, T_c, *fractions = NODES[node_index(i, j, n)]
        out.append((i / n, j / n, float(sign2), np.asarray(fractions, dtype=np.float64), T_c))
    return out


def guesses(reduction: Reduction) -> list[Guess]:
    """Starting points from the table cell of ``reduction``: the corners' solutions, nearest
    first, preceded by their linear interpolation when the corners share a structure."""
    entries = table_entries(reduction.p, reduction.q)
    out = [to_problem(reduction, s, f, T) for _, _, s, f, T in entries]
    if len({e[2] for e in entries}) == 1:
        (p0, q0, *_), (p1, q1, *_), (p2, q2, *_) = entries
        det = (p1 - p0) * (q2 - q0) - (p2 - p0) * (q1 - q0)
        w1 = ((reduction.p - p0) * (q2 - q0) - (p2 - p0) * (reduction.q - q0)) / det
        w2 = ((p1 - p0) * (reduction.q - q0) - (reduction.p - p0) * (q1 - q0)) / det
        w = (1.0 - w1 - w2, w1, w2)
        fractions = sum(wk * e[3] for wk, e in zip(w, entries, strict=True))
        duration = float(sum(wk * e[4] for wk, e in zip(w, entries, strict=True)))
        out.insert(0, to_problem(reduction, entries[0][2], np.asarray(fractions), duration))
    return out


def neighbour_guesses(reduction: Reduction) -> list[Guess]:
    """Starting points from the table nodes near ``reduction`` other than its cell's corners
    (within two grid steps, nearest first)."""
    from ._min_time_data import DIVISIONS, NODES

    n = DIVISIONS
    corners = set(_cell(reduction.p, reduction.q, n))
    near = []
    for i in range(n + 1):
        for j in range(n + 1 - i):
            distance = math.hypot(i / n - reduction.p, j / n - reduction.q)
            if (i, j) not in corners and distance <= 2.0 / n:
                near.append((distance, i, j))
    out = []
    for _, i, j in sorted(near):
        sign2, T_c, *fractions = NODES[node_index(i, j, n)]
        out.append(to_problem(reduction, sign2, np.asarray(fractions, dtype=np.float64), T_c))
    return out
