"""Reading and writing plans: JSON plan files and CSV time series.

Plan file schema (``version`` 1)::

    {"format": "chainedform.plan", "version": 1,
     "model": {"order": k, "length": n},
     "start": [z1, ..., z_{n k}],
     "phases": [{"kind": "rest_to_rest", "input": 1 or 2, "start": t0,
                 "duration": T, "displacement": D, "profile": "sinusoid"}, ...],
     "meta": {...}}

``model`` is absent for the paper's system (order 2, length 3), and a file
without it is read as that system. ``kind`` defaults to ``"rest_to_rest"``
when absent; other segment kinds carry their own keys (see
:func:`chainedform.segments.register_segment_kind`). Floats are written with
``repr`` precision, so a round trip is exact. Files of another format or of a
newer version are refused with :class:`~chainedform.errors.PlanFormatError`.

CSV columns: ``t,z1,...,z{n_states},u1,u2`` (inputs right-continuous); for the
paper's system ``t,z1,z2,z3,z4,z5,z6,u1,u2``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._schema import PLAN_FORMAT, PLAN_VERSION
from .errors import PlanFormatError
from .model import SECOND_ORDER, ChainedForm
from .plans import Plan
from .segments import segment_from_dict

__all__ = [
    "CSV_COLUMNS",
    "PLAN_FORMAT",
    "PLAN_VERSION",
    "csv_columns",
    "load_plan",
    "plan_from_dict",
    "plan_to_dict",
    "save_plan",
    "write_csv",
]

CSV_COLUMNS = ("t", "z1", "z2", "z3", "z4", "z5", "z6", "u1", "u2")


def csv_columns(model: ChainedForm = SECOND_ORDER) -> tuple[str, ...]:
    """CSV header of a plan of ``model``: ``t``, the states, ``u1``, ``u2``."""
    return ("t", *model.state_names, "u1", "u2")


def plan_to_dict(plan: Plan) -> dict[str, Any]:
    """The plan as a JSON-compatible dictionary (schema in the module docstring)."""
    return plan.to_dict()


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
    model = SECOND_ORDER
    if "model" in data:
        try:
            model = ChainedForm.from_dict(data["model"])
        except (TypeError, ValueError) as exc:
            raise PlanFormatError(f"malformed 'model' entry: {exc}") from None
    for key in ("start", "phases"):
        if key not in data:
            raise PlanFormatError(f"plan file lacks the key {key!r}")
    phases = data["phases"]
    if not isinstance(phases, list):
        raise PlanFormatError(f"'phases' must be a list, got {type(phases).__name__}")
    try:
        segments = tuple(segment_from_dict(p, model) for p in phases)
        return Plan(
            np.asarray(data["start"], dtype=np.float64),
            segments,
            t0=float(data.get("t0", 0.0)),
            meta=dict(data.get("meta", {})) or None,
            model=model,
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
    """Write the exact time series of ``plan`` to CSV (columns :func:`csv_columns`).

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
    np.savetxt(
        target,
        table,
        delimiter=",",
        header=",".join(csv_columns(plan.model)),
        comments="",
        fmt="%.17g",
    )
    return target
