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
from the piece's start state), piece after piece, with jets: every polynomial coefficient
carries its gradient and, when asked, its Hessian in ``y``, vectorised over points.
States are carried in the local derivatives ``h**d d^d/ds^d`` (``h = 1 / P``), the units
in which the pieces join.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import cast

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ..model import ChainedForm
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


@lru_cache(maxsize=64)
def _gather_index(rows: int, width: int, pad: int) -> npt.NDArray[np.intp]:
    """``idx[i, j] = i - j`` where ``0 <= i - j < pad``, else ``pad`` (a zero entry)."""
    i = np.arange(rows)[:, None] - np.arange(width)[None, :]
    out = np.where((i >= 0) & (i < pad), i, pad)
    out.setflags(write=False)
    return out


def _banded(x: FloatArray, width: int) -> FloatArray:
    """``out[r, i, j, ...] = x[r, i - j, ...]`` (zero outside): (R, D + width - 1, width, ...).

    ``out @ g`` is the polynomial product of the coefficients ``x`` with the ``width``
    coefficients ``g``.
    """
    R, D = x.shape[:2]
    padded = np.concatenate([x, np.zeros((R, 1, *x.shape[2:]))], axis=1)
    return np.asarray(padded[:, _gather_index(D + width - 1, width, D)], dtype=np.float64)


@lru_cache(maxsize=64)
def _integration_factors(n_powers: int, order: int) -> FloatArray:
    """``m! / (m + k)!``: the ``k``-fold antiderivative maps ``r**m`` to this times ``r**(m+k)``."""
    out = np.array([math.factorial(m) / math.factorial(m + order) for m in range(n_powers)])
    out.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def _end_weights(n_powers: int, order: int) -> FloatArray:
    """``E[d, m] = m! / (m - d)!``: ``d``-th derivatives at ``r = 1`` of ``r**m``, (k, D)."""
    out = np.zeros((order, n_powers))
    for d in range(order):
        for m in range(d, n_powers):
            out[d, m] = math.factorial(m) / math.factorial(m - d)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=16)
def _taylor_factors(order: int) -> FloatArray:
    out = 1.0 / np.array([math.factorial(d) for d in range(order)])
    out.setflags(write=False)
    return out


class _Jet:
    """Polynomial coefficients (or values) with gradients and Hessians (either may be None).

    ``v`` (R, D), ``g`` (R, D, N), ``h`` (R, D, N, N).
    """

    __slots__ = ("g", "h", "v")

    def __init__(self, v: FloatArray, g: FloatArray | None, h: FloatArray | None) -> None:
        self.v, self.g, self.h = v, g, h

    def times(self, a: FloatArray, a_grad: FloatArray) -> _Jet:
        """Product with ``alpha``: coefficients ``a`` (R, K), gradient ``a_grad`` (R, K, N)
        independent of the point (``alpha`` is linear in the unknowns)."""
        K = a.shape[1]
        band_a = _banded(a[:, :, None], self.v.shape[1])[..., 0]  # (R, D + K - 1, D)
        v = (band_a @ self.v[:, :, None])[:, :, 0]
        g = h = None
        if self.g is not None:
            g = band_a @ self.g + _banded(self.v, K) @ a_grad
            if self.h is not None:
                R, D, N = self.g.shape
                # The product as K shifted multiply-adds: one batched GEMM of this size
                # (about 1e6 flops per point) goes to multithreaded BLAS, whose threads cost
                # ~100 times the arithmetic on a loaded machine.
                h = np.zeros((R, D + K - 1, N, N))
                for s in range(K):
                    h[:, s : s + D] += a[:, s, None, None, None] * self.h
                cross = np.swapaxes(_banded(self.g, K), 2, 3) @ a_grad[:, None]
                h += cross + np.swapaxes(cross, 2, 3)
        return _Jet(v, g, h)

    def integrated(self, order: int, scale: float, start: _Jet) -> _Jet:
        """``scale`` times the ``order``-fold antiderivative from 0, plus the Taylor part
        ``sum_d start_d r**d / d!`` of the start values ``start`` (a jet with ``D = order``)."""
        fac = scale * _integration_factors(self.v.shape[1], order)
        inv = _taylor_factors(order)

        def one(x: FloatArray | None, x0: FloatArray | None) -> FloatArray | None:
            if x is None:
                return None
            extra = (1,) * (x.ndim - 2)
            out = np.empty((x.shape[0], x.shape[1] + order, *x.shape[2:]))
            out[:, order:] = x * fac.reshape(-1, *extra)
            if x0 is None:
                out[:, :order] = 0.0
            else:
                out[:, :order] = x0 * inv.reshape(-1, *extra)
            return out

        v = one(self.v, start.v)
        assert v is not None
        return _Jet(v, one(self.g, start.g), one(self.h, start.h))

    def end(self, order: int) -> _Jet:
        """The derivatives ``0..order-1`` at ``r = 1`` (a jet with ``D = order``)."""
        E = _end_weights(self.v.shape[1], order)
        v = self.v @ E.T
        g = None if self.g is None else np.einsum("dm,rmp->rdp", E, self.g)
        h = None
        if self.h is not None:
            R, D, N, _ = self.h.shape
            h = (E @ self.h.reshape(R, D, N * N)).reshape(R, order, N, N)
        return _Jet(v, g, h)


@dataclass(frozen=True, eq=False)
class ChainProblem:
    """The end conditions of one planning problem as constraints on the free coefficients.

    Attributes
    ----------
    model : ChainedForm
    local : ndarray, shape (P, K, K)
        Local power series of the basis on the ``P`` pieces (:func:`._legendre.piece_maps`).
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
        h = 1.0 / P
        hk = h**k
        hd = h ** np.arange(k)
        want_g, want_h = order >= 1, order >= 2
        a, b = self.coefficients(y)
        # Start states of xi3..xin in local derivatives (constants before the first piece).
        states = []
        for j in range(2, n):
            states.append(
                _Jet(
                    np.broadcast_to(self.w0[:, j] * hd, (S, k)).copy(),
                    np.zeros((S, k, N)) if want_g else None,
                    np.zeros((S, k, N, N)) if want_h else None,
                )
            )
        for q in range(P):
            L = self.local[q]
            A = a @ L.T
            A_grad = np.zeros((K, N))
            A_grad[:, :m] = L[:, k:]
            A_grad_r = np.broadcast_to(A_grad, (S, K, N))
            B_grad = np.zeros((K, N))
            B_grad[:, m:] = L[:, k:]
            x2 = _Jet(
                self.xi2_start[q] + y @ self.xi2_gradient[q].T,
                np.broadcast_to(self.xi2_gradient[q], (S, k, N)).copy() if want_g else None,
                np.zeros((S, k, N, N)) if want_h else None,
            )
            top = _Jet(
                b @ L.T,
                np.broadcast_to(B_grad, (S, K, N)).copy() if want_g else None,
                np.zeros((S, K, N, N)) if want_h else None,
            )
            poly = top.integrated(k, hk, x2)
            new_states = []
            for start in states:
                poly = poly.times(A, A_grad_r).integrated(k, hk, start)
                new_states.append(poly.end(k))
            states = new_states
        undo = 1.0 / hd
        c = np.concatenate(
            [st.v * undo - self.goal[:, j + 2] for j, st in enumerate(states)], axis=1
        )
        J = H = None
        if want_g:
            J = np.concatenate([cast(FloatArray, st.g) * undo[:, None] for st in states], axis=1)
        if want_h:
            H = np.concatenate(
                [cast(FloatArray, st.h) * undo[:, None, None] for st in states], axis=1
            )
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
    fac = h**k * _integration_factors(K, k)
    E = _end_weights(K + k, k)
    inv = _taylor_factors(k)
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
