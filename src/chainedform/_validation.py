"""Private helpers that validate user input and raise clear errors."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import NotAtRestError

FloatArray = NDArray[np.float64]


def finite_real_list(value: list[Any] | tuple[Any, ...]) -> bool:
    """Whether a flat list holds only finite real numbers (``False`` for anything else)."""
    try:
        return all(map(math.isfinite, value))
    except (TypeError, OverflowError):  # complex, str, nested, or an int beyond float range
        return False


#: numpy kinds accepted where real numbers are meant: signed/unsigned integers and floats.
_REAL_KINDS = frozenset("iuf")


def as_float_array(value: ArrayLike, name: str) -> FloatArray:
    """Convert ``value`` to a float64 array of finite real numbers.

    Integers and floats (and sequences of them) are accepted; complex, boolean, object,
    string and date arrays raise ``TypeError`` instead of being coerced (numpy would drop
    an imaginary part or parse a string); NaN and inf raise ``ValueError``.
    """
    if (type(value) is list or type(value) is tuple) and finite_real_list(value):
        # A flat list of finite numbers (the scalar planning hot path).
        return np.array(value, dtype=np.float64)
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise TypeError(f"{name} must be an array of real numbers, got {value!r}") from exc
    if raw.dtype.kind not in _REAL_KINDS:
        what = {
            "c": "complex",
            "b": "boolean",
            "O": "non-numeric or out-of-range",
            "U": "string",
            "S": "string",
        }.get(raw.dtype.kind, f"{raw.dtype}")
        raise TypeError(
            f"{name} must be an array of real numbers, got {what} values {value!r}; "
            "convert them to floats explicitly"
        )
    arr = raw.astype(np.float64, copy=False)
    # For a handful of numbers Python's check is faster than numpy's.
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


#: The representable range of planning values: magnitudes of positions, levels and bounds
#: up to ``MAX_MAGNITUDE`` (their squares and products stay finite), durations in
#: ``[MIN_DURATION, MAX_DURATION]`` seconds (the powers ``T**(2k - 1)`` of a phase's energy
#: stay normal floating-point numbers for the chain orders planned). Values outside are
#: refused up front; inside, a plan whose inputs or energy would still overflow is refused
#: by its planner's check.
MAX_MAGNITUDE = 1e100
MIN_MAGNITUDE = 1e-100
MIN_DURATION = 1e-30
MAX_DURATION = 1e30


def duration_float(value: Any, name: str) -> float:
    """A duration in s, positive and within ``[MIN_DURATION, MAX_DURATION]``."""
    out = positive_float(value, name)
    if not MIN_DURATION <= out <= MAX_DURATION:
        raise ValueError(
            f"{name}={out!r} s is outside the representable range [{MIN_DURATION:g}, "
            f"{MAX_DURATION:g}] s; rescale time (a plan of duration T for a problem is the plan "
            "of duration 1 with inputs scaled by T**order)"
        )
    return out


def magnitude_float(value: Any, name: str, *, nonzero: bool = True) -> float:
    """A finite number with ``MIN_MAGNITUDE <= abs(value) <= MAX_MAGNITUDE`` (or 0 if allowed)."""
    out = finite_float(value, name)
    if out == 0.0:
        if nonzero:
            raise ValueError(f"{name} must be non-zero, got {out!r}")
        return out
    if not MIN_MAGNITUDE <= abs(out) <= MAX_MAGNITUDE:
        raise ValueError(
            f"{name}={out!r} is outside the representable range {MIN_MAGNITUDE:g} <= abs({name}) "
            f"<= {MAX_MAGNITUDE:g}; rescale the problem"
        )
    return out


def check_magnitudes(arr: FloatArray, name: str) -> None:
    """``ValueError`` if a state component exceeds ``MAX_MAGNITUDE`` in magnitude."""
    if arr.size > 16:  # two reductions, no temporary array of magnitudes
        big = max(float(arr.max()), -float(arr.min()))
    else:
        big = max(map(abs, arr.ravel().tolist()), default=0.0)
    if big > MAX_MAGNITUDE:
        raise ValueError(
            f"{name} has a component of magnitude {big:.3g}, beyond the representable range "
            f"(abs <= {MAX_MAGNITUDE:g}); rescale the problem"
        )


def over_power(x: float, t: float, p: int) -> float:
    """``x / t**p`` for floats, ``inf`` or 0 where it leaves the floating-point range
    (Python's ``**`` raises ``OverflowError`` there, and a ``t**p`` that underflows to 0
    would divide by zero)."""
    try:
        return x / t**p
    except (OverflowError, ZeroDivisionError):
        if x == 0.0:
            return 0.0
        with np.errstate(all="ignore"):
            return float(np.float64(x) / np.float64(t) ** p)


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
