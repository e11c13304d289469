"""Private helpers that validate user input and raise clear errors."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import NotAtRestError

FloatArray = NDArray[np.float64]


def as_float_array(value: ArrayLike, name: str) -> FloatArray:
    """Convert ``value`` to a float64 array, rejecting non-numeric and non-finite input."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers, got {value!r}") from exc
    # For a handful of numbers (the scalar planning hot path) Python's check is faster.
    finite = (
        all(map(math.isfinite, arr.ravel().tolist()))
        if arr.size <= 16
        else (bool(np.isfinite(arr).all()))
    )
    if not finite:
        raise ValueError(f"{name} must contain only finite numbers (no NaN or inf), got {value!r}")
    return arr


def finite_float(value: Any, name: str) -> float:
    """Return ``value`` as a finite Python float or raise."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {out!r}")
    return out


def positive_float(value: Any, name: str) -> float:
    """Return ``value`` as a finite, strictly positive float or raise."""
    out = finite_float(value, name)
    if out <= 0.0:
        raise ValueError(f"{name} must be positive, got {out!r}")
    return out


def nonzero_float(value: Any, name: str) -> float:
    """Return ``value`` as a finite, non-zero float or raise."""
    out = finite_float(value, name)
    if out == 0.0:
        raise ValueError(f"{name} must be non-zero, got {out!r}")
    return out


def equilibrium_positions(
    value: ArrayLike, name: str, *, n_positions: int = 3, rest_tol: float = 0.0
) -> FloatArray:
    """Validate an equilibrium given as positions or as a full state at rest.

    Parameters
    ----------
    value : array_like, shape (..., n_positions) or (..., 2 * n_positions)
        Either the positions ``(xi1, xi2, xi3)`` or a full state whose
        velocities must be zero.
    name : str
        Argument name used in error messages.
    n_positions : int
        Number of chained coordinates (3 for the second-order chained form).
    rest_tol : float
        Largest velocity magnitude accepted as "at rest".

    Returns
    -------
    ndarray, shape (..., n_positions)
        The positions; leading batch dimensions are preserved.
    """
    arr = as_float_array(value, name)
    if arr.ndim == 0 or arr.shape[-1] not in (n_positions, 2 * n_positions):
        raise ValueError(
            f"{name} must have shape (..., {n_positions}) (positions) or "
            f"(..., {2 * n_positions}) (a state at rest), got shape {arr.shape}"
        )
    if arr.shape[-1] == 2 * n_positions:
        vel = arr[..., n_positions:]
        if np.any(np.abs(vel) > rest_tol):
            raise NotAtRestError(
                f"{name} must be at rest (velocities zero) for this planner, got velocities "
                f"{vel.tolist() if vel.size <= 12 else 'with non-zero entries'}; give the "
                f"{n_positions} positions only, or use a planner that accepts moving states"
            )
        arr = arr[..., :n_positions]
    return arr


def reject_unknown_options(options: Mapping[str, Any], allowed: set[str], where: str) -> None:
    """Raise ``TypeError`` naming options that ``where`` does not accept."""
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise TypeError(
            f"{where} got unknown option(s) {', '.join(unknown)}; "
            f"accepted options are: {', '.join(sorted(allowed)) or 'none'}"
        )
