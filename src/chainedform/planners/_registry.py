"""The registry of named planning methods behind :func:`chainedform.plan`.

A method is registered with :func:`register_planner`: a ``solve(problem, **options)``
function that receives a validated :class:`~chainedform.Problem`, the names of its
own options, and its :class:`Capabilities`. :func:`plan` builds the problem once,
refuses combinations the method does not declare (naming the methods that do),
and calls it.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, overload

import numpy as np
from numpy.typing import ArrayLike

from .._validation import reject_unknown_options
from ..model import ChainedForm
from ..problem import PROBLEM_OPTIONS, Problem, as_model
from ._capabilities import PAPER_MODEL, Capabilities
from ._listing import MethodTable, describe_method
from ._planner_spec import PlannerSpec, Solver, others

if TYPE_CHECKING:
    from ..batch import BatchPlan
    from ..plans import Plan
    from ..polynomial_batch import PolynomialBatchPlan

__all__ = [
    "DEFAULT_METHOD",
    "PlannerSpec",
    "available_methods",
    "default_method",
    "get_method",
    "methods",
    "methods_supporting",
    "plan",
    "register_method",
    "register_planner",
]


_METHODS: dict[str, PlannerSpec] = {}
#: The modules of the built-in methods, imported (and so registered) on the first lookup:
#: importing them costs more than the rest of ``import chainedform``.
_BUILTIN_MODULES = ("holonomy", "min_energy", "min_time", "murray_sastry", "ocp", "state_switching")
_builtins_loaded = False


def _load_builtins() -> None:
    global _builtins_loaded
    if not _builtins_loaded:
        _builtins_loaded = True  # first: the modules register themselves through this module
        for module in _BUILTIN_MODULES:
            importlib.import_module(f"{__package__}.{module}")


def register_method(
    name: str,
    function: Callable[..., Any],
    *,
    options: set[str] | frozenset[str],
    batch: Callable[..., Any] | None = None,
    summary: str = "",
) -> PlannerSpec:
    """Register ``function(start, goal, **options) -> Plan`` for the paper's system only.

    Methods for other chained forms, or that want a validated problem, use
    :func:`register_planner`.
    """
    _load_builtins()
    if name in _METHODS:
        raise ValueError(f"a planning method named {name!r} is already registered")
    caps = Capabilities(models=PAPER_MODEL, batch=PAPER_MODEL if batch else Capabilities().batch)
    spec = PlannerSpec(name, function, frozenset(options), batch, summary, caps)
    _METHODS[name] = spec
    return spec


def register_planner(
    name: str,
    solve: Solver,
    *,
    options: set[str] | frozenset[str],
    capabilities: Capabilities,
    summary: str = "",
) -> PlannerSpec:
    """Register ``solve(problem, **options)`` under ``name`` and return its spec.

    Parameters
    ----------
    name : str
    solve : callable
        ``solve(problem: Problem, **options) -> Plan``; for a batch problem (only on
        the models of ``capabilities.batch``) it returns a ``BatchPlan``.
    options : set of str
        The method's own keyword options.
    capabilities : Capabilities
        What it supports; :func:`plan` refuses everything else.
    summary : str
    """
    _load_builtins()
    if name in _METHODS:
        raise ValueError(f"a planning method named {name!r} is already registered")

    def function(start: ArrayLike, goal: ArrayLike, **opts: Any) -> Any:
        return plan(start, goal, method=name, **opts)

    function.__name__ = name
    function.__doc__ = f"``plan(start, goal, method={name!r}, **options)``."
    spec = PlannerSpec(
        name,
        function,
        frozenset(options) | capabilities.bounds,
        None,
        summary,
        capabilities,
        solve,
    )
    _METHODS[name] = spec
    return spec


def available_methods() -> tuple[str, ...]:
    """Names of the registered planning methods."""
    _load_builtins()
    return tuple(sorted(_METHODS))


def methods(model: ChainedForm | None = None) -> MethodTable:
    """Every registered planning method with its options, defaults and capabilities.

    Parameters
    ----------
    model : ChainedForm, optional
        List only the methods that plan for this chained form (default: all).

    Returns
    -------
    MethodTable
        One row per method, sorted by name: its own options with their defaults (read
        from its ``solve`` function), the problem bounds it honours, and the models on
        which it plans, accepts moving starts and goals, and plans batches. Printing it
        gives a table with one line per method (the ``chainedform methods`` command
        prints the same); ``methods()["ocp"]`` is one row.

    Examples
    --------
    >>> import chainedform as cf
    >>> "min_energy" in cf.methods().names
    True
    >>> cf.methods()["ocp"].option("n_intervals").default
    100
    """
    names = available_methods() if model is None else methods_supporting(as_model(model))
    return MethodTable(tuple(describe_method(_METHODS[name]) for name in names))


def get_method(name: str) -> PlannerSpec:
    """The spec registered under ``name``; ``ValueError`` listing the choices otherwise."""
    _load_builtins()
    try:
        return _METHODS[name]
    except (KeyError, TypeError):
        close = (
            difflib.get_close_matches(name.replace("-", "_"), available_methods(), n=1)
            if isinstance(name, str)
            else []
        )
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(
            f"unknown method {name!r}{hint}; available methods: {', '.join(available_methods())}"
        ) from None


def methods_supporting(
    model: ChainedForm,
    *,
    moving_start: bool = False,
    moving_goal: bool = False,
    batch: bool = False,
    bounds: frozenset[str] | set[str] = frozenset(),
) -> tuple[str, ...]:
    """Names of the methods that declare support for this combination."""
    out = []
    for name in available_methods():
        caps = _METHODS[name].capabilities
        if model not in caps.models:
            continue
        if moving_start and model not in caps.moving_start:
            continue
        if moving_goal and model not in caps.moving_goal:
            continue
        if batch and model not in caps.batch:
            continue
        if not set(bounds) <= caps.bounds:
            continue
        out.append(name)
    return tuple(out)


#: The preferred method, used whenever it supports the model.
DEFAULT_METHOD = "state_switching"


def default_method(model: ChainedForm) -> str:
    """The method used when none is named: state switching where it plans for ``model``,
    otherwise the first registered method (by name) that does.

    Raises
    ------
    ValueError
        If no registered method declares support for ``model``.
    """
    supporting = methods_supporting(model)
    if DEFAULT_METHOD in supporting:
        return DEFAULT_METHOD
    if not supporting:
        raise ValueError(f"no registered planning method plans for {model}")
    return supporting[0]


def _is_batch(value: ArrayLike) -> bool:
    return np.ndim(value) >= 2 if not isinstance(value, (str, bytes)) else False


@overload
def plan(
    start: Sequence[float],
    goal: Sequence[float],
    *,
    model: ChainedForm | None = None,
    method: str = "state_switching",
    **options: Any,
) -> Plan: ...


@overload
def plan(
    start: Sequence[Sequence[float]],
    goal: ArrayLike,
    *,
    model: ChainedForm | None = None,
    method: str = "state_switching",
    **options: Any,
) -> BatchPlan | PolynomialBatchPlan: ...


@overload
def plan(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    model: ChainedForm | None = None,
    method: str = "state_switching",
    **options: Any,
) -> Any: ...


def plan(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    model: ChainedForm | None = None,
    method: str = "state_switching",
    **options: Any,
) -> Any:
    """Plan a motion of a chained form from ``start`` to ``goal``.

    Every method, with its options and their defaults, the bounds it honours and the
    models and starts it supports, is listed by :func:`methods`
    (``print(chainedform.methods())``, or the ``chainedform methods`` command); each
    method's options are described by its function in ``chainedform.planners``
    (``state_switching.state_switching``, ``min_energy.min_energy``, ``ocp.ocp``, ...).

    Parameters
    ----------
    start, goal : array_like, shape (n,) or (n k,), or (N, n) / (N, n k) for a batch
        ``n = model.length`` positions of an equilibrium, or full states
        ``(xi1..xin, xi1'..xin', ..., xi1^(k-1)..xin^(k-1))``. Which derivatives
        may be non-zero depends on the method (``get_method(m).capabilities``).
    model : ChainedForm, optional
        The chained form; ``None`` is the paper's ``ChainedForm(order=2, length=3)``.
    method : str
        A registered method, see :func:`methods`.
    **options
        Keyword options of the method, and the problem bounds ``total_duration``,
        ``max_input``, ``max_abs_xi2`` where the method honours them; unknown
        options raise ``TypeError``.

    Returns
    -------
    Plan or BatchPlan or PolynomialBatchPlan
        A :class:`~chainedform.Plan` for one problem; a batch when ``start`` or ``goal``
        is 2-D (:func:`plan_batch` is the same call, typed and checked as a batch). For
        type checkers the result is a ``Plan`` when both are sequences of numbers, a batch
        when ``start`` is a sequence of sequences, and unknown (``Any``) for arrays.

    Raises
    ------
    ValueError, TypeError
        For a bad argument, an unknown option, or a model, batch or moving state the
        method does not support (the message names the methods that do).
    """
    spec = _METHODS.get(method) if isinstance(method, str) else None
    if spec is None:
        spec = get_method(method)
    if options and not options.keys() <= spec.options:
        reject_unknown_options(options, set(spec.options), f"method {method!r}")
    if spec.solve is None:
        if as_model(model) != as_model(None):
            raise ValueError(
                f"method {method!r} plans for the paper's system only; methods for {model}: "
                f"{others(methods_supporting(as_model(model)))}"
            )
        if _is_batch(start) or _is_batch(goal):
            if spec.batch is None:
                raise ValueError(
                    f"method {method!r} plans one problem at a time; call it per problem "
                    f"(batch-capable methods: "
                    f"{others(methods_supporting(as_model(None), batch=True))})"
                )
            return spec.batch(start, goal, **options)
        return spec.function(start, goal, **options)
    if options:
        bounds = {k: options.pop(k) for k in PROBLEM_OPTIONS if k in options}
        problem = Problem.build(start, goal, model=model, **bounds)
    else:  # the common call: no keyword to sort
        problem = Problem.build(start, goal, model=model)
    spec.check(problem, methods_supporting)
    result = spec.solve(problem, **options)
    if getattr(result, "status", None) is None:
        # Every plan is checked before it is returned: planners that do not record their
        # own verification are verified here on the exact end state.
        from ._verify import verify_result

        verify_result(result, problem, spec.name)
    return result
