"""Segments: pieces of a plan with a known input law and an exact flow.

A plan is a start state followed by contiguous segments. Each segment knows

* its input law ``inputs(tau)`` on local time ``tau in [0, duration]``;
* its exact flow ``flow(z0, tau)``: the state reached from ``z0`` after ``tau``;
* its exact energy ``integral (u1**2 + u2**2)`` and peak inputs;
* how to write itself to a JSON-compatible ``dict`` (``to_dict``), with a
  ``"kind"`` key that :func:`segment_from_dict` dispatches on.

:class:`Phase` is the state-switching primitive: one input moves a double
integrator rest to rest along a :mod:`profile <chainedform.profiles>`, the other
input is zero. Other segment kinds (both inputs active, polynomial or
piecewise-constant inputs, ...) implement :class:`Segment` and register a reader
with :func:`register_segment_kind`; :class:`~chainedform.Plan` only chains them.

All states have shape ``(..., 6)`` in the order ``(xi1, xi2, xi3, xi1', xi2', xi3')``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray
from .errors import PlanFormatError
from .profiles import Profile, Sinusoid, get_profile

__all__ = [
    "Phase",
    "Segment",
    "register_segment_kind",
    "segment_from_dict",
    "single_input_flow",
]


@runtime_checkable
class Segment(Protocol):
    """Protocol of one piece of a plan (see the module docstring)."""

    @property
    def kind(self) -> str:
        """Name written under ``"kind"`` in plan files."""
        ...

    @property
    def start(self) -> float:
        """Start time in s."""
        ...

    @property
    def duration(self) -> float:
        """Duration in s, positive."""
        ...

    @property
    def end(self) -> float:
        """End time ``start + duration`` in s."""
        ...

    def inputs(self, tau: ArrayLike) -> FloatArray:
        """Inputs at local times ``tau``, shape ``tau.shape + (2,)``."""
        ...

    def flow(self, z0: ArrayLike, tau: ArrayLike) -> FloatArray:
        """Exact states from ``z0`` at local times ``tau``: ``tau.shape + (6,)``."""
        ...

    def energy(self) -> float:
        """Exact ``integral (u1**2 + u2**2) dt`` over the segment."""
        ...

    def peak_inputs(self) -> FloatArray:
        """Exact ``(max abs(u1), max abs(u2))`` over the segment, shape ``(2,)``."""
        ...

    def shifted(self, start: float) -> Segment:
        """The same segment starting at ``start``."""
        ...

    def to_dict(self) -> dict[str, Any]:
        """JSON-compatible description, including ``"kind"``, ``"start"``, ``"duration"``."""
        ...


def single_input_flow(
    moving: int,
    displacement: ArrayLike,
    duration: ArrayLike,
    profile: Profile,
    z0: ArrayLike,
    tau: ArrayLike,
) -> FloatArray:
    """Exact flow of a phase in which one input follows ``profile`` and the other is zero.

    From any state (velocities need not be zero). With ``s = tau / T``,
    ``p`` the profile and ``P`` its antiderivative:

    * ``moving = 2`` (``u1 = 0``): ``xi1``, ``xi3`` drift at constant velocity,
      ``xi2 += xi2'(0) tau + D p(s)``;
    * ``moving = 1`` (``u2 = 0``): ``xi2 = xi2(0) + xi2'(0) tau`` drifts,
      ``xi1 += xi1'(0) tau + D p(s)`` and, integrating ``xi3'' = xi2 u1`` by parts,
      ``xi3' += xi2(0) D p'(s) / T + xi2'(0) D (s p'(s) - p(s))``,
      ``xi3 += xi3'(0) tau + xi2(0) D p(s) + xi2'(0) D T (s p(s) - 2 P(s))``.

    Parameters
    ----------
    moving : {1, 2}
        The input that moves.
    displacement, duration : array_like, shape (...)
        ``D`` and ``T`` per problem (``T > 0``, or ``T = 0`` together with ``D = 0``).
    profile : Profile
    z0 : array_like, shape (..., 6)
        State at the start of the phase.
    tau : array_like, shape (..., m)
        Local times in ``[0, T]``; the leading dimensions broadcast with ``z0``'s.

    Returns
    -------
    ndarray, shape (..., m, 6)
    """
    z0 = np.asarray(z0, dtype=np.float64)[..., None, :]
    d = np.asarray(displacement, dtype=np.float64)[..., None]
    t_len = np.asarray(duration, dtype=np.float64)[..., None]
    tau = np.asarray(tau, dtype=np.float64)
    t_safe = np.where(t_len > 0.0, t_len, 1.0)
    s = tau / t_safe
    p = profile.position(s)
    dp = profile.velocity(s)
    x1, x2, x3, v1, v2, v3 = (z0[..., i] for i in range(6))
    # Build component-major (6, ...) so each component is one contiguous write.
    out = np.empty((6, *np.broadcast_shapes(tau.shape, z0.shape[:-1])))
    if moving == 2:
        out[0] = x1 + v1 * tau
        out[1] = x2 + v2 * tau + d * p
        out[2] = x3 + v3 * tau
        out[3] = v1
        out[4] = v2 + d * dp / t_safe
        out[5] = v3
    elif moving == 1:
        out[0] = x1 + v1 * tau + d * p
        out[1] = x2 + v2 * tau
        out[3] = v1 + d * dp / t_safe
        out[4] = v2
        out[5] = v3 + x2 * d * dp / t_safe + v2 * d * (s * dp - p)
        out[2] = x3 + v3 * tau + x2 * d * p + v2 * d * t_safe * (s * p - 2.0 * profile.integral(s))
    else:
        raise ValueError(f"moving input must be 1 or 2, got {moving!r}")
    return np.moveaxis(out, 0, -1)


def _real(name: str, value: object) -> float:
    if isinstance(value, bool):
        raise TypeError(f"Phase.{name} must be a real number, got {value!r}")
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TypeError(f"Phase.{name} must be a real number, got {value!r}") from None


_CHECKED_PROFILE_TYPES: set[type] = {Sinusoid}


def _check_profile(profile: object) -> None:
    # isinstance against a runtime Protocol is slow; remember the types that passed.
    if type(profile) in _CHECKED_PROFILE_TYPES:
        return
    if not isinstance(profile, Profile):
        raise TypeError(f"profile must implement chainedform.Profile, got {profile!r}")
    _CHECKED_PROFILE_TYPES.add(type(profile))


@dataclass(frozen=True)
class Phase:
    """A rest-to-rest phase of one input; the other input is zero.

    Parameters
    ----------
    input : {1, 2}
        The moving input: 1 drives ``xi1`` (and ``xi3`` through ``xi2``), 2 drives ``xi2``.
    start : float
        Start time in s.
    duration : float
        Duration ``T > 0`` in s.
    displacement : float
        Displacement ``D`` of the driven double integrator over the phase.
    profile : Profile, default Sinusoid()
        Shape of the motion; the input is ``D p''(tau / T) / T**2``.
    """

    input: int
    start: float
    duration: float
    displacement: float
    profile: Profile = field(default_factory=Sinusoid)

    def __post_init__(self) -> None:
        if self.input not in (1, 2) or isinstance(self.input, bool):
            raise ValueError(f"Phase.input must be 1 or 2, got {self.input!r}")
        # Inline checks: a phase is built on every planning call (hot path).
        start, duration, displacement = self.start, self.duration, self.displacement
        if type(start) is not float or type(duration) is not float or (
            type(displacement) is not float
        ):
            start = _real("start", start)
            duration = _real("duration", duration)
            displacement = _real("displacement", displacement)
            object.__setattr__(self, "start", start)
            object.__setattr__(self, "duration", duration)
            object.__setattr__(self, "displacement", displacement)
        if not (math.isfinite(start) and math.isfinite(displacement)):
            name = "start" if not math.isfinite(start) else "displacement"
            raise ValueError(f"Phase.{name} must be finite, got {getattr(self, name)!r}")
        if not (duration > 0.0 and math.isfinite(duration)):
            raise ValueError(
                f"Phase.duration must be positive and finite, got {duration!r}; "
                "drop phases that have nothing to do instead"
            )
        _check_profile(self.profile)

    @classmethod
    def _trusted(
        cls, moving: int, start: float, duration: float, displacement: float, profile: Profile
    ) -> Phase:
        """Build without validation, for planners whose values are already checked.

        The caller guarantees ``moving in (1, 2)``, finite floats, ``duration > 0`` and a
        valid profile. Planning builds several phases per call, so this is the hot path.
        """
        phase = object.__new__(cls)
        setter = object.__setattr__
        setter(phase, "input", moving)
        setter(phase, "start", start)
        setter(phase, "duration", duration)
        setter(phase, "displacement", displacement)
        setter(phase, "profile", profile)
        return phase

    @property
    def kind(self) -> str:
        return "rest_to_rest"

    @property
    def end(self) -> float:
        return self.start + self.duration

    @property
    def amplitude(self) -> float:
        """Profile amplitude of this phase (sinusoid: the paper's ``a = D / 2 pi``)."""
        return self.profile.amplitude(self.displacement)

    def inputs(self, tau: ArrayLike) -> FloatArray:
        """Inputs at local times ``tau`` (s), shape ``tau.shape + (2,)``."""
        tau = np.asarray(tau, dtype=np.float64)
        u = np.zeros((*tau.shape, 2))
        scale = self.displacement / self.duration**2
        u[..., self.input - 1] = scale * self.profile.acceleration(tau / self.duration)
        return u

    def flow(self, z0: ArrayLike, tau: ArrayLike) -> FloatArray:
        """Exact states from ``z0`` at local times ``tau``: ``tau.shape + (6,)``."""
        tau = np.asarray(tau, dtype=np.float64)
        out = single_input_flow(
            self.input, self.displacement, self.duration, self.profile, z0, tau.reshape(-1)
        )
        return out.reshape(*tau.shape, 6)

    def input_discontinuities(self) -> tuple[float, ...]:
        """Local times (s) inside the phase where the input jumps (profile ``discontinuities``)."""
        return tuple(float(s) * self.duration for s in getattr(self.profile, "discontinuities", ()))

    def energy(self) -> float:
        """Exact input energy ``c D**2 / T**3`` with ``c`` the profile's energy coefficient."""
        return self.profile.energy_coefficient * self.displacement**2 / self.duration**3

    def peak_inputs(self) -> FloatArray:
        """Exact peak ``(abs(u1), abs(u2))``, shape ``(2,)``."""
        peak = np.zeros(2)
        peak[self.input - 1] = (
            self.profile.peak_coefficient * abs(self.displacement) / self.duration**2
        )
        return peak

    def shifted(self, start: float) -> Phase:
        return Phase(self.input, start, self.duration, self.displacement, self.profile)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "kind": self.kind,
            "input": self.input,
            "start": self.start,
            "duration": self.duration,
            "displacement": self.displacement,
            "profile": self.profile.name,
        }
        params = self.profile.params()
        if params:
            out["profile_params"] = params
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Phase:
        """Read the dictionary written by :meth:`to_dict`."""
        try:
            profile_spec = {
                "name": data.get("profile", "sinusoid"),
                **data.get("profile_params", {}),
            }
            return cls(
                input=int(data["input"]),
                start=data["start"],
                duration=data["duration"],
                displacement=data["displacement"],
                profile=get_profile(profile_spec),
            )
        except KeyError as exc:
            raise PlanFormatError(
                f"a phase lacks the key {exc.args[0]!r}: {dict(data)!r}"
            ) from None


_SEGMENT_READERS: dict[str, Callable[[Mapping[str, Any]], Segment]] = {}


def register_segment_kind(kind: str, reader: Callable[[Mapping[str, Any]], Segment]) -> None:
    """Register ``reader(dict) -> Segment`` for plan files whose segment says ``"kind": kind``."""
    if kind in _SEGMENT_READERS:
        raise ValueError(f"segment kind {kind!r} is already registered")
    _SEGMENT_READERS[kind] = reader


def segment_from_dict(data: Mapping[str, Any]) -> Segment:
    """Build a segment from its dictionary; ``"kind"`` defaults to ``"rest_to_rest"``."""
    if not isinstance(data, Mapping):
        raise PlanFormatError(f"each phase must be a JSON object, got {data!r}")
    kind = data.get("kind", "rest_to_rest")
    try:
        reader = _SEGMENT_READERS[kind]
    except KeyError:
        raise PlanFormatError(
            f"unknown segment kind {kind!r}; known kinds: {', '.join(sorted(_SEGMENT_READERS))}"
        ) from None
    return reader(data)


register_segment_kind("rest_to_rest", Phase.from_dict)
