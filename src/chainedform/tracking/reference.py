"""The reference a controller tracks: a plan placed on the clock, evaluated fast.

A :class:`Reference` is a :class:`~chainedform.Plan` shifted to start at
``offset`` seconds (a plan made by replanning at time ``t`` starts there), seen
through an optional vehicle. Its states and inputs are the plan's exact
closed-form ones: the quasi-polynomial coefficients of every state on every
input piece are computed once, by the same engine as :meth:`Plan.states`
(:func:`chainedform._flow.chain_coefficients`), and only evaluated afterwards.
That makes one evaluation about ten times cheaper than :meth:`Plan.states`,
which matters inside an integrator's right-hand side.

Times are global (s). Inputs are right-continuous at switches; :meth:`Reference.at`
also evaluates a given piece on its closed interval (the left limit at its end),
so an integrator restarted at every :attr:`Reference.cuts` never sees a jump.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _quasipoly as qp
from .._flow import chain_coefficients
from .._validation import FloatArray, as_float_array, finite_float
from ..model import ChainedForm
from ..plans import Plan
from ..vehicles import VehicleTrajectory
from ..vehicles._base import Vehicle

__all__ = ["Reference"]


@dataclass(frozen=True, eq=False)
class _Piece:
    """One input piece: global start ``a`` (s), length ``h`` (s), stacked coefficients.

    ``first`` is where the piece takes over (the plan's breakpoint for a segment's
    first piece, which may differ from ``a`` by rounding), as :meth:`Plan.states` does.
    """

    first: float
    a: float
    h: float
    coeffs: Any  # (n_states + 2, M, F): the states, then u1, u2
    w: float


def _stack(states: Any, u1: Any, u2: Any) -> Any:
    m = max(states.shape[-2], u1.shape[-2], u2.shape[-2])
    f = max(states.shape[-1], u1.shape[-1], u2.shape[-1])
    dtype = np.result_type(states.dtype, u1.dtype, u2.dtype)
    out = np.zeros((states.shape[0] + 2, m, f), dtype=dtype)
    out[:-2] = qp.pad_to(states, m, f)
    out[-2] = qp.pad_to(u1, m, f)
    out[-1] = qp.pad_to(u2, m, f)
    return out


@dataclass(frozen=True, eq=False)
class Reference:
    """A plan on the global clock, optionally seen through a vehicle.

    Parameters
    ----------
    plan : Plan
        The chained plan (its own times start at ``plan.t0``).
    offset : float, default 0
        Global time (s) of the plan's start: global ``t`` is plan time
        ``t - offset + plan.t0``.
    vehicle : Vehicle, optional
        The vehicle whose chained form the plan drives (enables :meth:`physical`).
    """

    plan: Plan
    offset: float = 0.0
    vehicle: Vehicle | None = None
    _pieces: tuple[_Piece, ...] = field(init=False, repr=False)
    _starts: list[float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.plan, Plan):
            raise TypeError(f"plan must be a chainedform.Plan, got {type(self.plan).__name__}")
        object.__setattr__(self, "offset", finite_float(self.offset, "offset"))
        if self.vehicle is not None and self.vehicle.model != self.plan.model:
            raise ValueError(
                f"the plan drives {self.plan.model} but the {self.vehicle.kind} maps to "
                f"{self.vehicle.model}; plan with plan_vehicle or model=vehicle.model"
            )
        model = self.plan.model
        shift = self.offset - self.plan.t0
        pieces: list[_Piece] = []
        breakpoints = self.plan.breakpoints
        for k, seg in enumerate(self.plan.segments):
            z = np.asarray(self.plan.boundary_states[k], dtype=np.float64)
            for j, piece in enumerate(seg.input_pieces()):
                states = chain_coefficients(model, z, piece.u1, piece.u2, piece.duration, piece.w)
                a = seg.start + piece.offset + shift
                first = float(breakpoints[k]) + shift if j == 0 else a
                coeffs = _stack(states, piece.u1, piece.u2)
                pieces.append(_Piece(first, a, piece.duration, coeffs, piece.w))
                z = qp.at_one(states, piece.w)
        object.__setattr__(self, "_pieces", tuple(pieces))
        object.__setattr__(self, "_starts", [p.first for p in pieces[1:]])

    @classmethod
    def of(cls, target: Plan | VehicleTrajectory | Reference, offset: float = 0.0) -> Reference:
        """The reference of a plan, a vehicle trajectory (with its vehicle) or a reference."""
        if isinstance(target, Reference):
            return target
        if isinstance(target, VehicleTrajectory):
            return cls(target.plan, offset, target.vehicle)
        if isinstance(target, Plan):
            return cls(target, offset)
        raise TypeError(
            "the target must be a chainedform.Plan or a VehicleTrajectory (from plan_vehicle), "
            f"got {type(target).__name__}"
        )

    # ------------------------------------------------------------------ timing
    @property
    def model(self) -> ChainedForm:
        """The plan's chained form."""
        return self.plan.model

    @property
    def t0(self) -> float:
        """Global start time in s."""
        return self.offset

    @property
    def t_end(self) -> float:
        """Global end time in s."""
        return self.plan.t_end + (self.offset - self.plan.t0)

    @property
    def n_pieces(self) -> int:
        """Number of input pieces (intervals on which the inputs are smooth)."""
        return len(self._pieces)

    @property
    def cuts(self) -> FloatArray:
        """Global times ``(t0, ..., t_end)`` bounding the smooth pieces, ``(n_pieces + 1,)``."""
        if not self._pieces:
            return np.array([self.t0, self.t_end])
        return np.array([p.first for p in self._pieces] + [self.t_end])

    @property
    def switch_times(self) -> FloatArray:
        """Global times of the plan's interior segment boundaries, ``(n_segments - 1,)``."""
        return np.asarray(self.plan.switch_times) + (self.offset - self.plan.t0)

    @property
    def goal(self) -> FloatArray:
        """Chained goal: the planner's ``meta["goal"]``, else the final state, ``(n_states,)``."""
        goal = (self.plan.meta or {}).get("goal")
        if goal is None:
            return np.array(self.plan.final_state)
        return np.asarray(goal, dtype=np.float64).reshape(self.model.n_states)

    def piece_index(self, t: float) -> int:
        """Index of the piece containing global time ``t`` (right-continuous at cuts)."""
        return bisect.bisect_right(self._starts, t)

    # -------------------------------------------------------------- evaluation
    def at(self, t: float, piece: int | None = None) -> tuple[FloatArray, FloatArray]:
        """Chained state ``(n_states,)`` and input ``(2,)`` at one global time ``t``.

        Parameters
        ----------
        t : float
            Global time in s (clamped to the piece's closed interval).
        piece : int, optional
            Evaluate on this piece (its left limit at its end); default: the piece
            containing ``t``. After the plan's end the final state and the last
            input are held.
        """
        n = self.model.n_states
        if not self._pieces:
            return np.array(self.plan.final_state), np.zeros(2)
        p = self._pieces[self.piece_index(t) if piece is None else piece]
        x = min(max((t - p.a) / p.h, 0.0), 1.0)
        values = qp.evaluate(p.coeffs, p.w, np.array([x]))[:, 0]
        return values[:n].copy(), values[n:].copy()

    def chained(self, t: ArrayLike, piece: int | None = None) -> tuple[FloatArray, FloatArray]:
        """Exact chained states ``t.shape + (n_states,)`` and inputs ``t.shape + (2,)``.

        Parameters
        ----------
        t : array_like
            Global times in s within ``[t0, t_end]`` (inputs right-continuous).
        piece : int, optional
            Evaluate every time on this piece (clamped to its closed interval).
        """
        slack = 1e-9 * max(1.0, abs(self.t_end))
        if isinstance(t, float) and self.t0 - slack <= t <= self.t_end + slack:
            return self.at(t, piece)  # the integrator's path: one time, no arrays of times
        t = as_float_array(t, "t")
        if t.size and (t.min() < self.t0 - slack or t.max() > self.t_end + slack):
            raise ValueError(
                f"t must lie in the reference's interval [{self.t0:g}, {self.t_end:g}] s, got "
                f"values in [{float(t.min()):g}, {float(t.max()):g}]"
            )
        n = self.model.n_states
        flat = t.reshape(-1)
        out = np.empty((flat.size, n + 2))
        if not self._pieces:
            out[:, :n] = self.plan.final_state
            out[:, n:] = 0.0
        else:
            if piece is None:
                idx = np.searchsorted(np.array(self._starts), flat, side="right")
            else:
                idx = np.full(flat.size, piece)
            for k in np.unique(idx):
                p = self._pieces[int(k)]
                mask = idx == k
                x = np.clip((flat[mask] - p.a) / p.h, 0.0, 1.0)
                out[mask] = qp.evaluate(p.coeffs, p.w, x[None, :]).T
        return out[:, :n].reshape(*t.shape, n), out[:, n:].reshape(*t.shape, 2)

    def physical(self, t: ArrayLike, piece: int | None = None) -> tuple[FloatArray, FloatArray]:
        """The vehicle's exact states ``q`` and inputs ``f`` at global times ``t``.

        Raises
        ------
        TypeError
            If the reference has no vehicle.
        """
        vehicle = self._vehicle()
        z, u = self.chained(t, piece)
        return vehicle.from_chained(z), vehicle.inputs_from_chained(z, u)

    def _vehicle(self) -> Vehicle:
        if self.vehicle is None:
            raise TypeError("this reference has no vehicle (build it from a VehicleTrajectory)")
        return self.vehicle

    def __repr__(self) -> str:
        who = "" if self.vehicle is None else f", vehicle={self.vehicle.kind}"
        return (
            f"Reference({len(self.plan)} segments on [{self.t0:g}, {self.t_end:g}] s, "
            f"{self.model}{who})"
        )
