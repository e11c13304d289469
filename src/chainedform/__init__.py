"""chainedform: exact motion planning for nonholonomic systems in chained form.

Chained forms of any order ``k`` and length ``n`` (:class:`ChainedForm`):
``xi1^(k) = u1``, ``xi2^(k) = u2``, ``xi_j^(k) = xi_{j-1} u1``. The default is the
paper's second-order chain ``xi1'' = u1, xi2'' = u2, xi3'' = xi2 u1`` with state
``z = (xi1, xi2, xi3, xi1', xi2', xi3')``; order 1 is the kinematic form of the
unicycle (``n = 3``), the car (``n = 4``) and trailer systems. Plans are data (a
start state and contiguous segments) with exact closed-form trajectories;
planners are selected by name through :func:`plan`, which validates a
:class:`Problem` once and checks the method's declared capabilities;
:func:`simulate` is the independent numerical check.

Array convention everywhere: states have shape ``(..., n_states)`` with
``n_states = n k`` in derivative-major order ``(xi1..xin, xi1'..xin', ...)``
(``(..., 6)`` for the paper's system), inputs ``(..., 2)``, time series
``(n_times, n_states)``; batches add a leading dimension ``N``.
"""

from importlib import import_module
from typing import TYPE_CHECKING, Any

from .batch import BatchPlan
from .errors import ChartError, InfeasibleError, NotAtRestError, PlanFormatError, SolverError
from .fourier import FourierSegment
from .harmonic import HarmonicSegment
from .io import load_plan, plan_from_dict, plan_to_dict, save_plan, write_csv
from .model import SECOND_ORDER, ChainedForm
from .paper import compare_with_paper, paper_example
from .planners import (
    Capabilities,
    ModelSet,
    PlannerSpec,
    available_methods,
    get_method,
    methods,
    methods_supporting,
    plan,
    plan_batch,
    register_method,
    register_planner,
)
from .plans import Plan
from .polynomial import PolynomialSegment
from .polynomial_batch import PolynomialBatchPlan
from .problem import Problem
from .profiles import (
    BangBang,
    MinimumEnergy,
    PiecewiseProfile,
    Profile,
    Sinusoid,
    available_profiles,
    get_profile,
    min_duration,
    register_profile,
)
from .segments import Phase, Segment, register_segment_kind
from .simulate import SimulationResult, simulate

if TYPE_CHECKING:  # loaded on first use (see __getattr__): they pull in matplotlib and scipy
    __version__: str
    from .plotting import plot_path, plot_time_series
    from .vehicles import (
        PVTOL,
        Hovercraft,
        KinematicCar,
        PPRArm,
        Unicycle,
        VehicleTrajectory,
        plan_vehicle,
        simulate_vehicle,
    )

# Public names whose modules import matplotlib or scipy.optimize: imported on first access,
# so that ``import chainedform`` stays light.
_LAZY = {
    "plot_path": "plotting",
    "plot_time_series": "plotting",
    "PVTOL": "vehicles",
    "Hovercraft": "vehicles",
    "KinematicCar": "vehicles",
    "PPRArm": "vehicles",
    "Unicycle": "vehicles",
    "VehicleTrajectory": "vehicles",
    "plan_vehicle": "vehicles",
    "simulate_vehicle": "vehicles",
}


def __getattr__(name: str) -> Any:
    """Import the module of a lazily loaded public name on first access (PEP 562)."""
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            found = version("chainedform")
        except PackageNotFoundError:  # pragma: no cover - running from a source tree
            found = "0.0.0"
        globals()[name] = found
        return found
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'chainedform' has no attribute {name!r}")
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | {"__version__"})


__all__ = [
    "PVTOL",
    "SECOND_ORDER",
    "BangBang",
    "BatchPlan",
    "Capabilities",
    "ChainedForm",
    "ChartError",
    "FourierSegment",
    "HarmonicSegment",
    "Hovercraft",
    "InfeasibleError",
    "KinematicCar",
    "MinimumEnergy",
    "ModelSet",
    "NotAtRestError",
    "PPRArm",
    "Phase",
    "PiecewiseProfile",
    "Plan",
    "PlanFormatError",
    "PlannerSpec",
    "PolynomialBatchPlan",
    "PolynomialSegment",
    "Problem",
    "Profile",
    "Segment",
    "SimulationResult",
    "Sinusoid",
    "SolverError",
    "Unicycle",
    "VehicleTrajectory",
    "__version__",
    "available_methods",
    "available_profiles",
    "compare_with_paper",
    "get_method",
    "get_profile",
    "load_plan",
    "methods",
    "methods_supporting",
    "min_duration",
    "paper_example",
    "plan",
    "plan_batch",
    "plan_from_dict",
    "plan_to_dict",
    "plan_vehicle",
    "plot_path",
    "plot_time_series",
    "register_method",
    "register_planner",
    "register_profile",
    "register_segment_kind",
    "save_plan",
    "simulate",
    "simulate_vehicle",
    "write_csv",
]
