"""Private: the checks every plan or trajectory file passes, and the limits on what it may hold.

A file is parsed strictly (:func:`parse_json`): ``NaN``/``Infinity`` literals and
numbers beyond the float range are kept only as markers, nesting is bounded, and
:func:`clean_tree` then refuses every marker outside the free-form parts of the
file (``meta`` other than its ``goal``, a trajectory's ``summary``), where they
become floats. The typed readers (:func:`integer`, :func:`real`, :func:`real_list`,
...) accept JSON numbers only: no booleans, no numeric strings, no non-integral
numbers where an integer is meant. Every failure is a
:class:`~chainedform.errors.PlanFormatError` naming the offending entry by its
path in the file (``phases[2].input``).

The limits live in :mod:`chainedform._limits` and are documented in :mod:`chainedform.io`.
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import PlanFormatError

__all__ = [
    "check_segment_entry",
    "check_timeline",
    "clean_tree",
    "integer",
    "mapping",
    "parse_json",
    "read_json_file",
    "real",
    "real_list",
    "text",
    "trajectory_fields",
]

from ._limits import (
    CONTIGUITY_RTOL,
    MAX_COEFFICIENTS,
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_FOURIER_TERMS,
    MIN_DURATION_SPACINGS,
)

_GAP_SPACINGS = 4


class _Marker:
    """A number of the file that is not a finite float: ``NaN``, ``Infinity``, ``1e999``."""

    __slots__ = ("literal", "value")

    def __init__(self, literal: str, value: float) -> None:
        self.literal = literal
        self.value = value


def _constant(literal: str) -> _Marker:
    return _Marker(literal, float(literal))


def _float(literal: str) -> float | _Marker:
    value = float(literal)
    return value if math.isfinite(value) else _Marker(literal, value)


def _int(literal: str) -> int | _Marker:
    digits = len(literal.lstrip("-"))
    if digits <= 308:  # within the float range
        return int(literal)
    short = f"{literal[:12]}...({digits} digits)"
    try:
        value: float = int(literal)  # kept exactly where free-form values may stand
    except ValueError:  # beyond Python's digit limit for int()
        value = -math.inf if literal.startswith("-") else math.inf
    if abs(value) <= sys.float_info.max:
        return int(value)
    return _Marker(short, value)


def parse_json(source: str, where: str) -> Any:
    """Parse ``source`` strictly (markers for non-finite numbers, bounded nesting).

    Raises
    ------
    PlanFormatError
        If it is not JSON, or nested deeper than :data:`MAX_DEPTH`.
    """
    try:
        return json.loads(source, parse_constant=_constant, parse_float=_float, parse_int=_int)
    except RecursionError:
        raise PlanFormatError(
            f"{where}: JSON nested too deeply (plan files nest at most {MAX_DEPTH} levels)"
        ) from None
    except ValueError as exc:  # JSONDecodeError and its parent
        raise PlanFormatError(f"{where}: not valid JSON ({exc})") from None


def read_json_file(path: str | os.PathLike[str]) -> Any:
    """The strictly parsed JSON of the file at ``path`` (at most :data:`MAX_FILE_BYTES`).

    Raises
    ------
    PlanFormatError
        If the file is too large, not UTF-8 or not JSON.
    OSError
        If it cannot be read (missing, a directory, no permission).
    """
    target = Path(path)
    with target.open("rb") as handle:
        raw = handle.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise PlanFormatError(
            f"{path}: the file is larger than the limit of {MAX_FILE_BYTES} bytes"
        )
    try:
        decoded = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PlanFormatError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
    return parse_json(decoded, str(path))


def _name(path: tuple[str | int, ...]) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out or "the file"


def clean_tree(
    data: Any, where: str, free: Sequence[tuple[str, ...]] = (), fixed: Sequence[str] = ()
) -> Any:
    """``data`` as plain JSON values (dicts, lists, str, bool, None, int, finite float).

    Numpy arrays and scalars and tuples become lists and Python numbers. Markers
    (non-finite numbers) are refused unless the path starts with one in ``free`` and
    does not continue with a key in ``fixed`` (e.g. ``meta`` is free, ``goal`` fixed);
    there they become floats.

    Raises
    ------
    PlanFormatError
        Naming the first offending entry.
    """
    free_set = {tuple(p) for p in free}

    def walk(value: Any, path: tuple[str | int, ...], loose: bool) -> Any:
        if len(path) > MAX_DEPTH:
            raise PlanFormatError(
                f"{where}: {_name(path[:3])}... nests deeper than {MAX_DEPTH} levels"
            )
        if not loose and path in free_set:
            loose = True
        elif loose and len(path) and path[-1] in fixed:
            loose = False
        if value is None or isinstance(value, (str, bool)):
            return value
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, _Marker) or (isinstance(value, float) and not math.isfinite(value)):
            if loose:
                return value.value if isinstance(value, _Marker) else value
            literal = value.literal if isinstance(value, _Marker) else repr(value)
            raise PlanFormatError(
                f"{where}: {_name(path)} is {literal}; plan files hold finite numbers "
                f"within the float range (about 1.8e308)"
            )
        if isinstance(value, int):
            if not loose and abs(value) > sys.float_info.max:
                raise PlanFormatError(f"{where}: {_name(path)} is beyond the float range")
            return value
        if isinstance(value, float):
            return value
        if isinstance(value, Mapping):
            out = {}
            for key, item in value.items():
                if not isinstance(key, str):
                    raise PlanFormatError(f"{where}: {_name(path)} has a non-string key {key!r}")
                out[key] = walk(item, (*path, key), loose)
            return out
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if isinstance(value, (list, tuple)):
            return [walk(item, (*path, k), loose) for k, item in enumerate(value)]
        raise PlanFormatError(
            f"{where}: {_name(path)} is a {type(value).__name__}; plan files hold JSON values "
            "only (objects, arrays, strings, numbers, true/false, null)"
        )

    try:
        return walk(data, (), False)
    except RecursionError:
        raise PlanFormatError(f"{where}: nested deeper than {MAX_DEPTH} levels") from None


# ------------------------------------------------------------------ typed readers
def _json_type(value: Any) -> str:
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {value!r}" if len(value) < 40 else "a string"
    if isinstance(value, Mapping):
        return "an object"
    if isinstance(value, (list, tuple)):
        return "an array"
    if value is None:
        return "null"
    return repr(value)


def integer(value: Any, name: str, *, choices: Sequence[int] | None = None) -> int:
    """``value`` if it is a JSON integer (not a boolean, not ``1.0``), optionally in ``choices``."""
    if isinstance(value, bool) or not isinstance(value, int):
        want = " or ".join(map(str, choices)) if choices else "an integer"
        raise PlanFormatError(f"{name} must be {want}, got {_json_type(value)}")
    if choices is not None and value not in choices:
        raise PlanFormatError(f"{name} must be {' or '.join(map(str, choices))}, got {value}")
    return value


def real(value: Any, name: str) -> float:
    """``value`` as a float if it is a finite JSON number (not a boolean or a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PlanFormatError(f"{name} must be a number, got {_json_type(value)}")
    out = float(value)
    if not math.isfinite(out):
        raise PlanFormatError(f"{name} must be finite, got {out!r}")
    return out


def real_list(
    value: Any, name: str, *, length: int | None = None, max_length: int | None = None
) -> list[float]:
    """``value`` as floats if it is a flat array of finite numbers (of ``length`` entries)."""
    if not isinstance(value, (list, tuple)):
        raise PlanFormatError(f"{name} must be an array of numbers, got {_json_type(value)}")
    if length is not None and len(value) != length:
        raise PlanFormatError(
            f"{name} must have shape ({length},) ({length} numbers), got {len(value)} numbers"
        )
    if max_length is not None and len(value) > max_length:
        raise PlanFormatError(
            f"{name} holds {len(value)} numbers, more than the limit of {max_length}"
        )
    out = []
    for k, item in enumerate(value):
        if isinstance(item, (list, tuple)):
            raise PlanFormatError(
                f"{name} must be a flat array of numbers, but {name}[{k}] is an array"
            )
        out.append(real(item, f"{name}[{k}]"))
    return out


def text(value: Any, name: str) -> str:
    """``value`` if it is a JSON string."""
    if not isinstance(value, str):
        raise PlanFormatError(f"{name} must be a string, got {_json_type(value)}")
    return value


def mapping(value: Any, name: str) -> Mapping[str, Any]:
    """``value`` if it is a JSON object."""
    if not isinstance(value, Mapping):
        raise PlanFormatError(f"{name} must be an object, got {_json_type(value)}")
    return value


# ----------------------------------------------------------------------- segments
_REAL, _REALS, _FOURIER, _STR, _PARAMS = "real", "reals", "fourier", "str", "params"
#: Typed fields of the built-in segment kinds: name -> (kind of value, required).
_FIELDS: dict[str, dict[str, tuple[str, bool]]] = {
    "rest_to_rest": {
        "displacement": (_REAL, True),
        "profile": (_STR, False),
        "profile_params": (_PARAMS, False),
    },
    "polynomial": {"u1": (_REALS, True), "u2": (_REALS, True)},
    "harmonic": {"a1": (_REAL, True), "a2": (_REAL, True)},
    "fourier": {name: (_FOURIER, True) for name in ("u1_cos", "u1_sin", "u2_cos", "u2_sin")},
}


def check_segment_entry(data: Mapping[str, Any], kind: str, name: str = "segment") -> None:
    """Check the types of a segment's entry in a plan file before its reader builds it.

    Every kind needs numbers ``start`` and ``duration``; the built-in kinds' other
    fields are checked by type and size (coefficient arrays flat, at most
    :data:`MAX_COEFFICIENTS` / :data:`MAX_FOURIER_TERMS` numbers; a phase's ``input``
    the integer 1 or 2). Readers of other kinds check their own fields.

    Raises
    ------
    PlanFormatError
        Naming the field, e.g. ``phases[3].input must be 1 or 2, got 1.7``.
    """
    for key in ("start", "duration"):
        if key not in data:
            raise PlanFormatError(f"{name} ({kind}) lacks the key {key!r}")
        real(data[key], f"{name}.{key}")
    if kind == "rest_to_rest":
        if "input" not in data:
            raise PlanFormatError(f"{name} ({kind}) lacks the key 'input'")
        integer(data["input"], f"{name}.input", choices=(1, 2))
    for key, (what, required) in _FIELDS.get(kind, {}).items():
        if key not in data:
            if required:
                raise PlanFormatError(f"{name} ({kind}) lacks the key {key!r}")
            continue
        value, label = data[key], f"{name}.{key}"
        if what == _REAL:
            real(value, label)
        elif what == _REALS:
            real_list(value, label, max_length=MAX_COEFFICIENTS)
        elif what == _FOURIER:
            real_list(value, label, max_length=MAX_FOURIER_TERMS)
        elif what == _STR:
            text(value, label)
        else:
            for param, item in mapping(value, label).items():
                if not isinstance(item, str):
                    real(item, f"{label}.{param}")


def check_timeline(segments: Sequence[Any], name: str = "phases") -> None:
    """Refuse segments below the time resolution, and gaps or overlaps between segments.

    A segment must end at a finite time and last at least
    :data:`MIN_DURATION_SPACINGS` float spacings of its end time. Consecutive segments
    may be apart by at most :data:`CONTIGUITY_RTOL` times the shorter duration (or
    4 float spacings of the switching time), whatever the absolute time.

    Raises
    ------
    PlanFormatError
        Naming the segment.
    """
    previous_end = previous_duration = 0.0
    for k, seg in enumerate(segments):
        start, duration = float(seg.start), float(seg.duration)
        end = start + duration
        if not math.isfinite(end):
            raise PlanFormatError(
                f"{name}[{k}] ends beyond the float range ({start!r} + {duration!r})"
            )
        spacing = math.ulp(max(abs(start), abs(end)))
        if duration < MIN_DURATION_SPACINGS * spacing:
            hint = "; shift the times so that the plan starts near 0" if abs(start) > 1.0 else ""
            raise PlanFormatError(
                f"{name}[{k}] lasts {duration:.6g} s, below the resolution of its time "
                f"{start:.6g} s (float spacing {spacing:.3g} s; a segment must last at least "
                f"{MIN_DURATION_SPACINGS} of them){hint}"
            )
        if k:
            gap = start - previous_end
            allowed = max(
                CONTIGUITY_RTOL * min(duration, previous_duration),
                _GAP_SPACINGS * math.ulp(abs(previous_end)),
            )
            if abs(gap) > allowed:
                what = "gap" if gap > 0 else "overlap"
                raise PlanFormatError(
                    f"{name}[{k}] starts at {start!r} s but {name}[{k - 1}] ends at "
                    f"{previous_end!r} s: a {what} of {abs(gap):.3g} s between segments of "
                    f"{previous_duration:.3g} s and {duration:.3g} s; segments must be "
                    "contiguous (each starts where the previous one ends)"
                )
        previous_end, previous_duration = end, duration


def trajectory_fields(data: Mapping[str, Any], version: int) -> tuple[str, dict[str, float], float]:
    """``(kind, params, max_angle)`` of a vehicle trajectory file's dictionary.

    Checks the ``version`` (the integer ``version``), that ``vehicle``, ``plan`` and
    ``max_angle`` are present, ``vehicle`` is ``{"kind": str, "params": {str: number}}``,
    ``max_angle`` a number and ``plan`` an object (read by the plan loader).

    Raises
    ------
    PlanFormatError
        Naming the entry.
    """
    found = integer(data.get("version"), "'version'")
    if found != version:
        raise PlanFormatError(
            f"unsupported vehicle trajectory version {found!r}; this chainedform reads "
            f"version {version}"
        )
    for key in ("vehicle", "plan", "max_angle"):
        if key not in data:
            raise PlanFormatError(f"vehicle trajectory lacks the key {key!r}")
    entry = mapping(data["vehicle"], "'vehicle'")
    kind = text(entry.get("kind"), "vehicle.kind")
    params = {
        name: real(value, f"vehicle.params.{name}")
        for name, value in mapping(entry.get("params", {}), "vehicle.params").items()
    }
    mapping(data["plan"], "'plan'")
    return kind, params, real(data["max_angle"], "max_angle")
