"""Segments: pieces of a plan with a known input law and an exact flow.

A plan is a start state followed by contiguous segments. Each segment knows

* its input law ``inputs(tau)`` on local time ``tau in [0, duration]``, also as
  quasi-polynomial pieces (:meth:`Segment.input_pieces`);
* its exact flow ``flow(z0, tau, model=...)`` on any chained form: the state
  reached from ``z0`` after ``tau`` (one engine for every kind and model);
* its exact energy ``integral (u1**2 + u2**2)`` and peak inputs;
* how to write itself to a JSON-compatible ``dict`` (``to_dict``), with a
  ``"kind"`` key that :func:`segment_from_dict` dispatches on.

:class:`Phase` is the state-switching primitive: one input moves one channel
rest to rest along a :mod:`profile <chainedform.profiles>` of the chain's order,
the other input is zero. Other segment kinds implement :class:`Segment` and
register a reader with :func:`register_segment_kind`; :class:`~chainedform.Plan`
only chains them.

States have shape ``(..., model.n_states)`` in the model's order (for the
paper's system ``(xi1, xi2, xi3, xi1', xi2', xi3')``); inputs ``(..., 2)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ._file_checks import check_segment_entry
from ._flow import (
    InputPiece,
    pieces_end,
    pieces_energy,
    pieces_flow,
    pieces_inputs,
    pieces_peaks,
)
from ._single_input import single_input_end, single_input_flow
from ._validation import FloatArray, over_power
from .errors import PlanFormatError
from .model import SECOND_ORDER, ChainedForm
from .profiles import PiecewiseProfile, Profile, Sinusoid, get_profile

__all__ = [
    "InputPiece",
    "Phase",
    "Segment",
    "SegmentBase",
    "register_segment_kind",
    "segment_from_dict",
    "single_input_end",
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

    def input_pieces(self) -> tuple[InputPiece, ...]:
        """The input law as quasi-polynomial pieces covering ``[0, duration]``."""
        ...

    def inputs(self, tau: ArrayLike) -> FloatArray:
        """Inputs at local times ``tau``, shape ``tau.shape + (2,)``."""
        ...

    def flow(self, z0: ArrayLike, tau: ArrayLike, *, model: ChainedForm = ...) -> FloatArray:
        """Exact states from ``z0`` at local times ``tau``: ``tau.shape + (n_states,)``."""
        ...

    def end_state(self, z0: ArrayLike, *, model: ChainedForm = ...) -> FloatArray:
        """Exact state at the segment's end from ``z0``, shape ``(n_states,)``."""
        ...

    def energy(self) -> float:
        """Exact ``integral (u1**2 + u2**2) dt`` over the segment."""
        ...

    def peak_inputs(self) -> FloatArray:
        """Exact ``(max abs(u1), max abs(u2))`` over the segment, shape ``(2,)``."""
        ...

    def input_discontinuities(self) -> tuple[float, ...]:
        """Local times inside the segment where an input may jump."""
        ...

    def describe(self) -> str:
        """A short label (``"u1"``, ``"polynomial"``, ...) for tables and reprs."""
        ...

    def to_dict(self) -> dict[str, Any]:
        """JSON-compatible description, including ``"kind"``, ``"start"``, ``"duration"``."""
        ...


class SegmentBase:
    """Mixin giving every segment kind its flow, energy, peaks and inputs from
    :meth:`input_pieces` (the one exact engine); kinds may override with closed forms."""

    start: float
    duration: float

    @property
    def end(self) -> float:
        """End time ``start + duration`` in s."""
        return self.start + self.duration

    def input_pieces(self) -> tuple[InputPiece, ...]:  # pragma: no cover - abstract
        raise NotImplementedError

    def inputs(self, tau: ArrayLike) -> FloatArray:
        """Inputs at local times ``tau`` (s), shape ``tau.shape + (2,)``; right-continuous."""
        return pieces_inputs(self.input_pieces(), tau)

    def flow(
        self, z0: ArrayLike, tau: ArrayLike, *, model: ChainedForm = SECOND_ORDER
    ) -> FloatArray:
        """Exact states from ``z0`` (shape ``(n_states,)``) at local times ``tau`` (s).

        Returns
        -------
        ndarray, shape ``tau.shape + (model.n_states,)``
        """
        return pieces_flow(self.input_pieces(), model, z0, tau)

    def end_state(self, z0: ArrayLike, *, model: ChainedForm = SECOND_ORDER) -> FloatArray:
        """Exact state at the end of the segment from ``z0``, shape ``(n_states,)``."""
        return pieces_end(self.input_pieces(), model, z0)

    def energy(self) -> float:
        """Exact ``integral (u1**2 + u2**2) dtau`` over the segment."""
        return pieces_energy(self.input_pieces())

    def peak_inputs(self) -> FloatArray:
        """Exact ``(max abs(u1), max abs(u2))`` over the segment, shape ``(2,)``."""
        return pieces_peaks(self.input_pieces())

    def input_discontinuities(self) -> tuple[float, ...]:
        """Local times (s) inside the segment where the input law changes piece."""
        return tuple(p.offset for p in self.input_pieces()[1:])


#: ``object.__new__`` without the attribute lookup (planning builds up to ~20 phases a call).
_new = object.__new__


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
class Phase(SegmentBase):
    """A rest-to-rest phase of one input; the other input is zero.

    Parameters
    ----------
    input : {1, 2}
        The moving input: 1 drives ``xi1`` (and ``xi3..xin`` through the chain),
        2 drives ``xi2``.
    start : float
        Start time in s.
    duration : float
        Duration ``T > 0`` in s.
    displacement : float
        Displacement ``D`` of the driven channel over the phase.
    profile : Profile, default Sinusoid()
        Shape of the motion; the input is ``D p^(k)(tau / T) / T**k``.
    order : int, default 2
        Order ``k`` of the chain the phase drives (2 for the paper's system); the
        profile must support it.
    """

    input: int
    start: float
    duration: float
    displacement: float
    profile: Profile = field(default_factory=Sinusoid)
    order: int = 2

    def __post_init__(self) -> None:
        if self.input not in (1, 2) or isinstance(self.input, bool):
            raise ValueError(f"Phase.input must be 1 or 2, got {self.input!r}")
        # Inline checks: a phase is built on every planning call (hot path).
        start, duration, displacement = self.start, self.duration, self.displacement
        if (
            type(start) is not float
            or type(duration) is not float
            or (type(displacement) is not float)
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
        if type(self.order) is not int or self.order < 1:
            raise ValueError(f"Phase.order must be an integer >= 1, got {self.order!r}")
        _check_profile(self.profile)
        if not self.profile.supports(self.order):
            if isinstance(self.profile, PiecewiseProfile):
                self.profile.check_order(self.order)
            raise ValueError(f"profile {self.profile.name!r} does not support order {self.order}")

    @classmethod
    def _trusted(
        cls,
        moving: int,
        start: float,
        duration: float,
        displacement: float,
        profile: Profile,
        order: int = 2,
    ) -> Phase:
        """Build without validation, for planners whose values are already checked.

        The caller guarantees ``moving in (1, 2)``, finite floats, ``duration > 0`` and a
        profile that supports ``order``. Planning builds several phases per call.
        """
        phase = _new(cls)
        fields = phase.__dict__  # item stores: cheaper than update() with keywords
        fields["input"] = moving
        fields["start"] = start
        fields["duration"] = duration
        fields["displacement"] = displacement
        fields["profile"] = profile
        fields["order"] = order
        return phase

    @property
    def kind(self) -> str:
        return "rest_to_rest"

    @property
    def amplitude(self) -> float:
        """Profile amplitude of this phase (sinusoid: the paper's ``a = D / 2 pi``)."""
        return self.profile.amplitude(self.displacement)

    def describe(self) -> str:
        """``"u1"`` or ``"u2"``: the moving input."""
        return f"u{self.input}"

    @cached_property
    def _pieces(self) -> tuple[InputPiece, ...]:
        gain = over_power(self.displacement, self.duration, self.order)
        zero = np.zeros((1, 1))
        out = []
        for piece in self.profile.derivative_pieces(self.order):
            u = gain * piece.coeffs
            u1, u2 = (u, zero) if self.input == 1 else (zero, u)
            out.append(
                InputPiece(
                    piece.s0 * self.duration, (piece.s1 - piece.s0) * self.duration, u1, u2, piece.w
                )
            )
        return tuple(out)

    def input_pieces(self) -> tuple[InputPiece, ...]:
        """The profile's pieces scaled by ``D / T**k`` on the moving input."""
        return self._pieces

    def flow(
        self, z0: ArrayLike, tau: ArrayLike, *, model: ChainedForm = SECOND_ORDER
    ) -> FloatArray:
        """Exact states from ``z0`` at local times ``tau``: ``tau.shape + (n_states,)``."""
        self._check_model(model)
        return pieces_flow(self._pieces, model, z0, tau)

    def end_state(self, z0: ArrayLike, *, model: ChainedForm = SECOND_ORDER) -> FloatArray:
        """Exact state at the end of the phase from ``z0``, shape ``(n_states,)``."""
        self._check_model(model)
        return pieces_end(self._pieces, model, z0)

    def _check_model(self, model: ChainedForm) -> None:
        if model.order != self.order:
            raise ValueError(
                f"a phase of order {self.order} cannot drive {model}; build it with "
                f"order={model.order}"
            )

    def energy(self) -> float:
        """Exact input energy ``c D**2 / T**(2k - 1)``, ``c`` the profile's energy coefficient."""
        gain = over_power(self.displacement, self.duration, self.order)
        return self.profile.energy_coefficient_at(self.order) * gain * gain * self.duration

    def peak_inputs(self) -> FloatArray:
        """Exact peak ``(abs(u1), abs(u2))``, shape ``(2,)``."""
        peak = np.zeros(2)
        peak[self.input - 1] = self.profile.peak_coefficient_at(self.order) * abs(
            over_power(self.displacement, self.duration, self.order)
        )
        return peak

    def input_discontinuities(self) -> tuple[float, ...]:
        """Local times (s) inside the phase where the input jumps (profile switches)."""
        return tuple(float(s) * self.duration for s in self.profile.discontinuities_at(self.order))

    def shifted(self, start: float) -> Phase:
        """The same phase starting at ``start`` (s)."""
        return Phase(self.input, start, self.duration, self.displacement, self.profile, self.order)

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
    def from_dict(cls, data: Mapping[str, Any], model: ChainedForm = SECOND_ORDER) -> Phase:
        """Read the dictionary written by :meth:`to_dict` (a phase of ``model``'s order)."""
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
                order=model.order,
            )
        except KeyError as exc:
            raise PlanFormatError(
                f"a phase lacks the key {exc.args[0]!r}: {dict(data)!r}"
            ) from None


SegmentReader = Callable[[Mapping[str, Any], ChainedForm], Segment]
_SEGMENT_READERS: dict[str, SegmentReader] = {}


def register_segment_kind(kind: str, reader: SegmentReader) -> None:
    """Register ``reader(dict, model) -> Segment`` for plan files whose segment says
    ``"kind": kind`` (``model`` is the plan's :class:`~chainedform.ChainedForm`)."""
    if kind in _SEGMENT_READERS:
        raise ValueError(f"segment kind {kind!r} is already registered")
    _SEGMENT_READERS[kind] = reader


def segment_from_dict(data: Mapping[str, Any], model: ChainedForm = SECOND_ORDER) -> Segment:
    """Build a segment of a plan of ``model`` from its dictionary.

    ``"kind"`` defaults to ``"rest_to_rest"``.
    """
    if not isinstance(data, Mapping):
        raise PlanFormatError(f"each phase must be a JSON object, got {data!r}")
    kind = data.get("kind", "rest_to_rest")
    try:
        reader = _SEGMENT_READERS[kind]
    except (KeyError, TypeError):
        raise PlanFormatError(
            f"unknown segment kind {kind!r}; known kinds: {', '.join(sorted(_SEGMENT_READERS))}"
        ) from None
    check_segment_entry(data, kind)  # types and sizes of the built-in kinds' fields
    return reader(data, model)


register_segment_kind("rest_to_rest", Phase.from_dict)
