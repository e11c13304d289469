"""Rest-to-rest motion profiles on normalised time.

A profile is a shape ``p(s)`` on ``s in [0, 1]`` with ``p(0) = 0``, ``p(1) = 1``
and ``p'(0) = p'(1) = 0``. A phase of duration ``T`` that moves one double
integrator by ``D`` uses the input ``u(tau) = D p''(tau / T) / T**2``; then its
position changes by ``D p(tau / T)`` and its velocity by ``D p'(tau / T) / T``.

Exact figures of a phase follow from two coefficients of the shape:

* energy ``integral u**2 dtau = energy_coefficient * D**2 / T**3``;
* peak ``max abs(u) = peak_coefficient * abs(D) / T**2``, so the shortest
  phase under ``abs(u) <= U`` lasts ``sqrt(peak_coefficient * abs(D) / U)``.

New profiles implement :class:`Profile` and are added with
:func:`register_profile`; plans, JSON files, the simulator and plots then handle
them without change.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray, positive_float

__all__ = [
    "BangBang",
    "MinimumEnergy",
    "Profile",
    "Sinusoid",
    "available_profiles",
    "get_profile",
    "min_duration",
    "register_profile",
]

TWO_PI = 2.0 * math.pi


@runtime_checkable
class Profile(Protocol):
    """Protocol of a rest-to-rest shape ``p(s)`` on ``s in [0, 1]``.

    All array methods take ``s`` of any shape and return an array of that shape.
    """

    @property
    def name(self) -> str:
        """Registry name, stored in plan files."""
        ...

    @property
    def energy_coefficient(self) -> float:
        """``integral_0^1 p''(s)**2 ds``."""
        ...

    @property
    def peak_coefficient(self) -> float:
        """``max_s abs(p''(s))``."""
        ...

    def position(self, s: ArrayLike) -> FloatArray:
        """``p(s)``."""
        ...

    def velocity(self, s: ArrayLike) -> FloatArray:
        """``p'(s)``."""
        ...

    def acceleration(self, s: ArrayLike) -> FloatArray:
        """``p''(s)``; right-continuous where it jumps."""
        ...

    def integral(self, s: ArrayLike) -> FloatArray:
        """``integral_0^s p(r) dr``."""
        ...

    def amplitude(self, displacement: float) -> float:
        """The coefficient a user reads off the input law (profile specific)."""
        ...

    def params(self) -> dict[str, Any]:
        """Parameters beyond the name, as JSON-compatible values."""
        ...


@dataclass(frozen=True)
class Sinusoid:
    """The paper's sinusoidal profile.

    ``p(s) = s - sin(2 pi s) / (2 pi)``, so with ``w = 2 pi / T`` the input is
    ``u(tau) = a w**2 sin(w tau)`` with amplitude ``a = D / (2 pi)``.
    Energy coefficient ``2 pi**2``, peak coefficient ``2 pi``.
    """

    @property
    def name(self) -> str:
        return "sinusoid"

    @property
    def energy_coefficient(self) -> float:
        return 2.0 * math.pi**2

    @property
    def peak_coefficient(self) -> float:
        return TWO_PI

    def position(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return s - np.sin(TWO_PI * s) / TWO_PI

    def velocity(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return 1.0 - np.cos(TWO_PI * s)

    def acceleration(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return TWO_PI * np.sin(TWO_PI * s)

    def integral(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return 0.5 * s * s + (np.cos(TWO_PI * s) - 1.0) / (TWO_PI * TWO_PI)

    def amplitude(self, displacement: float) -> float:
        """The paper's ``a`` in ``u = a w**2 sin(w tau)``: ``D / (2 pi)``."""
        return displacement / TWO_PI

    def params(self) -> dict[str, Any]:
        return {}


@dataclass(frozen=True)
class MinimumEnergy:
    """The minimum-energy rest-to-rest profile (cubic position, linear input).

    ``p(s) = 3 s**2 - 2 s**3``, so the input ``u(tau) = 6 D (1 - 2 tau / T) / T**2``
    is linear in time; among all rest-to-rest motions of a double integrator by
    ``D`` in time ``T`` it has the least ``integral u**2``. Energy coefficient
    ``12``, peak coefficient ``6`` (at both ends), amplitude ``6 D`` (the input at
    ``tau = 0`` times ``T**2``).
    """

    @property
    def name(self) -> str:
        return "min_energy"

    @property
    def energy_coefficient(self) -> float:
        return 12.0

    @property
    def peak_coefficient(self) -> float:
        return 6.0

    def position(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return s * s * (3.0 - 2.0 * s)

    def velocity(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return 6.0 * s * (1.0 - s)

    def acceleration(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return 6.0 - 12.0 * s

    def integral(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return s**3 * (1.0 - 0.5 * s)

    def amplitude(self, displacement: float) -> float:
        """``6 D``: the input is ``(6 D / T**2) (1 - 2 tau / T)``."""
        return 6.0 * displacement

    def params(self) -> dict[str, Any]:
        return {}


@dataclass(frozen=True)
class BangBang:
    """The minimum-time rest-to-rest profile under ``abs(u) <= U`` (bang-bang).

    ``p''(s) = 4`` on ``[0, 1/2)`` and ``-4`` on ``[1/2, 1]``: full acceleration,
    then full braking, so the input is ``+-4 D / T**2``. Position
    ``p = 2 s**2`` then ``1 - 2 (1 - s)**2``. Energy coefficient ``16``, peak
    coefficient ``4``, so the shortest phase under ``abs(u) <= U`` lasts
    ``2 sqrt(abs(D) / U)``, the time-optimal value. The input jumps at
    ``s = 1/2`` (:attr:`discontinuities`), where the simulator restarts.
    Amplitude ``4 D`` (the input during the first half times ``T**2``).
    """

    #: Normalised times where ``p''`` jumps.
    discontinuities: ClassVar[tuple[float, ...]] = (0.5,)

    @property
    def name(self) -> str:
        return "bang_bang"

    @property
    def energy_coefficient(self) -> float:
        return 16.0

    @property
    def peak_coefficient(self) -> float:
        return 4.0

    def position(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        r = 1.0 - s
        return np.where(s < 0.5, 2.0 * s * s, 1.0 - 2.0 * r * r)

    def velocity(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return np.where(s < 0.5, 4.0 * s, 4.0 * (1.0 - s))

    def acceleration(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        return np.where(s < 0.5, 4.0, -4.0)

    def integral(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        r = 1.0 - s
        return np.where(s < 0.5, 2.0 * s**3 / 3.0, s - 0.5 + 2.0 * r**3 / 3.0)

    def amplitude(self, displacement: float) -> float:
        """``4 D``: the input is ``+4 D / T**2`` then ``-4 D / T**2``."""
        return 4.0 * displacement

    def params(self) -> dict[str, Any]:
        return {}


_REGISTRY: dict[str, Callable[..., Profile]] = {}


def register_profile(name: str, factory: Callable[..., Profile]) -> None:
    """Register ``factory(**params)`` under ``name`` (used by plan files and ``profile=``)."""
    if name in _REGISTRY:
        raise ValueError(f"a profile named {name!r} is already registered")
    _REGISTRY[name] = factory


def available_profiles() -> tuple[str, ...]:
    """Names of the registered profiles."""
    return tuple(sorted(_REGISTRY))


def get_profile(spec: Profile | str | Mapping[str, Any]) -> Profile:
    """Resolve a profile from an instance, a registered name, or ``{"name": ..., **params}``.

    Raises
    ------
    ValueError
        If the name is not registered or the parameters are rejected.
    TypeError
        If ``spec`` is of none of the accepted kinds.
    """
    if isinstance(spec, str):
        name, params = spec, {}
    elif isinstance(spec, Mapping):
        params = dict(spec)
        name = params.pop("name", None)
        if not isinstance(name, str):
            raise ValueError(f"a profile mapping needs a string 'name', got {spec!r}")
    elif isinstance(spec, Profile):
        return spec
    else:
        raise TypeError(
            f"profile must be a Profile, a name or a mapping, got {type(spec).__name__}"
        )
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"unknown profile {name!r}; available: {', '.join(available_profiles())}"
        ) from None
    try:
        return factory(**params)
    except TypeError as exc:
        raise ValueError(f"bad parameters for profile {name!r}: {exc}") from exc


def min_duration(profile: Profile | str, displacement: float, max_input: float) -> float:
    """Shortest duration of a phase moving by ``displacement`` with ``abs(u) <= max_input``.

    Parameters
    ----------
    profile : Profile or str
    displacement : float
        Displacement ``D`` of the phase (same unit as the moved coordinate).
    max_input : float
        Bound ``U > 0`` on the absolute input (coordinate unit per s**2).

    Returns
    -------
    float
        ``sqrt(peak_coefficient * abs(D) / U)`` in seconds (0 when ``D = 0``).
    """
    prof = get_profile(profile)
    bound = positive_float(max_input, "max_input")
    return math.sqrt(prof.peak_coefficient * abs(float(displacement)) / bound)


register_profile("sinusoid", Sinusoid)
register_profile("min_energy", MinimumEnergy)
register_profile("bang_bang", BangBang)
