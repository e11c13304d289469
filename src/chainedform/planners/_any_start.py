"""Private: bringing a moving state to rest with exact segments ("brake" prefix).

From ``z = (x1, x2, x3, v1, v2, v3)``:

1. ``stop2`` (if ``v2 != 0``): ``u1 = 0``, ``u2 = -v2 / tau`` constant, so ``xi2'`` reaches
   0 and ``xi2`` ends at ``x2 + v2 tau / 2``; ``xi1``, ``xi3`` drift.
2. With ``xi2 = c`` held (``u2 = 0``, ``xi2' = 0``), ``xi3'' = c u1`` keeps
   ``xi3' - c xi1'`` constant, so ``u1`` can stop ``xi1'`` and ``xi3'`` together
   only at the level ``c = v3 / v1``: ``move2`` (a rest-to-rest ``u2`` phase to ``c``),
   then ``stop1`` (``u1 = -v1 / tau`` constant).
3. Special case ``v1 = 0, v3 != 0`` (no level works), or ``abs(v3 / v1) > b`` under
   ``max_abs_xi2 = b`` (``b = DIRECT_LEVEL_MAX = 4`` when no bound is given, so that a
   tiny ``v1`` never asks for a huge level): ``accel1`` at the current level ``c0``
   changes ``xi1'`` to ``v*`` (``xi3'`` becomes ``v3 + c0 (v* - v1)``), ``move2`` to
   ``c1 != c0``, then
   ``stop1`` at ``c1``, which needs ``v3 + c0 (v* - v1) = c1 v*``, i.e.
   ``v* = (v3 - c0 v1) / (c1 - c0)``.

Every piece is a :class:`~chainedform.polynomial.PolynomialSegment` of degree 0
or a :class:`~chainedform.segments.Phase`, each with an exact flow (the state
after each piece is the segment's own ``end_state``), so the whole plan stays
closed-form. The rest-to-rest part then starts from the final state. This is
the paper's second-order chain of length 3 (order 1 has no velocities; order 3
would need its accelerations braked too).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray
from ..errors import InfeasibleError
from ..model import SECOND_ORDER
from ..polynomial import PolynomialSegment
from ..profiles import Profile
from ..segments import Phase, Segment
from ._switching_check import TINY_SCALE
from ._timing import min_time_split

__all__ = ["DIRECT_LEVEL_MAX", "BrakeSpec", "brake", "brake_piece_count"]

#: Without ``max_abs_xi2``, stop at the level ``v3 / v1`` only when ``abs(v3 / v1)`` is at
#: most this (about 76 degrees for the vehicles); otherwise use the two-level route.
DIRECT_LEVEL_MAX = 4.0


@dataclass(frozen=True)
class BrakeSpec:
    """How long each brake piece lasts.

    ``duration``: every piece lasts this long (s), at least its bound-limited
    minimum when ``max_input`` is given; ``None``: each piece at that minimum
    (``max_input`` required). ``peak_coefficient`` is the profile's at order 2.
    """

    duration: float | None
    max_input: tuple[float, float] | None
    bound: float | None
    profile: Profile
    peak_coefficient: float


def _velocities(z: FloatArray) -> tuple[float, float, float]:
    """``(v1, v2, v3)``, those below ``TINY_SCALE`` (no brake duration resolves them) as 0."""
    v1, v2, v3 = (float(v) if abs(v) > TINY_SCALE else 0.0 for v in z[3:6])
    return v1, v2, v3


def _pieces(z: FloatArray, bound: float | None) -> list[str]:
    """The kinds of brake pieces for state ``z`` (none if it is at rest up to ``TINY_SCALE``)."""
    v1, v2, v3 = _velocities(z)
    out: list[str] = []
    if v2 != 0.0:
        out.append("stop2")
    if v1 == 0.0 and v3 == 0.0:
        return out
    b = DIRECT_LEVEL_MAX if bound is None else bound
    if v1 != 0.0 and abs(v3) <= b * abs(v1):
        out.extend(["move2", "stop1"])
    else:
        out.extend(["accel1", "move2", "stop1"])
    return out


def brake_piece_count(z: FloatArray, bound: float | None) -> int:
    """Number of brake pieces (before dropping a ``move2`` of zero displacement)."""
    return len(_pieces(z, bound))


def _stop2_duration(x2: float, v2: float, spec: BrakeSpec) -> float:
    u2 = None if spec.max_input is None else spec.max_input[1]
    tau_min = 0.0 if u2 is None else abs(v2) / u2
    tau = tau_min if spec.duration is None else max(spec.duration, tau_min)
    if spec.bound is not None:
        b = spec.bound
        end = x2 + 0.5 * v2 * tau
        if abs(end) > b:
            tau_max = 2.0 * (math.copysign(b, v2) - x2) / v2
            if tau_max < tau_min * (1.0 - 1e-12):
                need = abs(x2 + 0.5 * v2 * tau_min)
                raise InfeasibleError(
                    f"max_abs_xi2={b!r} is too small: stopping xi2' = {v2!r} from xi2 = {x2!r} "
                    f"with |u2| <= {u2!r} overshoots to |xi2| = {need!r}; the smallest bound "
                    f"that works is max_abs_xi2={need!r}"
                )
            tau = max(tau_max, tau_min)
    return tau


def brake(
    z0: FloatArray, spec: BrakeSpec, t0: float = 0.0
) -> tuple[list[Segment], list[FloatArray]]:
    """Segments from a moving state ``z0`` (shape ``(6,)``) to rest, and the state after each.

    The last state is at rest; no segment when ``z0`` is at rest up to ``TINY_SCALE``
    (then the only state is ``z0`` with those velocities zeroed). Every piece moves
    ``xi2`` monotonically (or not at all), so ``abs(xi2)`` is largest at a piece boundary.

    Raises
    ------
    InfeasibleError
        When ``max_abs_xi2`` cannot be respected while stopping ``xi2'``.
    """
    z = np.array(z0, dtype=np.float64)
    segments: list[Segment] = []
    states: list[FloatArray] = []
    t = t0
    u1_bound = None if spec.max_input is None else spec.max_input[0]

    def piece_duration(tau_min: float) -> float:
        return tau_min if spec.duration is None else max(spec.duration, tau_min)

    def push(seg: Segment) -> None:
        nonlocal z, t
        segments.append(seg)
        z = seg.end_state(z, model=SECOND_ORDER)
        states.append(z)
        t = seg.end

    def move2(level: float) -> None:
        disp = level - float(z[1])
        if disp != 0.0:
            tau_min = (
                0.0
                if spec.max_input is None
                else min_time_split((disp,), (2,), spec.max_input, spec.peak_coefficient, 2)[0]
            )
            push(Phase(2, t, piece_duration(tau_min), disp, spec.profile))
            z[1] = level  # exactly (the flow gives it up to rounding)

    def u1_constant(dv: float) -> None:
        if dv != 0.0:
            tau = piece_duration(0.0 if u1_bound is None else abs(dv) / u1_bound)
            push(PolynomialSegment.constant(t, tau, (_rate(dv, tau, u1_bound), 0.0)))

    kinds = _pieces(z, spec.bound)
    z[3:6] = _velocities(z)
    if "stop2" in kinds:
        v2 = float(z[4])
        tau = _stop2_duration(float(z[1]), v2, spec)
        u2_bound = None if spec.max_input is None else spec.max_input[1]
        push(PolynomialSegment.constant(t, tau, (0.0, _rate(-v2, tau, u2_bound))))
        z[4] = 0.0  # exactly zero (the flow gives it up to rounding)
    if "accel1" in kinds:
        c0 = float(z[1])
        c1 = _second_level(c0, spec.bound)
        v_star = (float(z[5]) - c0 * float(z[3])) / (c1 - c0)
        u1_constant(v_star - float(z[3]))
        z[3] = v_star
        move2(c1)
    elif "move2" in kinds:
        move2(float(z[5]) / float(z[3]))
    if "stop1" in kinds:
        u1_constant(-float(z[3]))
        z[3] = z[5] = 0.0  # exactly at rest (the flow gives it up to rounding)
    return segments, states or [z]


def _rate(change: float, tau: float, bound: float | None) -> float:
    """The constant input that changes a velocity by ``change`` in ``tau`` s, within ``bound``.

    At the bound-limited duration the input is the bound itself (``change / tau`` could
    round above it for tiny velocities).
    """
    u = change / tau
    if bound is not None and abs(u) > bound:
        return math.copysign(bound, change)
    return u


def _second_level(c0: float, bound: float | None) -> float:
    """The level ``c1`` used after ``accel1`` at level ``c0``.

    With ``max_abs_xi2 = b``: the end of ``[-b, b]`` farther from ``c0`` (smallest
    ``abs(v*)``); otherwise ``c0 - 1`` or ``c0 + 1``, towards zero (unit gap, as the paper's
    switching value).
    """
    if bound is not None:
        return -bound if c0 > 0.0 else bound
    return c0 - 1.0 if c0 > 0.0 else c0 + 1.0
