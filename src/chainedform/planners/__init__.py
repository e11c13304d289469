"""Planning methods, selected by name through :func:`plan`.

Importing this package registers the built-in methods.
"""

from . import state_switching as _state_switching  # noqa: F401  (registers the method)
from ._registry import PlannerSpec, available_methods, get_method, plan, register_method

__all__ = ["PlannerSpec", "available_methods", "get_method", "plan", "register_method"]
