"""Reading and writing plans: JSON plan files and CSV time series.

Plan file schema (``version`` 1)::

    {"format": "chainedform.plan", "version": 1,
     "model": {"order": k, "length": n},
     "start": [z1, ..., z_{n k}],
     "phases": [{"kind": "rest_to_rest", "input": 1 or 2, "start": t0,
                 "duration": T, "displacement": D, "profile": "sinusoid"}, ...],
     "meta": {...}, "status": {...}}

``model`` is absent for the paper's system (order 2, length 3), and a file
without it is read as that system. ``kind`` defaults to ``"rest_to_rest"``
when absent; other segment kinds carry their own keys (see
:func:`chainedform.segments.register_segment_kind`). Floats are written with
``repr`` precision, so a round trip is exact. Files of another format or of a
newer version are refused with :class:`~chainedform.errors.PlanFormatError`.

Reading is strict: every malformed file raises
:class:`~chainedform.errors.PlanFormatError` (a ``ValueError``) naming the entry
(``phases[2].input must be 1 or 2, got 1.7``). Numbers must be JSON numbers
(no booleans, no numeric strings; integers such as ``version``, ``input`` and the
model's ``order``/``length`` written as integers, not ``1.0``), finite and within the
float range (``NaN``, ``Infinity`` and ``1e999`` are refused, except in ``status``
and in ``meta`` entries other than ``goal``, which no computation uses); coefficient arrays
are flat; ``meta.goal``, when present, is a state of the model (``n_states`` numbers).
Consecutive segments must be contiguous relative to their own durations: a gap or
overlap of more than ``1e-9`` of the shorter duration (or 4 float spacings of the
switching time) is refused, at any absolute time, and so is a segment lasting less
than ``2**20`` float spacings of its end time (its time would not be resolved; shift
the times of such a plan to start near 0). The exact state at every segment's end
must be finite (a plan whose states overflow is refused).

Limits on what a file may hold (larger files are refused, not truncated):

=====================================  ==========
file size                              64 MiB
nesting of arrays and objects          32 levels
segments (``phases``)                  100,000
coefficients of one polynomial input   4,096
coefficients of one Fourier series     256
states of the model (order x length)   1,000
=====================================  ==========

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

from . import _file_checks as fc
from . import _limits as limits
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


def plan_from_dict(data: Any, *, where: str = "plan") -> Plan:
    """Build a plan from the dictionary of :func:`plan_to_dict`.

    Parameters
    ----------
    data : dict
        The plan-file dictionary (schema and limits in the module docstring).
    where : str
        Name of the source in error messages (the file's path when loading).

    Raises
    ------
    PlanFormatError
        If the format name or version is wrong, or a key is missing or malformed.
    """
    data = fc.clean_tree(data, where, free=[("meta",), ("status",)], fixed=("goal",))
    if not isinstance(data, Mapping):
        raise PlanFormatError(f"{where}: a plan must be a JSON object, got {type(data).__name__}")
    try:
        return _build(data, where)
    except PlanFormatError as exc:
        text = str(exc)
        raise PlanFormatError(text if text.startswith(where) else f"{where}: {text}") from None


def _build(data: Mapping[str, Any], where: str) -> Plan:
    if data.get("format") != PLAN_FORMAT:
        raise PlanFormatError(
            f"not a chainedform plan: 'format' is {data.get('format')!r}, expected {PLAN_FORMAT!r}"
        )
    version = fc.integer(data.get("version"), "'version'")
    if version != PLAN_VERSION:
        raise PlanFormatError(
            f"unsupported plan version {version!r}; this chainedform reads version "
            f"{PLAN_VERSION} (upgrade chainedform to read newer files)"
        )
    model = _model(data)
    for key in ("start", "phases"):
        if key not in data:
            raise PlanFormatError(f"plan file lacks the key {key!r}")
    start = fc.real_list(data["start"], "start", length=model.n_states)
    phases = data["phases"]
    if not isinstance(phases, list):
        raise PlanFormatError(f"'phases' must be a list, got {type(phases).__name__}")
    if len(phases) > limits.MAX_SEGMENTS:
        raise PlanFormatError(
            f"'phases' holds {len(phases)} segments, more than the limit of {limits.MAX_SEGMENTS}"
        )
    t0 = fc.real(data.get("t0", 0.0), "t0")
    meta = _meta(data, model)
    status = None if data.get("status") is None else dict(fc.mapping(data["status"], "'status'"))
    segments = []
    for k, entry in enumerate(phases):
        try:
            segments.append(segment_from_dict(entry, model))
        except PlanFormatError as exc:
            text = str(exc)  # the entry checks call the entry "segment"
            if text.startswith("segment"):
                text = text.replace("segment.", f"phases[{k}].").replace(
                    "segment ", f"phases[{k}] "
                )
            else:
                text = f"phases[{k}]: {text}"
            raise PlanFormatError(text) from None
        except _BUILD_ERRORS as exc:
            raise PlanFormatError(f"phases[{k}]: {_message(exc)}") from None
    fc.check_timeline(segments)
    try:
        plan = Plan(np.array(start), tuple(segments), t0=t0, meta=meta, model=model, status=status)
        with np.errstate(all="ignore"):
            reached = plan.boundary_states
    except _BUILD_ERRORS as exc:
        raise PlanFormatError(f"malformed plan: {_message(exc)}") from None
    if not np.all(np.isfinite(reached)):
        k = int(np.argmax(~np.all(np.isfinite(reached), axis=1))) - 1
        raise PlanFormatError(
            f"phases[{k}]: the exact state overflows (beyond about 1.8e308) at the end of this "
            "segment; its values are too large for the plan to be evaluated"
        )
    return plan


#: Errors of the segment readers and constructors that a malformed entry may raise.
_BUILD_ERRORS = (TypeError, ValueError, ArithmeticError, LookupError, AttributeError)


def _message(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _model(data: Mapping[str, Any]) -> ChainedForm:
    if "model" not in data:
        return SECOND_ORDER
    entry = data["model"]
    for key in ("order", "length"):
        if isinstance(entry, Mapping) and key in entry:
            fc.integer(entry[key], f"model.{key}")
    try:
        model = ChainedForm.from_dict(entry)
    except (TypeError, ValueError) as exc:
        raise PlanFormatError(f"malformed 'model' entry: {exc}") from None
    if model.n_states > limits.MAX_MODEL_STATES:
        raise PlanFormatError(
            f"the file's chained form {model} has {model.n_states} states, more than the "
            f"limit of {limits.MAX_MODEL_STATES}"
        )
    return model


def _meta(data: Mapping[str, Any], model: ChainedForm) -> dict[str, Any] | None:
    """The metadata; a ``goal`` (used by :func:`~chainedform.simulate`) must be a state."""
    if "meta" not in data or data["meta"] is None:
        return None
    meta = dict(fc.mapping(data["meta"], "'meta'"))
    if "goal" in meta:
        fc.real_list(meta["goal"], "meta.goal", length=model.n_states)
    return meta or None


def save_plan(plan: Plan, path: str | os.PathLike[str]) -> Path:
    """Write ``plan`` to a JSON file and return its path.

    Raises
    ------
    TypeError
        If ``plan`` is not a :class:`~chainedform.Plan` (save the plans of a
        :class:`~chainedform.BatchPlan` one at a time: ``batch[i]``).
    """
    _check_plan(plan, "save_plan")
    target = Path(path)
    target.write_text(json.dumps(plan_to_dict(plan), indent=2) + "\n", encoding="utf-8")
    return target


def _check_plan(plan: object, where: str) -> None:
    if isinstance(plan, Plan):
        return
    hint = ""
    if type(plan).__name__ == "BatchPlan":
        hint = "; a BatchPlan holds several plans: save them one at a time (batch[i])"
    raise TypeError(f"{where}: plan must be a chainedform.Plan, got {type(plan).__name__}{hint}")


def load_plan(path: str | os.PathLike[str]) -> Plan:
    """Read a plan from a JSON file written by :func:`save_plan`.

    Raises
    ------
    PlanFormatError
        If the file is not valid JSON, not a supported plan, malformed, or beyond the
        limits of the module docstring.
    FileNotFoundError
        If the file does not exist.
    """
    return plan_from_dict(fc.read_json_file(path), where=str(path))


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
    _check_plan(plan, "write_csv")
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
