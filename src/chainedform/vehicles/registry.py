"""Vehicles by name: ``get_vehicle("hovercraft", mass=6.0)``; used by files and the CLI."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ._base import Vehicle
from .car import KinematicCar
from .hovercraft import Hovercraft
from .ppr import PPRArm
from .pvtol import PVTOL
from .unicycle import Unicycle

__all__ = ["available_vehicles", "get_vehicle", "register_vehicle", "vehicle_factory"]

_VEHICLES: dict[str, Callable[..., Vehicle]] = {
    Hovercraft.kind: Hovercraft,
    PPRArm.kind: PPRArm,
    PVTOL.kind: PVTOL,
    Unicycle.kind: Unicycle,
    KinematicCar.kind: KinematicCar,
}


def register_vehicle(kind: str, factory: Callable[..., Vehicle]) -> None:
    """Register ``factory(**params) -> Vehicle`` under ``kind``."""
    if kind in _VEHICLES:
        raise ValueError(f"a vehicle kind {kind!r} is already registered")
    _VEHICLES[kind] = factory


def available_vehicles() -> tuple[str, ...]:
    """Registered vehicle kinds."""
    return tuple(sorted(_VEHICLES))


def vehicle_factory(kind: str) -> Callable[..., Vehicle]:
    """The factory (usually the dataclass) registered under ``kind``."""
    try:
        return _VEHICLES[kind]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown vehicle {kind!r}; available vehicles: {', '.join(available_vehicles())}"
        ) from None


def get_vehicle(kind: str | Vehicle, **params: Any) -> Vehicle:
    """The vehicle ``kind`` with parameters ``params`` (defaults for the rest).

    A :class:`Vehicle` instance is returned unchanged (``params`` must then be empty).

    Raises
    ------
    ValueError
        For an unknown kind (the message lists the known ones) or a bad parameter value.
    TypeError
        For an unknown parameter name.
    """
    if isinstance(kind, Vehicle):
        if params:
            raise TypeError("get_vehicle: parameters given together with a vehicle instance")
        return kind
    factory = vehicle_factory(kind)
    try:
        return factory(**params)
    except TypeError as exc:
        if "unexpected keyword" in str(exc):
            raise TypeError(f"vehicle {kind!r}: {exc}") from None
        raise
