"""Controllers that follow a reference, and the designs that build them.

A controller maps a time and a measured plant state to the plant's input: for a
vehicle its physical inputs (N, N m, ...), for a plain plan the chained inputs.
Every controller is vectorised over times (``t`` of shape ``(m,)`` or a scalar,
states ``(m, n)`` or ``(n,)``) and clips its output to ``saturation``.

* :class:`OpenLoopController`: the planned input ``f_ref(t)``, whatever the state.
* :class:`TrackingController`: ``u = u_ref(t) - K(t) (z - z_ref(t))`` with the
  TV-LQR gain. In chained coordinates the measured vehicle state is mapped to
  ``z`` and the chained input back to physical inputs through the vehicle's exact
  maps (so on the nominal vehicle the closed loop is exactly the chained form
  under this law); in physical coordinates ``f = f_ref(t) - K(t) (q - q_ref(t))``.

A *design* (:class:`OpenLoop`, :class:`TVLQR`) holds the choices and builds the
controller of any reference (``design.build(reference)``), which the replanning
supervisor does for every new plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, positive_float
from ..problem import input_bounds
from .linearize import COORDINATES, check_coordinates, jacobians_unchecked, vehicle_jacobians
from .lqr import Gains, check_method, check_weight, tvlqr_gains
from .reference import Reference

__all__ = [
    "TVLQR",
    "Controller",
    "ControllerDesign",
    "OpenLoop",
    "OpenLoopController",
    "TrackingController",
]


@runtime_checkable
class Controller(Protocol):
    """A feedback law along a reference (see the module docstring)."""

    @property
    def reference(self) -> Reference:
        """The tracked reference."""
        ...

    def feedforward(self, t: ArrayLike, piece: int | None = None) -> FloatArray:
        """Planned plant input at global times ``t``: ``t.shape + (2,)``."""
        ...

    def inputs(self, t: ArrayLike, measured: ArrayLike, piece: int | None = None) -> FloatArray:
        """Saturated plant input for measured states ``(..., n)`` at times ``t``: ``(..., 2)``."""
        ...

    def saturate(self, value: FloatArray) -> FloatArray:
        """``value`` clipped to the saturation limits."""
        ...


@runtime_checkable
class ControllerDesign(Protocol):
    """Builds the controller of a reference."""

    def build(self, reference: Reference) -> Controller:
        """The controller tracking ``reference``."""
        ...


def _saturation(value: Any) -> tuple[float, float] | None:
    return None if value is None else input_bounds(value, "saturation")


def _clip(value: FloatArray, limits: tuple[float, float] | None) -> FloatArray:
    if limits is None:
        return value
    bound = np.asarray(limits)
    return np.clip(value, -bound, bound)


def _feedforward(reference: Reference, t: ArrayLike, piece: int | None) -> FloatArray:
    if reference.vehicle is None:
        return reference.chained(t, piece)[1]
    return reference.physical(t, piece)[1]


@dataclass(frozen=True, eq=False)
class OpenLoopController:
    """The planned input, ignoring the measurement.

    Parameters
    ----------
    reference : Reference
    saturation : (float, float), optional
        Largest ``abs`` of each plant input (vehicle units; chained for a plan).
    """

    reference: Reference
    saturation: tuple[float, float] | None = None

    def feedforward(self, t: ArrayLike, piece: int | None = None) -> FloatArray:
        """Planned plant input at global times ``t``, shape ``t.shape + (2,)``."""
        return _feedforward(self.reference, t, piece)

    def inputs(self, t: ArrayLike, measured: ArrayLike, piece: int | None = None) -> FloatArray:
        """The saturated planned input (the measurement is not used), ``t.shape + (2,)``."""
        return self.saturate(self.feedforward(t, piece))

    def saturate(self, value: FloatArray) -> FloatArray:
        """``value`` clipped to ``saturation``."""
        return _clip(value, self.saturation)


@dataclass(frozen=True, eq=False)
class TrackingController:
    """Time-varying LQR tracking: ``u = u_ref(t) - K(t) (x - x_ref(t))``, then saturation.

    Parameters
    ----------
    gains : Gains
        From :func:`~chainedform.tracking.tvlqr_gains` (fixes the reference and the
        coordinates).
    saturation : (float, float), optional
        Largest ``abs`` of each plant input.
    """

    gains: Gains
    saturation: tuple[float, float] | None = None

    @property
    def reference(self) -> Reference:
        """The tracked reference."""
        return self.gains.reference

    def feedforward(self, t: ArrayLike, piece: int | None = None) -> FloatArray:
        """Planned plant input at global times ``t``, shape ``t.shape + (2,)``."""
        return _feedforward(self.reference, t, piece)

    def inputs(self, t: ArrayLike, measured: ArrayLike, piece: int | None = None) -> FloatArray:
        """Saturated input for measured plant states ``(..., n)`` at global times ``t``.

        Raises
        ------
        ChartError
            If a measured vehicle state is outside the chart (chained coordinates).
        """
        ref, gains = self.reference, self.gains
        x = np.asarray(measured, dtype=np.float64)
        z_ref, u_ref = ref.chained(t, piece)
        vehicle = ref.vehicle
        p = gains.riccati(t, piece)
        if gains.coordinates == "chained":
            _, b = jacobians_unchecked(ref.model, z_ref, u_ref)
            z = x if vehicle is None else vehicle.to_chained(x)
            k = gains.R_inv @ np.swapaxes(b, -1, -2) @ p
            u = u_ref - (k @ (z - z_ref)[..., None])[..., 0]
            out = u if vehicle is None else vehicle.inputs_from_chained(z, u)
        else:
            assert vehicle is not None
            q_ref, f_ref = vehicle.from_chained(z_ref), vehicle.inputs_from_chained(z_ref, u_ref)
            _, b = vehicle_jacobians(vehicle, q_ref, f_ref)
            k = gains.R_inv @ np.swapaxes(b, -1, -2) @ p
            out = f_ref - (k @ (x - q_ref)[..., None])[..., 0]
        return self.saturate(out)

    def saturate(self, value: FloatArray) -> FloatArray:
        """``value`` clipped to ``saturation``."""
        return _clip(value, self.saturation)


@dataclass(frozen=True)
class OpenLoop:
    """Design of the open-loop controller (the plan's own inputs).

    Parameters
    ----------
    saturation : float or (float, float), optional
        Largest ``abs`` of each plant input.
    """

    saturation: Any = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "saturation", _saturation(self.saturation))

    @property
    def label(self) -> str:
        """Short name for tables."""
        return "open loop"

    def build(self, reference: Reference) -> OpenLoopController:
        """The open-loop controller of ``reference``."""
        return OpenLoopController(reference, self.saturation)


@dataclass(frozen=True, eq=False)
class TVLQR:
    """Design of the time-varying LQR tracking controller.

    Parameters
    ----------
    Q : float or array_like, shape (n,) or (n, n), default 1
        State weight (a number times the identity, a diagonal or a matrix),
        symmetric positive semidefinite.
    R : float or array_like, shape (2,) or (2, 2), default 1
        Input weight, symmetric positive definite.
    Qf : float or array_like, optional
        Terminal weight, symmetric positive semidefinite (default ``Q``).
    coordinates : {"chained", "physical"}
        Deviation coordinates (see :func:`~chainedform.tracking.tvlqr_gains`).
    saturation : float or (float, float), optional
        Largest ``abs`` of each plant input.
    rtol, atol : float
        Tolerances of the backward Riccati integration.
    method : str
        ``solve_ivp`` method of the Riccati integration.
    """

    Q: Any = 100.0
    R: Any = 1.0
    Qf: Any = None
    coordinates: str = "chained"
    saturation: Any = None
    rtol: float = 1e-5
    atol: float = 1e-7
    method: str = "RK45"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "Q", check_weight(self.Q, "Q", definite=False))
        set_(self, "R", check_weight(self.R, "R", definite=True))
        if self.Qf is not None:
            set_(self, "Qf", check_weight(self.Qf, "Qf", definite=False))
        if self.coordinates not in COORDINATES:
            raise ValueError(
                f"coordinates must be 'chained' or 'physical', got {self.coordinates!r}"
            )
        set_(self, "saturation", _saturation(self.saturation))
        set_(self, "rtol", positive_float(self.rtol, "rtol"))
        set_(self, "atol", positive_float(self.atol, "atol"))
        check_method(self.method)

    @property
    def label(self) -> str:
        """Short name for tables."""
        return "TV-LQR"

    def build(self, reference: Reference) -> TrackingController:
        """Solve the Riccati equation along ``reference`` and return the controller.

        Raises
        ------
        SolverError
            If the Riccati solve fails.
        """
        check_coordinates(self.coordinates, reference)
        gains = tvlqr_gains(
            reference,
            Q=self.Q,
            R=self.R,
            Qf=self.Qf,
            coordinates=self.coordinates,
            rtol=self.rtol,
            atol=self.atol,
            method=self.method,
        )
        return TrackingController(gains, self.saturation)
