"""Planar underactuated hovercraft (no sway damping) in the chained form.

Mass ``m`` [kg], yaw inertia ``J`` [kg m^2]; a surge force ``F`` [N] acts through
the centre of mass along the hull axis and a yaw torque ``tau`` [N m] turns it::

    m x'' = F cos th,   m y'' = F sin th,   J th'' = tau

Chained coordinates and inputs (valid for ``abs(th) < pi/2``)::

    xi1 = x,  xi2 = tan th,  xi3 = y
    u1 = F cos(th) / m,   u2 = (tan th)'' = (tau/J + 2 tan(th) th'^2) / cos(th)^2
    back: F = m u1 / cos th,   tau = J (cos(th)^2 u2 - 2 tan(th) th'^2)

Sway damping would break the exact form; this model has none.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, positive_float
from ._base import (
    Glyph,
    SecondOrderBase,
    Sketch,
    angle_acceleration,
    check_chained,
    check_inputs,
    check_physical,
    rotation,
    tan_acceleration,
)

__all__ = ["Hovercraft"]


@dataclass(frozen=True)
class Hovercraft(SecondOrderBase):
    """A planar hovercraft with surge thrust through its centre of mass and a yaw torque.

    Defaults describe a small laboratory hovercraft.

    Parameters
    ----------
    mass : float, default 5.15
        Mass ``m`` in kg, positive.
    inertia : float, default 0.047
        Yaw moment of inertia ``J`` about the centre of mass in kg m^2, positive.
    length, width : float, default 0.6, 0.4
        Hull length and width in m (drawing only), positive.
    """

    mass: float = 5.15
    inertia: float = 0.047
    length: float = 0.6
    width: float = 0.4

    kind: ClassVar[str] = "hovercraft"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "th", "x'", "y'", "th'")
    input_names: ClassVar[tuple[str, str]] = ("F", "tau")
    chart_sign: ClassVar[float] = 1.0  # xi2 = chart_sign * tan(th)
    heading_index: ClassVar[int] = 1
    input_units: ClassVar[tuple[str, str]] = ("N", "N m")

    def __post_init__(self) -> None:
        for name in ("mass", "inertia", "length", "width"):
            object.__setattr__(
                self, name, positive_float(getattr(self, name), f"Hovercraft.{name}")
            )

    @property
    def size(self) -> float:
        """Hull length in m."""
        return self.length

    def dynamics(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """``dq/dt`` of ``m x'' = F cos th, m y'' = F sin th, J th'' = tau``; shape ``(..., 6)``."""
        q = np.asarray(q, dtype=np.float64)
        f = np.asarray(f, dtype=np.float64)
        th = q[..., 2]
        out = np.empty(np.broadcast_shapes(q.shape, (*f.shape[:-1], 6)))
        out[..., :3] = q[..., 3:]
        out[..., 3] = f[..., 0] * np.cos(th) / self.mass
        out[..., 4] = f[..., 0] * np.sin(th) / self.mass
        out[..., 5] = f[..., 1] / self.inertia
        return out

    def to_chained(self, q: ArrayLike) -> FloatArray:
        """``z = (x, tan th, y, x', th'/cos^2 th, y')``; ``ChartError`` if ``abs(th) >= pi/2``."""
        return self._to_chained(check_physical(q, "q"))

    def _to_chained(self, q: np.ndarray) -> np.ndarray:
        # No validation, complex-safe (tests differentiate it by complex step).
        th = q[..., 2]
        z = np.empty(q.shape, dtype=np.result_type(q, np.float64))
        z[..., 0] = q[..., 0]
        z[..., 1] = np.tan(th)
        z[..., 2] = q[..., 1]
        z[..., 3] = q[..., 3]
        z[..., 4] = q[..., 5] / np.cos(th) ** 2
        z[..., 5] = q[..., 4]
        return z

    def from_chained(self, z: ArrayLike) -> FloatArray:
        """``q = (xi1, xi3, atan xi2, xi1', xi3', xi2'/(1 + xi2^2))``."""
        z = check_chained(z, "z")
        q = np.empty(z.shape)
        q[..., 0] = z[..., 0]
        q[..., 1] = z[..., 2]
        q[..., 2] = np.arctan(z[..., 1])
        q[..., 3] = z[..., 3]
        q[..., 4] = z[..., 5]
        q[..., 5] = z[..., 4] / (1.0 + z[..., 1] ** 2)
        return q

    def _chained_accelerations(self, q: FloatArray, acc: FloatArray) -> FloatArray:
        # the exact tangent map (see SecondOrderBase.chained_accelerations)
        th, th_d = q[..., 2], q[..., 5]
        out = np.empty((*np.broadcast_shapes(q.shape[:-1], acc.shape[:-1]), 3))
        out[..., 0] = acc[..., 0]
        out[..., 1] = tan_acceleration(th, th_d, acc[..., 2])
        out[..., 2] = acc[..., 1]
        return out

    def inputs_from_chained(self, z: ArrayLike, u: ArrayLike) -> FloatArray:
        """``F = m u1 / cos th``, ``tau = J (cos^2(th) u2 - 2 tan(th) th'^2)``."""
        q = self.from_chained(z)
        u = check_inputs(u, "u")
        th, th_d = q[..., 2], q[..., 5]
        f = np.empty((*np.broadcast_shapes(q.shape[:-1], u.shape[:-1]), 2))
        f[..., 0] = self.mass * u[..., 0] / np.cos(th)
        f[..., 1] = self.inertia * angle_acceleration(th, th_d, u[..., 1])
        return f

    def trace_point(self, q: ArrayLike) -> FloatArray:
        """Centre of mass ``(x, y)`` in m, shape ``(..., 2)``."""
        q = np.asarray(q, dtype=np.float64)
        return q[..., :2].copy()

    def sketch(self, q: ArrayLike) -> Sketch:
        """Hull rectangle with a pointed bow; thrust at the stern, torque about the centre."""
        q = np.asarray(q, dtype=np.float64).reshape(6)
        centre = q[:2]
        rot = rotation(float(q[2]))
        half_l, half_w = 0.5 * self.length, 0.5 * self.width
        hull = np.array(
            [
                [-half_l, -half_w],
                [0.75 * half_l, -half_w],
                [half_l, 0.0],
                [0.75 * half_l, half_w],
                [-half_l, half_w],
            ]
        )
        skirt = np.array([[-half_l, 0.0], [0.5 * half_l, 0.0]])
        axis = rot[:, 0]
        glyphs = (
            Glyph(0, centre - half_l * axis, axis),
            Glyph(1, centre, axis, rotary=True),
        )
        return Sketch(
            bodies=(hull @ rot.T + centre,),
            lines=(skirt @ rot.T + centre,),
            glyphs=glyphs,
            points=centre.reshape(1, 2),
        )
