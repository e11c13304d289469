"""Private: validating a problem's boundary states and bounds into its fields.

:meth:`chainedform.Problem.build` calls these once, at the boundary; the
:class:`~chainedform.Problem` it returns is trusted everywhere after. Array
convention: one state has shape ``(n_states,)``, a batch ``(N, n_states)``; a
batch given as positions keeps shape ``(N, length)`` until its full states are
needed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import (
    MAX_MAGNITUDE,
    FloatArray,
    as_float_array,
    check_magnitudes,
    duration_float,
    magnitude_float,
    positive_float,
)
from .errors import InfeasibleError
from .model import ChainedForm

__all__ = [
    "at_rest",
    "batch_fields",
    "bound_fields",
    "input_bounds",
    "positions_fields",
    "state_fields",
]


def _input_bound(value: Any, name: str) -> float:
    u = positive_float(value, name)
    return magnitude_float(u, name)


def input_bounds(value: Any, name: str = "max_input") -> tuple[float, float]:
    """Validate input bounds: one positive number for both inputs, or a pair ``(U1, U2)``."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        u = _input_bound(value, name)
        return (u, u)
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(
            f"{name} must be a pair (U1, U2) of positive numbers, got {type(value).__name__} "
            f"{value!r}"
        )
    if len(value) != 2:
        raise ValueError(f"{name} must be a pair (U1, U2), got {len(value)} numbers: {value!r}")
    out = []
    for i, item in enumerate(value):
        label = f"{name}[{i}] (U{i + 1})"
        try:
            out.append(_input_bound(item, label))
        except TypeError as exc:
            raise ValueError(str(exc)) from None
    return (out[0], out[1])


def at_rest(z: FloatArray, length: int) -> bool:
    """Whether every state of ``z`` (shape ``(..., n_states)``) has zero derivatives."""
    if z.ndim == 1:  # a handful of numbers (the scalar planning path): Python is faster
        return not any(z[length:].tolist())
    return not z[..., length:].any()


def _xi2_bound(value: Any, z0: FloatArray, zf: FloatArray) -> float:
    """``max_abs_xi2``, which the start and the goal must already keep."""
    bound = magnitude_float(positive_float(value, "max_abs_xi2"), "max_abs_xi2")
    need = max(float(np.max(np.abs(z0[..., 1]))), float(np.max(np.abs(zf[..., 1]))))
    if need > bound:
        raise InfeasibleError(
            f"max_abs_xi2={bound!r} is broken by the start or the goal already (abs(xi2) = "
            f"{need!r} there); the smallest bound that works is max_abs_xi2={need!r}"
        )
    return bound


def bound_fields(
    fields: dict[str, Any],
    total_duration: Any,
    max_input: Any,
    max_abs_xi2: Any,
) -> None:
    """Validate the bounds into ``fields``, whose ``start`` and ``goal`` are set already."""
    fields["total_duration"] = (
        None if total_duration is None else duration_float(total_duration, "total_duration")
    )
    fields["max_input"] = None if max_input is None else input_bounds(max_input)
    if max_abs_xi2 is None:
        fields["max_abs_xi2"] = None
    else:
        states = fields.get("_positions") or (fields["start"], fields["goal"])
        fields["max_abs_xi2"] = _xi2_bound(max_abs_xi2, *states)


def _fill_one(
    fields: dict[str, Any],
    z0: FloatArray,
    zf: FloatArray,
    values: tuple[float, ...],
    rest: tuple[bool, bool] | None,
    length: int,
) -> None:
    """The fields of one problem: read-only states ``z0``, ``zf`` and ``values``, both
    states' numbers as Python floats (start first); ``rest`` if known."""
    k = len(values) >> 1  # n_states: the two states have the same size
    size = max(map(abs, values))
    if size > MAX_MAGNITUDE:
        check_magnitudes(z0, "start")
        check_magnitudes(zf, "goal")
    v0, vf = values[:k], values[k:]
    fields["_size"] = size
    fields["start"] = z0
    fields["goal"] = zf
    fields["_rest"] = (not any(v0[length:]), not any(vf[length:])) if rest is None else rest
    fields["_values"] = (v0, vf)


def positions_fields(
    fields: dict[str, Any], m: ChainedForm, start: list[Any], goal: list[Any]
) -> bool:
    """One problem from two lists of ``m.length`` finite numbers (the scalar hot path).

    Both states live in one read-only array (start and goal are views of it), so one
    conversion serves both. ``False`` where numpy refuses an entry: the general path
    (:func:`state_fields`) then raises its message.
    """
    zeros = m._zero_derivatives
    try:
        both = np.array([*start, *zeros, *goal, *zeros], dtype=np.float64)
    except (TypeError, ValueError):
        return False
    if both.ndim != 1:
        return False
    k = len(both) >> 1
    both.setflags(write=False)  # views of a read-only array are read-only
    _fill_one(fields, both[:k], both[k:], tuple(both.tolist()), (True, True), m.length)
    return True


def _boundary(m: ChainedForm, value: ArrayLike, name: str) -> FloatArray:
    """A validated state; a batch of positions ``(N, length)`` stays positions."""
    if isinstance(value, np.ndarray) and value.ndim == 2 and value.shape[1] == m.length:
        if m.length != m.n_states:
            return as_float_array(value, name)
    return m.state(value, name)


def state_fields(fields: dict[str, Any], m: ChainedForm, start: ArrayLike, goal: ArrayLike) -> None:
    """Validate ``start`` and ``goal``, one problem or a batch, into ``fields``."""
    z0, zf = _boundary(m, start, "start"), _boundary(m, goal, "goal")
    if z0.ndim != 1 or zf.ndim != 1:
        batch_fields(fields, m, z0, zf)
        return
    z0.setflags(write=False)
    zf.setflags(write=False)
    _fill_one(fields, z0, zf, tuple(z0.tolist() + zf.tolist()), None, m.length)


def batch_fields(fields: dict[str, Any], m: ChainedForm, z0: FloatArray, zf: FloatArray) -> None:
    """The fields of a batch of problems from validated states (one of them may be single)."""
    check_magnitudes(z0, "start")  # before broadcasting: one state is checked once
    check_magnitudes(zf, "goal")
    z0, zf = _batch_states(m, z0, zf)
    z0.flags.writeable = False
    zf.flags.writeable = False
    fields["_values"] = None
    n = m.length
    if z0.shape[-1] == m.n_states:
        fields.update(start=z0, goal=zf, _rest=(at_rest(z0, n), at_rest(zf, n)))
    else:  # a batch given as positions: full states are made on first use
        fields.update(_positions=(z0, zf), _rest=(True, True))


def _batch_states(m: ChainedForm, z0: FloatArray, zf: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Start and goal of a batch, broadcast to one shape ``(N, n_states)`` or ``(N, length)``.

    Positions stay positions only when both are given as positions.
    """
    for name, z in (("start", z0), ("goal", zf)):
        if z.ndim > 2:
            raise ValueError(
                f"{name} must be one state or a batch of shape (N, {m.n_states}), got "
                f"shape {z.shape}"
            )
    if z0.shape[-1] != zf.shape[-1]:  # one of them positions: drop zero derivatives, or add
        n = m.length
        if at_rest(z0, n) and at_rest(zf, n):
            z0, zf = z0[..., :n], zf[..., :n]
        else:
            z0, zf = m.state(z0, "start"), m.state(zf, "goal")
    a, b = np.atleast_2d(z0), np.atleast_2d(zf)
    if a.shape[0] != b.shape[0] and 1 not in (a.shape[0], b.shape[0]):
        raise ValueError(
            f"start and goal batches differ in size: {a.shape[0]} and {b.shape[0]}; give one "
            "state, or N states, for each"
        )
    # One state against N is a broadcast view (no copy): the problem's arrays are read-only.
    shape = (max(a.shape[0], b.shape[0]), a.shape[1])
    return np.broadcast_to(a, shape), np.broadcast_to(b, shape)
