"""Private: the bound ``abs(xi2) <= X`` as exact constraints of the switching-time search.

On a piece with ``u2 = w`` constant, ``xi2`` is the parabola
``x + v tau + w tau**2 / 2``: its extremes over the piece are the end values and, when
``0 < -v / w < h``, the vertex ``x - v**2 / (2 w)`` (a minimum for ``w > 0``, a maximum
for ``w < 0``). The constraints are ``X -+ xi2 >= 0`` at every cut and
``X + sign(w) xi2(tau_c) >= 0`` at the clamped vertex ``tau_c = clip(-v / w, 0, h)`` of
every piece: together exactly ``max abs(xi2) <= X``, and continuously differentiable in
the switching times (at the vertex ``xi2' = 0``, so the clamp does not break the
derivative).

With the bound active the shortest motion rides it: ``u2 = 0`` while ``xi2 = +-X``.
:func:`with_rides` inserts such arcs, of zero length, at every vertex of an unbounded
solution that exceeds the bound; the constrained search lengthens them.
"""

from __future__ import annotations

import numpy as np

from .._validation import FloatArray
from ..model import ChainedForm
from ._min_time_flow import Switching, boundary_states

__all__ = ["least_bound", "peak", "stopping_excursion", "with_rides", "xi2_constraints"]


def stopping_excursion(x2: float, v2: float, u2: float) -> float:
    """``abs(xi2)`` where ``xi2'`` (from ``v2``) is braked to zero at ``abs(u2) = u2``."""
    return abs(x2 + v2 * abs(v2) / (2.0 * u2))


def least_bound(model: ChainedForm, start: FloatArray, goal: FloatArray, u2: float) -> float:
    """Smallest ``max abs(xi2)`` any motion from ``start`` to ``goal`` has under
    ``abs(u2) <= u2``: the levels of both ends and the stopping excursions of their
    ``xi2'`` (forwards from the start, backwards from the goal)."""
    n = model.length
    return max(
        abs(float(start[1])),
        abs(float(goal[1])),
        stopping_excursion(float(start[1]), float(start[n + 1]), u2),
        stopping_excursion(float(goal[1]), -float(goal[n + 1]), u2),
    )


def _vertices(
    states: FloatArray, h: FloatArray, w: FloatArray, n: int
) -> tuple[FloatArray, FloatArray]:
    """Clamped vertex times and values of ``xi2`` on every piece (``w == 0``: the start)."""
    x, v = states[:-1, 1], states[:-1, n + 1]
    safe = np.where(w != 0.0, w, 1.0)
    tau = np.where(w != 0.0, np.clip(-v / safe, 0.0, h), 0.0)
    return tau, x + v * tau + 0.5 * w * tau * tau


def peak(model: ChainedForm, switching: Switching, theta: FloatArray, start: FloatArray) -> float:
    """``max abs(xi2)`` over the motion (unit-bound coordinates)."""
    states, _, h, _, w = boundary_states(model, switching, theta, start)
    _, top = _vertices(states, h, w, model.length)
    return float(max(np.max(np.abs(states[:, 1])), np.max(np.abs(top))))


def xi2_constraints(
    model: ChainedForm, switching: Switching, theta: FloatArray, start: FloatArray, bound: float
) -> tuple[FloatArray, FloatArray]:
    """Values ``g >= 0`` of the constraints and their Jacobian ``(len(g), n_params)``."""
    n = model.length
    states, d_states, h, d_h, w = boundary_states(model, switching, theta, start)
    tau, top = _vertices(states, h, w, n)
    v = states[:-1, n + 1]
    at_end = (w != 0.0) & (tau >= h) & (h > 0.0)
    # d xi2(tau_c) = d x + tau d v + (v + w tau) d tau; the last term vanishes inside and at
    # tau = 0, and at tau = h the clamp moves with h.
    d_top = d_states[:-1, 1] + tau[:, None] * d_states[:-1, n + 1]
    d_top += np.where(at_end, v + w * h, 0.0)[:, None] * d_h
    sign = np.sign(w)
    cuts = states[1:-1, 1]
    d_cuts = d_states[1:-1, 1]
    values = np.concatenate([bound - cuts, bound + cuts, bound + sign * top])
    jac = np.concatenate([-d_cuts, d_cuts, sign[:, None] * d_top])
    return values, jac


def with_rides(
    model: ChainedForm, switching: Switching, theta: FloatArray, start: FloatArray, bound: float
) -> tuple[Switching, FloatArray]:
    """The same inputs with an empty ``u2 = 0`` arc at every vertex of ``xi2`` beyond
    ``bound`` (inputs, and so the motion, unchanged)."""
    states, _, h, _, w = boundary_states(model, switching, theta, start)
    tau, top = _vertices(states, h, w, model.length)
    m1, _ = switching.n_switches
    cuts = np.concatenate([[0.0], np.cumsum(h)])
    rides = sorted(
        float(cuts[p] + tau[p])
        for p in range(len(h))
        if w[p] != 0.0 and 0.0 < tau[p] < h[p] and abs(top[p]) > bound
    )
    values = list(switching.values2)
    times = [float(t) for t in theta[m1:-1]]
    for t in rides:
        arc = int(np.searchsorted(times, t, side="right"))
        values[arc : arc + 1] = [values[arc], 0.0, values[arc]]
        times[arc:arc] = [t, t]
    new = Switching(switching.values1, tuple(values))
    return new, np.concatenate([theta[:m1], times, theta[-1:]])
