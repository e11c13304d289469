"""The result of a closed-loop run: the simulated states and inputs, the reference, the
replanning events, and the errors against the goal (returned by
:func:`~chainedform.tracking.simulate_closed_loop`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray
from ..model import ChainedForm
from ..vehicles._base import Vehicle
from .reference import Reference
from .replan import ReplanEvent

__all__ = ["ClosedLoopResult"]


@dataclass(frozen=True, eq=False)
class ClosedLoopResult:
    """Result of :func:`simulate_closed_loop`.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Output times in s.
    states : ndarray, shape (m, n)
        True plant states (physical for a vehicle, chained for a plan).
    inputs : ndarray, shape (m, 2)
        Commanded, saturated inputs (the plant applies ``input_gain`` times these).
    reference_states : ndarray, shape (m, n)
        The tracked reference at ``t`` (plant coordinates; it jumps at replans).
    tracking_error : ndarray, shape (m,)
        ``max abs(states - reference_states)`` per time.
    goal : ndarray, shape (n,)
        Goal state (plant coordinates).
    events : tuple of ReplanEvent
        Every replan, in time order.
    references : tuple of Reference
        Every tracked reference (the plan first, then the replans).
    stop_reason : str
        One of :data:`~chainedform.tracking.replan.STOP_REASONS`.
    message : str
        A readable account of why the run stopped.
    vehicle : Vehicle or None
        The nominal vehicle (None for a plain plan).
    true_vehicle : Vehicle or None
        The vehicle actually simulated (parameters changed).
    n_rhs : int
        Plant right-hand-side evaluations.
    """

    t: FloatArray
    states: FloatArray
    inputs: FloatArray
    reference_states: FloatArray
    tracking_error: FloatArray
    goal: FloatArray
    events: tuple[ReplanEvent, ...]
    references: tuple[Reference, ...]
    stop_reason: str
    message: str
    vehicle: Vehicle | None
    true_vehicle: Vehicle | None
    n_rhs: int

    @property
    def model(self) -> ChainedForm:
        """The chained form of the plans."""
        return self.references[0].model

    @property
    def end_state(self) -> FloatArray:
        """True state at the last time, shape ``(n,)``."""
        return self.states[-1]

    @property
    def end_error(self) -> float:
        """``max abs(end_state - goal)`` over every component (plant units)."""
        return float(np.max(np.abs(self.end_state - self.goal)))

    @property
    def position_error(self) -> float:
        """Vehicle: distance (m) of the end ``(x, y)`` from the goal's. Plan: largest
        error of the chained coordinates ``xi``."""
        d = self.end_state - self.goal
        if self.vehicle is None:
            return float(np.max(np.abs(d[: self.model.length])))
        return float(math.hypot(d[0], d[1]))

    @property
    def angle_error(self) -> float | None:
        """Vehicle: ``abs`` of the end angle error in rad; None for a plan."""
        if self.vehicle is None:
            return None
        return float(abs(self.end_state[2] - self.goal[2]))

    @property
    def velocity_error(self) -> float:
        """Largest end velocity component (the goal is at rest for a vehicle): for a
        plan the largest error of the derivatives; 0 for a first-order vehicle."""
        d = self.end_state - self.goal
        if self.vehicle is None:
            return float(np.max(np.abs(d[self.model.length :]), initial=0.0))
        if self.vehicle.model.order == 1:
            return 0.0
        return float(np.max(np.abs(d[3:])))

    @property
    def peak_inputs(self) -> FloatArray:
        """Largest ``abs`` of each commanded input over the output times, ``(2,)``."""
        return np.max(np.abs(self.inputs), axis=0)

    @property
    def n_replans(self) -> int:
        """Number of replans (failed attempts included)."""
        return len(self.events)

    @property
    def duration(self) -> float:
        """Simulated time in s."""
        return float(self.t[-1] - self.t[0])

    def __repr__(self) -> str:
        return (
            f"ClosedLoopResult({self.stop_reason}: end error {self.end_error:.3e} after "
            f"{self.duration:.4g} s, {self.n_replans} replans)"
        )
