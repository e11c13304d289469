"""Replanning: an event-triggered supervisor that plans again from the measured state.

Tracking alone cannot finish a motion of a chained form: at the goal the
linearisation loses controllability of the last coordinates, and no smooth
time-invariant feedback stabilises it (Brockett's condition fails). What is left
at the end of a plan is removed by planning again, from the *measured* state
(moving, in general) to the goal, with a planner that accepts moving starts, and
tracking the new plan. The supervisor decides when:

* at the end of every plan (always): stop if the measured end error is at most
  ``tolerance``, or if ``budget`` replans were made; otherwise replan;
* optionally at every switch of the plan being tracked (``on_switch``);
* optionally when the measured tracking error exceeds ``error_threshold``.

Every replan is recorded as a :class:`ReplanEvent`, and the run's stop reason says
why it ended (:data:`STOP_REASONS`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import FloatArray, positive_float
from ..errors import ChartError
from ..planners import get_method, methods_supporting, plan
from ..plans import Plan
from ..vehicles import VehicleTrajectory
from ..vehicles.chart import chart_bound
from .reference import Reference

__all__ = [
    "STOP_REASONS",
    "TRIGGERS",
    "ReplanEvent",
    "Replanning",
    "Supervisor",
    "replanning_methods",
]

#: Why a closed-loop run ended.
STOP_REASONS = (
    "converged",  # the measured end error is within the tolerance
    "finished",  # the plan ended and no replanning was asked for
    "budget",  # the replanning budget is spent
    "replanning_failed",  # the planner could not plan from the measured state
    "left_chart",  # the measured state left the chart of the chained form
    "integration_failed",  # the integrator failed (the run diverged)
)

#: What triggered a replan.
TRIGGERS = ("end", "switch", "threshold")

#: Relative margin kept inside the chart bound handed to planners that honour ``max_abs_xi2``.
CHART_MARGIN = 1e-9

#: Options that fix a replan's timing themselves (no ``total_duration`` is added).
_TIMING_OPTIONS = frozenset({"total_duration", "phase_duration", "max_input", "stage_duration"})


def replanning_methods(model: Any) -> tuple[str, ...]:
    """Registered planners that can replan from a measured state of ``model``.

    On order 1 every state is at rest, so every planner of the model qualifies;
    otherwise the planner must declare moving starts on ``model``.
    """
    return methods_supporting(model, moving_start=getattr(model, "order", 2) >= 2)


@dataclass(frozen=True)
class Replanning:
    """How and when to plan again from the measured state.

    Parameters
    ----------
    method : str, default "min_energy"
        A planner that accepts moving starts on the tracked model
        (:func:`replanning_methods`).
    options : mapping, optional
        The planner's options (e.g. ``{"sequence": "two_level", "max_input": (1, 1)}``
        for state switching).
    duration : float, optional
        ``total_duration`` (s) of a replan made at the end of a plan; a replan
        made earlier takes the larger of this and the time left. Default: the
        first plan's duration. Not used when ``options`` fix the timing
        (``total_duration``, ``phase_duration``, ``max_input``, ``stage_duration``)
        or the method has no ``total_duration``.
    on_switch : bool, default False
        Also replan at every switch of the plan being tracked.
    error_threshold : float, optional
        Also replan when the measured tracking error (largest component of
        ``measured - reference``, plant coordinates) exceeds it.
    tolerance : float, default 1e-4
        Stop when the measured end error (largest component of
        ``measured - goal``) is at most this.
    budget : int, default 5
        Largest number of replans, ``>= 1``.
    """

    method: str = "min_energy"
    options: Mapping[str, Any] = field(default_factory=dict)
    duration: float | None = None
    on_switch: bool = False
    error_threshold: float | None = None
    tolerance: float = 1e-4
    budget: int = 5

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.method, str):
            raise TypeError(f"method must be a planner name, got {self.method!r}")
        spec = get_method(self.method)  # ValueError listing the methods
        if not isinstance(self.options, Mapping):
            raise TypeError(f"options must be a mapping, got {type(self.options).__name__}")
        options = dict(self.options)
        unknown = sorted(set(options) - spec.options)
        if unknown:
            raise TypeError(
                f"options: {self.method} has no option(s) {', '.join(unknown)}; its options are "
                f"{', '.join(sorted(spec.options))}"
            )
        if "model" in options:
            raise TypeError("options: the model is the tracked plan's; leave 'model' out")
        set_(self, "options", options)
        if self.duration is not None:
            set_(self, "duration", positive_float(self.duration, "duration"))
            if "total_duration" not in spec.capabilities.bounds:
                raise ValueError(
                    f"duration: {self.method} takes no total_duration; leave duration out and "
                    "set the planner's own timing in options"
                )
            fixed = sorted(_TIMING_OPTIONS & set(options))
            if fixed:
                raise ValueError(
                    f"duration: options already fix the timing ({', '.join(fixed)}); give one "
                    "or the other"
                )
        for name in ("on_switch",):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.error_threshold is not None:
            set_(self, "error_threshold", positive_float(self.error_threshold, "error_threshold"))
        set_(self, "tolerance", positive_float(self.tolerance, "tolerance"))
        budget = self.budget
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)):
            raise TypeError(f"budget must be an integer >= 1, got {budget!r}")
        if budget < 1:
            raise ValueError(
                f"budget must be an integer >= 1 (the number of replans allowed), got {budget}; "
                "for no replanning pass replanning=None"
            )
        set_(self, "budget", int(budget))

    @property
    def label(self) -> str:
        """Short description for tables."""
        return f"replanning ({self.method})"


@dataclass(frozen=True, eq=False)
class ReplanEvent:
    """One decision of the supervisor to plan again.

    Attributes
    ----------
    time : float
        Global time in s.
    trigger : {"end", "switch", "threshold"}
    error : float
        Measured error that led to it: end error (``"end"``, ``"switch"``) or tracking
        error (``"threshold"``), largest state component (plant coordinates).
    method : str
    plan : Plan or None
        The new plan (None when planning failed).
    reason : str
        Why planning failed (empty on success).
    """

    time: float
    trigger: str
    error: float
    method: str
    plan: Plan | None
    reason: str = ""

    @property
    def ok(self) -> bool:
        """Whether a plan was made."""
        return self.plan is not None

    @property
    def duration(self) -> float:
        """Duration of the new plan in s (NaN on failure)."""
        return float("nan") if self.plan is None else self.plan.duration


class Supervisor:
    """Runs a :class:`Replanning` policy along one closed-loop simulation.

    Parameters
    ----------
    replanning : Replanning
    first : Reference
        The first tracked reference (fixes the model, the vehicle and the goal).
    max_angle : float
        Largest ``abs(th)`` (rad) a replanned vehicle motion may reach.
    """

    def __init__(self, replanning: Replanning, first: Reference, max_angle: float) -> None:
        if not isinstance(replanning, Replanning):
            raise TypeError(f"replanning must be a Replanning, got {type(replanning).__name__}")
        model = first.model
        allowed = replanning_methods(model)
        if replanning.method not in allowed:
            raise ValueError(
                f"replanning: {replanning.method} cannot plan from a moving start on {model}; "
                f"methods that can: {', '.join(allowed) or 'none'}"
            )
        self.policy = replanning
        self.first = first
        self.goal = first.goal
        self.max_angle = max_angle
        self.events: list[ReplanEvent] = []
        spec = get_method(replanning.method)
        options = dict(replanning.options)
        self._timed = "total_duration" in spec.capabilities.bounds and not (
            _TIMING_OPTIONS & set(options)
        )
        self._duration = (
            replanning.duration if replanning.duration is not None else first.plan.duration
        )
        vehicle = first.vehicle
        if (
            vehicle is not None
            and vehicle.heading_index == 1
            and "max_abs_xi2" in spec.capabilities.bounds
            and "max_abs_xi2" not in options
        ):
            # Shaded by 1e-9 relative: a plan may touch its bound within the planner's
            # rounding slack, which the chart check would refuse.
            options["max_abs_xi2"] = chart_bound(max_angle) * (1.0 - CHART_MARGIN)
        self._options = options

    @property
    def n_replans(self) -> int:
        """Replans made so far (failed attempts included)."""
        return len(self.events)

    @property
    def budget_left(self) -> bool:
        """Whether another replan is allowed."""
        return self.n_replans < self.policy.budget

    def switch_times(self, reference: Reference) -> FloatArray:
        """Times at which to replan mid-plan (the switches, if asked for)."""
        if not self.policy.on_switch:
            return np.zeros(0)
        return np.asarray(reference.switch_times, dtype=np.float64)

    @property
    def threshold(self) -> float | None:
        """Tracking-error threshold, or None."""
        return self.policy.error_threshold

    def converged(self, end_error: float) -> bool:
        """Whether a measured end error is within the tolerance."""
        return end_error <= self.policy.tolerance

    def replan(
        self, t: float, trigger: str, error: float, measured: FloatArray, remaining: float
    ) -> Reference | None:
        """Plan from a measured plant state at global time ``t``; None if planning failed.

        Parameters
        ----------
        t : float
            Global time (s) of the event.
        trigger : {"end", "switch", "threshold"}
        error : float
            The measured error behind the decision (recorded).
        measured : ndarray, shape (n,)
            Measured plant state (physical for a vehicle).
        remaining : float
            Time (s) left on the plan being tracked.

        Raises
        ------
        ChartError
            If the measured vehicle state is outside the chart (no chained state).
        """
        first = self.first
        vehicle = first.vehicle
        z = measured if vehicle is None else vehicle.to_chained(measured)
        options = dict(self._options)
        if self._timed:
            options["total_duration"] = max(self._duration, remaining)
        method = self.policy.method
        model = first.model
        try:
            new = plan(z, self.goal, model=model, method=method, **options)
            if not isinstance(new, Plan):
                raise TypeError(f"{method} returned {type(new).__name__}, not a Plan")
            if vehicle is not None:
                VehicleTrajectory(vehicle, new, self.max_angle)  # the chart check
        except ChartError as exc:
            self._record(t, trigger, error, None, f"ChartError: {_one_line(exc)}")
            return None
        except (ValueError, TypeError, RuntimeError) as exc:
            self._record(t, trigger, error, None, f"{type(exc).__name__}: {_one_line(exc)}")
            return None
        self._record(t, trigger, error, new, "")
        return Reference(new, t, vehicle)

    def _record(self, t: float, trigger: str, error: float, new: Plan | None, why: str) -> None:
        self.events.append(ReplanEvent(t, trigger, error, self.policy.method, new, why))


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300]
