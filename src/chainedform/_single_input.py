"""Private: rest-to-rest phases of one input, vectorised over problems.

The flow and the end states of ``N`` phases that share a moving input and a
profile (the :class:`~chainedform.BatchPlan` path). They come from one template
per (moving input, profile, model), computed once by the exact engine of
:mod:`chainedform._flow` for ``D = 1`` and ``T = 1``, and two exact symmetries of
the chained form:

* time scaling: with ``s = tau / T`` and ``w^(d) = T**d z^(d)`` the phase of
  duration ``T`` is the phase of duration 1;
* for a ``u1`` phase, the dilation ``xi1 -> D xi1``, ``xi2 -> xi2``,
  ``xi_j -> D**(j - 2) xi_j`` (every derivative alike) maps the phase of
  displacement 1 onto the phase of displacement ``D``; a ``u2`` phase is linear in
  ``(z0, D)`` since ``u1 = 0``.

So the state at ``s`` is ``sum_j F_ij(D, T) L_ij(s) z0_j + F_i(D, T) c_i(s)``, with
the template's quasi-polynomials ``L_ij``, ``c_i`` and factors that are monomials
in ``D`` and ``T`` (non-negative powers of ``D``: the chain only feeds forward).
Each ``L_ij`` and ``c_i`` is a combination of a few basis functions ``s**m cos(j w s)``,
``s**m sin(j w s)`` (see :mod:`chainedform._real_rows`), so the flow sums the pairs
into per-problem coefficients of that basis once, and each point costs the basis and
one small product.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _quasipoly as qp
from ._flow import chain_coefficients
from ._real_rows import PRODUCT_SIZE, fill_basis, real_rows, row_products
from ._validation import FloatArray
from .model import SECOND_ORDER, ChainedForm
from .profiles import Profile

__all__ = ["single_input_end", "single_input_flow"]

#: Points evaluated at once by :func:`single_input_flow` (bounds its temporaries).
_POINTS_PER_CHUNK = 1 << 15
#: The cost of one more small matrix product, in multiply-adds (measured: a call costs
#: about as much as a product of this size).
_CALL_COST = 2048


class _TemplatePiece(NamedTuple):
    """One piece of the profile on ``[s0, s1]``: its basis functions (see
    :class:`~chainedform._real_rows.RealRows`) in ``x = (s - s0) / (s1 - s0)``, which are
    columns ``first .. first + len(basis) - 1`` of the template's table."""

    s0: float
    s1: float
    w: float
    basis: tuple[tuple[int, int, int], ...]
    first: int


class _Template(NamedTuple):
    """The phase with ``D = T = 1``: ``pairs`` are ``(input j, output i)`` index arrays
    (``j = n_states`` is the constant term), with their exponents of ``D`` and ``T``.

    ``table[r, k, i]`` is the coefficient of basis function ``k`` (of all pieces, each
    zero outside its piece) in pair ``r``, placed at the pair's output ``i``: the states
    are ``sum_k basis_k(s) sum_r F_r(D, T) z_r table[r, k, :]``.
    """

    pieces: tuple[_TemplatePiece, ...]
    inputs: NDArray[np.intp]
    outputs: NDArray[np.intp]
    end: FloatArray  # (R,): each pair at s = 1
    d_power: NDArray[np.intp]
    t_power: NDArray[np.intp]
    table: FloatArray  # (R, K, n_states)


def _weights(model: ChainedForm) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Dilation weight and derivative level of every state (derivative-major layout)."""
    n, k = model.length, model.order
    omega = np.array([1, 0, *range(1, n - 1)], dtype=np.intp)
    return np.tile(omega, k), np.repeat(np.arange(k, dtype=np.intp), n)


def _template(moving: int, profile: Profile, model: ChainedForm) -> _Template:
    try:
        return _cached_template(moving, profile, model)  # type: ignore[arg-type]
    except TypeError:  # a profile that is not hashable: build its template every time
        return _build_template(moving, profile, model)


def _build_template(moving: int, profile: Profile, model: ChainedForm) -> _Template:
    n_states = model.n_states
    # Start states: the unit vectors, then 0 (the affine part). Each piece is affine in its
    # start state, so chaining the images of this basis through the pieces stays exact.
    basis = np.vstack([np.eye(n_states), np.zeros((1, n_states))])
    zero = np.zeros((1, 1))
    per_piece = []
    for piece in profile.derivative_pieces(model.order):
        u1, u2 = (piece.coeffs, zero) if moving == 1 else (zero, piece.coeffs)
        coeffs = chain_coefficients(model, basis, u1, u2, piece.s1 - piece.s0, piece.w)
        linear = coeffs[:-1] - coeffs[-1:]  # (n_states in, n_states out, M, F)
        per_piece.append((piece, np.concatenate([linear, coeffs[-1:]])))
        basis = qp.at_one(coeffs, piece.w)
    used = np.zeros((n_states + 1, n_states), dtype=bool)
    for _, c in per_piece:
        used |= np.any(c != 0, axis=(-2, -1))
    inputs, outputs = np.nonzero(used)
    omega, level = _weights(model)
    omega_in = np.append(omega, 0)[inputs]
    level_in = np.append(level, 0)[inputs]
    if moving == 1:
        d_power = omega[outputs] - omega_in
    else:  # linear in D through the constant term only
        d_power = (inputs == n_states).astype(np.intp)
    if np.any(d_power < 0):  # pragma: no cover - the chain feeds forward only
        raise AssertionError("a single-input phase coupled a state to a lower chain weight")
    compiled = [real_rows(c[inputs, outputs], piece.w) for piece, c in per_piece]
    firsts = np.cumsum([0, *(len(rows.basis) for rows in compiled)])
    table = np.zeros((len(inputs), int(firsts[-1]), n_states))
    pieces = []
    for (piece, _), rows, first in zip(per_piece, compiled, firsts[:-1].tolist(), strict=True):
        for k in range(len(rows.basis)):
            table[np.arange(len(inputs)), first + k, outputs] = rows.coef[k]
        pieces.append(_TemplatePiece(piece.s0, piece.s1, rows.w, rows.basis, first))
    last = per_piece[-1]
    end = qp.at_one(last[1][inputs, outputs], last[0].w)
    return _Template(
        tuple(pieces),
        inputs,
        outputs,
        end,
        d_power,
        level_in - level[outputs],
        table,
    )


_cached_template = lru_cache(maxsize=256)(_build_template)


def _integer_powers(base: FloatArray, exponents: NDArray[np.intp]) -> FloatArray:
    """``base ** e`` for every integer ``e`` of ``exponents``: shape ``(R, ...)``, by products
    (``pow`` on floats costs an order of magnitude more)."""
    lo, hi = min(int(exponents.min()), 0), max(int(exponents.max()), 0)
    table = np.empty((hi - lo + 1, *base.shape))
    table[-lo] = 1.0
    for e in range(1, hi + 1):
        np.multiply(table[-lo + e - 1], base, out=table[-lo + e])
    if lo < 0:
        inverse = 1.0 / base
        for e in range(-1, lo - 1, -1):
            np.multiply(table[-lo + e + 1], inverse, out=table[-lo + e])
    return table[exponents - lo]


def _pair_weights(tpl: _Template, d: FloatArray, t_safe: FloatArray, z0: FloatArray) -> FloatArray:
    """``F_ij(D, T) z0_j`` for every template pair, shape ``(R, ...)`` (pairs first)."""
    z_ext = np.concatenate([np.moveaxis(z0, -1, 0), np.ones((1, *z0.shape[:-1]))])
    out = _integer_powers(t_safe, tpl.t_power)
    out *= z_ext[tpl.inputs]
    if np.any(tpl.d_power):
        out *= _integer_powers(d, tpl.d_power)
    else:
        out[tpl.inputs == z0.shape[-1]] *= d  # a u2 phase: D enters the constant terms only
    return out


def _combine(tpl: _Template, weighted: FloatArray, n_states: int) -> FloatArray:
    """Sum the weighted pairs into states: ``(R, ...) -> (..., n_states)``."""
    out = np.zeros((n_states, *weighted.shape[1:]))
    for r, i in enumerate(tpl.outputs.tolist()):
        out[i] += weighted[r]
    return np.moveaxis(out, 0, -1)


def _prepare(
    moving: int, displacement: ArrayLike, duration: ArrayLike, z0: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    if moving not in (1, 2):
        raise ValueError(f"moving input must be 1 or 2, got {moving!r}")
    z = np.asarray(z0, dtype=np.float64)
    d = np.asarray(displacement, dtype=np.float64)
    t_len = np.asarray(duration, dtype=np.float64)
    return z, d, t_len, np.where(t_len > 0.0, t_len, 1.0)


def single_input_flow(
    moving: int,
    displacement: ArrayLike,
    duration: ArrayLike,
    profile: Profile,
    z0: ArrayLike,
    tau: ArrayLike,
    *,
    model: ChainedForm = SECOND_ORDER,
    out: NDArray[np.float64] | None = None,
) -> FloatArray:
    """Exact flow of rest-to-rest phases of one input, vectorised over problems.

    From any state (velocities need not be zero): the moving input is
    ``D p^(k)(tau / T) / T**k`` along the profile at the model's order ``k``, the
    other input is zero.

    Parameters
    ----------
    moving : {1, 2}
        The input that moves.
    displacement, duration : array_like, shape (...)
        ``D`` and ``T`` per problem (``T > 0``, or ``T = 0`` together with ``D = 0``).
    profile : Profile
    z0 : array_like, shape (..., n_states)
        State at the start of the phase.
    tau : array_like, shape (..., m)
        Local times in ``[0, T]``; the leading dimensions broadcast with ``z0``'s.
    model : ChainedForm
        The chained form (default: the paper's).
    out : ndarray, shape (..., m, n_states), optional
        Receives the states when given (any strides).

    Returns
    -------
    ndarray, shape (..., m, n_states)
    """
    z, d, t_len, t_safe = _prepare(moving, displacement, duration, z0)
    tau = np.asarray(tau, dtype=np.float64)
    tpl = _template(moving, profile, model)
    n_states = model.n_states
    lead = np.broadcast_shapes(z.shape[:-1], d.shape, t_len.shape, tau.shape[:-1])
    m = tau.shape[-1]
    if out is None:
        out = np.empty((*lead, m, n_states))
    elif out.shape != (*lead, m, n_states):
        raise ValueError(f"out must have shape {(*lead, m, n_states)}, got {out.shape}")
    if out.size == 0:
        return out
    # The states are sum_k basis_k(s) coef[g, k, :] with per-problem coefficients
    # coef = sum_r F_r(D, T) z_r table[r]: the pairs are summed once per problem, and
    # the work per point is the basis and one small product.
    weights = _pair_weights(
        tpl,
        np.broadcast_to(d, lead),
        np.broadcast_to(t_safe, lead),
        np.broadcast_to(z, (*lead, n_states)),
    ).reshape(len(tpl.outputs), -1)
    n_problems = weights.shape[1]
    try:  # (G, m, n_states) rows of ``out`` itself when its strides allow
        views = np.reshape(out, (-1, m, n_states), copy=False)
        direct = True
    except ValueError:
        views, direct = np.empty((n_problems, m, n_states)), False
    t_flat = t_safe.reshape(-1)
    n_basis = tpl.table.shape[1]
    # points per problem in one product (of the basis and its coefficients)
    width = min(m, _POINTS_PER_CHUNK, max(1, PRODUCT_SIZE // (n_basis * n_states)))
    shared = bool(t_flat.size and t_flat.min() == t_flat.max() and _shared_rows(tau))
    n_pairs = len(tpl.outputs)
    # Multiply-adds per problem: the pairs' values weighted (R m n), or the coefficients
    # summed (R K n) and a product of their own (m K n, one call per problem).
    few = m * n_pairs * n_states <= min(
        n_pairs * n_basis * n_states + m * n_basis * n_states + _CALL_COST, PRODUCT_SIZE // 8
    )
    if shared and few:
        # Every problem at the same few s: the pairs' values there, weighted per problem
        # (one product for all problems).
        s_row = tau[(0,) * (tau.ndim - 1)] / t_flat[0]
        basis = np.empty((n_basis, m))
        _fill_pieces(tpl, s_row, basis)
        pairs = np.einsum("rki,kt->rti", tpl.table, basis).reshape(n_pairs, -1)
        try:
            rows = np.reshape(views, (n_problems, m * n_states), copy=False)
        except ValueError:  # (a strided time axis)
            rows, direct = np.empty((n_problems, m * n_states)), False
            views = rows.reshape(views.shape)
        row_products(weights.T, pairs, rows)
        if not direct:
            out[...] = views.reshape(out.shape)
        return out
    coef = _problem_coefficients(weights, tpl.table)  # (G, K, n_states)
    if shared:
        # Every problem at the same s (one grid, one duration): the basis once for all.
        s_row = tau[(0,) * (tau.ndim - 1)] / t_flat[0]
        basis = np.empty((n_basis, width))
        for lo in range(0, m, width):
            s_c = s_row[lo : lo + width]
            b = basis[:, : s_c.size]
            _fill_pieces(tpl, s_c, b)
            np.matmul(b.T, coef, out=views[:, lo : lo + s_c.size])
    else:
        s = np.broadcast_to(tau, (*lead, m)) / np.broadcast_to(t_safe, lead)[..., None]
        s = s.reshape(-1, m)
        per_chunk = max(1, _POINTS_PER_CHUNK // width)
        basis = np.empty((n_basis, min(s.shape[0], per_chunk) * width))
        for g0 in range(0, s.shape[0], per_chunk):
            for lo in range(0, m, width):
                s_c = s[g0 : g0 + per_chunk, lo : lo + width]
                b = basis[:, : s_c.size]
                _fill_pieces(tpl, s_c.reshape(-1), b)
                np.matmul(
                    b.reshape(-1, *s_c.shape).transpose(1, 2, 0),
                    coef[g0 : g0 + per_chunk],
                    out=views[g0 : g0 + per_chunk, lo : lo + width],
                )
    if not direct:
        out[...] = views.reshape(out.shape)
    return out


def _shared_rows(tau: FloatArray) -> bool:
    """Whether every leading index of ``tau`` (``(..., m)``) holds the same row: the
    leading dimensions have length 1 or are broadcast (stride 0)."""
    return all(n == 1 or st == 0 for n, st in zip(tau.shape[:-1], tau.strides[:-1], strict=True))


def _problem_coefficients(weights: FloatArray, table: FloatArray) -> FloatArray:
    """``sum_r weights[r, g] table[r]``: shape ``(G, K, n_states)``."""
    n_pairs, n_basis, n_states = table.shape
    out = np.empty((weights.shape[1], n_basis * n_states))
    row_products(weights.T, table.reshape(n_pairs, -1), out)
    return out.reshape(-1, n_basis, n_states)


def _fill_pieces(tpl: _Template, s: FloatArray, out: FloatArray) -> None:
    """The basis functions of every piece at ``s`` (shape ``(S,)``) into ``out``
    (``(K, S)``), each piece's zero outside it (right-continuous: a time on a boundary
    belongs to the later piece; times before the first piece or after the last go to it)."""
    last = len(tpl.pieces) - 1
    for idx, piece in enumerate(tpl.pieces):
        rows = out[piece.first : piece.first + len(piece.basis)]
        if not last:  # one piece (the sinusoid): no masks, no shift
            fill_basis(piece.w, piece.basis, s, rows)
            continue
        x = (s - piece.s0) / (piece.s1 - piece.s0)
        fill_basis(piece.w, piece.basis, x, rows)
        inside = s >= piece.s0 if idx else np.ones(s.shape, dtype=bool)
        if idx < last:
            inside &= s < piece.s1
        rows *= inside


def single_input_end(
    moving: int,
    displacement: ArrayLike,
    duration: ArrayLike,
    profile: Profile,
    z0: ArrayLike,
    *,
    model: ChainedForm = SECOND_ORDER,
) -> FloatArray:
    """End states of rest-to-rest phases of one input, vectorised over problems.

    The same flow as :func:`single_input_flow` evaluated at ``tau = T`` only.

    Parameters
    ----------
    moving : {1, 2}
    displacement, duration : array_like, shape (...)
        ``D`` and ``T`` per problem (``T = 0`` together with ``D = 0`` leaves ``z0``).
    profile : Profile
    z0 : array_like, shape (..., n_states)
    model : ChainedForm

    Returns
    -------
    ndarray, shape (..., n_states)
    """
    z, d, t_len, t_safe = _prepare(moving, displacement, duration, z0)
    tpl = _template(moving, profile, model)
    lead = np.broadcast_shapes(z.shape[:-1], d.shape, t_len.shape)
    zb = np.broadcast_to(z, (*lead, model.n_states))
    weighted = _pair_weights(tpl, np.broadcast_to(d, lead), np.broadcast_to(t_safe, lead), zb)
    weighted *= tpl.end.reshape(-1, *(1,) * len(lead))
    end = _combine(tpl, weighted, model.n_states)
    return np.where((t_len > 0.0)[..., None], end, zb)
