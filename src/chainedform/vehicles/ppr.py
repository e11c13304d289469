"""Planar PPR manipulator with a passive last joint, in a horizontal plane.

Two actuated prismatic joints ``x``, ``y`` [m] (forces ``F1``, ``F2`` [N]) carry a
passive revolute joint ``th`` [rad]. Link 1 (mass ``m1``) moves along ``x``;
link 2 (``m2``) along ``x`` and ``y``; link 3 (``m3``, inertia ``I3`` about its
centre of mass, at distance ``d`` from the passive joint) turns freely. With
``q = (x, y, th)`` the Lagrangian model is ``M(q) q'' + c(q, q') = (F1, F2, 0)``::

    M = [[m1+m2+m3, 0, -m3 d sin th], [0, m2+m3, m3 d cos th],
         [-m3 d sin th, m3 d cos th, I3 + m3 d^2]]
    c = (-m3 d cos(th) th'^2, -m3 d sin(th) th'^2, 0)

The passive row reads ``K th'' = sin(th) x'' - cos(th) y''`` with
``K = (I3 + m3 d^2) / (m3 d)``, the distance from the joint to the centre of
percussion of link 3. Chained coordinates (valid for ``abs(th) < pi/2``)::

    xi1 = x + K cos th,   xi2 = tan th,   xi3 = y + K sin th
    u1 = x'' - K sin(th) th'' - K cos(th) th'^2,   u2 = (tan th)''

so ``(xi1, xi3)`` is the centre of percussion. In a ``u2 = 0`` phase the link
translates along its own axis; in a ``u1 = 0`` phase it turns about the centre
of percussion, which stays still.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, finite_float, nonzero_float, positive_float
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

__all__ = ["PPRArm"]

_ROD = 0.5  # default link-3 length in m: a uniform rod


@dataclass(frozen=True)
class PPRArm(SecondOrderBase):
    """A PPR manipulator whose revolute joint is passive.

    The defaults are a uniform rod of length ``L = 0.5`` m and mass 1 kg as link 3
    (``I3 = m3 L^2 / 12``, ``d = L / 2``, hence ``K = 2 L / 3``) on prismatic
    carriages of 2 kg and 1.5 kg.

    Parameters
    ----------
    m1, m2, m3 : float
        Link masses in kg, positive (``m1`` moves along x only; ``m2`` along x and y).
    inertia3 : float
        Moment of inertia ``I3`` of link 3 about its centre of mass in kg m^2, ``>= 0``.
    d : float
        Distance in m from the passive joint to link 3's centre of mass, non-zero.
    length : float
        Length of link 3 in m (drawing only), positive.
    """

    m1: float = 2.0
    m2: float = 1.5
    m3: float = 1.0
    inertia3: float = 1.0 * _ROD**2 / 12.0
    d: float = 0.5 * _ROD
    length: float = _ROD

    kind: ClassVar[str] = "ppr"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "th", "x'", "y'", "th'")
    input_names: ClassVar[tuple[str, str]] = ("F1", "F2")
    chart_sign: ClassVar[float] = 1.0  # xi2 = chart_sign * tan(th)
    heading_index: ClassVar[int] = 1
    input_units: ClassVar[tuple[str, str]] = ("N", "N")

    def __post_init__(self) -> None:
        for name in ("m1", "m2", "m3", "length"):
            object.__setattr__(self, name, positive_float(getattr(self, name), f"PPRArm.{name}"))
        inertia = finite_float(self.inertia3, "PPRArm.inertia3")
        if inertia < 0.0:
            raise ValueError(f"PPRArm.inertia3 must be >= 0 kg m^2, got {inertia!r}")
        object.__setattr__(self, "inertia3", inertia)
        try:
            object.__setattr__(self, "d", nonzero_float(self.d, "PPRArm.d"))
        except ValueError:
            raise ValueError(
                "PPRArm.d must be non-zero: with the centre of mass on the passive joint the "
                "link cannot be steered (no chained form); give its distance from the joint in m"
            ) from None

    @classmethod
    def uniform_rod(
        cls, length: float = _ROD, mass: float = 1.0, *, m1: float = 2.0, m2: float = 1.5
    ) -> PPRArm:
        """An arm whose link 3 is a uniform rod of ``length`` [m] and ``mass`` [kg]."""
        length = positive_float(length, "length")
        mass = positive_float(mass, "mass")
        return cls(m1, m2, mass, mass * length**2 / 12.0, 0.5 * length, length)

    @property
    def percussion_distance(self) -> float:
        """``K = (I3 + m3 d^2) / (m3 d)`` in m: joint to centre of percussion."""
        return (self.inertia3 + self.m3 * self.d**2) / (self.m3 * self.d)

    @property
    def size(self) -> float:
        """Length of link 3 in m."""
        return self.length

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """``M(q)``, shape ``(..., 3, 3)``."""
        th = np.asarray(q, dtype=np.float64)[..., 2]
        md = self.m3 * self.d
        m = np.zeros((*th.shape, 3, 3))
        m[..., 0, 0] = self.m1 + self.m2 + self.m3
        m[..., 1, 1] = self.m2 + self.m3
        m[..., 2, 2] = self.inertia3 + self.m3 * self.d**2
        m[..., 0, 2] = m[..., 2, 0] = -md * np.sin(th)
        m[..., 1, 2] = m[..., 2, 1] = md * np.cos(th)
        return m

    def bias_forces(self, q: ArrayLike) -> FloatArray:
        """Centripetal terms ``c(q, q')``, shape ``(..., 3)``."""
        q = np.asarray(q, dtype=np.float64)
        th, w2 = q[..., 2], q[..., 5] ** 2
        md = self.m3 * self.d
        return np.stack([-md * np.cos(th) * w2, -md * np.sin(th) * w2, np.zeros_like(th)], -1)

    def dynamics(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """``dq/dt`` with ``q'' = M(q)^-1 ((F1, F2, 0) - c(q, q'))``; shape ``(..., 6)``."""
        q = np.asarray(q, dtype=np.float64)
        f = np.asarray(f, dtype=np.float64)
        lead = np.broadcast_shapes(q.shape[:-1], f.shape[:-1])
        q = np.broadcast_to(q, (*lead, 6))
        gen = np.zeros((*lead, 3))
        gen[..., :2] = f
        acc = np.linalg.solve(self.mass_matrix(q), (gen - self.bias_forces(q))[..., None])
        return np.concatenate([q[..., 3:], acc[..., 0]], axis=-1)

    def to_chained(self, q: ArrayLike) -> FloatArray:
        """Centre of percussion, ``tan th`` and rates; ``ChartError`` if ``abs(th) >= pi/2``."""
        return self._to_chained(check_physical(q, "q"))

    def _to_chained(self, q: np.ndarray) -> np.ndarray:
        # No validation, complex-safe (tests differentiate it by complex step).
        k = self.percussion_distance
        th, th_d = q[..., 2], q[..., 5]
        c, s = np.cos(th), np.sin(th)
        z = np.empty(q.shape, dtype=np.result_type(q, np.float64))
        z[..., 0] = q[..., 0] + k * c
        z[..., 1] = np.tan(th)
        z[..., 2] = q[..., 1] + k * s
        z[..., 3] = q[..., 3] - k * s * th_d
        z[..., 4] = th_d / c**2
        z[..., 5] = q[..., 4] + k * c * th_d
        return z

    def from_chained(self, z: ArrayLike) -> FloatArray:
        """Joint positions and rates from the centre of percussion and ``xi2 = tan th``."""
        z = check_chained(z, "z")
        k = self.percussion_distance
        th = np.arctan(z[..., 1])
        th_d = z[..., 4] / (1.0 + z[..., 1] ** 2)
        c, s = np.cos(th), np.sin(th)
        q = np.empty(z.shape)
        q[..., 0] = z[..., 0] - k * c
        q[..., 1] = z[..., 2] - k * s
        q[..., 2] = th
        q[..., 3] = z[..., 3] + k * s * th_d
        q[..., 4] = z[..., 5] - k * c * th_d
        q[..., 5] = th_d
        return q

    def _chained_accelerations(self, q: FloatArray, acc: FloatArray) -> FloatArray:
        # the exact tangent map (see SecondOrderBase.chained_accelerations)
        k = self.percussion_distance
        th, th_d = q[..., 2], q[..., 5]
        c, s = np.cos(th), np.sin(th)
        out = np.empty((*np.broadcast_shapes(q.shape[:-1], acc.shape[:-1]), 3))
        out[..., 0] = acc[..., 0] - k * s * acc[..., 2] - k * c * th_d**2
        out[..., 1] = tan_acceleration(th, th_d, acc[..., 2])
        out[..., 2] = acc[..., 1] + k * c * acc[..., 2] - k * s * th_d**2
        return out

    def inputs_from_chained(self, z: ArrayLike, u: ArrayLike) -> FloatArray:
        """Joint forces ``(F1, F2)`` realising ``u``: accelerations, then rows 1-2 of the model."""
        q = self.from_chained(z)
        u = check_inputs(u, "u")
        k = self.percussion_distance
        th, th_d = q[..., 2], q[..., 5]
        c, s = np.cos(th), np.sin(th)
        th_dd = angle_acceleration(th, th_d, u[..., 1])
        x_dd = u[..., 0] + k * s * th_dd + k * c * th_d**2
        y_dd = np.tan(th) * u[..., 0] - k * c * th_dd + k * s * th_d**2
        md = self.m3 * self.d
        f = np.empty((*np.broadcast_shapes(q.shape[:-1], u.shape[:-1]), 2))
        f[..., 0] = (self.m1 + self.m2 + self.m3) * x_dd - md * (s * th_dd + c * th_d**2)
        f[..., 1] = (self.m2 + self.m3) * y_dd + md * (c * th_dd - s * th_d**2)
        return f

    def trace_point(self, q: ArrayLike) -> FloatArray:
        """Centre of percussion of link 3 (the chained ``(xi1, xi3)``), shape ``(..., 2)``."""
        q = np.asarray(q, dtype=np.float64)
        k = self.percussion_distance
        return np.stack([q[..., 0] + k * np.cos(q[..., 2]), q[..., 1] + k * np.sin(q[..., 2])], -1)

    def sketch(self, q: ArrayLike) -> Sketch:
        """Column of the x carriage, the y carriage, link 3, its centre of mass and percussion."""
        q = np.asarray(q, dtype=np.float64).reshape(6)
        x, y, th = (float(v) for v in q[:3])
        rot = rotation(th)
        size = self.length
        column = np.array([[x, y - 0.8 * size], [x, y + 0.8 * size]])
        h = 0.08 * size
        carriage = np.array([[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]])
        foot = np.array(
            [
                [x - 2 * h, y - 0.8 * size - h],
                [x + 2 * h, y - 0.8 * size - h],
                [x + 2 * h, y - 0.8 * size],
                [x - 2 * h, y - 0.8 * size],
            ]
        )
        w = 0.03 * size
        rod = np.array([[0.0, -w], [size, -w], [size, w], [0.0, w]]) @ rot.T + [x, y]
        axis = rot[:, 0]
        points = np.array([[x, y] + self.d * axis, [x, y] + self.percussion_distance * axis])
        glyphs = (
            Glyph(0, np.array([x, y - 0.8 * size - 0.5 * h]), np.array([1.0, 0.0])),
            Glyph(1, np.array([x, y]), np.array([0.0, 1.0])),
        )
        return Sketch(
            bodies=(foot, carriage, rod),
            lines=(column,),
            glyphs=glyphs,
            points=points,
        )
