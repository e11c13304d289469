"""Rear-axle kinematic car (front-wheel steering) in the first-order chained form.

State ``q = (x, y, th, phi)``: rear-axle midpoint (m), heading (rad) and steering
angle of the front wheels (rad, bicycle model); inputs ``f = (v, omega)``, the
rear-axle speed [m/s] and the steering rate [rad/s]. With wheelbase ``L`` [m]::

    x' = v cos th,   y' = v sin th,   th' = v tan(phi) / L,   phi' = omega

Chained coordinates of ``ChainedForm(order=1, length=4)`` (valid for
``abs(th) < pi/2`` and ``abs(phi) < pi/2``; this class also refuses
``abs(phi) >= max_steering``)::

    xi1 = x,   xi2 = tan(phi) / (L cos^3 th),   xi3 = tan th,   xi4 = y
    u1 = v cos th
    u2 = xi2' = omega / (L cos^3(th) cos^2(phi)) + 3 v sin(th) tan^2(phi) / (L^2 cos^4 th)
    back: v = u1 / cos th,
          omega = L cos^3(th) cos^2(phi) (u2 - 3 u1 xi2^2 xi3 / (1 + xi3^2))

Derivation of ``u2``: differentiate ``xi2`` with ``phi' = omega`` and
``(cos th)^-3' = 3 sin(th) th' / cos^4 th``, ``th' = v tan(phi) / L``. The inverse
uses ``v sin(th) tan^2(phi) / (L^2 cos^4 th) = u1 xi2^2 xi3 cos^2 th`` and
``cos^2 th = 1 / (1 + xi3^2)``. The chain closes since ``xi3' = th' / cos^2 th
= xi2 u1`` and ``xi4' = v sin th = xi3 u1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, finite_float, positive_float
from ..errors import ChartError
from ..model import ChainedForm
from ._base import Glyph, Sketch, params_of, rotation
from .unicycle import _check_heading, _check_inputs, _check_last

__all__ = ["KinematicCar"]

_CAR_MODEL = ChainedForm(order=1, length=4)
_Z_LAYOUT = "(xi1, xi2, xi3, xi4)"


@dataclass(frozen=True)
class KinematicCar:
    """A kinematic car: rear-axle speed and front-wheel steering rate, no slip.

    Defaults describe a mid-size passenger car.

    Parameters
    ----------
    wheelbase : float, default 2.5
        Distance ``L`` between the rear and the front axle in m, positive.
    max_steering : float, default 0.6
        Largest accepted ``abs(phi)`` in rad (0.6 rad is 34.4 deg, a typical
        passenger-car lock), strictly between 0 and ``pi/2``. States with
        ``abs(phi) >= max_steering`` raise :class:`~chainedform.errors.ChartError`.
    width : float, default 1.8
        Body width in m (drawing only), positive.
    """

    wheelbase: float = 2.5
    max_steering: float = 0.6
    width: float = 1.8

    kind: ClassVar[str] = "car"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "th", "phi")
    state_units: ClassVar[tuple[str, ...]] = ("m", "m", "rad", "rad")
    input_names: ClassVar[tuple[str, str]] = ("v", "omega")
    input_units: ClassVar[tuple[str, str]] = ("m/s", "rad/s")
    #: ``z[heading_index] = chart_sign * tan(th)``.
    chart_sign: ClassVar[float] = 1.0
    heading_index: ClassVar[int] = 2

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "wheelbase", positive_float(self.wheelbase, "KinematicCar.wheelbase")
        )
        limit = finite_float(self.max_steering, "KinematicCar.max_steering")
        if not 0.0 < limit < 0.5 * math.pi:
            raise ValueError(
                "KinematicCar.max_steering must lie strictly between 0 and pi/2 rad (90 deg), "
                f"got {limit!r} rad ({math.degrees(limit):.4g} deg); it is in radians"
            )
        object.__setattr__(self, "max_steering", limit)
        object.__setattr__(self, "width", positive_float(self.width, "KinematicCar.width"))

    @property
    def model(self) -> ChainedForm:
        """The chained form reached, ``ChainedForm(order=1, length=4)``."""
        return _CAR_MODEL

    @property
    def size(self) -> float:
        """Wheelbase in m."""
        return self.wheelbase

    def params(self) -> dict[str, float]:
        """Constructor parameters as a dict."""
        return params_of(self)

    # ------------------------------------------------------------ validation
    def check_state(self, q: ArrayLike, name: str = "q") -> FloatArray:
        """Physical states ``q``, finite, shape ``(..., 4)``, inside the chart.

        Raises
        ------
        ChartError
            If some heading has ``abs(th) >= pi/2`` or some steering angle has
            ``abs(phi) >= max_steering``; the message names ``name``.
        ValueError, TypeError
            For another shape or non-finite / non-numeric entries.
        """
        arr = _check_last(as_float_array(q, name), 4, name, "(x, y, th, phi)")
        _check_heading(arr[..., 2], name)
        phi = arr[..., 3]
        bad = np.abs(phi) >= self.max_steering
        if np.any(bad):
            worst = float(phi[bad].reshape(-1)[0])
            raise ChartError(
                f"{name}: steering angle phi = {worst:.6g} rad ({math.degrees(worst):.4g} deg) "
                f"is at or beyond the steering limit max_steering = {self.max_steering:.6g} rad "
                f"({math.degrees(self.max_steering):.4g} deg)"
            )
        return arr

    def in_chart(self, q: ArrayLike) -> np.ndarray:
        """Whether each state ``q`` of shape ``(..., 4)`` is accepted (bool, shape ``(...)``)."""
        arr = np.asarray(q, dtype=np.float64)
        return np.asarray(
            (np.abs(arr[..., 2]) < 0.5 * math.pi) & (np.abs(arr[..., 3]) < self.max_steering)
        )

    def steering_angle(self, z: ArrayLike) -> FloatArray:
        """``phi = atan(L xi2 / (1 + xi3^2)^(3/2))`` of chained states ``z``, shape ``(...)``."""
        z = _check_last(as_float_array(z, "z"), 4, "z", _Z_LAYOUT)
        return np.asarray(np.arctan(self.wheelbase * z[..., 1] / (1.0 + z[..., 2] ** 2) ** 1.5))

    # ---------------------------------------------------------------- maps
    def dynamics(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """``dq/dt = (v cos th, v sin th, v tan(phi) / L, omega)``, shape ``(..., 4)``.

        Parameters
        ----------
        q : array_like, shape (..., 4)
            States ``(x, y, th, phi)``; not checked against the chart.
        f : array_like, shape (..., 2)
            Inputs ``(v, omega)`` in m/s and rad/s; broadcast against ``q``.
        """
        q = np.asarray(q, dtype=np.float64)
        f = np.asarray(f, dtype=np.float64)
        th, phi, v = q[..., 2], q[..., 3], f[..., 0]
        out = np.empty((*np.broadcast_shapes(q.shape[:-1], f.shape[:-1]), 4))
        out[..., 0] = v * np.cos(th)
        out[..., 1] = v * np.sin(th)
        out[..., 2] = v * np.tan(phi) / self.wheelbase
        out[..., 3] = f[..., 1]
        return out

    def to_chained(self, q: ArrayLike) -> FloatArray:
        """``z = (x, tan(phi) / (L cos^3 th), tan th, y)``, shape ``(..., 4)``.

        Raises
        ------
        ChartError
            If ``abs(th) >= pi/2`` or ``abs(phi) >= max_steering``.
        """
        return self._to_chained(self.check_state(q, "q"))

    def _to_chained(self, q: np.ndarray) -> np.ndarray:
        # No validation, complex-safe (tests differentiate it by complex step).
        th = q[..., 2]
        z = np.empty(q.shape, dtype=np.result_type(q, np.float64))
        z[..., 0] = q[..., 0]
        z[..., 1] = np.tan(q[..., 3]) / (self.wheelbase * np.cos(th) ** 3)
        z[..., 2] = np.tan(th)
        z[..., 3] = q[..., 1]
        return z

    def from_chained(self, z: ArrayLike) -> FloatArray:
        """``q = (xi1, xi4, atan xi3, atan(L xi2 cos^3 th))``, shape ``(..., 4)``.

        Defined for every ``z`` (``abs(phi) < pi/2`` always); the steering limit
        is not checked here, see :meth:`check_state`.
        """
        z = _check_last(as_float_array(z, "z"), 4, "z", _Z_LAYOUT)
        q = np.empty(z.shape)
        q[..., 0] = z[..., 0]
        q[..., 1] = z[..., 3]
        q[..., 2] = np.arctan(z[..., 2])
        q[..., 3] = np.arctan(self.wheelbase * z[..., 1] / (1.0 + z[..., 2] ** 2) ** 1.5)
        return q

    def chained_velocities(self, q: ArrayLike, q_dot: ArrayLike) -> FloatArray:
        """The tangent map ``z' = J(q) q_dot`` of states moving at ``q_dot``.

        Parameters
        ----------
        q : array_like, shape (..., 4)
            States inside the chart.
        q_dot : array_like, shape (..., 4)
            ``(x', y', th', phi')`` in m/s, m/s, rad/s, rad/s.

        Returns
        -------
        ndarray, shape (..., 4)
            ``(x', phi' / (L cos^3 th cos^2 phi) + 3 tan(phi) sin(th) th' / (L cos^4 th),
            th' / cos^2 th, y')``.
        """
        q = self.check_state(q, "q")
        q_dot = _check_last(as_float_array(q_dot, "q_dot"), 4, "q_dot", "(x', y', th', phi')")
        th, phi = q[..., 2], q[..., 3]
        c, s, cp = np.cos(th), np.sin(th), np.cos(phi)
        length = self.wheelbase
        out = np.empty((*np.broadcast_shapes(q.shape[:-1], q_dot.shape[:-1]), 4))
        out[..., 0] = q_dot[..., 0]
        out[..., 1] = q_dot[..., 3] / (length * c**3 * cp**2) + 3.0 * np.tan(phi) * s * q_dot[
            ..., 2
        ] / (length * c**4)
        out[..., 2] = q_dot[..., 2] / c**2
        out[..., 3] = q_dot[..., 1]
        return out

    def inputs_to_chained(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """``u1 = v c``, ``u2 = omega / (L c^3 cos^2 phi) + 3 v sin(th) tan^2(phi) / (L^2 c^4)``.

        Parameters
        ----------
        q : array_like, shape (..., 4)
            States inside the chart (``c = cos th``).
        f : array_like, shape (..., 2)
            Inputs ``(v, omega)`` in m/s and rad/s.

        Returns
        -------
        ndarray, shape (..., 2)
        """
        q = self.check_state(q, "q")
        f = _check_inputs(f, "f")
        th, phi = q[..., 2], q[..., 3]
        v, omega = f[..., 0], f[..., 1]
        c, tp = np.cos(th), np.tan(phi)
        length = self.wheelbase
        u = np.empty((*np.broadcast_shapes(q.shape[:-1], f.shape[:-1]), 2))
        u[..., 0] = v * c
        u[..., 1] = omega * (1.0 + tp**2) / (length * c**3) + 3.0 * v * np.sin(th) * tp**2 / (
            length**2 * c**4
        )
        return u

    def inputs_from_chained(self, z: ArrayLike, u: ArrayLike) -> FloatArray:
        """``v = u1 / cos th``, ``omega = L cos^3(th) cos^2(phi) (u2 - 3 u1 xi2^2 xi3 cos^2 th)``.

        Parameters
        ----------
        z : array_like, shape (..., 4)
            Chained states.
        u : array_like, shape (..., 2)
            Chained inputs.

        Returns
        -------
        ndarray, shape (..., 2)
            ``(v, omega)`` in m/s and rad/s.
        """
        z = _check_last(as_float_array(z, "z"), 4, "z", _Z_LAYOUT)
        u = _check_inputs(u, "u")
        xi2, xi3 = z[..., 1], z[..., 2]
        sec2 = 1.0 + xi3**2  # 1 / cos^2 th
        cos3 = sec2**-1.5
        tan_phi = self.wheelbase * xi2 * cos3
        f = np.empty((*np.broadcast_shapes(z.shape[:-1], u.shape[:-1]), 2))
        f[..., 0] = u[..., 0] * np.sqrt(sec2)
        f[..., 1] = (
            self.wheelbase
            * cos3
            / (1.0 + tan_phi**2)
            * (u[..., 1] - 3.0 * u[..., 0] * xi2**2 * xi3 / sec2)
        )
        return f

    # ------------------------------------------------------------- drawing
    def trace_point(self, q: ArrayLike) -> FloatArray:
        """Rear-axle midpoint ``(x, y)`` in m, shape ``(..., 2)``."""
        q = np.asarray(q, dtype=np.float64)
        return q[..., :2].copy()

    def sketch(self, q: ArrayLike) -> Sketch:
        """Body, four wheels (the front pair turned by ``phi``) and both axles.

        ``v`` is drawn at the rear axle along the heading, ``omega`` about the
        front-axle midpoint.

        Parameters
        ----------
        q : array_like, shape (4,)
            One state ``(x, y, th, phi)``.
        """
        q = np.asarray(q, dtype=np.float64).reshape(4)
        rear = q[:2]
        th, phi = float(q[2]), float(q[3])
        rot = rotation(th)
        length, half_w = self.wheelbase, 0.5 * self.width
        hull = np.array(
            [
                [-0.3 * length, -half_w],
                [1.3 * length, -half_w],
                [1.3 * length, half_w],
                [-0.3 * length, half_w],
            ]
        )
        wl, ww = 0.13 * length, 0.07 * self.width  # half length and half width of a tyre
        tyre = np.array([[-wl, -ww], [wl, -ww], [wl, ww], [-wl, ww]])
        track = 0.8 * half_w
        front_tyre = tyre @ rotation(phi).T
        wheels = [tyre + np.array([0.0, s * track]) for s in (-1.0, 1.0)]
        wheels += [front_tyre + np.array([length, s * track]) for s in (-1.0, 1.0)]
        axles = [np.array([[x, -track], [x, track]]) for x in (0.0, length)]

        def world(p: FloatArray) -> FloatArray:
            return np.asarray(p @ rot.T + rear)

        front = world(np.array([length, 0.0]))
        return Sketch(
            bodies=(world(hull), *(world(w) for w in wheels)),
            lines=tuple(world(a) for a in axles),
            glyphs=(
                Glyph(0, rear, rot[:, 0]),
                Glyph(1, front, rotation(th + phi)[:, 0], rotary=True),
            ),
            points=rear.reshape(1, 2),
        )
