"""Linearisation along a trajectory: ``A(t) = df/dz``, ``B(t) = df/du``.

For the chained form of order ``k`` and length ``n`` (state ``z``, derivative-major,
``N = n k`` states) the right-hand side is linear in the state for fixed inputs
and bilinear overall, so the Jacobians are exact and sparse:

* ``A[i, i + n] = 1`` for ``i < N - n`` (each derivative is the next state);
* ``A[N - n + j, j - 1] = u1`` for ``j = 2..n-1`` (``xi_{j+1}^(k) = xi_j u1``, 0-based);
* ``B[N - n, 0] = 1``, ``B[N - n + 1, 1] = 1``, ``B[N - n + j, 0] = xi_j`` for ``j = 2..n-1``.

Along a plan they are evaluated at its exact closed-form state and input
(:func:`plan_jacobians`, vectorised over times). A vehicle's physical model
``q' = g(q, f)`` is linearised by central finite differences of
``vehicle.dynamics`` (:func:`vehicle_jacobians`), which every vehicle provides.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, positive_float
from ..model import ChainedForm
from ..plans import Plan
from ..vehicles import VehicleTrajectory
from ..vehicles._base import Vehicle
from .reference import Reference

__all__ = [
    "COORDINATES",
    "chained_jacobians",
    "finite_difference_jacobians",
    "plan_jacobians",
    "vehicle_jacobians",
]

#: Coordinates a vehicle can be linearised and controlled in.
COORDINATES = ("chained", "physical")

#: Default relative step of the central differences, ``eps ** (1/3)``.
FD_STEP = float(np.finfo(np.float64).eps ** (1.0 / 3.0))


def chained_jacobians(
    model: ChainedForm, z: ArrayLike, u: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Exact Jacobians of ``model.rhs`` at states ``z`` and inputs ``u``.

    Parameters
    ----------
    model : ChainedForm
    z : array_like, shape (..., n_states)
    u : array_like, shape (..., 2)
        Broadcast against the leading dimensions of ``z``.

    Returns
    -------
    A : ndarray, shape (..., n_states, n_states)
    B : ndarray, shape (..., n_states, 2)
    """
    if not isinstance(model, ChainedForm):
        raise TypeError(f"model must be a ChainedForm, got {type(model).__name__}")
    z = as_float_array(z, "z")
    u = as_float_array(u, "u")
    big = model.n_states
    if z.ndim == 0 or z.shape[-1] != big:
        raise ValueError(f"z must have shape (..., {big}) for {model}, got {z.shape}")
    if u.ndim == 0 or u.shape[-1] != 2:
        raise ValueError(f"u must have shape (..., 2), got {u.shape}")
    return jacobians_unchecked(model, z, u)


@lru_cache(maxsize=64)
def _constant_parts(model: ChainedForm) -> tuple[FloatArray, FloatArray, Any, Any]:
    """The input-independent entries of ``A`` and ``B`` and the chain's row/column indices."""
    big, n = model.n_states, model.length
    a = np.zeros((big, big))
    rows = np.arange(big - n)
    a[rows, rows + n] = 1.0
    b = np.zeros((big, 2))
    b[big - n, 0] = 1.0
    b[big - n + 1, 1] = 1.0
    chain = np.arange(2, n)  # 0-based coordinates j = 2..n-1 driven by xi_{j-1} u1
    for arr in (a, b):
        arr.setflags(write=False)
    return a, b, big - n + chain, chain - 1


def jacobians_unchecked(
    model: ChainedForm, z: FloatArray, u: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """:func:`chained_jacobians` for float arrays already known to be valid."""
    a0, b0, rows, cols = _constant_parts(model)
    if z.ndim == 1 and u.ndim == 1:  # one time (the integrators' path)
        a, b = a0.copy(), b0.copy()
        a[rows, cols] = u[0]
        b[rows, 0] = z[cols]
        return a, b
    lead = np.broadcast_shapes(z.shape[:-1], u.shape[:-1])
    a = np.broadcast_to(a0, (*lead, *a0.shape)).copy()
    b = np.broadcast_to(b0, (*lead, *b0.shape)).copy()
    a[..., rows, cols] = u[..., 0][..., None]
    b[..., rows, 0] = np.broadcast_to(z[..., cols], (*lead, cols.size))
    return a, b


def finite_difference_jacobians(
    rhs: Callable[[FloatArray, FloatArray], FloatArray],
    x: ArrayLike,
    u: ArrayLike,
    *,
    step: float = FD_STEP,
) -> tuple[FloatArray, FloatArray]:
    """Central-difference Jacobians of a vectorised right-hand side ``rhs(x, u)``.

    Component ``i`` is perturbed by ``h_i = step * max(1, abs(x_i))`` (likewise for
    ``u``); the truncation error is ``O(h^2)`` and the rounding error
    ``O(eps / h)``, about ``1e-10`` relative with the default step.

    Parameters
    ----------
    rhs : callable
        ``rhs(x, u) -> dx/dt`` for ``x`` of shape ``(..., n)`` and ``u`` of shape
        ``(..., m)``, vectorised over leading dimensions.
    x : array_like, shape (..., n)
    u : array_like, shape (..., m)
    step : float
        Relative step, positive.

    Returns
    -------
    A : ndarray, shape (..., n, n)
    B : ndarray, shape (..., n, m)
    """
    step = positive_float(step, "step")
    x = as_float_array(x, "x")
    u = as_float_array(u, "u")
    lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
    x = np.broadcast_to(x, (*lead, x.shape[-1]))
    u = np.broadcast_to(u, (*lead, u.shape[-1]))
    n, m = x.shape[-1], u.shape[-1]
    hx = step * np.maximum(1.0, np.abs(x))
    hu = step * np.maximum(1.0, np.abs(u))
    # All 2 (n + m) perturbed points in one vectorised call: axis -2 enumerates them.
    eye_x, eye_u = np.eye(n), np.eye(m)
    xs = np.concatenate(
        [
            x[..., None, :] + hx[..., None, :] * eye_x,
            x[..., None, :] - hx[..., None, :] * eye_x,
            np.repeat(x[..., None, :], 2 * m, axis=-2),
        ],
        axis=-2,
    )
    us = np.concatenate(
        [
            np.repeat(u[..., None, :], 2 * n, axis=-2),
            u[..., None, :] + hu[..., None, :] * eye_u,
            u[..., None, :] - hu[..., None, :] * eye_u,
        ],
        axis=-2,
    )
    values = np.asarray(rhs(xs, us), dtype=np.float64)
    if values.shape[-1] != n:
        raise ValueError(f"rhs must return shape (..., {n}), got {values.shape}")
    da = (values[..., :n, :] - values[..., n : 2 * n, :]) / (2.0 * hx[..., :, None])
    db = (values[..., 2 * n : 2 * n + m, :] - values[..., 2 * n + m :, :]) / (
        2.0 * hu[..., :, None]
    )
    return np.swapaxes(da, -1, -2), np.swapaxes(db, -1, -2)


def vehicle_jacobians(
    vehicle: Vehicle, q: ArrayLike, f: ArrayLike, *, step: float = FD_STEP
) -> tuple[FloatArray, FloatArray]:
    """Jacobians of a vehicle's physical model ``q' = vehicle.dynamics(q, f)``.

    Parameters
    ----------
    vehicle : Vehicle
    q : array_like, shape (..., len(vehicle.state_names))
        Physical states (SI units).
    f : array_like, shape (..., 2)
        Physical inputs in the vehicle's units.
    step : float
        Relative step of the central differences (see
        :func:`finite_difference_jacobians`).

    Returns
    -------
    A : ndarray, shape (..., n, n)
    B : ndarray, shape (..., n, 2)
    """
    return finite_difference_jacobians(vehicle.dynamics, q, f, step=step)


def plan_jacobians(
    target: Plan | VehicleTrajectory | Reference,
    t: ArrayLike,
    *,
    coordinates: str = "chained",
) -> tuple[FloatArray, FloatArray]:
    """``A(t)``, ``B(t)`` about a plan's exact state and input at times ``t``.

    Parameters
    ----------
    target : Plan, VehicleTrajectory or Reference
    t : array_like, shape S
        Times in s (the plan's own clock for a plan or trajectory; global for a
        reference). At a switch the input is the next segment's.
    coordinates : {"chained", "physical"}
        ``"chained"``: the chained form, exact. ``"physical"``: the vehicle's own
        model by central differences about ``q_ref(t)``, ``f_ref(t)`` (needs a
        vehicle trajectory).

    Returns
    -------
    A : ndarray, shape S + (n, n)
    B : ndarray, shape S + (n, 2)
    """
    ref = Reference.of(target, target.t0 if isinstance(target, (Plan, VehicleTrajectory)) else 0.0)
    coordinates = check_coordinates(coordinates, ref)
    if coordinates == "chained":
        z, u = ref.chained(t)
        return chained_jacobians(ref.model, z, u)
    q, f = ref.physical(t)
    assert ref.vehicle is not None
    return vehicle_jacobians(ref.vehicle, q, f)


def check_coordinates(coordinates: object, reference: Reference) -> str:
    """``coordinates`` if valid for the reference; ``ValueError`` naming the argument."""
    if coordinates not in COORDINATES:
        raise ValueError(f"coordinates must be 'chained' or 'physical', got {coordinates!r}")
    if coordinates == "physical" and reference.vehicle is None:
        raise ValueError(
            "coordinates='physical' needs a vehicle: track a VehicleTrajectory (from "
            "plan_vehicle), or use coordinates='chained' for a plain plan"
        )
    return str(coordinates)
