"""Private: the plan-file format name, its version, and JSON conversion of metadata."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["PLAN_FORMAT", "PLAN_VERSION", "jsonable"]

PLAN_FORMAT = "chainedform.plan"
PLAN_VERSION = 1


def jsonable(value: Any) -> Any:
    """``value`` with numpy arrays and scalars replaced by JSON-compatible Python values."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value
