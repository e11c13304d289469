"""Batches of single-input phase plans, evaluated for many problems at once.

A :class:`BatchPlan` holds ``N`` plans that share one pattern of moving inputs
and profiles (for instance the paper's five steps) and differ in start states,
displacements and durations. A step that has nothing to do in some problem has
displacement 0 and duration 0 there; indexing (``batch[i]``) drops such steps,
so ``batch[i]`` equals the scalar plan of problem ``i``.

Array conventions: ``start`` has shape ``(N, n_states)`` of the batch's
``model`` (the paper's system by default, ``(N, 6)``); per-step arrays ``(N, P)``;
evaluation at times ``t`` of shape ``(M,)`` (shared) or ``(N, M)`` returns
``(N, M, n_states)`` states or ``(N, M, 2)`` inputs. Times may run to the end of the
longest plan of the batch; after its own end a problem's inputs are zero and its
state drifts with zero input (a problem that ends at rest stays put).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._equality import fields_equal
from ._validation import FloatArray, as_float_array
from ._windows import drift_after_end, fill_steps
from .model import SECOND_ORDER, ChainedForm
from .plans import TIME_RTOL, Plan
from .profiles import Profile
from .segments import Phase, single_input_end, single_input_flow

__all__ = ["BatchPlan"]

_CHUNK = 1 << 14  # problems per chunk when computing end states of large batches


@dataclass(frozen=True, eq=False)
class BatchPlan:
    """``N`` plans of ``P`` single-input phases each, with one input/profile pattern.

    Parameters
    ----------
    start : ndarray, shape (N, n_states) or (N, length)
        Start states, or start positions of problems that start at rest.
    moving : tuple of int, length P
        Moving input (1 or 2) of each step.
    profiles : tuple of Profile, length P
        Profile of each step.
    displacements : ndarray, shape (N, P)
        Displacement of each step in each problem.
    durations : ndarray, shape (N, P) or (P,)
        Duration of each step (s), per problem or shared by all problems.
        A step whose displacement is exactly 0 has nothing to do and is
        dropped (it lasts 0 s), as the scalar planners drop it.
    meta : dict, optional
        Metadata copied to every ``batch[i]``.
    model : ChainedForm, optional
        The chained form (default: the paper's system).
    status : dict, optional
        The planner's verification (as :attr:`Plan.status <chainedform.Plan.status>`;
        ``end_error`` and ``relative_error`` are the largest over the batch), which
        ``batch[i]`` carries too.
    goal : ndarray, shape (N, n_states) or (N, length), optional
        The goals planned for; ``batch[i].meta["goal"]`` is goal ``i`` (as in the plan of
        the problem alone).
    """

    start: FloatArray
    moving: tuple[int, ...]
    profiles: tuple[Profile, ...]
    displacements: FloatArray
    durations: FloatArray
    meta: dict[str, Any] | None = None
    model: ChainedForm = SECOND_ORDER
    status: dict[str, Any] | None = None
    goal: FloatArray | None = None

    def __post_init__(self) -> None:
        start = as_float_array(self.start, "start")
        m = self.model
        if start.ndim != 2 or start.shape[1] not in (m.length, m.n_states):
            raise ValueError(
                f"start must have shape (N, {m.n_states}) or (N, {m.length}) for {m}, got "
                f"{start.shape}"
            )
        object.__setattr__(self, "start", m.state(start, "start"))
        n_steps = len(self.moving)
        if len(self.profiles) != n_steps or any(m not in (1, 2) for m in self.moving):
            raise ValueError("moving and profiles must have one entry per step, inputs 1 or 2")
        for prof in self.profiles:
            if not prof.supports(self.model.order):
                raise ValueError(f"profile {prof.name!r} does not support {self.model}")
        disp = as_float_array(self.displacements, "displacements")
        dur = as_float_array(self.durations, "durations")
        expected = (start.shape[0], n_steps)
        if disp.shape != expected or dur.shape not in (expected, (n_steps,)):
            raise ValueError(
                f"displacements must have shape {expected} and durations {expected} or "
                f"({n_steps},), got {disp.shape} and {dur.shape}"
            )
        if dur.ndim == 1:
            if np.any(dur <= 0.0):
                raise ValueError(f"shared step durations must be positive, got {dur.tolist()}")
        elif np.any(dur < 0.0) or np.any((dur == 0.0) & (disp != 0.0)):
            raise ValueError("durations must be >= 0, and 0 only for steps with zero displacement")
        object.__setattr__(self, "displacements", disp)
        object.__setattr__(self, "durations", dur)

    @classmethod
    def _trusted(
        cls,
        start: FloatArray,
        moving: tuple[int, ...],
        profiles: tuple[Profile, ...],
        displacements: FloatArray,
        durations: FloatArray,
        meta: dict[str, Any] | None,
        model: ChainedForm,
        status: dict[str, Any] | None = None,
        goal: FloatArray | None = None,
    ) -> BatchPlan:
        """Build without validation, for planners whose arrays are already checked.

        ``start`` must be finite of shape ``(N, model.n_states)``, or ``(N, length)``
        positions at rest (their full states are made on first use), ``displacements``
        finite of shape ``(N, P)``, ``durations`` positive of shape ``(P,)`` or
        ``(N, P)``, and every profile must support the model's order.
        """
        batch = object.__new__(cls)
        if start.shape[-1] == model.n_states:
            batch.__dict__["start"] = start
        else:
            batch.__dict__["_start_positions"] = start
        batch.__dict__.update(
            moving=moving,
            profiles=profiles,
            displacements=displacements,
            durations=durations,
            meta=meta,
            model=model,
            status=status,
            goal=goal,
        )
        return batch

    def __getattr__(self, name: str) -> Any:
        # Only reached for ``start`` of a batch planned from positions: allocating the
        # (N, n_states) array costs more than planning the batch, so it waits for first use.
        positions = self.__dict__.get("_start_positions")
        if positions is None or name != "start":
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        full = self.model.state(positions, "start")
        full.flags.writeable = False
        self.__dict__["start"] = full
        return full

    @cached_property
    def step_durations(self) -> FloatArray:
        """Duration of each step in each problem (0 for dropped steps), shape ``(N, P)``."""
        return np.where(self.displacements != 0.0, self.durations, 0.0)

    def __eq__(self, other: object) -> bool:
        """Structural equality: same model, pattern (inputs and profiles), starts,
        displacements and durations (arrays by shape and value), ``meta`` and ``status``."""
        if not isinstance(other, BatchPlan):
            return NotImplemented
        return fields_equal(self, other)

    def __hash__(self) -> int:
        # Of the pattern only (the arrays may be large): equal batches hash equal.
        return hash((self.model, self.moving, self.profiles, self.displacements.shape))

    def __len__(self) -> int:
        return int(self.displacements.shape[0])

    @property
    def n_steps(self) -> int:
        """Number of steps ``P`` in the shared pattern."""
        return len(self.moving)

    @cached_property
    def breakpoints(self) -> FloatArray:
        """Step boundaries per problem, shape ``(N, P + 1)``, starting at 0."""
        out = np.zeros((len(self), self.n_steps + 1))
        np.cumsum(self.step_durations, axis=1, out=out[:, 1:])
        return out

    @property
    def duration(self) -> FloatArray:
        """Total duration per problem in s, shape ``(N,)``."""
        return self.breakpoints[:, -1]

    @cached_property
    def boundary_states(self) -> FloatArray:
        """Exact states at the step boundaries, shape ``(N, P + 1, n_states)``."""
        out = np.empty((len(self), self.n_steps + 1, self.model.n_states))
        out[:, 0] = self.start
        for k in range(self.n_steps):
            dur = self.step_durations[:, k]
            out[:, k + 1] = single_input_end(
                self.moving[k],
                self.displacements[:, k],
                dur,
                self.profiles[k],
                out[:, k],
                model=self.model,
            )
        return out

    @cached_property
    def final_state(self) -> FloatArray:
        """Exact final states, shape ``(N, n_states)``."""
        out = np.empty((len(self), self.model.n_states))
        # In chunks, so the flow's temporaries stay small for large batches.
        for lo in range(0, len(self), _CHUNK):
            rows = slice(lo, lo + _CHUNK)
            z = self.start[rows]
            for k in range(self.n_steps):
                disp = self.displacements[rows, k]
                given = self.durations[k] if self.durations.ndim == 1 else self.durations[rows, k]
                dur = np.where(disp != 0.0, given, 0.0)
                z = single_input_end(
                    self.moving[k], disp, dur, self.profiles[k], z, model=self.model
                )
            out[rows] = z
        return out

    def _local_times(self, t: ArrayLike) -> FloatArray:
        """Times as ``(N, M)``, clipped to the batch's span; a shared grid ``(M,)`` stays
        one row broadcast to every problem (stride 0)."""
        t = as_float_array(t, "t")
        if t.ndim not in (1, 2) or (t.ndim == 2 and t.shape[0] != len(self)):
            raise ValueError(f"t must have shape (M,) or ({len(self)}, M), got {t.shape}")
        longest = float(self.duration.max()) if len(self) else 0.0
        slack = TIME_RTOL * max(1.0, longest)
        if t.size and (t.min() < -slack or t.max() > longest + slack):
            raise ValueError(
                f"times must lie in [0, {longest!r}] (the longest plan of the batch), got values "
                f"in [{t.min()!r}, {t.max()!r}]"
            )
        t = np.clip(t, 0.0, longest)
        return np.broadcast_to(t, (len(self), t.shape[0])) if t.ndim == 1 else t

    def states(self, t: ArrayLike) -> FloatArray:
        """Exact states at times ``t`` (shape ``(M,)`` or ``(N, M)``): ``(N, M, n_states)``."""
        t = self._local_times(t)
        out = np.empty((*t.shape, self.model.n_states))
        if out.size == 0:
            return out
        order = None
        shared = t.strides[0] == 0  # one grid for every problem (a broadcast row)
        grid = t[0] if shared else t
        if not bool(np.all(grid[..., 1:] >= grid[..., :-1])):
            if shared:
                order = np.argsort(grid, kind="stable")
                t = np.broadcast_to(grid[order], t.shape)
            else:
                order = np.argsort(t, axis=1, kind="stable")
                t = np.take_along_axis(t, order, axis=1)
        elif not shared:
            t = np.ascontiguousarray(t)
        z_b = self.boundary_states
        moving, disp, profiles, model = self.moving, self.displacements, self.profiles, self.model

        def flow(k: int, rows: Any, lengths: FloatArray, tau: FloatArray, target: Any) -> Any:
            return single_input_flow(
                moving[k],
                disp[rows, k],
                lengths,
                profiles[k],
                z_b[rows, k],
                tau,
                model=model,
                out=target,
            )

        fill_steps(out, t, shared, self.breakpoints, self.step_durations, flow)
        drift_after_end(out, t, shared, self.breakpoints[:, -1], z_b[:, -1], model)
        if order is not None:
            unsorted = np.empty_like(out)
            if order.ndim == 1:
                unsorted[:, order] = out
            else:
                np.put_along_axis(unsorted, order[..., None], out, axis=1)
            out = unsorted
        return out

    def inputs(self, t: ArrayLike) -> FloatArray:
        """Right-continuous inputs at times ``t`` (``(M,)`` or ``(N, M)``): ``(N, M, 2)``."""
        t = self._local_times(t)
        bp = self.breakpoints
        out = np.zeros((*t.shape, 2))
        last = np.full(t.shape, -1, dtype=np.intp)
        for k in range(self.n_steps):
            active = (t >= bp[:, k : k + 1]) & (self.step_durations[:, k : k + 1] > 0.0)
            last[active] = k
        last[t > bp[:, -1:]] = -1  # past its own end a problem's inputs are zero
        for k in range(self.n_steps):
            mask = last == k
            if not np.any(mask):
                continue
            rows = np.nonzero(mask)[0]
            dur = self.step_durations[rows, k]
            s = (t[mask] - bp[rows, k]) / dur
            order = self.model.order
            out[mask, self.moving[k] - 1] = (
                self.displacements[rows, k]
                / dur**order
                * self.profiles[k].derivative(s, order, order=order)
            )
        return out

    def energy(self) -> FloatArray:
        """Exact input energy per problem, shape ``(N,)``."""
        total = np.zeros(len(self))
        for k in range(self.n_steps):
            dur = self.step_durations[:, k]
            safe = np.where(dur > 0.0, dur, 1.0)
            coef = self.profiles[k].energy_coefficient_at(self.model.order)
            total += coef * self.displacements[:, k] ** 2 / safe ** (2 * self.model.order - 1)
        return total

    def peak_inputs(self) -> FloatArray:
        """Exact ``(max abs(u1), max abs(u2))`` per problem, shape ``(N, 2)``."""
        peak = np.zeros((len(self), 2))
        for k in range(self.n_steps):
            dur = self.step_durations[:, k]
            safe = np.where(dur > 0.0, dur, 1.0)
            coef = self.profiles[k].peak_coefficient_at(self.model.order)
            value = coef * np.abs(self.displacements[:, k]) / safe**self.model.order
            col = self.moving[k] - 1
            peak[:, col] = np.maximum(peak[:, col], value)
        return peak

    def __getitem__(self, i: int) -> Plan:
        """The plan of problem ``i``, without the steps that have nothing to do."""
        if not isinstance(i, (int, np.integer)):
            raise TypeError(f"index a BatchPlan with an integer, got {type(i).__name__}")
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"problem index {i} out of range for a batch of {n}")
        segments = []
        t = 0.0
        for k in range(self.n_steps):
            dur = float(self.step_durations[i, k])
            if dur > 0.0:
                disp = float(self.displacements[i, k])
                prof = self.profiles[k]
                segments.append(Phase(self.moving[k], t, dur, disp, prof, self.model.order))
                t += dur
        meta = None if self.meta is None else dict(self.meta)
        if self.goal is not None:
            goal = self.model.state(self.goal[i], "goal")
            meta = {**(meta or {}), "goal": goal.tolist()}
        status = None if self.status is None else dict(self.status)
        return Plan(self.start[i], tuple(segments), meta=meta, model=self.model, status=status)

    def __iter__(self):  # type: ignore[no-untyped-def]
        return (self[i] for i in range(len(self)))

    def __repr__(self) -> str:
        pattern = ", ".join(f"u{m}" for m in self.moving)
        return f"BatchPlan(N={len(self)}, steps=[{pattern}])"
