"""Reading and writing plans: JSON plan files and CSV time series.

Plan file schema (``version`` 1)::

    {"format": "chainedform.plan", "version": 1,
     "start": [z1, ..., z6],
     "phases": [{"kind": "rest_to_rest", "input": 1 or 2, "start": t0,
                 "duration": T, "displacement": D, "profile": "sinusoid"}, ...],
     "meta": {...}}

``kind`` defaults to ``"rest_to_rest"`` when absent; other segment kinds carry
their own keys (see :func:`chainedform.segments.register_segment_kind`). Floats
are written with ``repr`` precision, so a round trip is exact. Files of another
format or of a newer version are refused with :class:`~chainedform.errors.PlanFormatError`.

CSV columns: ``t,z1,z2,z3,z4,z5,z6,u1,u2`` (inputs right-continuous).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import PlanFormatError
from .plans import Plan
from .segments import segment_from_dict

__all__ = [
    "CSV_COLUMNS",
    "PLAN_FORMAT",
    "PLAN_VERSION",
    "load_plan",
    "plan_from_dict",
    "plan_to_dict",
    "save_plan",
    "write_csv",
]

PLAN_FORMAT = "chainedform.plan"
PLAN_VERSION = 1
CSV_COLUMNS = ("t", "z1", "z2", "z3", "z4", "z5", "z6", "u1", "u2")


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def plan_to_dict(plan: Plan) -> dict[str, Any]:
    """The plan as a JSON-compatible dictionary (schema in the module docstring)."""
    out: dict[str, Any] = {
        "format": PLAN_FORMAT,
        "version": PLAN_VERSION,
        "start": [float(v) for v in plan.start],
        "phases": [seg.to_dict() for seg in plan.segments],
    }
    if not plan.segments:
        out["t0"] = plan.t0
    if plan.meta:
        out["meta"] = _jsonable(plan.meta)
    return out


def plan_from_dict(data: Any) -> Plan:
    """Build a plan from the dictionary of :func:`plan_to_dict`.

    Raises
    ------
    PlanFormatError
        If the format name or version is wrong, or a key is missing or malformed.
    """
    if not isinstance(data, Mapping):
        raise PlanFormatError(f"a plan file must hold a JSON object, got {type(data).__name__}")
    if data.get("format") != PLAN_FORMAT:
        raise PlanFormatError(
            f"not a chainedform plan: 'format' is {data.get('format')!r}, expected {PLAN_FORMAT!r}"
        )
    version = data.get("version")
    if version != PLAN_VERSION:
        raise PlanFormatError(
            f"unsupported plan version {version!r}; this chainedform reads version "
            f"{PLAN_VERSION} (upgrade chainedform to read newer files)"
        )
    for key in ("start", "phases"):
        if key not in data:
            raise PlanFormatError(f"plan file lacks the key {key!r}")
    phases = data["phases"]
    if not isinstance(phases, list):
        raise PlanFormatError(f"'phases' must be a list, got {type(phases).__name__}")
    try:
        segments = tuple(segment_from_dict(p) for p in phases)
        return Plan(
            np.asarray(data["start"], dtype=np.float64),
            segments,
            t0=float(data.get("t0", 0.0)),
            meta=dict(data.get("meta", {})) or None,
        )
    except PlanFormatError:
        raise
    except (TypeError, ValueError) as exc:
        raise PlanFormatError(f"malformed plan: {exc}") from exc


def save_plan(plan: Plan, path: str | os.PathLike[str]) -> Path:
    """Write ``plan`` to a JSON file and return its path."""
    target = Path(path)
    target.write_text(json.dumps(plan_to_dict(plan), indent=2) + "\n", encoding="utf-8")
    return target


def load_plan(path: str | os.PathLike[str]) -> Plan:
    """Read a plan from a JSON file written by :func:`save_plan`.

    Raises
    ------
    PlanFormatError
        If the file is not valid JSON or not a supported plan.
    FileNotFoundError
        If the file does not exist.
    """
    text = Path(path).read_text(encoding="utf-8")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanFormatError(f"{path}: not valid JSON ({exc})") from exc
    return plan_from_dict(data)


def write_csv(
    plan: Plan, path: str | os.PathLike[str], *, t: ArrayLike | None = None, n: int = 501
) -> Path:
    """Write the exact time series of ``plan`` to CSV (columns :data:`CSV_COLUMNS`).

    Parameters
    ----------
    plan : Plan
    path : path-like
    t : array_like, shape (m,), optional
        Times to write; by default ``plan.time_grid(n)`` (includes every breakpoint).
    n : int
        Approximate number of rows when ``t`` is not given.
    """
    times = plan.time_grid(n) if t is None else np.asarray(t, dtype=np.float64).reshape(-1)
    table = np.column_stack([times, plan.states(times), plan.inputs(times)])
    target = Path(path)
    np.savetxt(target, table, delimiter=",", header=",".join(CSV_COLUMNS), comments="", fmt="%.17g")
    return target
