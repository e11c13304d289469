"""Private: structural equality and closeness of values that hold numpy arrays.

Dataclass equality compares fields with ``==``, which for numpy arrays is elementwise and
has no truth value; the values of this package (segments, plans, batches) compare through
these functions instead. Arrays are equal when they have the same shape and the same
numbers (NaN equal to NaN), lists equal tuples of the same items, numpy scalars equal the
Python numbers they hold, and mappings are compared key by key.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping
from numbers import Integral, Real
from typing import TYPE_CHECKING, Any

import numpy as np

from ._schema import jsonable

if TYPE_CHECKING:
    from .plans import Plan

__all__ = [
    "closeness",
    "fields_close",
    "fields_equal",
    "fields_hash",
    "plans_agree",
    "same_value",
    "values_close",
]


def _as_python(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def _is_array(value: Any) -> bool:
    return isinstance(value, np.ndarray)


def same_value(a: Any, b: Any) -> bool:
    """Whether ``a`` and ``b`` are structurally equal (see the module docstring)."""
    a, b = _as_python(a), _as_python(b)
    if _is_array(a) or _is_array(b):
        if not (_is_array(a) and _is_array(b)) or a.shape != b.shape:
            return False
        if a.dtype.kind in "fc" or b.dtype.kind in "fc":
            return bool(np.array_equal(a, b, equal_nan=True))
        return bool(np.array_equal(a, b))
    if isinstance(a, Mapping) or isinstance(b, Mapping):
        if not (isinstance(a, Mapping) and isinstance(b, Mapping)) or a.keys() != b.keys():
            return False
        return all(same_value(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        if not (isinstance(a, (list, tuple)) and isinstance(b, (list, tuple))):
            return False
        return len(a) == len(b) and all(map(same_value, a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, bool) is not isinstance(b, bool):
        return False  # True is not the number 1 in a plan's metadata
    return bool(a == b)


def _numbers_close(a: Any, b: Any, rtol: float, atol: float) -> bool:
    a64 = np.asarray(a, dtype=np.float64)
    b64 = np.asarray(b, dtype=np.float64)
    if a64.shape != b64.shape:
        return False
    both_nan = np.isnan(a64) & np.isnan(b64)
    with np.errstate(invalid="ignore", over="ignore"):
        same = a64 == b64  # equal infinities
        close = np.abs(a64 - b64) <= atol + rtol * np.maximum(np.abs(a64), np.abs(b64))
    return bool(np.all(both_nan | same | close))


def _is_number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def values_close(a: Any, b: Any, *, rtol: float, atol: float) -> bool:
    """Whether ``a`` and ``b`` have the same structure with every float close.

    Floats (and float arrays of the same shape) are close when
    ``abs(a - b) <= atol + rtol * max(abs(a), abs(b))``; integers, booleans, strings and
    other values must be equal; dataclasses are compared field by field.
    """
    a, b = _as_python(a), _as_python(b)
    if _is_array(a) or _is_array(b):
        if not (_is_array(a) and _is_array(b)):
            return False
        if a.dtype.kind not in "iufc" or b.dtype.kind not in "iufc":
            return same_value(a, b)
        if a.dtype.kind == "c" or b.dtype.kind == "c":
            real = _numbers_close(a.real, b.real, rtol, atol)
            return real and _numbers_close(a.imag, b.imag, rtol, atol)
        return _numbers_close(a, b, rtol, atol)
    if isinstance(a, Mapping) or isinstance(b, Mapping):
        if not (isinstance(a, Mapping) and isinstance(b, Mapping)) or a.keys() != b.keys():
            return False
        return all(values_close(a[k], b[k], rtol=rtol, atol=atol) for k in a)
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        if not (isinstance(a, (list, tuple)) and isinstance(b, (list, tuple))):
            return False
        return len(a) == len(b) and all(
            values_close(x, y, rtol=rtol, atol=atol) for x, y in zip(a, b, strict=True)
        )
    if _is_number(a) and _is_number(b):
        if isinstance(a, Integral) and isinstance(b, Integral):
            return bool(a == b)
        return _numbers_close(a, b, rtol, atol)
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return fields_close(a, b, rtol=rtol, atol=atol)
    return same_value(a, b)


def _field_names(value: Any) -> Iterable[str]:
    return (f.name for f in dataclasses.fields(value) if f.compare)


def fields_equal(a: Any, b: Any) -> bool:
    """Whether dataclass instances ``a`` and ``b`` have the same type and equal fields."""
    if a is b:
        return True
    if type(a) is not type(b):
        return False
    return all(same_value(getattr(a, n), getattr(b, n)) for n in _field_names(a))


def fields_close(a: Any, b: Any, *, rtol: float, atol: float) -> bool:
    """Whether dataclass instances ``a`` and ``b`` have the same type and close fields."""
    if type(a) is not type(b):
        return False
    return all(
        values_close(getattr(a, n), getattr(b, n), rtol=rtol, atol=atol) for n in _field_names(a)
    )


def _hashable(value: Any) -> Any:
    value = _as_python(value)
    if _is_array(value):
        return (value.shape, tuple(value.ravel().tolist()))
    if isinstance(value, (list, tuple)):
        return tuple(_hashable(v) for v in value)
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    return value


def fields_hash(value: Any) -> int:
    """A hash of a dataclass instance consistent with :func:`fields_equal`."""
    return hash((type(value), *(_hashable(getattr(value, n)) for n in _field_names(value))))


def closeness(rtol: float, atol: float) -> Callable[[Any, Any], bool]:
    """``values_close`` with these tolerances, checked (``ValueError`` naming them)."""
    for name, tol in (("rtol", rtol), ("atol", atol)):
        if isinstance(tol, bool) or not isinstance(tol, Real) or not float(tol) >= 0.0:
            raise ValueError(f"{name} must be a number >= 0, got {tol!r}")
    r, a = float(rtol), float(atol)
    return lambda x, y: values_close(x, y, rtol=r, atol=a)


def plans_agree(a: Plan, b: Plan, same: Callable[[Any, Any], bool]) -> bool:
    """Whether every part of plans ``a`` and ``b`` agrees under ``same(x, y)``: model,
    segments (kind by kind), ``t0``, start, and ``meta``/``status`` as written to files."""
    return (
        a.model == b.model
        and len(a.segments) == len(b.segments)
        and same(a.t0, b.t0)
        and same(a.start, b.start)
        and all(
            type(x) is type(y) and same(x, y) for x, y in zip(a.segments, b.segments, strict=True)
        )
        and same(jsonable(a.meta or {}), jsonable(b.meta or {}))
        and same(jsonable(a.status), jsonable(b.status))
    )
