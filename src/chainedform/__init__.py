"""chainedform: exact motion planning for nonholonomic systems in chained form.

The second-order chained form ``xi1'' = u1, xi2'' = u2, xi3'' = xi2 u1`` with
state ``z = (xi1, xi2, xi3, xi1', xi2', xi3')``. Plans are data (a start state
and contiguous segments) with exact closed-form trajectories; planners are
selected by name through :func:`plan`; :func:`simulate` is the independent
numerical check.

Array convention everywhere: states have shape ``(..., 6)``, inputs ``(..., 2)``,
time series ``(n_times, 6)``; batches add a leading dimension ``N``.
"""

from importlib.metadata import PackageNotFoundError, version

from .batch import BatchPlan
from .errors import ChartError, InfeasibleError, NotAtRestError, PlanFormatError, SolverError
from .harmonic import HarmonicSegment
from .io import load_plan, plan_from_dict, plan_to_dict, save_plan, write_csv
from .model import SECOND_ORDER, ChainedForm
from .paper import compare_with_paper, paper_example
from .planners import PlannerSpec, available_methods, get_method, plan, register_method
from .plans import Plan
from .plotting import plot_path, plot_time_series
from .polynomial import PolynomialSegment
from .profiles import (
    BangBang,
    MinimumEnergy,
    Profile,
    Sinusoid,
    available_profiles,
    get_profile,
    min_duration,
    register_profile,
)
from .segments import Phase, Segment, register_segment_kind
from .simulate import SimulationResult, simulate
from .vehicles import (
    PVTOL,
    Hovercraft,
    PPRArm,
    VehicleTrajectory,
    plan_vehicle,
    simulate_vehicle,
)

try:
    __version__ = version("chainedform")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = [
    "PVTOL",
    "SECOND_ORDER",
    "BangBang",
    "BatchPlan",
    "ChainedForm",
    "ChartError",
    "HarmonicSegment",
    "Hovercraft",
    "InfeasibleError",
    "MinimumEnergy",
    "NotAtRestError",
    "PPRArm",
    "Phase",
    "Plan",
    "PlanFormatError",
    "PlannerSpec",
    "PolynomialSegment",
    "Profile",
    "Segment",
    "SimulationResult",
    "Sinusoid",
    "SolverError",
    "VehicleTrajectory",
    "__version__",
    "available_methods",
    "available_profiles",
    "compare_with_paper",
    "get_method",
    "get_profile",
    "load_plan",
    "min_duration",
    "paper_example",
    "plan",
    "plan_from_dict",
    "plan_to_dict",
    "plan_vehicle",
    "plot_path",
    "plot_time_series",
    "register_method",
    "register_profile",
    "register_segment_kind",
    "save_plan",
    "simulate",
    "simulate_vehicle",
    "write_csv",
]
