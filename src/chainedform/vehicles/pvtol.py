"""Planar vertical take-off and landing aircraft without gravity (Hauser, Sastry, Meyer).

Normalised thrust ``v1`` [m/s^2] along the body's vertical axis and rolling
acceleration ``v2`` [rad/s^2], with coupling ``eps`` [m] of the rolling moment
into lateral force::

    x'' = -v1 sin th + eps v2 cos th,   y'' = v1 cos th + eps v2 sin th,   th'' = v2

The centre of oscillation ``(xc, yc) = (x - eps sin th, y + eps cos th)`` gives
the chained coordinates (valid for ``abs(th) < pi/2``)::

    xi1 = yc,   xi2 = -tan th,   xi3 = xc
    u1 = (v1 - eps th'^2) cos th,   u2 = -(v2 + 2 tan(th) th'^2) / cos(th)^2
    back: v1 = u1 / cos th + eps th'^2,   v2 = -cos(th)^2 u2 - 2 tan(th) th'^2

With gravity the form breaks (``xi3'' = xi2 (xi1'' + g)``), so it is left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, finite_float, positive_float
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

__all__ = ["PVTOL"]


@dataclass(frozen=True)
class PVTOL(SecondOrderBase):
    """A planar VTOL aircraft in zero gravity.

    Parameters
    ----------
    eps : float, default 0.3
        Coupling between rolling moment and lateral acceleration in m (any finite
        value; 0 means no coupling).
    span : float, default 0.8
        Wing span in m (drawing only), positive.
    """

    eps: float = 0.3
    span: float = 0.8

    kind: ClassVar[str] = "pvtol"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "th", "x'", "y'", "th'")
    input_names: ClassVar[tuple[str, str]] = ("v1", "v2")
    chart_sign: ClassVar[float] = -1.0  # xi2 = chart_sign * tan(th)
    heading_index: ClassVar[int] = 1
    input_units: ClassVar[tuple[str, str]] = ("m/s^2", "rad/s^2")

    def __post_init__(self) -> None:
        object.__setattr__(self, "eps", finite_float(self.eps, "PVTOL.eps"))
        object.__setattr__(self, "span", positive_float(self.span, "PVTOL.span"))

    @property
    def size(self) -> float:
        """Wing span in m."""
        return self.span

    def dynamics(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """``dq/dt`` of the gravity-free PVTOL; shape ``(..., 6)``."""
        q = np.asarray(q, dtype=np.float64)
        f = np.asarray(f, dtype=np.float64)
        th = q[..., 2]
        v1, v2 = f[..., 0], f[..., 1]
        c, s = np.cos(th), np.sin(th)
        out = np.empty(np.broadcast_shapes(q.shape, (*f.shape[:-1], 6)))
        out[..., :3] = q[..., 3:]
        out[..., 3] = -v1 * s + self.eps * v2 * c
        out[..., 4] = v1 * c + self.eps * v2 * s
        out[..., 5] = v2
        return out

    def to_chained(self, q: ArrayLike) -> FloatArray:
        """Centre of oscillation (swapped), ``-tan th`` and rates; ``ChartError`` off the chart."""
        return self._to_chained(check_physical(q, "q"))

    def _to_chained(self, q: np.ndarray) -> np.ndarray:
        # No validation, complex-safe (tests differentiate it by complex step).
        th, th_d = q[..., 2], q[..., 5]
        c, s = np.cos(th), np.sin(th)
        e = self.eps
        z = np.empty(q.shape, dtype=np.result_type(q, np.float64))
        z[..., 0] = q[..., 1] + e * c
        z[..., 1] = -np.tan(th)
        z[..., 2] = q[..., 0] - e * s
        z[..., 3] = q[..., 4] - e * s * th_d
        z[..., 4] = -th_d / c**2
        z[..., 5] = q[..., 3] - e * c * th_d
        return z

    def from_chained(self, z: ArrayLike) -> FloatArray:
        """Pose and rates from the centre of oscillation and ``xi2 = -tan th``."""
        z = check_chained(z, "z")
        th = -np.arctan(z[..., 1])
        th_d = -z[..., 4] / (1.0 + z[..., 1] ** 2)
        c, s = np.cos(th), np.sin(th)
        e = self.eps
        q = np.empty(z.shape)
        q[..., 0] = z[..., 2] + e * s
        q[..., 1] = z[..., 0] - e * c
        q[..., 2] = th
        q[..., 3] = z[..., 5] + e * c * th_d
        q[..., 4] = z[..., 3] + e * s * th_d
        q[..., 5] = th_d
        return q

    def _chained_accelerations(self, q: FloatArray, acc: FloatArray) -> FloatArray:
        # the exact tangent map (see SecondOrderBase.chained_accelerations)
        e = self.eps
        th, th_d = q[..., 2], q[..., 5]
        c, s = np.cos(th), np.sin(th)
        out = np.empty((*np.broadcast_shapes(q.shape[:-1], acc.shape[:-1]), 3))
        out[..., 0] = acc[..., 1] - e * s * acc[..., 2] - e * c * th_d**2
        out[..., 1] = -tan_acceleration(th, th_d, acc[..., 2])
        out[..., 2] = acc[..., 0] - e * c * acc[..., 2] + e * s * th_d**2
        return out

    def inputs_from_chained(self, z: ArrayLike, u: ArrayLike) -> FloatArray:
        """``v1 = u1 / cos th + eps th'^2``, ``v2 = -cos^2(th) u2 - 2 tan(th) th'^2``."""
        q = self.from_chained(z)
        u = check_inputs(u, "u")
        th, th_d = q[..., 2], q[..., 5]
        f = np.empty((*np.broadcast_shapes(q.shape[:-1], u.shape[:-1]), 2))
        f[..., 0] = u[..., 0] / np.cos(th) + self.eps * th_d**2
        f[..., 1] = angle_acceleration(th, th_d, -u[..., 1])
        return f

    def trace_point(self, q: ArrayLike) -> FloatArray:
        """Centre of mass ``(x, y)`` in m, shape ``(..., 2)``."""
        q = np.asarray(q, dtype=np.float64)
        return q[..., :2].copy()

    def sketch(self, q: ArrayLike) -> Sketch:
        """Wing and fuselage; thrust along the body's vertical axis, rolling about the centre."""
        q = np.asarray(q, dtype=np.float64).reshape(6)
        centre = q[:2]
        th = float(q[2])
        rot = rotation(th)
        half = 0.5 * self.span
        t = 0.04 * self.span
        wing = np.array([[-half, -t], [half, -t], [half, t], [-half, t]])
        body = np.array([[-2 * t, -2 * t], [2 * t, -2 * t], [0.0, 4 * t]])
        up = rot[:, 1]
        oscillation = centre + self.eps * up
        return Sketch(
            bodies=(wing @ rot.T + centre, body @ rot.T + centre),
            lines=(),
            glyphs=(Glyph(0, centre, up), Glyph(1, centre, up, rotary=True)),
            points=np.array([centre, oscillation]),
        )
