"""The true plant of a closed-loop run: model errors, disturbances, measurement noise.

:class:`Perturbation` describes what differs from the model the plan and the
controller were made with; :class:`Plant` applies it to a reference's system:

* a vehicle is simulated on its own physical model (``vehicle.dynamics``) with
  its parameters scaled (``parameters={"mass": 1.2}`` replaces the field by
  ``1.2 * mass`` through :func:`dataclasses.replace`);
* a plain plan is simulated on its chained form.

Disturbances are generalised forces ``w`` on the pose coordinates: for the
second-order vehicles ``(x, y, th)`` (hovercraft: world-frame forces in N and a
yaw torque in N m, divided by the true mass and inertia; PPR arm: forces on the
two prismatic joints in N and a torque on the passive joint in N m, through the
true mass matrix ``M(q)``; PVTOL: accelerations in m/s^2 and rad/s^2, its inputs
being normalised), for the first-order vehicles velocities added to ``q'``
(m/s, rad/s: wheel slip), for a plain plan terms added to ``xi_j^(k)``. A
constant part ``force`` and a random part (``force_std``: independent normal
components, constant over ``force_interval`` s) act until ``force_until``
(``"plan"``: the end of the first plan; ``"always"``; or a time in s).

``input_gain`` scales the applied inputs (an actuator calibration error) and
``measurement_noise`` adds independent normal noise (standard deviation per
state component) to every measurement of a sampled controller.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, finite_float, positive_float
from ..vehicles import PVTOL, Hovercraft
from ..vehicles._base import Vehicle
from .reference import Reference

__all__ = ["FORCE_WINDOWS", "Perturbation", "Plant", "force_names"]

#: Named ends of the disturbance window.
FORCE_WINDOWS = ("plan", "always")


def _nonnegative(value: Any, name: str) -> float | FloatArray:
    arr = as_float_array(value, name)
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a number or a 1-D array, got shape {arr.shape}")
    if (arr < 0.0).any():
        raise ValueError(f"{name} must be >= 0 (a standard deviation), got {arr.tolist()}")
    if arr.ndim == 0:
        return float(arr)
    out = np.array(arr)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Perturbation:
    """What the true plant does differently from the plan's model.

    Parameters
    ----------
    parameters : mapping of str to float, optional
        Relative factors of vehicle parameters, e.g. ``{"mass": 1.2, "inertia": 1.2}``
        (positive; names are the vehicle dataclass's fields).
    input_gain : float or (float, float), default 1
        Applied input = ``input_gain * commanded`` (positive factors).
    force : array_like, optional
        Constant generalised force on the pose coordinates (see the module
        docstring for units and length).
    force_std : float or array_like, default 0
        Standard deviation of the random generalised force, ``>= 0``.
    force_interval : float, default 0.1
        Time (s) over which each random force value is held.
    force_until : {"plan", "always"} or float, default "plan"
        End of the disturbance window.
    measurement_noise : float or array_like, default 0
        Standard deviation of the noise on each measured state component, ``>= 0``;
        needs a sampled controller (``sample_time``).
    initial_error : array_like, optional
        Added to the true initial state (plant coordinates).
    """

    parameters: Mapping[str, float] = field(default_factory=dict)
    input_gain: Any = 1.0
    force: Any = None
    force_std: Any = 0.0
    force_interval: float = 0.1
    force_until: Any = "plan"
    measurement_noise: Any = 0.0
    initial_error: Any = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.parameters, Mapping):
            raise TypeError(
                "parameters must be a mapping of parameter names to relative factors, e.g. "
                f"{{'mass': 1.2}}, got {type(self.parameters).__name__}"
            )
        set_(
            self,
            "parameters",
            {
                str(k): positive_float(v, f"parameters[{k!r}]")
                for k, v in dict(self.parameters).items()
            },
        )
        gain = self.input_gain
        if isinstance(gain, (int, float, np.integer, np.floating)) and not isinstance(gain, bool):
            gain = (gain, gain)
        if isinstance(gain, (str, bytes)) or len(gain) != 2:
            raise ValueError(f"input_gain must be a number or a pair, got {self.input_gain!r}")
        set_(self, "input_gain", tuple(positive_float(g, "input_gain") for g in gain))
        if self.force is not None:
            force = as_float_array(self.force, "force")
            if force.ndim != 1:
                raise ValueError(f"force must be a 1-D array, got shape {force.shape}")
            set_(self, "force", tuple(float(v) for v in force))
        set_(self, "force_std", _nonnegative(self.force_std, "force_std"))
        set_(self, "force_interval", positive_float(self.force_interval, "force_interval"))
        until = self.force_until
        if isinstance(until, str):
            if until not in FORCE_WINDOWS:
                raise ValueError(
                    f"force_until must be 'plan', 'always' or a time in s, got {until!r}"
                )
        else:
            set_(self, "force_until", finite_float(until, "force_until"))
        set_(self, "measurement_noise", _nonnegative(self.measurement_noise, "measurement_noise"))
        if self.initial_error is not None:
            err = as_float_array(self.initial_error, "initial_error")
            if err.ndim != 1:
                raise ValueError(f"initial_error must be a 1-D array, got shape {err.shape}")
            set_(self, "initial_error", tuple(float(v) for v in err))

    @property
    def has_noise(self) -> bool:
        """Whether any measurement noise is set."""
        return bool(np.any(np.asarray(self.measurement_noise) > 0.0))

    @property
    def has_random_force(self) -> bool:
        """Whether a random force is set."""
        return bool(np.any(np.asarray(self.force_std) > 0.0))


def force_names(reference: Reference) -> tuple[str, ...]:
    """Names of the generalised-force components of a reference's plant."""
    vehicle = reference.vehicle
    if vehicle is None:
        return tuple(f"xi{j + 1}" for j in range(reference.model.length))
    if vehicle.model.order == 1:
        return tuple(vehicle.state_names)
    return tuple(vehicle.state_names[:3])


def _vector(value: Any, n: int, name: str, what: str) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} entries ({what}), got {arr.shape[0]}")
    return np.array(arr)


@dataclass(frozen=True, eq=False)
class Plant:
    """The true system of a run: the reference's model with a perturbation applied.

    Parameters
    ----------
    reference : Reference
        The first plan (its vehicle, if any, is the nominal model).
    perturbation : Perturbation
    """

    reference: Reference
    perturbation: Perturbation
    true_vehicle: Vehicle | None = field(init=False)
    force: FloatArray = field(init=False)
    force_std: FloatArray = field(init=False)
    noise: FloatArray = field(init=False)
    force_end: float = field(init=False)
    gain: FloatArray = field(init=False)

    def __post_init__(self) -> None:
        ref, pert = self.reference, self.perturbation
        set_ = object.__setattr__
        set_(self, "true_vehicle", self._true_vehicle())
        names = force_names(ref)
        what = ", ".join(names)
        n_force = len(names)
        force = np.zeros(n_force) if pert.force is None else np.asarray(pert.force)
        set_(self, "force", _vector(force, n_force, "force", what))
        set_(self, "force_std", _vector(pert.force_std, n_force, "force_std", what))
        n = self.n_states
        set_(self, "noise", _vector(pert.measurement_noise, n, "measurement_noise", "states"))
        until = pert.force_until
        end = ref.t_end if until == "plan" else (math.inf if until == "always" else until)
        set_(self, "force_end", float(end))
        set_(self, "gain", np.array(pert.input_gain))
        vehicle = ref.vehicle
        if (np.any(self.force) or np.any(self.force_std)) and vehicle and vehicle.model.order >= 2:
            self._generalised_mass(np.asarray(self.initial_state()))  # fails early if unknown

    def _true_vehicle(self) -> Vehicle | None:
        vehicle = self.reference.vehicle
        factors = self.perturbation.parameters
        if vehicle is None:
            if factors:
                raise ValueError(
                    "parameters: a plan without a vehicle has no physical parameters; track a "
                    "VehicleTrajectory (plan_vehicle) or use input_gain for an actuator error"
                )
            return None
        fields = {f.name for f in dataclasses.fields(vehicle)}  # type: ignore[arg-type]
        unknown = sorted(set(factors) - fields)
        if unknown:
            raise ValueError(
                f"parameters: the {vehicle.kind} has no parameter(s) {', '.join(unknown)}; its "
                f"parameters are {', '.join(sorted(fields))}"
            )
        changes = {k: v * float(getattr(vehicle, k)) for k, v in factors.items()}
        return dataclasses.replace(vehicle, **changes)  # type: ignore[type-var]

    # ------------------------------------------------------------------ shape
    @property
    def n_states(self) -> int:
        """Number of plant states (physical for a vehicle, chained otherwise)."""
        vehicle = self.reference.vehicle
        return self.reference.model.n_states if vehicle is None else len(vehicle.state_names)

    def initial_state(self) -> FloatArray:
        """True initial state: the reference's start plus ``initial_error``."""
        ref = self.reference
        z0 = np.array(ref.plan.start)
        x0 = z0 if ref.vehicle is None else ref.vehicle.from_chained(z0)
        err = self.perturbation.initial_error
        if err is not None:
            if len(err) != x0.shape[0]:
                raise ValueError(
                    f"initial_error must have {x0.shape[0]} entries (the plant's states), got "
                    f"{len(err)}"
                )
            x0 = x0 + np.asarray(err)
        return np.asarray(x0, dtype=np.float64)

    def to_plant(self, z: ArrayLike) -> FloatArray:
        """Plant state of chained states ``z`` through the *nominal* map."""
        vehicle = self.reference.vehicle
        return np.asarray(z, dtype=np.float64) if vehicle is None else vehicle.from_chained(z)

    # --------------------------------------------------------------- dynamics
    def rhs(self, x: FloatArray, f: FloatArray, w: FloatArray | None) -> FloatArray:
        """``dx/dt`` of the true plant under commanded input ``f`` and force ``w`` (or None)."""
        applied = self.gain * f
        vehicle = self.true_vehicle
        if vehicle is None:
            model = self.reference.model
            dx = model.rhs(x, applied)
            if w is not None:
                dx[..., model.n_states - model.length :] += w
            return dx
        dx = vehicle.dynamics(x, applied)
        if w is not None:
            if vehicle.model.order == 1:
                dx = dx + w
            else:
                dx[..., 3:] += self._generalised_acceleration(x, w)
        return dx

    def _generalised_mass(self, x: FloatArray) -> FloatArray:
        vehicle = self.true_vehicle
        mass_matrix = getattr(vehicle, "mass_matrix", None)
        if callable(mass_matrix):
            return np.asarray(mass_matrix(x), dtype=np.float64)
        if isinstance(vehicle, Hovercraft):
            return np.diag([vehicle.mass, vehicle.mass, vehicle.inertia])
        if isinstance(vehicle, PVTOL):
            return np.eye(3)  # normalised inputs: the disturbance is an acceleration
        kind = getattr(vehicle, "kind", type(vehicle).__name__)
        raise TypeError(
            f"force: a force disturbance on the {kind} needs its generalised mass; give the "
            "vehicle a mass_matrix(q) method (shape (..., 3, 3) for (x, y, th))"
        )

    def _generalised_acceleration(self, x: FloatArray, w: FloatArray) -> FloatArray:
        mass = self._generalised_mass(x)
        return np.asarray(np.linalg.solve(mass, w[..., None])[..., 0], dtype=np.float64)

    def force_at(self, t: float, random_part: FloatArray | None) -> FloatArray | None:
        """Generalised force acting at ``t`` (None when none acts)."""
        if t >= self.force_end:
            return None
        w = self.force if random_part is None else self.force + random_part
        return w if np.any(w) else None
