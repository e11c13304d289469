"""Batches of plans made of polynomial-input segments, evaluated for many problems at once.

A :class:`PolynomialBatchPlan` holds ``N`` plans that each cut one duration ``T`` into ``P``
equal pieces with both inputs polynomial of degree ``M - 1`` on every piece (the result
of ``chainedform.plan(starts, goals, method="min_energy")``). It offers the interface of
:class:`~chainedform.BatchPlan`: ``len``, ``batch[i]`` (the :class:`~chainedform.Plan`
of problem ``i``, equal to the scalar planner's), ``duration``, ``final_state``,
``states(t)``, ``inputs(t)``, ``energy()``, ``peak_inputs()``, ``model`` and ``meta``, all
exact (the flow of :mod:`chainedform._flow`, vectorised over the batch).

Array conventions: ``start`` ``(N, n_states)``; coefficients ``(N, P, M)`` (power series in
the piece's normalised time, input units); evaluation at times ``t`` of shape ``(M_t,)`` or
``(N, M_t)`` in ``[0, T]`` returns ``(N, M_t, n_states)`` states or ``(N, M_t, 2)`` inputs.
A problem whose start is its goal has an empty plan (``batch[i].segments == ()``,
duration 0): it stays at its start state and its inputs are zero.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _quasipoly as qp
from ._flow import chain_coefficients, chain_end
from ._real_rows import PRODUCT_SIZE
from ._validation import FloatArray, as_float_array, positive_float
from .model import SECOND_ORDER, ChainedForm
from .plans import TIME_RTOL, Plan
from .polynomial import PolynomialSegment

__all__ = ["PolynomialBatchPlan"]

_CHUNK = 1 << 12  # problems whose state coefficients are held at once by ``states``
_POINTS = 1 << 13  # times per problem-block of ``states`` (bounds its temporaries)


def _row_value(value: np.ndarray) -> Any:
    return value.tolist()


def row_plan(
    start: FloatArray,
    u1: FloatArray,
    u2: FloatArray,
    piece_duration: float,
    meta: dict[str, Any],
    model: ChainedForm,
) -> Plan:
    """The plan of one problem: ``P`` pieces of ``piece_duration`` s with coefficients
    ``u1``, ``u2`` of shape (P, M) (used by :class:`PolynomialBatchPlan` and by the scalar
    planner, so that both build the same plan)."""
    h = float(piece_duration)
    a = np.array(u1, dtype=np.float64)  # private copies: the rows are the segments' inputs
    b = np.array(u2, dtype=np.float64)
    if a.ndim == 2 and a.shape[1] and b.ndim == 2 and b.shape[1] and math.isfinite(h) and h > 0:
        if np.isfinite(a).all() and np.isfinite(b).all():
            a.setflags(write=False)
            b.setflags(write=False)
            trusted = PolynomialSegment._trusted
            segments = tuple(trusted(q * h, h, a[q], b[q]) for q in range(a.shape[0]))
            return Plan._trusted(np.array(start, dtype=np.float64), segments, meta, model)
    # Numbers the segments refuse: their own checks raise the readable error.
    segments = tuple(PolynomialSegment(q * h, h, u1[q], u2[q]) for q in range(u1.shape[0]))
    return Plan._trusted(np.array(start, dtype=np.float64), segments, meta, model)


@dataclass(frozen=True, eq=False)
class PolynomialBatchPlan:
    """``N`` plans of ``P`` equal polynomial pieces over one duration.

    Parameters
    ----------
    start : ndarray, shape (N, n_states)
        Start states.
    total_duration : float
        Duration ``T`` in s of every (non-empty) plan.
    u1, u2 : ndarray, shape (N, P, M)
        Power-series coefficients of each input on each piece, in the piece's time
        ``s = (t - q T / P) / (T / P)`` (input units).
    model : ChainedForm, optional
        Default the paper's system.
    meta : dict, optional
        Metadata shared by every plan.
    problem_meta : mapping of str to ndarray with leading axis N, optional
        Per-problem metadata: ``batch[i].meta[key]`` is row ``i`` (as a number, a bool or a
        list).
    empty : ndarray of bool, shape (N,), optional
        Problems whose plan is empty (the start is the goal).
    empty_meta : dict, optional
        ``meta`` of an empty plan (default ``meta``).
    """

    start: FloatArray
    total_duration: float
    u1: FloatArray
    u2: FloatArray
    model: ChainedForm = SECOND_ORDER
    meta: dict[str, Any] | None = None
    problem_meta: Mapping[str, np.ndarray] = field(default_factory=dict)
    empty: np.ndarray | None = None
    empty_meta: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        m = self.model
        start = as_float_array(self.start, "start")
        if start.ndim != 2 or start.shape[1] != m.n_states:
            raise ValueError(f"start must have shape (N, {m.n_states}) for {m}, got {start.shape}")
        object.__setattr__(self, "start", start)
        object.__setattr__(
            self, "total_duration", positive_float(self.total_duration, "total_duration")
        )
        N = start.shape[0]
        u1 = as_float_array(self.u1, "u1")
        u2 = as_float_array(self.u2, "u2")
        if u1.ndim != 3 or u1.shape != u2.shape or u1.shape[0] != N:
            raise ValueError(
                f"u1 and u2 must have one shape (N={N}, P, M), got {u1.shape} and {u2.shape}"
            )
        object.__setattr__(self, "u1", u1)
        object.__setattr__(self, "u2", u2)
        empty = np.zeros(N, dtype=bool) if self.empty is None else np.asarray(self.empty, bool)
        if empty.shape != (N,):
            raise ValueError(f"empty must have shape ({N},), got {empty.shape}")
        object.__setattr__(self, "empty", empty)
        for key, value in self.problem_meta.items():
            if np.shape(value)[:1] != (N,):
                raise ValueError(f"problem_meta[{key!r}] must have leading size {N}")

    def __len__(self) -> int:
        return int(self.start.shape[0])

    @property
    def n_pieces(self) -> int:
        """Number ``P`` of equal pieces."""
        return int(self.u1.shape[1])

    @property
    def piece_duration(self) -> float:
        """``T / P`` in s."""
        return self.total_duration / self.n_pieces

    @cached_property
    def duration(self) -> FloatArray:
        """Duration per problem in s (0 for an empty plan), shape ``(N,)``."""
        assert self.empty is not None
        return np.where(self.empty, 0.0, self.total_duration)

    @cached_property
    def boundary_states(self) -> FloatArray:
        """Exact states at the piece boundaries, shape ``(N, P + 1, n_states)``."""
        out = np.empty((len(self), self.n_pieces + 1, self.model.n_states))
        out[:, 0] = self.start
        z = self.start
        h = self.piece_duration
        for q in range(self.n_pieces):
            z = chain_end(self.model, z, self.u1[:, q, :, None], self.u2[:, q, :, None], h, 0.0)
            out[:, q + 1] = z
        assert self.empty is not None
        out[self.empty] = self.start[self.empty][:, None, :]
        return out

    @property
    def final_state(self) -> FloatArray:
        """Exact final states, shape ``(N, n_states)``."""
        return self.boundary_states[:, -1]

    def _local(self, t: ArrayLike) -> tuple[FloatArray, np.ndarray, FloatArray]:
        """Times (N, M_t), their piece and normalised time in the piece (a shared grid
        ``(M_t,)`` stays one row broadcast to every problem)."""
        t = as_float_array(t, "t")
        if t.ndim not in (1, 2) or (t.ndim == 2 and t.shape[0] != len(self)):
            raise ValueError(f"t must have shape (M,) or ({len(self)}, M), got {t.shape}")
        T = self.total_duration
        slack = TIME_RTOL * max(1.0, T)
        if t.size and (t.min() < -slack or t.max() > T + slack):
            raise ValueError(
                f"times must lie in [0, {T!r}], got values in [{t.min()!r}, {t.max()!r}]"
            )
        t = np.clip(t, 0.0, T)
        h = self.piece_duration
        piece = np.minimum((t // h).astype(np.intp), self.n_pieces - 1)
        x = t / h - piece
        if t.ndim == 1:  # one grid for every problem: rows broadcast (stride 0)
            shape = (len(self), t.shape[0])
            return (
                np.broadcast_to(t, shape),
                np.broadcast_to(piece, shape),
                np.broadcast_to(x, shape),
            )
        return t, piece, x

    def states(self, t: ArrayLike) -> FloatArray:
        """Exact states at times ``t`` (``(M_t,)`` or ``(N, M_t)``): ``(N, M_t, n_states)``."""
        t, piece, x = self._local(t)
        n_states = self.model.n_states
        out = np.empty((*t.shape, n_states))
        if out.size == 0:
            return out
        shared = t.strides[0] == 0  # one grid for every problem: its pieces found once
        if shared:
            piece, x = piece[0], x[0]
        z_b = self.boundary_states
        h = self.piece_duration
        for lo in range(0, len(self), _CHUNK):
            rows = slice(lo, lo + _CHUNK)
            for q in range(self.n_pieces):
                mask = piece == q
                if not mask.any():
                    continue
                # Each problem's states on the piece as polynomials in x, (G, M', n_states)
                coef = np.ascontiguousarray(
                    chain_coefficients(
                        self.model,
                        z_b[rows, q],
                        self.u1[rows, q, :, None],
                        self.u2[rows, q, :, None],
                        h,
                        0.0,
                    )[..., 0].real.transpose(0, 2, 1)
                )
                if shared:
                    cols = np.flatnonzero(mask)
                    powers = _powers(x[cols], coef.shape[1])  # (m, M')
                    contiguous = cols.size == cols[-1] - cols[0] + 1
                    # times per product (each below the size at which BLAS starts threads)
                    width = max(1, PRODUCT_SIZE // coef[0].size)
                    for c0 in range(0, cols.size, width):
                        part = powers[c0 : c0 + width]
                        if contiguous:
                            start = int(cols[0]) + c0
                            np.matmul(part, coef, out=out[rows, start : start + part.shape[0]])
                        else:
                            out[rows, cols[c0 : c0 + width]] = np.matmul(part, coef)
                    continue
                # Times per problem: the piece's polynomials at a block of every problem's
                # times (x = 0 off the piece), kept where the time is on the piece.
                x_rows, on_rows, out_rows = x[rows], mask[rows], out[rows]
                width = min(x.shape[1], max(1, PRODUCT_SIZE // coef[0].size))
                per = max(1, _POINTS // width)
                for g0 in range(0, x_rows.shape[0], per):
                    for c0 in range(0, x.shape[1], width):
                        block = (slice(g0, g0 + per), slice(c0, c0 + width))
                        on = on_rows[block]
                        if not on.any():
                            continue
                        xq = np.where(on, x_rows[block], 0.0)
                        powers = _powers(xq.reshape(-1), coef.shape[1])
                        values = np.matmul(powers.reshape(*xq.shape, -1), coef[g0 : g0 + per])
                        np.copyto(out_rows[block], values, where=on[..., None])
        assert self.empty is not None
        out[self.empty] = self.start[self.empty][:, None, :]
        return out

    def inputs(self, t: ArrayLike) -> FloatArray:
        """Right-continuous inputs at times ``t`` (``(M_t,)`` or ``(N, M_t)``): ``(N, M_t, 2)``."""
        _, piece, x = self._local(t)
        rows = np.arange(len(self))[:, None]
        out = np.zeros((*piece.shape, 2))
        for i, u in enumerate((self.u1, self.u2)):
            c = u[rows, piece]  # (N, M_t, M)
            val = c[..., -1]
            for j in range(c.shape[-1] - 2, -1, -1):
                val = val * x + c[..., j]
            out[..., i] = val
        assert self.empty is not None
        out[self.empty] = 0.0
        return out

    def energy(self) -> FloatArray:
        """Exact input energy per problem, shape ``(N,)``."""
        total = np.zeros(len(self))
        h = self.piece_duration
        for q in range(self.n_pieces):
            for u in (self.u1, self.u2):
                c = u[:, q, :, None]
                total += h * qp.at_one(qp.integrate(qp.multiply(c, c), 0.0), 0.0).real
        assert self.empty is not None
        return np.where(self.empty, 0.0, total)

    def peak_inputs(self) -> FloatArray:
        """Exact ``(max abs(u1), max abs(u2))`` per problem, shape ``(N, 2)``."""
        out = np.zeros((len(self), 2))
        assert self.empty is not None
        for i in np.flatnonzero(~self.empty):
            for j, u in enumerate((self.u1, self.u2)):
                out[i, j] = max(qp.abs_max(u[i, q, :, None], 0.0) for q in range(self.n_pieces))
        return out

    def __getitem__(self, i: int) -> Plan:
        """The plan of problem ``i`` (equal to the scalar planner's)."""
        if not isinstance(i, (int, np.integer)):
            raise TypeError(f"index a PolynomialBatchPlan with an integer, got {type(i).__name__}")
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"problem index {i} out of range for a batch of {n}")
        i = int(i) % n
        assert self.empty is not None
        if self.empty[i]:
            meta = dict(self.empty_meta if self.empty_meta is not None else (self.meta or {}))
            if "goal" in self.problem_meta:
                meta["goal"] = _row_value(np.asarray(self.problem_meta["goal"][i]))
            return Plan._trusted(self.start[i].copy(), (), meta, self.model)
        meta = dict(self.meta or {})
        for key, value in self.problem_meta.items():
            meta[key] = _row_value(np.asarray(value[i]))
        return row_plan(
            self.start[i], self.u1[i], self.u2[i], self.piece_duration, meta, self.model
        )

    def __iter__(self) -> Iterator[Plan]:
        return (self[i] for i in range(len(self)))

    def __repr__(self) -> str:
        return f"PolynomialBatchPlan(N={len(self)}, {self.model}, pieces={self.n_pieces})"


def _powers(x: FloatArray, n: int) -> FloatArray:
    """``x**p`` for ``p = 0..n - 1`` by products: shape ``(S, n)`` from ``x`` of shape ``(S,)``."""
    out = np.empty((x.size, n))
    out[:, 0] = 1.0
    if n > 1:
        out[:, 1] = x
    for p in range(2, n):
        np.multiply(out[:, p - 1], x, out=out[:, p])
    return out
