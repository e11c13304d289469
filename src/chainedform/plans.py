"""Plans: a start state followed by contiguous segments, evaluated exactly.

A plan knows its :class:`~chainedform.ChainedForm` (``plan.model``; the paper's
second-order chain of length 3 by default). Array conventions: states have shape
``(..., model.n_states)`` in the model's order (for the paper's system
``(xi1, xi2, xi3, xi1', xi2', xi3')``), inputs ``(..., 2)`` ordered ``(u1, u2)``;
evaluating at times ``t`` of shape ``S`` returns ``S + (n_states,)`` or ``S + (2,)``.

Inputs are **right-continuous** at switching times: at a time where one segment
ends and the next begins, :meth:`Plan.inputs` returns the next segment's value;
at the final time it returns the last segment's value there (its left limit).
States are continuous, so the convention does not matter for them.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ._equality import closeness, plans_agree, same_value
from ._schema import PLAN_FORMAT, PLAN_VERSION, jsonable
from ._validation import FloatArray, as_float_array
from .model import SECOND_ORDER, ChainedForm
from .segments import Segment

if TYPE_CHECKING:
    from .interop import InputFunction

__all__ = ["Plan"]

#: Relative tolerance on segment contiguity and on evaluation times just outside the plan.
TIME_RTOL = 1e-12


_SEGMENT_TYPES: set[type] = set()


def _check_segment(k: int, seg: object) -> None:
    """``TypeError`` unless ``seg`` implements :class:`Segment` (passing types are remembered:
    isinstance against a runtime Protocol is slow)."""
    if not isinstance(seg, Segment):
        raise TypeError(
            f"segments[{k}] must be a segment (Phase, PolynomialSegment, ...), got "
            f"{type(seg).__name__} {seg!r:.60}"
        )
    _SEGMENT_TYPES.add(type(seg))


@dataclass(frozen=True, eq=False)
class Plan:
    """A motion plan: start state and contiguous segments with exact closed-form flows.

    Parameters
    ----------
    start : array_like, shape (model.n_states,)
        State at the first segment's start time.
    segments : sequence of Segment
        Contiguous segments (each starts where the previous one ends). May be
        empty: the plan then stays at ``start`` (duration 0).
    t0 : float, optional
        Start time when ``segments`` is empty; otherwise taken from the first segment.
    meta : dict, optional
        Metadata (method, options, goal), written to plan files.
    model : ChainedForm, optional
        The chained form the plan drives (default: the paper's system).
    status : dict, optional
        The planner's verification of the plan, set by :func:`chainedform.plan`'s
        planners (``None`` for plans built by hand): ``verified`` (bool), ``end_error``
        (largest ``abs(final_state - goal)``), ``tolerance`` (the largest accepted:
        ``1e-9`` of the problem's scale), ``margins`` (bound minus exact peak for each
        bound given: ``max_input`` as ``[m1, m2]``, ``max_abs_xi2``) and, where a
        numerical solver ran, ``solver`` (its own report). Written to plan files.
    """

    start: FloatArray
    segments: tuple[Segment, ...]
    t0: float = 0.0
    meta: dict[str, Any] | None = None
    model: ChainedForm = SECOND_ORDER
    status: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        try:
            start = np.array(self.start, dtype=np.float64)  # a private, read-only copy
        except (TypeError, ValueError):
            start = as_float_array(self.start, "start")  # raises the readable error
        if not isinstance(self.model, ChainedForm):
            raise TypeError(f"model must be a ChainedForm, got {type(self.model).__name__}")
        n_states = self.model.n_states
        if start.shape != (n_states,):
            raise ValueError(
                f"start must have shape ({n_states},) for {self.model}, got {start.shape}"
            )
        if not all(map(math.isfinite, start.tolist())):  # faster than numpy for a few numbers
            raise ValueError(f"start must contain only finite numbers, got {start.tolist()}")
        start.setflags(write=False)
        object.__setattr__(self, "start", start)
        try:
            segments = tuple(self.segments)
        except TypeError:
            raise TypeError(
                f"segments must be a sequence of segments, got {type(self.segments).__name__}"
            ) from None
        object.__setattr__(self, "segments", segments)
        for k, seg in enumerate(segments):
            if type(seg) not in _SEGMENT_TYPES:
                _check_segment(k, seg)
            order = getattr(seg, "order", self.model.order)
            if order != self.model.order:
                raise ValueError(
                    f"segment {k} is a phase of order {order} but the plan's model is "
                    f"{self.model}; build the phases with order={self.model.order}"
                )
        if segments:
            object.__setattr__(self, "t0", float(segments[0].start))
            slack = TIME_RTOL * max(1.0, abs(segments[-1].end))
            previous_end = segments[0].end
            for k in range(1, len(segments)):
                seg = segments[k]
                if abs(seg.start - previous_end) > slack:
                    raise ValueError(
                        f"segments must be contiguous: segment {k} starts at "
                        f"{seg.start!r} but segment {k - 1} ends at {previous_end!r}"
                    )
                previous_end = seg.end
        elif not math.isfinite(self.t0):
            raise ValueError(f"t0 must be finite, got {self.t0!r}")

    @classmethod
    def _trusted(
        cls,
        start: FloatArray,
        segments: tuple[Segment, ...],
        meta: dict[str, Any] | None,
        model: ChainedForm = SECOND_ORDER,
    ) -> Plan:
        """Build without validation, for planners that made contiguous segments from t = 0.

        ``start`` must be a finite float64 array of shape ``(model.n_states,)`` that
        nobody else holds, and every phase must have the model's order.
        """
        plan = object.__new__(cls)
        if start.flags.writeable:  # a problem's own start is read-only already
            start.setflags(write=False)
        fields = plan.__dict__  # item stores: cheaper than update() with keywords
        fields["start"] = start
        fields["segments"] = segments
        fields["t0"] = float(segments[0].start) if segments else 0.0
        fields["meta"] = meta
        fields["model"] = model
        fields["status"] = None
        return plan

    def _record_status(self, status: dict[str, Any]) -> None:
        """Record the planner's verification (once, before the plan is returned)."""
        object.__setattr__(self, "status", status)

    # ----------------------------------------------------------------- equality
    def __eq__(self, other: object) -> bool:
        """Structural equality: same model, start, segments, ``t0``, ``meta`` and ``status``.

        A plan read back from its file (:func:`~chainedform.load_plan`) equals the plan
        saved. Arrays compare by shape and value; ``meta`` and ``status`` compare as they
        are written to files (tuples as lists, numpy numbers as numbers; no metadata
        equals empty metadata). Use :meth:`allclose` to allow rounding differences.
        """
        if not isinstance(other, Plan):
            return NotImplemented
        return self is other or plans_agree(self, other, same_value)

    def __hash__(self) -> int:
        # Of the structure only (``meta`` and ``status`` are dicts): equal plans hash equal.
        return hash((self.model, self.t0, len(self.segments), tuple(self.start.tolist())))

    def allclose(self, other: Plan, *, rtol: float = 1e-12, atol: float = 0.0) -> bool:
        """Whether ``other`` has the same structure as this plan with every number close.

        Same model, segment kinds and coefficient shapes, the same integers and strings
        in ``meta`` and ``status``; floats (times, start, coefficients, metadata) agree
        to ``abs(a - b) <= atol + rtol * max(abs(a), abs(b))``.

        Parameters
        ----------
        other : Plan
        rtol : float, default 1e-12
            Relative tolerance (dimensionless).
        atol : float, default 0.0
            Absolute tolerance (in the units of each number compared).

        Returns
        -------
        bool
        """
        if not isinstance(other, Plan):
            raise TypeError(f"other must be a chainedform.Plan, got {type(other).__name__}")
        return plans_agree(self, other, closeness(rtol, atol))

    # ----------------------------------------------------------------- structure
    def __len__(self) -> int:
        return len(self.segments)

    @property
    def t_end(self) -> float:
        """Final time in s."""
        return self.segments[-1].end if self.segments else self.t0

    @property
    def duration(self) -> float:
        """Total duration in s."""
        return self.t_end - self.t0

    @cached_property
    def breakpoints(self) -> FloatArray:
        """Segment boundaries ``(t0, t1, ..., t_end)``, shape ``(n_segments + 1,)``."""
        times = [self.t0] + [seg.end for seg in self.segments]
        out = np.array(times)
        out.setflags(write=False)
        return out

    @cached_property
    def _interior_starts(self) -> list[float]:
        return [float(v) for v in self.breakpoints[1:-1]]

    @property
    def switch_times(self) -> FloatArray:
        """Interior times where the input law switches, shape ``(n_segments - 1,)``."""
        return self.breakpoints[1:-1]

    @cached_property
    def boundary_states(self) -> FloatArray:
        """Exact states at :attr:`breakpoints`, shape ``(n_segments + 1, n_states)``."""
        states = [self.start]
        for seg in self.segments:
            states.append(seg.end_state(states[-1], model=self.model))
        out = np.array(states)
        out.setflags(write=False)
        return out

    @property
    def final_state(self) -> FloatArray:
        """Exact state at the final time, shape ``(n_states,)``."""
        return self.boundary_states[-1]

    # ---------------------------------------------------------------- evaluation
    def _checked_times(self, t: ArrayLike) -> FloatArray:
        t = as_float_array(t, "t")
        if not t.size:
            return t
        lo, hi = self.t0, self.t_end
        slack = TIME_RTOL * max(1.0, abs(lo), abs(hi))
        first, last = t.min(), t.max()
        if first < lo - slack or last > hi + slack:
            raise ValueError(
                f"times must lie in the plan's interval [{lo!r}, {hi!r}], got values in "
                f"[{first!r}, {last!r}]"
            )
        return t if lo <= first and last <= hi else np.clip(t, lo, hi)

    def _pieces(self, t: FloatArray) -> Iterator[tuple[int, Segment, Any]]:
        """``(k, segment, where)`` for the times of ``t`` in each segment (right-continuous).

        ``where`` is a slice when ``t`` is 1-D and sorted (the common case, no masks),
        otherwise a boolean mask.
        """
        starts = self.breakpoints[1:-1]
        if t.ndim == 0:
            # One time (the integrator's right-hand side): a bisection, no masks.
            k = bisect.bisect_right(self._interior_starts, float(t))
            yield k, self.segments[k], ()
            return
        if t.ndim == 1 and (t.size < 2 or bool(np.all(t[1:] >= t[:-1]))):
            cuts = [0, *np.searchsorted(t, starts, side="left").tolist(), t.size]
            for k, seg in enumerate(self.segments):
                if cuts[k + 1] > cuts[k]:
                    yield k, seg, slice(cuts[k], cuts[k + 1])
            return
        idx = np.searchsorted(starts, t, side="right")
        for k, seg in enumerate(self.segments):
            mask = idx == k
            if np.any(mask):
                yield k, seg, mask

    def states(self, t: ArrayLike) -> FloatArray:
        """Exact states at times ``t``.

        Parameters
        ----------
        t : array_like, shape S
            Times in s within ``[t0, t_end]``.

        Returns
        -------
        ndarray, shape S + (n_states,)
        """
        t = self._checked_times(t)
        out = np.empty((*t.shape, self.model.n_states))
        if not self.segments:
            out[...] = self.start
            return out
        z_b = self.boundary_states
        for k, seg, where in self._pieces(t):
            out[where] = seg.flow(z_b[k], t[where] - seg.start, model=self.model)
        return out

    def inputs(self, t: ArrayLike) -> FloatArray:
        """Inputs at times ``t``, right-continuous at switching times.

        Parameters
        ----------
        t : array_like, shape S
            Times in s within ``[t0, t_end]``.

        Returns
        -------
        ndarray, shape S + (2,)
        """
        t = self._checked_times(t)
        out = np.zeros((*t.shape, 2))
        for _, seg, where in self._pieces(t):
            out[where] = seg.inputs(t[where] - seg.start)
        return out

    def sample(self, n: int = 501) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Times, states and inputs on a grid that contains every breakpoint.

        Parameters
        ----------
        n : int
            Approximate number of samples (at least 2 per segment).

        Returns
        -------
        t : ndarray, shape (m,)
        states : ndarray, shape (m, n_states)
        inputs : ndarray, shape (m, 2)
        """
        t = self.time_grid(n)
        return t, self.states(t), self.inputs(t)

    def time_grid(self, n: int = 501) -> FloatArray:
        """Sorted times covering the plan, including every breakpoint, shape ``(m,)``."""
        if not isinstance(n, (int, np.integer)) or n < 2:
            raise ValueError(f"n must be an integer >= 2, got {n!r}")
        if not self.segments:
            return np.array([self.t0])
        grid = np.linspace(self.t0, self.t_end, int(n))
        return np.union1d(grid, self.breakpoints)

    # ------------------------------------------------------------------- figures
    def energy(self) -> float:
        """Exact input energy ``integral (u1**2 + u2**2) dt`` over the plan."""
        return float(sum(seg.energy() for seg in self.segments))

    def peak_inputs(self) -> FloatArray:
        """Exact ``(max abs(u1), max abs(u2))`` over the plan, shape ``(2,)``."""
        peak = np.zeros(2)
        for seg in self.segments:
            peak = np.maximum(peak, seg.peak_inputs())
        return peak

    # ---------------------------------------------------------------- conversion
    def to_dict(self) -> dict[str, Any]:
        """The plan as a JSON-compatible dictionary (the plan-file schema of
        :mod:`chainedform.io`; the ``"model"`` key is written for chains other than
        the paper's)."""
        out: dict[str, Any] = {
            "format": PLAN_FORMAT,
            "version": PLAN_VERSION,
        }
        if not self.model.is_paper:
            out["model"] = self.model.to_dict()
        out["start"] = [float(v) for v in self.start]
        out["phases"] = [seg.to_dict() for seg in self.segments]
        if not self.segments:
            out["t0"] = self.t0
        if self.meta:
            out["meta"] = jsonable(self.meta)
        if self.status is not None:
            out["status"] = jsonable(self.status)
        return out

    # ------------------------------------------------------------------- interop
    def to_response(self, t: ArrayLike | None = None) -> Any:
        """The exact states and inputs as a python-control ``TimeResponseData``.

        See :func:`chainedform.interop.plan_response` (needs
        ``pip install 'chainedform[control]'``).
        """
        from .interop import plan_response

        return plan_response(self, t)

    def input_function(
        self, *, outside: Literal["raise", "zero", "hold"] = "raise"
    ) -> InputFunction:
        """The inputs as a vectorised callable ``u(t)`` for ``solve_ivp`` and python-control.

        See :func:`chainedform.interop.input_function`.
        """
        from .interop import input_function

        return input_function(self, outside=outside)

    def to_dataframe(self, t: ArrayLike | None = None) -> Any:
        """The exact states and inputs at times ``t`` as a pandas ``DataFrame``.

        See :func:`chainedform.interop.to_dataframe` (needs
        ``pip install 'chainedform[dataframe]'``).
        """
        from .interop import to_dataframe

        return to_dataframe(self, t)

    def __repr__(self) -> str:
        kinds = ", ".join(seg.describe() for seg in self.segments)
        model = "" if self.model.is_paper else f"model={self.model}, "
        return (
            f"Plan({model}start={self.start.tolist()}, segments=[{kinds}], "
            f"duration={self.duration:g}, final_state={self.final_state.tolist()})"
        )
