"""The registry of named planning methods behind :func:`chainedform.plan`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import reject_unknown_options

__all__ = ["PlannerSpec", "available_methods", "get_method", "plan", "register_method"]


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planning method.

    Parameters
    ----------
    name : str
        Name passed as ``method=``.
    function : callable
        ``function(start, goal, **options) -> Plan`` for one problem.
    options : frozenset of str
        Keyword options the method accepts; others are rejected.
    batch : callable, optional
        ``batch(start, goal, **options) -> BatchPlan`` for ``(N, k)`` arrays,
        vectorised over problems.
    summary : str
        One line shown by ``chainedform methods`` and in errors.
    """

    name: str
    function: Callable[..., Any]
    options: frozenset[str]
    batch: Callable[..., Any] | None = None
    summary: str = ""


_METHODS: dict[str, PlannerSpec] = {}


def register_method(
    name: str,
    function: Callable[..., Any],
    *,
    options: set[str] | frozenset[str],
    batch: Callable[..., Any] | None = None,
    summary: str = "",
) -> PlannerSpec:
    """Register a planning method under ``name`` and return its spec."""
    if name in _METHODS:
        raise ValueError(f"a planning method named {name!r} is already registered")
    spec = PlannerSpec(name, function, frozenset(options), batch, summary)
    _METHODS[name] = spec
    return spec


def available_methods() -> tuple[str, ...]:
    """Names of the registered planning methods."""
    return tuple(sorted(_METHODS))


def get_method(name: str) -> PlannerSpec:
    """The spec registered under ``name``; ``ValueError`` listing the choices otherwise."""
    try:
        return _METHODS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown method {name!r}; available methods: {', '.join(available_methods())}"
        ) from None


def _is_batch(value: ArrayLike) -> bool:
    if isinstance(value, np.ndarray):
        return value.ndim >= 2
    if isinstance(value, (list, tuple)):
        return bool(value) and isinstance(value[0], (list, tuple, np.ndarray))
    return False


def plan(
    start: ArrayLike, goal: ArrayLike, *, method: str = "state_switching", **options: Any
) -> Any:
    """Plan a motion of the second-order chained form from ``start`` to ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (3,) or (6,), or (N, 3) / (N, 6) for a batch
        Positions ``(xi1, xi2, xi3)`` of an equilibrium, or full states
        ``(xi1, xi2, xi3, xi1', xi2', xi3')``. Which velocities are allowed
        depends on the method (the paper's state switching needs rest).
    method : str
        A registered method, see :func:`available_methods`.
    **options
        Keyword options of the method; unknown options raise ``TypeError``.

    Returns
    -------
    Plan or BatchPlan
        A :class:`~chainedform.Plan` for one problem; a
        :class:`~chainedform.BatchPlan` when ``start`` or ``goal`` is 2-D.
    """
    spec = get_method(method)
    reject_unknown_options(options, set(spec.options), f"method {method!r}")
    if _is_batch(start) or _is_batch(goal):
        if spec.batch is None:
            raise ValueError(
                f"method {method!r} plans one problem at a time; call it per problem "
                f"(batch-capable methods: "
                f"{', '.join(n for n, s in _METHODS.items() if s.batch) or 'none'})"
            )
        return spec.batch(start, goal, **options)
    return spec.function(start, goal, **options)
