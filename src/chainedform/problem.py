"""The planning problem: a model, boundary states and the bounds, validated once.

:func:`chainedform.plan` builds a :class:`Problem` from its arguments and hands it
to the chosen planner, which trusts it. Planners that are called directly build
it with :meth:`Problem.build`.

Array convention: ``start`` and ``goal`` have shape ``(model.n_states,)`` for one
problem and ``(N, model.n_states)`` for a batch (one of them may be a single
state, broadcast against the other).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import (
    MAX_MAGNITUDE,
    FloatArray,
    as_float_array,
    check_magnitudes,
    duration_float,
    finite_real_list,
    magnitude_float,
    positive_float,
)
from .errors import InfeasibleError
from .model import SECOND_ORDER, ChainedForm

__all__ = ["PROBLEM_OPTIONS", "SCALE_FLOOR", "Problem", "as_model", "input_bounds"]

#: Keyword arguments of :func:`chainedform.plan` that belong to the problem, not the method.
PROBLEM_OPTIONS = ("total_duration", "max_input", "max_abs_xi2")


def as_model(model: ChainedForm | None) -> ChainedForm:
    """``model``, or the paper's system for ``None``; ``TypeError`` for anything else."""
    if model is None:
        return SECOND_ORDER
    if not isinstance(model, ChainedForm):
        raise TypeError(
            f"model must be a chainedform.ChainedForm (e.g. ChainedForm(order=1, length=4)) "
            f"or None for the paper's system, got {type(model).__name__} {model!r}"
        )
    return model


def _input_bound(value: Any, name: str) -> float:
    u = positive_float(value, name)
    return magnitude_float(u, name)


def input_bounds(value: Any, name: str = "max_input") -> tuple[float, float]:
    """Validate input bounds: one positive number for both inputs, or a pair ``(U1, U2)``."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        u = _input_bound(value, name)
        return (u, u)
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(
            f"{name} must be a pair (U1, U2) of positive numbers, got {type(value).__name__} "
            f"{value!r}"
        )
    if len(value) != 2:
        raise ValueError(f"{name} must be a pair (U1, U2), got {len(value)} numbers: {value!r}")
    out = []
    for i, item in enumerate(value):
        label = f"{name}[{i}] (U{i + 1})"
        try:
            out.append(_input_bound(item, label))
        except TypeError as exc:
            raise ValueError(str(exc)) from None
    return (out[0], out[1])


def _at_rest(z: FloatArray, length: int) -> bool:
    if z.ndim == 1:  # a handful of numbers (the scalar planning path): Python is faster
        return not any(z[length:].tolist())
    return not z[..., length:].any()


_FLOAT64 = np.dtype(np.float64)

#: Smallest problem scale (squares and powers of smaller scales leave floating point).
SCALE_FLOOR = 1e-150
#: Problems per chunk of :meth:`Problem.row_scales`.
_ROW_CHUNK = 1 << 13
#: ``(length, components) -> ((i, w_i, 1 / w_i), ...)`` for the components of weight >= 2.
_WEIGHTS: dict[tuple[int, int], tuple[tuple[int, int, float], ...]] = {}


def _weighted(n: int, size: int) -> tuple[tuple[int, int, float], ...]:
    """The first ``size`` components of a chain of length ``n`` whose dilation weight
    ``w_i`` is 2 or more, with ``w_i`` and ``1 / w_i`` (see :attr:`Problem.scale`)."""
    out = _WEIGHTS.get((n, size))
    if out is None:
        out = tuple((i, i % n, 1.0 / (i % n)) for i in range(2, size) if i % n >= 2)
        _WEIGHTS[(n, size)] = out
    return out


def _xi2_bound(value: Any, z0: FloatArray, zf: FloatArray) -> float:
    """``max_abs_xi2``, which the start and the goal must already keep."""
    bound = magnitude_float(positive_float(value, "max_abs_xi2"), "max_abs_xi2")
    need = max(float(np.max(np.abs(z0[..., 1]))), float(np.max(np.abs(zf[..., 1]))))
    if need > bound:
        raise InfeasibleError(
            f"max_abs_xi2={bound!r} is broken by the start or the goal already (abs(xi2) = "
            f"{need!r} there); the smallest bound that works is max_abs_xi2={need!r}"
        )
    return bound


def _boundary(m: ChainedForm, value: ArrayLike, name: str) -> FloatArray:
    """A validated state; a batch of positions ``(N, length)`` stays positions."""
    if isinstance(value, np.ndarray) and value.ndim == 2 and value.shape[1] == m.length:
        if m.length != m.n_states:
            return as_float_array(value, name)
    return m.state(value, name)


def _batch_states(m: ChainedForm, z0: FloatArray, zf: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Start and goal of a batch, broadcast to one shape ``(N, n_states)`` or ``(N, length)``.

    Positions stay positions only when both are given as positions.
    """
    for name, z in (("start", z0), ("goal", zf)):
        if z.ndim > 2:
            raise ValueError(
                f"{name} must be one state or a batch of shape (N, {m.n_states}), got "
                f"shape {z.shape}"
            )
    if z0.shape[-1] != zf.shape[-1]:  # one of them positions: drop zero derivatives, or add
        n = m.length
        if _at_rest(z0, n) and _at_rest(zf, n):
            z0, zf = z0[..., :n], zf[..., :n]
        else:
            z0, zf = m.state(z0, "start"), m.state(zf, "goal")
    a, b = np.atleast_2d(z0), np.atleast_2d(zf)
    if a.shape[0] != b.shape[0] and 1 not in (a.shape[0], b.shape[0]):
        raise ValueError(
            f"start and goal batches differ in size: {a.shape[0]} and {b.shape[0]}; give one "
            "state, or N states, for each"
        )
    # One state against N is a broadcast view (no copy): the problem's arrays are read-only.
    shape = (max(a.shape[0], b.shape[0]), a.shape[1])
    return np.broadcast_to(a, shape), np.broadcast_to(b, shape)


def _positions_problem(
    cls: type[Problem], m: ChainedForm, start: list[Any], goal: list[Any]
) -> Problem | None:
    """One problem from two lists of ``m.length`` finite numbers (the scalar hot path).

    Both states live in one read-only array (start and goal are views of it), so one
    conversion and one pass of Python float checks serve both. ``None`` where numpy
    refuses an entry: the general path then raises its message.
    """
    zeros = m._zero_derivatives
    try:
        both = np.array([*start, *zeros, *goal, *zeros], dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if both.ndim != 1:
        return None
    k = len(both) >> 1  # m.n_states: the two states have the same size
    values = tuple(both.tolist())
    size = max(map(abs, values))
    both.setflags(write=False)  # views of a read-only array are read-only
    z0, zf = both[:k], both[k:]
    if size > MAX_MAGNITUDE:
        check_magnitudes(z0, "start")
        check_magnitudes(zf, "goal")
    problem = object.__new__(cls)  # validated here: the dataclass constructor trusts
    fields = problem.__dict__
    fields["_size"] = size
    fields["start"] = z0
    fields["goal"] = zf
    fields["_rest"] = (True, True)  # positions: zero derivatives
    fields["_values"] = (values[:k], values[k:])
    fields["model"] = m
    return problem


def _bounds(
    fields: dict[str, Any],
    z0: FloatArray,
    zf: FloatArray,
    total_duration: Any,
    max_input: Any,
    max_abs_xi2: Any,
) -> None:
    """Validate the bounds of a problem with boundary states ``z0``, ``zf`` into its fields."""
    fields["total_duration"] = (
        None if total_duration is None else duration_float(total_duration, "total_duration")
    )
    fields["max_input"] = None if max_input is None else input_bounds(max_input)
    fields["max_abs_xi2"] = None if max_abs_xi2 is None else _xi2_bound(max_abs_xi2, z0, zf)


@dataclass(frozen=True, eq=False)
class Problem:
    """A validated planning problem.

    Parameters
    ----------
    model : ChainedForm
        The chained form.
    start, goal : ndarray, shape (n_states,) or (N, n_states)
        Boundary states (read-only arrays).
    total_duration : float or None
        Duration of the motion in s, where the caller fixed it.
    max_input : (float, float) or None
        Bounds ``(U1, U2)`` on ``abs(u1)``, ``abs(u2)``.
    max_abs_xi2 : float or None
        Bound on ``abs(xi2)`` along the motion.

    Notes
    -----
    Build it with :meth:`build`, which validates every field; the constructor
    trusts its arguments.
    """

    model: ChainedForm
    start: FloatArray
    goal: FloatArray
    total_duration: float | None = None
    max_input: tuple[float, float] | None = None
    max_abs_xi2: float | None = None
    _rest: tuple[bool, bool] = field(init=False, repr=False)
    _values: tuple[tuple[float, ...], tuple[float, ...]] | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.model.length
        object.__setattr__(self, "_rest", (_at_rest(self.start, n), _at_rest(self.goal, n)))
        single = self.start.ndim == 1 and self.goal.ndim == 1
        values = (tuple(self.start.tolist()), tuple(self.goal.tolist())) if single else None
        object.__setattr__(self, "_values", values)
        if values is not None:
            object.__setattr__(self, "_size", max(map(abs, values[0] + values[1])))

    @classmethod
    def build(
        cls,
        start: ArrayLike,
        goal: ArrayLike,
        *,
        model: ChainedForm | None = None,
        total_duration: Any = None,
        max_input: Any = None,
        max_abs_xi2: Any = None,
    ) -> Problem:
        """Validate and build a problem.

        Parameters
        ----------
        start, goal : array_like, shape (..., n) or (..., n k)
            ``n = model.length`` positions (a state at rest) or a full state
            ``(xi1..xin, xi1'..xin', ...)``; shape ``(N, .)`` for a batch.
        model : ChainedForm, optional
            Default: the paper's second-order chain of length 3.
        total_duration, max_input, max_abs_xi2
            See the class docstring; ``max_input`` may be one number for both inputs.

        Raises
        ------
        ValueError, TypeError
            Naming the argument and what it needs.
        """
        m = SECOND_ORDER if model is None else as_model(model)
        n = m.length
        # float positions as arrays: Python lists of the same numbers take the same path
        a, b = start, goal  # the arguments as given stay for the messages of the general path
        if type(a) is np.ndarray and a.dtype is _FLOAT64 and a.shape == (n,):
            a = a.tolist()
        if type(b) is np.ndarray and b.dtype is _FLOAT64 and b.shape == (n,):
            b = b.tolist()
        if (
            type(a) is list
            and type(b) is list
            and len(a) == n
            and len(b) == n
            and finite_real_list(a + b)
        ):
            fast = _positions_problem(cls, m, a, b)
            if fast is not None:
                fields = fast.__dict__
                if total_duration is None and max_input is None and max_abs_xi2 is None:
                    fields["total_duration"] = fields["max_input"] = fields["max_abs_xi2"] = None
                else:
                    _bounds(
                        fields,
                        fields["start"],
                        fields["goal"],
                        total_duration,
                        max_input,
                        max_abs_xi2,
                    )
                return fast
        # positions as Python numbers (the scalar hot path) go to the model directly
        z0 = m.state(start, "start") if type(start) is list else _boundary(m, start, "start")
        zf = m.state(goal, "goal") if type(goal) is list else _boundary(m, goal, "goal")
        problem = object.__new__(cls)  # validated here: the dataclass constructor trusts
        fields = problem.__dict__
        if z0.ndim == 1 and zf.ndim == 1:  # one problem: checks on Python floats (hot path)
            v0, vf = tuple(z0.tolist()), tuple(zf.tolist())
            size = max(max(map(abs, v0)), max(map(abs, vf)))
            if size > MAX_MAGNITUDE:
                check_magnitudes(z0, "start")
                check_magnitudes(zf, "goal")
            fields["_size"] = size
            z0.setflags(write=False)
            zf.setflags(write=False)
            fields["start"] = z0
            fields["goal"] = zf
            fields["_rest"] = (not any(v0[n:]), not any(vf[n:]))
            fields["_values"] = (v0, vf)
        else:
            check_magnitudes(z0, "start")  # before broadcasting: one state is checked once
            check_magnitudes(zf, "goal")
            z0, zf = _batch_states(m, z0, zf)
            z0.flags.writeable = False
            zf.flags.writeable = False
            fields["_values"] = None
            if z0.shape[-1] == m.n_states:
                fields.update(
                    start=z0, goal=zf, _rest=(_at_rest(z0, m.length), _at_rest(zf, m.length))
                )
            else:  # a batch given as positions: full states are made on first use
                fields.update(_positions=(z0, zf), _rest=(True, True))
        fields["model"] = m
        _bounds(fields, z0, zf, total_duration, max_input, max_abs_xi2)
        return problem

    def __getattr__(self, name: str) -> Any:
        # Only reached for the full states of a batch given as positions: allocating
        # (N, n_states) fresh arrays costs more than planning the batch, so it waits.
        positions = self.__dict__.get("_positions")
        if positions is None or name not in ("start", "goal"):
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        full = self.model.state(positions[name == "goal"], name)
        full.flags.writeable = False
        self.__dict__[name] = full
        return full

    # ------------------------------------------------------------------ shape
    @property
    def is_batch(self) -> bool:
        """Whether this is a batch of problems (``start`` of shape ``(N, n_states)``)."""
        return self._values is None

    @property
    def magnitude(self) -> float:
        """The largest ``abs`` of a component of the start or the goal (one problem).

        Raises
        ------
        ValueError
            For a batch.
        """
        if self._values is None:
            self.values  # noqa: B018 - raises its message
        return self.__dict__["_size"]

    @property
    def values(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``start`` and ``goal`` of one problem as Python floats (``n_states`` each).

        Raises
        ------
        ValueError
            For a batch (use ``start`` and ``goal``).
        """
        values = self._values
        if values is None:
            raise ValueError("a batch of problems has no single start and goal; index start/goal")
        return values

    def __len__(self) -> int:
        return int(self.start_positions.shape[0]) if self.is_batch else 1

    @property
    def start_positions(self) -> FloatArray:
        """``xi1..xin`` of the start, shape ``(..., n)``."""
        positions = self.__dict__.get("_positions")
        return positions[0] if positions is not None else self.start[..., : self.model.length]

    @property
    def goal_positions(self) -> FloatArray:
        """``xi1..xin`` of the goal, shape ``(..., n)``."""
        positions = self.__dict__.get("_positions")
        return positions[1] if positions is not None else self.goal[..., : self.model.length]

    @property
    def start_at_rest(self) -> bool:
        """Whether every start has zero derivatives."""
        return self._rest[0]

    @property
    def goal_at_rest(self) -> bool:
        """Whether every goal has zero derivatives."""
        return self._rest[1]

    @property
    def is_trivial(self) -> bool:
        """Whether the start already is the goal (one problem)."""
        return not self.is_batch and bool(np.array_equal(self.start, self.goal))

    @property
    def scale(self) -> float:
        """The problem's size, the scale every plan's end error is measured against.

        The largest of ``abs(z_i)`` and ``abs(z_i)**(1 / w_i)`` over the components of the
        start and the goal (of every problem of a batch), at least ``SCALE_FLOOR``, with
        ``w_i`` the component's weight in the chain's dilation (``xi1``, ``xi2`` weigh 1,
        ``xi_j`` weighs ``j - 1``, every derivative alike): moving ``xi3`` by ``d`` needs
        excursions of ``sqrt(d)`` in ``xi1`` and ``xi2`` whatever the plan.
        """
        cached = self.__dict__.get("_scale")
        if cached is None:
            values = self._values
            if values is None:
                cached = float(self.row_scales().max(initial=SCALE_FLOOR))
            else:  # one problem: Python floats (the scalar planning path)
                cached = max(self.__dict__["_size"], SCALE_FLOOR)
                v0, v1 = values
                n = self.model.length
                rest = self._rest  # zero derivatives weigh nothing: positions suffice
                for i, w, power in _weighted(n, n if rest[0] and rest[1] else len(v0)):
                    c = max(abs(v0[i]), abs(v1[i]))
                    if c > cached**w:
                        cached = c**power
            self.__dict__["_scale"] = cached
        return cached

    def row_scales(self) -> FloatArray:
        """:attr:`scale` of each problem, shape ``(N,)`` (``(1,)`` for one problem)."""
        n = self.model.length
        start = np.atleast_2d(self.start_positions if self.start_at_rest else self.start)
        goal = np.atleast_2d(self.goal_positions if self.goal_at_rest else self.goal)
        out = np.full(max(start.shape[0], goal.shape[0]), SCALE_FLOOR)
        # In chunks and column by column: fresh large temporaries cost more in page faults
        # than the arithmetic, and numpy's max over rows of a few columns is slow.
        for lo in range(0, len(out), _ROW_CHUNK):
            rows = slice(lo, lo + _ROW_CHUNK)
            part = out[rows]
            for z in (start, goal):
                block = z[rows] if z.shape[0] > 1 else z
                for i in range(z.shape[1]):
                    column = np.abs(block[:, i])
                    np.maximum(part, column, out=part)
                    w = i % n
                    if w >= 2:
                        np.maximum(part, column ** (1.0 / w), out=part)
        return out

    def given(self) -> dict[str, Any]:
        """The bounds the caller gave, as metadata (only those not ``None``)."""
        out: dict[str, Any] = {}
        if self.total_duration is not None:
            out["total_duration"] = self.total_duration
        if self.max_input is not None:
            out["max_input"] = list(self.max_input)
        if self.max_abs_xi2 is not None:
            out["max_abs_xi2"] = self.max_abs_xi2
        return out

    def __repr__(self) -> str:
        extra = "".join(f", {k}={v!r}" for k, v in self.given().items())
        if self.is_batch:
            return f"Problem({self.model}, N={len(self)}{extra})"
        return (
            f"Problem({self.model}, start={self.start.tolist()}, goal={self.goal.tolist()}{extra})"
        )
