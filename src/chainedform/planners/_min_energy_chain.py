"""Private: the end conditions of a chained form of any length as polynomial constraints on
the free Legendre coefficients of its inputs, with exact first and second derivatives.

In the scaled time ``s = t / T`` (:mod:`._legendre`) the inputs are
``alpha(s) = sum a_i phi_i(s)`` and ``beta(s) = sum b_i phi_i(s)`` and the chain is
``d^k xi1/ds^k = alpha``, ``d^k xi2/ds^k = beta``, ``d^k xi_j/ds^k = xi_{j-1} alpha``.
The linear end conditions on ``xi1``, ``xi2`` fix ``a_0..a_{k-1}``, ``b_0..b_{k-1}``
(:func:`._reduced.fixed_coefficients`); the free coefficients are
``y = (a_k.., b_k..)``. ``xi_j`` is of degree ``j - 2`` in ``a`` and linear in ``b``.

``[0, 1]`` is cut into ``P`` equal pieces, on which each input is the local power series
of the same global polynomial (:func:`._legendre.piece_maps`; on a piece the power series
does not cancel the way the global one does on long chains). The constraints
``c(y) = 0`` are the end errors of ``xi3..xin`` and their derivatives, computed by the
triangular recursion of the plan's own flow (multiply by ``alpha``, integrate ``k`` times
from the piece's start state), with jets: every polynomial coefficient carries its
gradient and, when asked, its Hessian in ``y`` (packed: every state is linear in ``b``,
so only the ``aa`` and ``ab`` blocks are carried), vectorised over points. The recursion
runs one coordinate at a time on every piece at once: the start values of a piece enter
``xi_j`` only through its Taylor part, so the start values of all pieces follow from the
end values of the integrated parts by one linear map. States are carried in the local
derivatives ``h**d d^d/ds^d`` (``h = 1 / P``), the units in which the pieces join.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ..model import ChainedForm
from ._chain_tensors import (
    JetLayout,
    PieceTensors,
    band_matrix,
    band_product,
    end_weights,
    integration_factors,
    jet_layout,
    piece_tensors,
    taylor_factors,
)
from ._legendre import end_condition_maps, piece_maps
from ._reduced import fixed_coefficients, scaled_state

__all__ = ["ChainProblem", "ChainValues", "chain_problem"]


@dataclass(frozen=True, eq=False)
class ChainValues:
    """Constraint values and derivatives at ``S`` points.

    Attributes
    ----------
    c : ndarray, shape (S, m)
        Constraints.
    J : ndarray, shape (S, m, N) or None
        Jacobians ``dc/dx``.
    H : ndarray, shape (S, m, N, N) or None
        Hessians of each constraint.
    """

    c: FloatArray
    J: FloatArray | None = None
    H: FloatArray | None = None

    def lagrangian_hessian(self, lam: ArrayLike) -> FloatArray:
        """``sum_i lam_i H(c_i)`` per point, shape (S, N, N), for multipliers (S, m)."""
        assert self.H is not None
        return np.asarray(np.einsum("si,sipq->spq", np.asarray(lam), self.H), dtype=np.float64)


def _next_state(
    x: FloatArray,
    A: FloatArray,
    ten: PieceTensors,
    j: int,
    start: FloatArray,
    lay: JetLayout,
    order: int,
    hessian_zero: bool,
    need_poly: bool,
) -> tuple[FloatArray | None, FloatArray]:
    """The jet of ``xi_{j+3}`` on every piece from that of ``xi_{j+2}`` and its start.

    On piece ``q``: ``h**k I^k[x alpha] + sum_d s_d r**d / d!`` with ``s`` the start
    values, the end values of piece ``q - 1``. ``x`` (P, S, C, D) the jets of
    ``xi_{j+2}``, ``A`` (P, S, K) the coefficients of ``alpha`` (linear in ``y_a``),
    ``start`` (k,) the start values on the first piece (the same at every point, constant
    in ``y``); ``hessian_zero``: the Hessian
    channels of ``x`` vanish (``xi2`` is affine); ``need_poly``: return the jets on every
    piece too (not for the last coordinate, which only ends).

    Returns
    -------
    poly : ndarray, shape (P, S, C, D + K - 1 + k), or None
    end : ndarray, shape (S, C, k)
        The values after the last piece.
    """
    P, S, C, D = x.shape
    K = A.shape[-1]
    k = start.shape[0]
    E = D + K - 1
    m = lay.m
    live = 1 + 2 * m if hessian_zero and order == 2 else C
    if need_poly:
        out = np.empty((P, S, C, k + E))
        acc = out[..., k:]  # h**k I^k[x alpha] without its Taylor part
        width, alpha_map, cross = E, band_matrix(A, D) * ten.fac[j], ten.cross[j]
    else:
        acc = np.empty((P, S, C, k))  # only its end values
        width, cross = k, ten.cross_end[j]
        alpha_map = (A.reshape(P * S, K) @ ten.alpha_end[j]).reshape(P, S, D, k)
    acc[:, :, :live] = band_product(x[:, :, :live], alpha_map)
    if live < C:
        acc[:, :, live:] = 0.0
    if order >= 1:
        rows = 1 + 2 * m if order == 2 else 1
        # Products of the value and gradient rows with the columns of dA/dy_a.
        src = x[:, :, :rows].reshape(P, S * rows, D)
        prod = band_product(src, cross).reshape(P, S, rows * m, width)
        acc[:, :, 1 : 1 + m] += prod[:, :, :m]
        if order == 2:
            n_aa = lay.pair_first.size
            hess = acc[:, :, 1 + 2 * m :]
            hess[:, :, :n_aa] += prod[:, :, lay.pair_first] + prod[:, :, lay.pair_second]
            hess[:, :, n_aa:] += prod[:, :, (1 + m) * m :]
    ends = band_product(acc, ten.end_T[j]) if need_poly else acc  # (P, S, C, k)
    flat = ends.transpose(1, 2, 0, 3).reshape(S * C, P * k)
    starts = band_product(flat, ten.from_ends).reshape(S, C, P + 1, k)
    starts[:, 0] += (start @ ten.from_start).reshape(P + 1, k)
    if not need_poly:
        return None, starts[:, :, P]
    out[..., :k] = starts[:, :, :P].transpose(2, 0, 1, 3) * taylor_factors(k)
    return out, starts[:, :, P]


@dataclass(frozen=True, eq=False)
class ChainProblem:
    """The end conditions of one planning problem as constraints on the free coefficients.

    Attributes
    ----------
    model : ChainedForm
    local : ndarray, shape (P, K, K)
        Local power series of the basis on the ``P`` pieces: ``piece_maps(K, P)``
        (:func:`._legendre.piece_maps`; the recursion's constants are cached by ``(K, P)``).
    w0, goal : ndarray, shape (k, n)
        Scaled start and goal states (derivatives in ``s``).
    a_fixed, b_fixed : ndarray, shape (k,)
        Coefficients fixed by the linear end conditions.
    xi2_start : ndarray, shape (P, k), and xi2_gradient : ndarray, shape (P, k, n_free)
        ``xi2`` and its local derivatives at each piece's start: affine in ``y``.
    """

    model: ChainedForm
    local: FloatArray
    w0: FloatArray
    goal: FloatArray
    a_fixed: FloatArray
    b_fixed: FloatArray
    xi2_start: FloatArray
    xi2_gradient: FloatArray

    @property
    def n_coefficients(self) -> int:
        """Basis size ``K``."""
        return int(self.local.shape[1])

    @property
    def n_pieces(self) -> int:
        """Number ``P`` of pieces."""
        return int(self.local.shape[0])

    @property
    def n_free(self) -> int:
        """Number of free coefficients ``2 (K - k)``."""
        return 2 * (self.n_coefficients - self.model.order)

    @property
    def n_constraints(self) -> int:
        """Constraints: ``(n - 2) k`` end conditions of ``xi3..xin``."""
        return (self.model.length - 2) * self.model.order

    @property
    def offset(self) -> float:
        """``|a_fixed|**2 + |b_fixed|**2``."""
        return float(self.a_fixed @ self.a_fixed + self.b_fixed @ self.b_fixed)

    def coefficients(self, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Full scaled coefficients ``(a, b)`` of shape ``(..., K)`` from ``y`` (..., n_free)."""
        y = np.asarray(y, dtype=np.float64)
        m = self.n_free // 2
        lead = y.shape[:-1]
        k = self.model.order
        a = np.concatenate([np.broadcast_to(self.a_fixed, (*lead, k)), y[..., :m]], axis=-1)
        b = np.concatenate([np.broadcast_to(self.b_fixed, (*lead, k)), y[..., m:]], axis=-1)
        return a, b

    def evaluate(self, y: ArrayLike, order: int = 0) -> ChainValues:
        """Constraints at ``y`` (S, n_free), with Jacobians (``order >= 1``) and Hessians
        (``order = 2``).

        Rows ``(j, d)`` for ``j = 3..n``, ``d = 0..k-1``: the end error of
        ``d^d xi_j / ds^d``.
        """
        y = np.atleast_2d(np.asarray(y, dtype=np.float64))
        S, N = y.shape
        k, n = self.model.order, self.model.length
        K, P = self.n_coefficients, self.n_pieces
        m = N // 2
        hd = (1.0 / P) ** np.arange(k)
        order = min(int(order), 2)
        lay = jet_layout(m, order)
        C = lay.n_channels
        ten = piece_tensors(K, P, k, n)
        inv = taylor_factors(k)
        a, b = self.coefficients(y)
        # alpha and beta on every piece (P, S, K); xi2 (P, S, k) at every piece's start.
        A = (a @ ten.LT).reshape(S, P, K).swapaxes(0, 1)
        B = (b @ ten.LT).reshape(S, P, K).swapaxes(0, 1)
        x2 = self.xi2_start[:, None] + (y @ self.xi2_gradient.reshape(P * k, N).T).reshape(
            S, P, k
        ).swapaxes(0, 1)
        # xi2 on every piece: the Taylor part of its start values and h**k I^k[beta].
        poly = np.zeros((P, S, C, K + k))
        poly[:, :, 0, :k] = x2 * inv
        poly[:, :, 0, k:] = B * ten.fac_top
        if order >= 1:
            poly[:, :, 1 : 1 + N, :k] = np.swapaxes(self.xi2_gradient, 1, 2)[:, None] * inv
            poly[:, :, 1 + m : 1 + N] += ten.top_grad
        ends = []
        for j in range(n - 2):
            # Start states of xi3..xin in local derivatives (constants before the first piece).
            start = self.w0[:, j + 2] * hd
            last = j == n - 3
            nxt, end = _next_state(poly, A, ten, j, start, lay, order, j == 0, not last)
            ends.append(end)
            if nxt is not None:
                poly = nxt
        undo = 1.0 / hd
        final = np.concatenate(ends, axis=2) * np.tile(undo, n - 2)  # (S, C, (n - 2) k)
        c = final[:, 0] - self.goal[:, 2:].T.reshape(-1)
        J = H = None
        if order >= 1:
            J = np.ascontiguousarray(np.swapaxes(final[:, 1 : 1 + N], 1, 2))
        if order == 2:
            packed = np.concatenate(
                [np.swapaxes(final[:, 1 + N :], 1, 2), np.zeros((S, final.shape[2], 1))], axis=2
            )
            H = packed[:, :, lay.full]
        return ChainValues(c, J, H)


def _xi2_starts(
    local: FloatArray, order: int, w0_xi2: FloatArray, b_fixed: FloatArray, n_free: int
) -> tuple[FloatArray, FloatArray]:
    """``xi2`` and its local derivatives at each piece's start, affine in ``y``.

    On piece ``q``: ``xi2 = sum_d omega_d r**d / d! + h**k I^k[beta_q]`` with ``beta_q`` the
    local power series of ``beta``; its end values are the next piece's start values.
    Returns the constant part (P, k) and the gradient (P, k, n_free).
    """
    P, K, _ = local.shape
    k = order
    h = 1.0 / P
    m = n_free // 2
    hd = h ** np.arange(k)
    value = w0_xi2 * hd
    grad = np.zeros((k, n_free))
    fac = h**k * integration_factors(K, k)
    E = end_weights(K + k, k)
    inv = taylor_factors(k)
    out_v = np.empty((P, k))
    out_g = np.empty((P, k, n_free))
    for q in range(P):
        out_v[q], out_g[q] = value, grad
        beta_fixed = local[q][:, :k] @ b_fixed  # (K,)
        beta_grad = np.zeros((K, n_free))
        beta_grad[:, m:] = local[q][:, k:]
        poly_v = np.concatenate([value * inv, beta_fixed * fac])
        poly_g = np.concatenate([grad * inv[:, None], beta_grad * fac[:, None]])
        value, grad = E @ poly_v, E @ poly_g
    return out_v, out_g


def chain_problem(
    model: ChainedForm,
    z0: ArrayLike,
    goal: ArrayLike,
    duration: float,
    n_coefficients: int,
    n_pieces: int,
) -> ChainProblem:
    """The constraints of planning ``z0 -> goal`` in ``duration`` with ``K`` coefficients.

    Parameters
    ----------
    model : ChainedForm
    z0, goal : array_like, shape (n_states,)
    duration : float
        ``T`` in s.
    n_coefficients : int
        Basis size ``K > k``.
    n_pieces : int
        Number ``P`` of equal pieces on which the recursion (and the plan) runs.
    """
    k, n = model.order, model.length
    maps = end_condition_maps(n_coefficients, k)
    w0 = scaled_state(z0, k, n, duration)
    g = scaled_state(goal, k, n, duration)
    a_f, b_f = fixed_coefficients(maps, w0, g)
    local = piece_maps(n_coefficients, n_pieces)
    n_free = 2 * (n_coefficients - k)
    x2v, x2g = _xi2_starts(local, k, w0[:, 1], b_f, n_free)
    for arr in (x2v, x2g):
        arr.setflags(write=False)
    return ChainProblem(model, local, w0, g, a_f, b_f, x2v, x2g)
