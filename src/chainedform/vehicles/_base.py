"""The vehicle contract shared by every vehicle.

A vehicle is a frozen, self-validating parameter dataclass that implements
:class:`Vehicle`. Its physical states ``q`` (shape ``(..., len(state_names))``,
SI units) start with the pose ``(x, y, th)``: ``(x, y, th, x', y', th')`` for
the second-order vehicles (hovercraft, PPR arm, PVTOL, :class:`SecondOrderVehicle`),
the pose itself for the unicycle and ``(x, y, th, phi)`` for the kinematic car.
Physical inputs ``f`` have shape ``(..., 2)`` with names and units given by the
vehicle. Chained states ``z`` and inputs ``u`` are those of ``vehicle.model``
(``(..., model.n_states)``, ``(..., 2)``); ``z[..., heading_index]`` is
``chart_sign * tan(th)``. A vehicle with a steering limit (the car) also
implements :class:`SteeredVehicle`.

The three second-order vehicles reach the chained form through ``xi2 = +-tan(th)``,
so they share the identity ``(tan th)'' = (th'' + 2 tan(th) th'^2) / cos(th)^2`` and
its inverse, implemented here once. The chart is ``abs(th) < pi/2`` for every vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array
from ..errors import ChartError
from ..model import SECOND_ORDER, ChainedForm

__all__ = [
    "Glyph",
    "SecondOrderBase",
    "SecondOrderVehicle",
    "Sketch",
    "SteeredVehicle",
    "Vehicle",
    "angle_acceleration",
    "check_accelerations",
    "check_physical",
    "tan_acceleration",
]


@dataclass(frozen=True, eq=False)
class Glyph:
    """Where and how one physical input is drawn.

    Parameters
    ----------
    input : {0, 1}
        Index of the physical input drawn.
    anchor : ndarray, shape (2,)
        Point of application in m (world frame).
    direction : ndarray, shape (2,)
        Unit direction of a positive value (ignored for a rotary glyph).
    rotary : bool
        ``True`` for a torque-like input drawn as a curved arrow about ``anchor``.
    """

    input: int
    anchor: FloatArray
    direction: FloatArray
    rotary: bool = False


@dataclass(frozen=True, eq=False)
class Sketch:
    """A drawing of a vehicle in one state, in world coordinates (m).

    Parameters
    ----------
    bodies : tuple of ndarray, each shape (k, 2)
        Closed outlines drawn filled (hull, links, carriages).
    lines : tuple of ndarray, each shape (k, 2)
        Open polylines (rails, rods).
    glyphs : tuple of Glyph
        Input arrows.
    points : ndarray, shape (p, 2)
        Marked points (centre of mass, centre of percussion, ...).
    """

    bodies: tuple[FloatArray, ...]
    lines: tuple[FloatArray, ...]
    glyphs: tuple[Glyph, ...]
    points: FloatArray

    def extent(self) -> FloatArray:
        """Bounding box ``(xmin, xmax, ymin, ymax)`` of bodies, lines and points, in m."""
        parts = [*self.bodies, *self.lines, self.points.reshape(-1, 2)]
        allpts = np.concatenate([p.reshape(-1, 2) for p in parts if p.size], axis=0)
        return np.array(
            [allpts[:, 0].min(), allpts[:, 0].max(), allpts[:, 1].min(), allpts[:, 1].max()]
        )


@runtime_checkable
class Vehicle(Protocol):
    """Protocol of a physical system with an exact map to a chained form (``model``).

    Implementations are frozen dataclasses of physical parameters (SI units),
    validated on construction; every method is vectorised over leading dimensions.
    """

    kind: ClassVar[str]
    state_names: ClassVar[tuple[str, ...]]
    input_names: ClassVar[tuple[str, str]]
    input_units: ClassVar[tuple[str, str]]
    #: ``z[heading_index] = chart_sign * tan(th)`` (+1 or -1).
    chart_sign: ClassVar[float]
    #: Index of ``chart_sign * tan(th)`` in the chained state (1 except for the car: 2).
    heading_index: ClassVar[int]

    @property
    def model(self) -> ChainedForm:
        """The chained form the vehicle maps to."""
        ...

    @property
    def size(self) -> float:
        """Characteristic length in m (sets drawing and arrow scales)."""
        ...

    def params(self) -> dict[str, float]:
        """Constructor parameters, JSON-compatible (``type(v)(**v.params()) == v``)."""
        ...

    def dynamics(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """Physical right-hand side ``dq/dt``, shape of ``q``, from the vehicle's own model."""
        ...

    def to_chained(self, q: ArrayLike) -> FloatArray:
        """Chained state ``z`` of physical states ``q``; ``ChartError`` outside the chart."""
        ...

    def from_chained(self, z: ArrayLike) -> FloatArray:
        """Physical state ``q`` of chained states ``z``."""
        ...

    def inputs_to_chained(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """Chained inputs ``u`` of physical inputs ``f`` applied in states ``q``."""
        ...

    def inputs_from_chained(self, z: ArrayLike, u: ArrayLike) -> FloatArray:
        """Physical inputs ``f`` that produce chained inputs ``u`` in chained states ``z``."""
        ...

    def trace_point(self, q: ArrayLike) -> FloatArray:
        """The point whose path is traced in pictures, shape ``(..., 2)`` in m."""
        ...

    def sketch(self, q: ArrayLike) -> Sketch:
        """Drawing of the vehicle in one physical state ``q``, shape ``(len(state_names),)``."""
        ...


@runtime_checkable
class SecondOrderVehicle(Vehicle, Protocol):
    """A :class:`Vehicle` of the second-order chained form, ``q = (x, y, th, x', y', th')``."""

    def chained_accelerations(self, q: ArrayLike, acc: ArrayLike) -> FloatArray:
        """``(xi1'', xi2'', xi3'')`` of states ``q`` with accelerations ``(x'', y'', th'')``."""
        ...


class SecondOrderBase:
    """What the second-order vehicles share: their model, their parameters, and the
    chained inputs of physical inputs through the exact tangent map.

    A subclass (a frozen parameter dataclass) defines ``dynamics`` and
    ``_chained_accelerations(q, acc)`` on validated arrays.
    """

    @property
    def model(self) -> ChainedForm:
        """The second-order chained form, ``ChainedForm(order=2, length=3)``."""
        return SECOND_ORDER

    def params(self) -> dict[str, float]:
        """Constructor parameters as a dict."""
        return params_of(self)

    def dynamics(self, q: ArrayLike, f: ArrayLike) -> FloatArray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _chained_accelerations(
        self, q: FloatArray, acc: FloatArray
    ) -> FloatArray:  # pragma: no cover - abstract
        raise NotImplementedError

    def chained_accelerations(self, q: ArrayLike, acc: ArrayLike) -> FloatArray:
        """``(xi1'', xi2'', xi3'')`` of physical states ``q`` with accelerations ``acc``.

        Parameters
        ----------
        q : array_like, shape (..., 6)
            Physical states.
        acc : array_like, shape (..., 3)
            ``(x'', y'', th'')`` in m/s^2, m/s^2, rad/s^2.

        Returns
        -------
        ndarray, shape (..., 3)
            Second derivatives of the chained coordinates (the exact tangent map).
        """
        return self._chained_accelerations(check_physical(q, "q"), check_accelerations(acc))

    def inputs_to_chained(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """Chained inputs ``u = (xi1'', xi2'')`` under physical inputs ``f`` in states ``q``."""
        q = check_physical(q, "q")
        f = check_inputs(f, "f")
        return self.chained_accelerations(q, self.dynamics(q, f)[..., 3:])[..., :2]


@runtime_checkable
class SteeredVehicle(Vehicle, Protocol):
    """A :class:`Vehicle` with a steering angle bounded by ``max_steering`` (the car)."""

    @property
    def max_steering(self) -> float:
        """Largest accepted ``abs(phi)`` in rad, in ``(0, pi/2)``."""
        ...

    def steering_angle(self, z: ArrayLike) -> FloatArray:
        """Steering angle ``phi`` in rad of chained states ``z``, shape ``z.shape[:-1]``."""
        ...


def check_accelerations(acc: ArrayLike, name: str = "acc") -> FloatArray:
    """Validate physical accelerations ``(x'', y'', th'')``: finite, shape ``(..., 3)``."""
    arr = as_float_array(acc, name)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got {arr.shape}")
    return arr


def check_physical(q: ArrayLike, name: str = "q") -> FloatArray:
    """Validate physical states: finite, shape ``(..., 6)``, angle inside the chart.

    Raises
    ------
    ChartError
        If some ``abs(th) >= pi/2``: the chained coordinates ``tan(th)`` do not exist there.
    """
    arr = as_float_array(q, name)
    if arr.ndim == 0 or arr.shape[-1] != 6:
        raise ValueError(
            f"{name} must have shape (..., 6) = (x, y, th, x', y', th'), got shape {arr.shape}"
        )
    th = arr[..., 2]
    bad = np.abs(th) >= 0.5 * math.pi
    if np.any(bad):
        worst = float(th[bad].reshape(-1)[0])
        raise ChartError(
            f"{name}: angle th = {worst:.6g} rad ({math.degrees(worst):.4g} deg) is outside the "
            "chart abs(th) < 90 deg where the chained form exists; rotate the world frame so "
            "that the vehicle's headings stay within +-90 deg of its x axis"
        )
    return arr


def check_inputs(f: ArrayLike, name: str = "f") -> FloatArray:
    """Validate inputs: finite, shape ``(..., 2)``."""
    arr = as_float_array(f, name)
    if arr.ndim == 0 or arr.shape[-1] != 2:
        raise ValueError(f"{name} must have shape (..., 2), got shape {arr.shape}")
    return arr


def check_chained(z: ArrayLike, name: str = "z") -> FloatArray:
    """Validate chained states: finite, shape ``(..., 6)``."""
    arr = as_float_array(z, name)
    if arr.ndim == 0 or arr.shape[-1] != 6:
        raise ValueError(f"{name} must have shape (..., 6), got shape {arr.shape}")
    return arr


def tan_acceleration(th: ArrayLike, th_d: ArrayLike, th_dd: ArrayLike) -> FloatArray:
    """``(tan th)'' = (th'' + 2 tan(th) th'^2) / cos(th)^2``, elementwise."""
    th = np.asarray(th, dtype=np.float64)
    c2 = np.cos(th) ** 2
    return (np.asarray(th_dd) + 2.0 * np.tan(th) * np.asarray(th_d) ** 2) / c2


def angle_acceleration(th: ArrayLike, th_d: ArrayLike, w: ArrayLike) -> FloatArray:
    """``th''`` given ``w = (tan th)''``: ``cos(th)^2 w - 2 tan(th) th'^2``, elementwise."""
    th = np.asarray(th, dtype=np.float64)
    return np.cos(th) ** 2 * np.asarray(w) - 2.0 * np.tan(th) * np.asarray(th_d) ** 2


def rotation(th: float) -> FloatArray:
    """2-D rotation matrix by ``th`` rad, shape ``(2, 2)``."""
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def params_of(obj: Any) -> dict[str, float]:
    """The dataclass fields of ``obj`` as a dict of floats."""
    from dataclasses import fields

    return {f.name: float(getattr(obj, f.name)) for f in fields(obj)}
