"""Kinematic unicycle (differential-drive robot) in the first-order chained form.

Pose ``q = (x, y, th)`` (m, m, rad) of the wheel-axle midpoint; inputs ``f = (v, w)``,
forward speed [m/s] and turn rate [rad/s]::

    x' = v cos th,   y' = v sin th,   th' = w

Chained coordinates and inputs of ``ChainedForm(order=1, length=3)`` (valid for
``abs(th) < pi/2``)::

    xi1 = x,  xi2 = tan th,  xi3 = y
    u1 = v cos th,   u2 = (tan th)' = w / cos(th)^2
    back: v = u1 / cos th,   w = cos(th)^2 u2

and indeed ``xi3' = v sin th = tan(th) v cos(th) = xi2 u1``. Every state is an
equilibrium (``u = 0`` stops the vehicle), so chained states are positions only.

This module also holds the small validators shared with :mod:`.car` (first-order
vehicles: the physical state is the pose itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, positive_float
from ..errors import ChartError
from ..model import ChainedForm
from ._base import Glyph, Sketch, params_of, rotation

__all__ = ["Unicycle"]

_UNICYCLE_MODEL = ChainedForm(order=1, length=3)


def _check_last(arr: FloatArray, n: int, name: str, layout: str) -> FloatArray:
    """``arr`` itself if its last axis has length ``n``, else ``ValueError`` naming ``layout``."""
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ValueError(f"{name} must have shape (..., {n}) = {layout}, got shape {arr.shape}")
    return arr


def _check_heading(th: FloatArray, name: str) -> None:
    """``ChartError`` naming ``name`` if some heading ``abs(th) >= pi/2`` (rad)."""
    bad = np.abs(th) >= 0.5 * math.pi
    if np.any(bad):
        worst = float(th[bad].reshape(-1)[0])
        raise ChartError(
            f"{name}: heading th = {worst:.6g} rad ({math.degrees(worst):.4g} deg) is outside the "
            "chart abs(th) < 90 deg where the chained form exists (xi = tan th); rotate the "
            "world frame so that the vehicle's headings stay within +-90 deg of its x axis"
        )


def _check_inputs(f: ArrayLike, name: str) -> FloatArray:
    return _check_last(as_float_array(f, name), 2, name, "two inputs")


@dataclass(frozen=True)
class Unicycle:
    """A kinematic unicycle: forward speed and turn rate, no side slip.

    Defaults describe a small differential-drive robot (drawing only: the
    kinematics have no parameters).

    Parameters
    ----------
    radius : float, default 0.2
        Body radius in m (drawing and arrow scale only), positive.
    """

    radius: float = 0.2

    kind: ClassVar[str] = "unicycle"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "th")
    state_units: ClassVar[tuple[str, ...]] = ("m", "m", "rad")
    input_names: ClassVar[tuple[str, str]] = ("v", "w")
    input_units: ClassVar[tuple[str, str]] = ("m/s", "rad/s")
    #: ``z[heading_index] = chart_sign * tan(th)``.
    chart_sign: ClassVar[float] = 1.0
    heading_index: ClassVar[int] = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", positive_float(self.radius, "Unicycle.radius"))

    @property
    def model(self) -> ChainedForm:
        """The chained form reached, ``ChainedForm(order=1, length=3)``."""
        return _UNICYCLE_MODEL

    @property
    def size(self) -> float:
        """Body diameter in m."""
        return 2.0 * self.radius

    def params(self) -> dict[str, float]:
        """Constructor parameters as a dict."""
        return params_of(self)

    # ------------------------------------------------------------ validation
    def check_state(self, q: ArrayLike, name: str = "q") -> FloatArray:
        """Physical states ``q``, finite, shape ``(..., 3)``, inside the chart.

        Raises
        ------
        ChartError
            If some heading has ``abs(th) >= pi/2``; the message names ``name``.
        ValueError, TypeError
            For another shape or non-finite / non-numeric entries.
        """
        arr = _check_last(as_float_array(q, name), 3, name, "(x, y, th)")
        _check_heading(arr[..., 2], name)
        return arr

    def in_chart(self, q: ArrayLike) -> np.ndarray:
        """Whether each pose ``q``, shape ``(..., 3)``, lies in the chart; bool, shape ``(...)``."""
        arr = np.asarray(q, dtype=np.float64)
        return np.asarray(np.abs(arr[..., 2]) < 0.5 * math.pi)

    # ---------------------------------------------------------------- maps
    def dynamics(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """``dq/dt = (v cos th, v sin th, w)``, shape ``(..., 3)`` (m/s, m/s, rad/s).

        Parameters
        ----------
        q : array_like, shape (..., 3)
            Poses ``(x, y, th)``; any heading is accepted (no chart here).
        f : array_like, shape (..., 2)
            Inputs ``(v, w)`` in m/s and rad/s; broadcast against ``q``.
        """
        q = np.asarray(q, dtype=np.float64)
        f = np.asarray(f, dtype=np.float64)
        th, v = q[..., 2], f[..., 0]
        out = np.empty((*np.broadcast_shapes(q.shape[:-1], f.shape[:-1]), 3))
        out[..., 0] = v * np.cos(th)
        out[..., 1] = v * np.sin(th)
        out[..., 2] = f[..., 1]
        return out

    def to_chained(self, q: ArrayLike) -> FloatArray:
        """``z = (x, tan th, y)``, shape ``(..., 3)``; ``ChartError`` if ``abs(th) >= pi/2``."""
        return self._to_chained(self.check_state(q, "q"))

    def _to_chained(self, q: np.ndarray) -> np.ndarray:
        # No validation, complex-safe (tests differentiate it by complex step).
        z = np.empty(q.shape, dtype=np.result_type(q, np.float64))
        z[..., 0] = q[..., 0]
        z[..., 1] = np.tan(q[..., 2])
        z[..., 2] = q[..., 1]
        return z

    def from_chained(self, z: ArrayLike) -> FloatArray:
        """``q = (xi1, xi3, atan xi2)``, shape ``(..., 3)``; defined for every ``z``."""
        z = _check_last(as_float_array(z, "z"), 3, "z", "(xi1, xi2, xi3)")
        q = np.empty(z.shape)
        q[..., 0] = z[..., 0]
        q[..., 1] = z[..., 2]
        q[..., 2] = np.arctan(z[..., 1])
        return q

    def chained_velocities(self, q: ArrayLike, q_dot: ArrayLike) -> FloatArray:
        """The tangent map: ``z' = (x', th' / cos^2 th, y')`` of poses moving at ``q_dot``.

        Parameters
        ----------
        q : array_like, shape (..., 3)
            Poses inside the chart.
        q_dot : array_like, shape (..., 3)
            ``(x', y', th')`` in m/s, m/s, rad/s.

        Returns
        -------
        ndarray, shape (..., 3)
        """
        q = self.check_state(q, "q")
        q_dot = _check_last(as_float_array(q_dot, "q_dot"), 3, "q_dot", "(x', y', th')")
        out = np.empty((*np.broadcast_shapes(q.shape[:-1], q_dot.shape[:-1]), 3))
        out[..., 0] = q_dot[..., 0]
        out[..., 1] = q_dot[..., 2] / np.cos(q[..., 2]) ** 2
        out[..., 2] = q_dot[..., 1]
        return out

    def inputs_to_chained(self, q: ArrayLike, f: ArrayLike) -> FloatArray:
        """``u = (v cos th, w / cos^2 th)``, shape ``(..., 2)``, for inputs ``f = (v, w)``."""
        q = self.check_state(q, "q")
        f = _check_inputs(f, "f")
        c = np.cos(q[..., 2])
        u = np.empty((*np.broadcast_shapes(q.shape[:-1], f.shape[:-1]), 2))
        u[..., 0] = f[..., 0] * c
        u[..., 1] = f[..., 1] / c**2
        return u

    def inputs_from_chained(self, z: ArrayLike, u: ArrayLike) -> FloatArray:
        """``f = (v, w) = (u1 / cos th, cos^2(th) u2)`` with ``1/cos th = sqrt(1 + xi2^2)``."""
        z = _check_last(as_float_array(z, "z"), 3, "z", "(xi1, xi2, xi3)")
        u = _check_inputs(u, "u")
        sec2 = 1.0 + z[..., 1] ** 2
        f = np.empty((*np.broadcast_shapes(z.shape[:-1], u.shape[:-1]), 2))
        f[..., 0] = u[..., 0] * np.sqrt(sec2)
        f[..., 1] = u[..., 1] / sec2
        return f

    # ------------------------------------------------------------- drawing
    def trace_point(self, q: ArrayLike) -> FloatArray:
        """Axle midpoint ``(x, y)`` in m, shape ``(..., 2)``."""
        q = np.asarray(q, dtype=np.float64)
        return q[..., :2].copy()

    def sketch(self, q: ArrayLike) -> Sketch:
        """Round body with a nose wedge (heading), two wheels; ``v`` ahead, ``w`` about the centre.

        Parameters
        ----------
        q : array_like, shape (3,)
            One pose ``(x, y, th)``.
        """
        q = np.asarray(q, dtype=np.float64).reshape(3)
        centre = q[:2]
        rot = rotation(float(q[2]))
        r = self.radius
        ang = np.linspace(0.0, 2.0 * math.pi, 33)[:-1]
        disc = r * np.column_stack([np.cos(ang), np.sin(ang)])
        nose = np.array([[r, 0.0], [0.2 * r, 0.45 * r], [0.2 * r, -0.45 * r]])
        wheel = np.array([[-0.45 * r, 0.0], [0.45 * r, 0.0]])
        axis = rot[:, 0]
        return Sketch(
            bodies=(disc @ rot.T + centre, nose @ rot.T + centre),
            lines=tuple(
                (wheel + np.array([0.0, s * 1.1 * r])) @ rot.T + centre for s in (-1.0, 1.0)
            ),
            glyphs=(Glyph(0, centre + r * axis, axis), Glyph(1, centre, axis, rotary=True)),
            points=centre.reshape(1, 2),
        )
