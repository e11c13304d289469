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
or a :class:`~chainedform.segments.Phase`, each with an exact flow, so the whole
plan stays closed-form. The rest-to-rest part then starts from the final state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray
from ..errors import InfeasibleError
from ..polynomial import PolynomialSegment
from ..profiles import Profile
from ..segments import Phase, Segment

__all__ = ["DIRECT_LEVEL_MAX", "BrakeSpec", "brake", "brake_piece_count", "constant_flow"]

#: Without ``max_abs_xi2``, stop at the level ``v3 / v1`` only when ``abs(v3 / v1)`` is at
#: most this (about 76 degrees for the vehicles); otherwise use the two-level route.
DIRECT_LEVEL_MAX = 4.0


@dataclass(frozen=True)
class BrakeSpec:
    """How long each brake piece lasts.

    ``duration``: every piece lasts this long (s), at least its bound-limited
    minimum when ``max_input`` is given; ``None``: each piece at that minimum
    (``max_input`` required).
    """

    duration: float | None
    max_input: tuple[float, float] | None
    bound: float | None
    profile: Profile


def _pieces(z: FloatArray, bound: float | None) -> list[tuple[str, float]]:
    """The brake pieces ``(kind, target)`` for state ``z`` (targets fixed later)."""
    v1, v2, v3 = float(z[3]), float(z[4]), float(z[5])
    out: list[tuple[str, float]] = []
    if v2 != 0.0:
        out.append(("stop2", 0.0))
    if v1 == 0.0 and v3 == 0.0:
        return out
    b = DIRECT_LEVEL_MAX if bound is None else bound
    if v1 != 0.0 and abs(v3) <= b * abs(v1):
        out.extend([("move2", v3 / v1), ("stop1", 0.0)])
    else:
        out.extend([("accel1", 0.0), ("move2", 0.0), ("stop1", 0.0)])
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


def brake(z0: FloatArray, spec: BrakeSpec, t0: float = 0.0) -> tuple[list[Segment], FloatArray]:
    """Segments from ``z0`` (shape ``(6,)``) to a state at rest, and that state.

    Raises
    ------
    InfeasibleError
        When ``max_abs_xi2`` cannot be respected while stopping ``xi2'``.
    """
    z = np.array(z0, dtype=np.float64)
    segments: list[Segment] = []
    t = t0
    u1_bound = None if spec.max_input is None else spec.max_input[0]
    u2_bound = None if spec.max_input is None else spec.max_input[1]

    def piece_duration(tau_min: float) -> float:
        if spec.duration is None:
            return tau_min
        return max(spec.duration, tau_min)

    def push(seg: Segment, u: tuple[float, float] | None = None) -> None:
        nonlocal z, t
        segments.append(seg)
        if u is not None:
            z = constant_flow(z, u, seg.duration)
        elif type(seg) is Phase and seg.input == 2:
            z = _u2_phase_end(z, seg)
        else:  # pragma: no cover - every brake Phase moves xi2
            z = seg.flow(z, np.array([seg.duration]))[0]
        t = seg.end

    def move2(level: float) -> None:
        disp = level - float(z[1])
        if disp != 0.0:
            # min_duration(profile, disp, U2) without re-resolving the profile (a Protocol
            # isinstance check costs more than the planning step itself)
            tau_min = (
                0.0
                if u2_bound is None
                else math.sqrt(spec.profile.peak_coefficient * abs(float(disp)) / u2_bound)
            )
            dur = piece_duration(tau_min)
            if 0.0 < dur < math.inf and math.isfinite(disp) and math.isfinite(t):
                push(Phase._trusted(2, float(t), float(dur), float(disp), spec.profile))
            else:
                push(Phase(2, t, dur, disp, spec.profile))
            z[1] = level

    def u1_constant(dv: float) -> None:
        if dv != 0.0:
            tau_min = 0.0 if u1_bound is None else abs(dv) / u1_bound
            tau = piece_duration(tau_min)
            push(_constant_segment(t, tau, dv / tau, 0.0), (dv / tau, 0.0))

    kinds = [kind for kind, _ in _pieces(z, spec.bound)]
    if "stop2" in kinds:
        v2 = float(z[4])
        tau = _stop2_duration(float(z[1]), v2, spec)
        push(_constant_segment(t, tau, 0.0, -v2 / tau), (0.0, -v2 / tau))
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
    return segments, z


def _u2_phase_end(z: FloatArray, seg: Phase) -> FloatArray:
    """``seg.flow(z, [T])[0]`` for a ``u2`` phase, in floats (the same arithmetic).

    ``single_input_flow`` with ``moving = 2`` at ``tau = T`` (``s = T / T = 1``):
    ``xi1``, ``xi3`` drift, ``xi2 += xi2'(0) T + D p(1)``, ``xi2' += D p'(1) / T``.
    """
    x1, x2, x3, v1, v2, v3 = z.tolist()
    tau = seg.duration
    one = np.array([1.0])
    p1 = float(seg.profile.position(one)[0])
    dp1 = float(seg.profile.velocity(one)[0])
    d = seg.displacement
    return np.array(
        [x1 + v1 * tau, x2 + v2 * tau + d * p1, x3 + v3 * tau, v1, v2 + d * dp1 / tau, v3]
    )


def _constant_segment(start: float, duration: float, u1: float, u2: float) -> PolynomialSegment:
    """``PolynomialSegment.constant(start, duration, (u1, u2))`` without re-validation.

    Builds exactly what the validating constructor stores (float times, read-only float64
    coefficient arrays of length 1) when the numbers are finite and the duration positive;
    otherwise the constructor runs (and raises its readable error).
    """
    start, duration, u1, u2 = float(start), float(duration), float(u1), float(u2)
    if not (
        0.0 < duration < math.inf
        and math.isfinite(start)
        and math.isfinite(u1)
        and math.isfinite(u2)
    ):
        return PolynomialSegment.constant(start, duration, (u1, u2))
    seg = object.__new__(PolynomialSegment)
    c1 = np.array([u1])
    c2 = np.array([u2])
    c1.setflags(write=False)
    c2.setflags(write=False)
    setter = object.__setattr__
    setter(seg, "start", start)
    setter(seg, "duration", duration)
    setter(seg, "u1", c1)
    setter(seg, "u2", c2)
    return seg


def constant_flow(z: FloatArray, u: tuple[float, float], tau: float) -> FloatArray:
    """Exact state after ``tau`` s of constant inputs ``u`` from ``z`` (shape ``(6,)``).

    ``xi3'' = xi2(t) u1`` with ``xi2(t) = x2 + v2 t + u2 t**2 / 2`` integrates to
    ``xi3' = v3 + u1 (x2 t + v2 t**2 / 2 + u2 t**3 / 6)`` and once more for ``xi3``.
    """
    x1, x2, x3, v1, v2, v3 = (float(v) for v in z)
    u1, u2 = u
    t2, t3 = tau * tau, tau * tau * tau
    return np.array(
        [
            x1 + v1 * tau + 0.5 * u1 * t2,
            x2 + v2 * tau + 0.5 * u2 * t2,
            x3 + v3 * tau + u1 * (0.5 * x2 * t2 + v2 * t3 / 6.0 + u2 * t3 * tau / 24.0),
            v1 + u1 * tau,
            v2 + u2 * tau,
            v3 + u1 * (x2 * tau + 0.5 * v2 * t2 + u2 * t3 / 6.0),
        ]
    )


def _second_level(c0: float, bound: float | None) -> float:
    """The level ``c1`` used after ``accel1`` at level ``c0``.

    With ``max_abs_xi2 = b``: the end of ``[-b, b]`` farther from ``c0`` (smallest
    ``abs(v*)``); otherwise ``c0 - 1`` or ``c0 + 1``, towards zero (unit gap, as the paper's
    switching value).
    """
    if bound is not None:
        return -bound if c0 > 0.0 else bound
    return c0 - 1.0 if c0 > 0.0 else c0 + 1.0
