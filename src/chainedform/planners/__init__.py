"""Planning methods, selected by name through :func:`plan`.

Importing this package registers the built-in methods.
"""

from . import holonomy as _holonomy  # noqa: F401  (registers the method)
from . import min_energy as _min_energy  # noqa: F401  (registers the method)
from . import min_time as _min_time  # noqa: F401  (registers the method)
from . import murray_sastry as _murray_sastry  # noqa: F401  (registers the method)
from . import ocp as _ocp  # noqa: F401  (registers the method; CasADi is lazy)
from . import state_switching as _state_switching  # noqa: F401  (registers the method)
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
