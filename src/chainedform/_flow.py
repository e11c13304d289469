"""Private: the exact flow of any chained form under quasi-polynomial inputs.

A segment describes its input law as :class:`InputPiece` objects: on each piece,
``u1`` and ``u2`` are quasi-polynomials (:mod:`chainedform._quasipoly`) of the
piece's normalised time ``x = (tau - offset) / duration``. For the chained form
of order ``k`` and length ``n``, every coordinate's ``k``-th derivative is then a
quasi-polynomial (``u1``, ``u2``, or ``xi_{j-1} u1``), so integrating ``k`` times
from the piece's start state gives every state exactly. Every segment kind
evaluates its flow, end state and energy here, for every model.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _quasipoly as qp
from ._real_rows import RealRows, real_rows
from ._validation import FloatArray
from .model import ChainedForm

__all__ = [
    "InputPiece",
    "chain_coefficients",
    "chain_end",
    "pieces_energy",
    "pieces_flow",
    "pieces_inputs",
]


@dataclass(frozen=True, eq=False)
class InputPiece:
    """Inputs on ``[offset, offset + duration]`` of a segment's local time.

    Parameters
    ----------
    offset, duration : float
        Start (s, local to the segment) and length (s, > 0) of the piece.
    u1, u2 : ndarray, shape (M, F)
        Quasi-polynomial coefficients of each input in ``x in [0, 1]`` (input units).
    w : float
        Base angular frequency of the coefficients, rad per unit ``x``.
    """

    offset: float
    duration: float
    u1: qp.Coeffs
    u2: qp.Coeffs
    w: float


def _state_coefficients(
    model: ChainedForm,
    z0: np.ndarray,
    u1: qp.Coeffs,
    u2: qp.Coeffs,
    h: np.ndarray,
    w: float,
) -> list[qp.Coeffs]:
    """Coefficients of every state on one piece, in the model's state order (unpadded)."""
    if u1.shape[-1] == 1 and u2.shape[-1] == 1:
        return [c[..., None] for c in _polynomial_states(model, z0, u1[..., 0], u2[..., 0], h)]
    n, k = model.length, model.order
    lead = z0.shape[:-1]
    coords: list[list[qp.Coeffs]] = []
    for i in range(n):
        if i == 0:
            top = u1
        elif i == 1:
            top = u2
        else:
            top = qp.multiply(coords[i - 1][0], u1)
        derivs: list[qp.Coeffs] = [top] * (k + 1)
        for d in range(k - 1, -1, -1):
            c = qp.scale(qp.integrate(derivs[d + 1], w), h)
            if c.shape[:-2] != lead:
                c = np.broadcast_to(c, (*np.broadcast_shapes(c.shape[:-2], lead), *c.shape[-2:]))
                c = c.copy()
            c[..., 0, (c.shape[-1] - 1) // 2] += z0[..., d * n + i]
            derivs[d] = c
        coords.append(derivs[:k])
    return [coords[i][d] for d in range(k) for i in range(n)]


def _polynomial_states(
    model: ChainedForm, z0: np.ndarray, u1: qp.Coeffs, u2: qp.Coeffs, h: np.ndarray
) -> list[qp.Coeffs]:
    """Power series ``(..., M_i)`` of every state on one piece when both inputs are
    polynomials (``u1``, ``u2`` of shape ``(..., M)``), in the model's state order.

    The same chain as the quasi-polynomial case without its frequency axis: no
    trigonometric terms arise, so each of the ``k`` integrations is one scaled division.
    """
    n, k = model.length, model.order
    start: Any  # start[j]: the start values of state j, shape (...)
    if z0.ndim == 1 and z0.dtype.char == "d":
        start = z0.tolist()  # Python numbers: cheaper to store one at a time
    else:
        start = np.moveaxis(z0, -1, 0)
    states: list[qp.Coeffs] = [u1] * (n * k)
    position = u1  # xi_{i-1}, the factor of the next coordinate's top derivative
    for i in range(n):
        top = u1 if i == 0 else u2 if i == 1 else qp.poly_multiply(position, u1)
        for d in range(k - 1, -1, -1):
            top = qp.poly_integrate(top, h, start[d * n + i])
            states[d * n + i] = top
        position = top
    return states


def chain_coefficients(
    model: ChainedForm,
    z0: ArrayLike,
    u1: qp.Coeffs,
    u2: qp.Coeffs,
    duration: ArrayLike,
    w: float,
) -> qp.Coeffs:
    """Coefficients of every state on one piece.

    Parameters
    ----------
    model : ChainedForm
    z0 : array_like, shape (..., n_states)
        States at the start of the piece.
    u1, u2 : ndarray, shape (..., M, F)
        Input coefficients in ``x``; batch dimensions broadcast with ``z0``'s.
    duration : array_like, shape (...)
        Piece durations in s.
    w : float
        Base angular frequency (rad per unit ``x``).

    Returns
    -------
    ndarray, shape (..., n_states, M', F')
        Coefficients of each state in ``x``, in the model's state order.
    """
    z = np.asarray(z0, dtype=np.float64)
    states = _state_coefficients(model, z, u1, u2, np.asarray(duration, dtype=np.float64), w)
    n_powers = max(c.shape[-2] for c in states)
    n_freqs = max(c.shape[-1] for c in states)
    lead = np.broadcast_shapes(*(c.shape[:-2] for c in states))
    dtype = np.result_type(*(c.dtype for c in states))
    out = np.zeros((*lead, len(states), n_powers, n_freqs), dtype=dtype)
    for idx, c in enumerate(states):
        out[..., idx, :, :] = qp.pad_to(c, n_powers, n_freqs)
    return out


def chain_end(
    model: ChainedForm,
    z0: np.ndarray,
    u1: qp.Coeffs,
    u2: qp.Coeffs,
    duration: ArrayLike,
    w: float,
) -> FloatArray:
    """States at the end of one piece (``x = 1``), shape ``(..., n_states)``."""
    h = np.asarray(duration, dtype=np.float64)
    if u1.shape[-1] == 1 and u2.shape[-1] == 1:
        poly = _polynomial_states(model, z0, u1[..., 0], u2[..., 0], h)
        if poly[0].ndim == 1:  # one piece: the sums as numbers, one array at the end
            total = np.add.reduce
            return np.array([total(c).real for c in poly])
        return np.stack([c.sum(axis=-1).real for c in poly], axis=-1)
    states = _state_coefficients(model, z0, u1, u2, h, w)
    return np.stack([qp.at_one(c, w) for c in states], axis=-1)


def pieces_flow(
    pieces: Sequence[InputPiece], model: ChainedForm, z0: ArrayLike, tau: ArrayLike
) -> FloatArray:
    """Exact states at local times ``tau`` (any shape, in ``[0, T]``): ``tau.shape + (n_states,)``.

    Times on a boundary between pieces are evaluated on the later piece (the
    states are continuous, so either side gives the same value).
    """
    z = np.asarray(z0, dtype=np.float64)
    if z.shape != (model.n_states,):
        raise ValueError(
            f"the segment's start state must have shape ({model.n_states},) for {model}, "
            f"got {z.shape}"
        )
    tau = np.asarray(tau, dtype=np.float64)
    flat = tau.reshape(-1)
    out = np.empty((flat.size, model.n_states))
    compiled = _compiled(pieces, model, z)
    if len(compiled) == 1:  # one piece: every time is on it, no masks
        compiled[0].values((flat - pieces[0].offset) / pieces[0].duration, out=out)
    else:
        for idx, _, mask, x in _located(pieces, flat):
            if x is not None:
                out[mask] = compiled[idx].values(x)
    return out.reshape(*tau.shape, model.n_states)


#: Compiled state rows of recently evaluated (pieces, model, start state): a plan evaluated
#: again and again (dense sampling, an integrator's right-hand side) compiles each piece once.
_COMPILED: dict[tuple[int, ChainedForm, bytes], tuple[Sequence[InputPiece], tuple[RealRows, ...]]]
_COMPILED = {}
_COMPILED_MAX = 256


def _compiled(
    pieces: Sequence[InputPiece], model: ChainedForm, z0: FloatArray
) -> tuple[RealRows, ...]:
    """Each piece's states as compiled rows, from ``z0`` chained through the pieces."""
    key = (id(pieces), model, z0.tobytes())
    hit = _COMPILED.get(key)
    if hit is not None and hit[0] is pieces:  # the held reference keeps the id unique
        return hit[1]
    z = z0
    rows = []
    for idx, piece in enumerate(pieces):
        coeffs = chain_coefficients(model, z, piece.u1, piece.u2, piece.duration, piece.w)
        rows.append(real_rows(coeffs, piece.w))
        if idx < len(pieces) - 1:
            z = qp.at_one(coeffs, piece.w)
    out = tuple(rows)
    if len(_COMPILED) >= _COMPILED_MAX:
        _COMPILED.clear()
    _COMPILED[key] = (pieces, out)
    return out


def _located(
    pieces: Sequence[InputPiece], flat: FloatArray
) -> Iterator[tuple[int, InputPiece, NDArray[np.bool_], FloatArray | None]]:
    """``(index, piece, mask, x)``: the times of ``flat`` on each piece (right-continuous;
    times before the first piece go to it, after the last to the last) and their ``x``."""
    last = len(pieces) - 1
    for idx, piece in enumerate(pieces):
        lo = piece.offset
        mask = (flat >= lo) & ((flat < lo + piece.duration) | (idx == last))
        if idx == 0:
            mask |= flat < lo
        x = (flat[mask] - lo) / piece.duration if np.any(mask) else None
        yield idx, piece, mask, x


def pieces_end(pieces: Sequence[InputPiece], model: ChainedForm, z0: ArrayLike) -> FloatArray:
    """Exact state at the end of the last piece, shape ``(n_states,)``."""
    z = np.asarray(z0, dtype=np.float64)
    for piece in pieces:
        z = chain_end(model, z, piece.u1, piece.u2, piece.duration, piece.w)
    return z


def pieces_inputs(pieces: Sequence[InputPiece], tau: ArrayLike) -> FloatArray:
    """Inputs at local times ``tau``, right-continuous at piece boundaries: ``tau.shape + (2,)``."""
    tau = np.asarray(tau, dtype=np.float64)
    flat = tau.reshape(-1)
    out = np.zeros((flat.size, 2))
    for _, piece, mask, x in _located(pieces, flat):
        if x is not None:
            out[mask, 0] = qp.evaluate(piece.u1, piece.w, x)
            out[mask, 1] = qp.evaluate(piece.u2, piece.w, x)
    return out.reshape(*tau.shape, 2)


def pieces_energy(pieces: Sequence[InputPiece]) -> float:
    """Exact ``integral (u1**2 + u2**2) dtau`` over the pieces."""
    total = 0.0
    for piece in pieces:
        for u in (piece.u1, piece.u2):
            if not u.any():
                continue
            if u.ndim == 2 and u.shape[1] == 1:  # a polynomial: no frequency axis
                p = u[:, 0]
                square = qp.poly_integrate(qp.poly_multiply(p, p), _ONE, 0.0)
                total += piece.duration * float(np.add.reduce(square).real)
            else:
                total += piece.duration * float(
                    qp.at_one(qp.integrate(qp.multiply(u, u), piece.w), piece.w)
                )
    return total


_ONE = np.ones(())


def pieces_peaks(pieces: Sequence[InputPiece]) -> FloatArray:
    """Exact ``(max abs(u1), max abs(u2))`` over the pieces, shape ``(2,)``."""
    peak = np.zeros(2)
    for piece in pieces:
        for i, u in enumerate((piece.u1, piece.u2)):
            if np.any(u):
                peak[i] = max(peak[i], qp.abs_max(u, piece.w))
    return peak
