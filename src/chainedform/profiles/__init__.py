"""Rest-to-rest motion profiles on normalised time, for chained forms of any order.

A profile is a shape ``p(s)`` on ``s in [0, 1]`` with ``p(0) = 0``, ``p(1) = 1``
and, for a chain of order ``k``, ``p^(i)(0) = p^(i)(1) = 0`` for ``i = 1..k-1``.
A phase of duration ``T`` that moves one channel by ``D`` uses the input
``u(tau) = D p^(k)(tau / T) / T**k``; then the channel moves by ``D p(tau / T)``
and its ``i``-th derivative changes by ``D p^(i)(tau / T) / T**i``.

Exact figures of a phase follow from two coefficients of the shape at order ``k``:

* energy ``integral u**2 dtau = energy_coefficient_at(k) * D**2 / T**(2k - 1)``;
* peak ``max abs(u) = peak_coefficient_at(k) * abs(D) / T**k``, so the shortest
  phase under ``abs(u) <= U`` lasts ``(peak_coefficient_at(k) * abs(D) / U)**(1/k)``.

The paper's system has order 2; the properties ``energy_coefficient`` and
``peak_coefficient`` and the methods ``position``, ``velocity``, ``acceleration``
and ``integral`` are the order-2 figures.

Every profile is stored as quasi-polynomial pieces (sums of ``s**m cos(2 pi j s)``
and ``s**m sin(2 pi j s)``), from which the exact flows of every chained form
follow. New profiles subclass :class:`PiecewiseProfile` (implementing
:meth:`~PiecewiseProfile.shape_pieces` and the peak coefficient) and are added
with :func:`register_profile`; plans, files, the simulator and plots then handle
them without change.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from .._validation import finite_float, positive_float
from ._base import TWO_PI, PiecewiseProfile, Profile, ProfilePiece
from ._builtin import BangBang, MinimumEnergy, Sinusoid, smoothstep_coefficients

__all__ = [
    "TWO_PI",
    "BangBang",
    "MinimumEnergy",
    "PiecewiseProfile",
    "Profile",
    "ProfilePiece",
    "Sinusoid",
    "available_profiles",
    "get_profile",
    "min_duration",
    "register_profile",
    "smoothstep_coefficients",
]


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


def min_duration(
    profile: Profile | str, displacement: float, max_input: float, *, order: int = 2
) -> float:
    """Shortest duration of a phase moving by ``displacement`` with ``abs(u) <= max_input``.

    Parameters
    ----------
    profile : Profile or str
    displacement : float
        Displacement ``D`` of the phase (same unit as the moved coordinate).
    max_input : float
        Bound ``U > 0`` on the absolute input (coordinate unit per s**order).
    order : int
        Order of the chain (2 for the paper's system).

    Returns
    -------
    float
        ``(peak_coefficient_at(order) * abs(D) / U)**(1 / order)`` in seconds
        (0 when ``D = 0``).
    """
    prof = get_profile(profile)
    bound = positive_float(max_input, "max_input")
    ratio = (
        prof.peak_coefficient_at(order) * abs(finite_float(displacement, "displacement")) / bound
    )
    return math.sqrt(ratio) if order == 2 else float(ratio ** (1.0 / order))


register_profile("sinusoid", Sinusoid)
register_profile("min_energy", MinimumEnergy)
register_profile("bang_bang", BangBang)
