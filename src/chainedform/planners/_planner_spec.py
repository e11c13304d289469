"""Private: a registered planning method and the check that it supports a problem.

:class:`PlannerSpec` is what :mod:`._registry` stores per method name;
:meth:`PlannerSpec.check` refuses a problem whose model, batch or moving states
the method does not declare, naming the methods that do.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..errors import NotAtRestError
from ..model import ChainedForm
from ..problem import PROBLEM_OPTIONS, Problem
from ._capabilities import Capabilities

__all__ = ["PlannerSpec", "Solver", "Supporting", "others"]

Solver = Callable[..., Any]
#: ``supporting(model, *, moving_start=, moving_goal=, batch=)``: the names of the methods
#: that declare a combination (:func:`._registry.methods_supporting`), for the messages.
Supporting = Callable[..., tuple[str, ...]]

#: (method, model) pairs that passed the capability checks for one problem at rest.
_SUPPORTED: set[tuple[str, ChainedForm]] = set()
#: The same pairs by the model's identity, for the models planned with (a model's hash is
#: computed field by field in Python); it holds the model, so its ``id`` stays its own.
_SUPPORTED_IDS: dict[tuple[str, int], ChainedForm] = {}
_MAX_SUPPORTED_IDS = 64


def others(names: tuple[str, ...]) -> str:
    """Method names for a message: comma-separated, or ``"none"``."""
    return ", ".join(names) if names else "none"


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planning method.

    Parameters
    ----------
    name : str
        Name passed as ``method=``.
    function : callable
        ``function(start, goal, **options) -> Plan`` for one problem (for methods
        registered with :func:`register_planner`: :func:`plan` with this method).
    options : frozenset of str
        Keyword options the method accepts (its own and the problem bounds it
        honours); others are rejected.
    batch : callable, optional
        ``batch(start, goal, **options) -> BatchPlan`` of a method registered with
        :func:`register_method` that plans ``(N, k)`` arrays at once.
    summary : str
        One line shown in listings and errors.
    capabilities : Capabilities
        What the method supports (models, moving starts, bounds, batch).
    solve : callable, optional
        ``solve(problem, **options) -> Plan`` (or ``BatchPlan`` for a batch problem).
    """

    name: str
    function: Callable[..., Any]
    options: frozenset[str]
    batch: Callable[..., Any] | None = None
    summary: str = ""
    capabilities: Capabilities = field(default_factory=Capabilities)
    solve: Solver | None = None

    @property
    def method_options(self) -> frozenset[str]:
        """The method's own options (without the problem bounds)."""
        return self.options - set(PROBLEM_OPTIONS)

    def supports(self, model: ChainedForm) -> bool:
        """Whether the method plans for ``model``."""
        return model in self.capabilities.models

    def check(self, problem: Problem, supporting: Supporting) -> None:
        """Raise unless the method declares ``problem``'s model, batch and moving states.

        Raises
        ------
        ValueError
            For a model, or a batch, the method does not plan.
        NotAtRestError
            For a moving start or goal the method does not accept.
        """
        rest = problem._rest  # the fields behind start_at_rest, goal_at_rest and is_batch
        simple = rest[0] and rest[1] and problem._values is not None
        model = problem.model
        name = self.name
        if simple:  # checked before: a dictionary or set lookup
            if _SUPPORTED_IDS.get((name, id(model))) is model:
                return
            if (name, model) in _SUPPORTED:
                _remember(name, model)
                return
        caps = self.capabilities
        if model not in caps.models:
            raise ValueError(
                f"method {name!r} does not plan for {model} (it supports "
                f"{caps.models.describe()}); methods for this model: {others(supporting(model))}"
            )
        if problem.is_batch and model not in caps.batch:
            raise ValueError(
                f"method {name!r} plans one problem at a time for {model}; call it per "
                f"problem (batch-capable methods: {others(supporting(model, batch=True))})"
            )
        if not problem.goal_at_rest and model not in caps.moving_goal:
            raise NotAtRestError(
                f"goal must be at rest (all derivatives zero) for method {name!r}; give the "
                f"{model.length} positions only (methods that accept a moving goal: "
                f"{others(supporting(model, moving_goal=True))})"
            )
        if not problem.start_at_rest and model not in caps.moving_start:
            raise NotAtRestError(
                f"start must be at rest (all derivatives zero) for method {name!r} on "
                f"{model}; give the {model.length} positions only, or use a method that "
                f"accepts moving starts: {others(supporting(model, moving_start=True))}"
            )
        if simple:
            _SUPPORTED.add((name, model))
            _remember(name, model)


def _remember(name: str, model: ChainedForm) -> None:
    if len(_SUPPORTED_IDS) < _MAX_SUPPORTED_IDS:
        _SUPPORTED_IDS[(name, id(model))] = model
