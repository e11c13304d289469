"""Planning methods, selected by name through :func:`plan`.

The built-in methods (one module each) register themselves on the first lookup of a
method (:func:`plan`, :func:`get_method`, :func:`available_methods`, ...).
"""

from ._capabilities import ANY_MODEL, NO_MODEL, PAPER_MODEL, Capabilities, ModelSet
from ._plan_batch import plan_batch
from ._registry import (
    DEFAULT_METHOD,
    PlannerSpec,
    available_methods,
    default_method,
    get_method,
    methods,
    methods_supporting,
    plan,
    register_method,
    register_planner,
)

__all__ = [
    "ANY_MODEL",
    "DEFAULT_METHOD",
    "NO_MODEL",
    "PAPER_MODEL",
    "Capabilities",
    "ModelSet",
    "PlannerSpec",
    "available_methods",
    "default_method",
    "get_method",
    "methods",
    "methods_supporting",
    "plan",
    "plan_batch",
    "register_method",
    "register_planner",
]
