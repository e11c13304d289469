"""The planning problem: a model, boundary states and the bounds, validated once.

:func:`chainedform.plan` builds a :class:`Problem` from its arguments and hands it
to the chosen planner, which trusts it. Planners that are called directly build
it with :meth:`Problem.build`.

Array convention: ``start`` and ``goal`` have shape ``(model.n_states,)`` for one
problem and ``(N, model.n_states)`` for a batch (one of them may be a single
state, broadcast against the other).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._boundary import at_rest, bound_fields, input_bounds, positions_fields, state_fields
from ._validation import FloatArray, finite_real_list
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
        object.__setattr__(self, "_rest", (at_rest(self.start, n), at_rest(self.goal, n)))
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
        problem = object.__new__(cls)  # validated here: the dataclass constructor trusts
        fields = problem.__dict__
        # Float positions as arrays take the path of Python lists of the same numbers.
        a, b = start, goal  # the arguments as given stay for the messages of the general path
        if type(a) is np.ndarray and a.dtype is _FLOAT64 and a.shape == (n,):
            a = a.tolist()
        if type(b) is np.ndarray and b.dtype is _FLOAT64 and b.shape == (n,):
            b = b.tolist()
        if not (
            type(a) is list
            and type(b) is list
            and len(a) == n
            and len(b) == n
            and finite_real_list(a + b)
            and positions_fields(fields, m, a, b)
        ):
            state_fields(fields, m, start, goal)
        fields["model"] = m
        if total_duration is None and max_input is None and max_abs_xi2 is None:
            fields["total_duration"] = fields["max_input"] = fields["max_abs_xi2"] = None
        else:
            bound_fields(fields, total_duration, max_input, max_abs_xi2)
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
