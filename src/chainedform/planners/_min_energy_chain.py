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

import math
from dataclasses import dataclass
from functools import lru_cache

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


#: Multiply-adds of one matrix product below which OpenBLAS keeps to one thread; products
#: are cut into pieces of at most this size (threads cost ~100 times the arithmetic of
#: these small products on a loaded machine).
_GEMM_LIMIT = 1 << 18


@lru_cache(maxsize=64)
def _band_index(width: int, rows: int, pad: int) -> npt.NDArray[np.intp]:
    """``idx[j, i] = i - j`` where ``0 <= i - j < pad``, else ``pad`` (a zero entry), shape
    (width, rows): ``x_padded[..., idx]`` is the band matrix with ``(v @ band)[i] = sum_j
    v[j] x[i - j]`` (the polynomial product of ``v`` with the coefficients ``x``)."""
    i = np.arange(rows)[None, :] - np.arange(width)[:, None]
    out = np.where((i >= 0) & (i < pad), i, pad)
    out.setflags(write=False)
    return out


def _band(x: FloatArray, width: int) -> FloatArray:
    """Band matrices of the coefficients ``x`` (..., K): shape (..., width, width + K - 1)."""
    K = x.shape[-1]
    padded = np.concatenate([x, np.zeros((*x.shape[:-1], 1))], axis=-1)
    return np.asarray(padded[..., _band_index(width, width + K - 1, K)], dtype=np.float64)


def _product(x: FloatArray, band: FloatArray) -> FloatArray:
    """``x @ band`` (matrices in the last two axes, leading axes broadcast), in blocks of
    rows of ``x`` that keep every BLAS call on one thread."""
    C, D = x.shape[-2:]
    E = band.shape[-1]
    step = max(1, _GEMM_LIMIT // max(1, D * E))
    if step >= C:
        return np.asarray(x @ band, dtype=np.float64)
    lead = np.broadcast_shapes(x.shape[:-2], band.shape[:-2])
    out = np.empty((*lead, C, E))
    for c in range(0, C, step):
        out[..., c : c + step, :] = x[..., c : c + step, :] @ band
    return out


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


@dataclass(frozen=True, eq=False)
class _Layout:
    """Channels of a jet: the value, the gradient ``(y_a, y_b)`` (``2 m``), and the Hessian
    packed: every state is linear in ``b``, so its ``bb`` block vanishes; the ``aa`` block
    by its upper triangle ``(p <= q)``, the ``ab`` block whole (``ab[q, p]``: row ``b_q``,
    column ``a_p``, channel ``aa_count + q m + p``).

    ``pair_first``, ``pair_second`` index the flattened cross products
    ``conv(jet row, La_p)`` (rows: value, gradient) whose sums are the ``aa`` channels;
    ``full`` maps ``(N, N)`` to packed channels (``n_hessian``: a zero).
    """

    m: int
    n_channels: int
    pair_first: npt.NDArray[np.intp]
    pair_second: npt.NDArray[np.intp]
    full: npt.NDArray[np.intp]

    @property
    def n_hessian(self) -> int:
        return self.n_channels - 1 - 2 * self.m


@lru_cache(maxsize=32)
def _layout(m: int, order: int) -> _Layout:
    N = 2 * m
    if order < 2:
        none = np.zeros(0, dtype=np.intp)
        return _Layout(m, 1 + N if order == 1 else 1, none, none, np.zeros((0, 0), np.intp))
    p, q = np.triu_indices(m)
    n_aa = p.size
    n_hess = n_aa + m * m
    # Cross rows: 0 the value, 1 + i the gradient entry i; flattened with the column p of La.
    first = (1 + p) * m + q
    second = (1 + q) * m + p
    full = np.full((N, N), n_hess, dtype=np.intp)
    aa = np.empty((m, m), dtype=np.intp)
    aa[p, q] = np.arange(n_aa)
    aa[q, p] = np.arange(n_aa)
    full[:m, :m] = aa
    ab = n_aa + np.arange(m)[:, None] * m + np.arange(m)[None, :]  # [b_q, a_p]
    full[m:, :m] = ab
    full[:m, m:] = ab.T
    for arr in (first, second, full):
        arr.setflags(write=False)
    return _Layout(m, 1 + N + n_hess, first, second, full)


@dataclass(frozen=True, eq=False)
class _PieceTensors:
    """Constants of the recursion for ``(K, P, k, n)``.

    ``LT`` (K, P K): ``a @ LT`` are the coefficients of ``alpha`` on every piece (``K`` per
    piece); ``top_grad`` (P, 1, m, K + k): the integrated gradient of ``beta`` in ``y_b``;
    per state ``j`` (``D_j`` coefficients of ``xi_{j+2}``, ``E_j = D_j + K - 1`` of its
    product with ``alpha``): ``fac[j]`` the integration factors times ``h**k``;
    ``cross[j]`` (P, D_j, m E_j), the products of a polynomial with the columns of
    ``dA/dy_a`` on every piece, times ``fac[j]`` (``h**k I^k`` of the product);
    ``end_T[j]`` (E_j, k) the end weights of the integrated part (powers ``>= k``);
    ``cross_end[j]`` (P, D_j, m k): ``cross[j]`` followed by the end values;
    ``alpha_end[j]`` (K, D_j k): ``A @ alpha_end[j]`` is, per point, the map from a
    polynomial's coefficients to the end values of ``h**k I^k`` of its product with
    ``alpha`` (the last coordinate needs only these).
    ``from_ends`` (P k, (P + 1) k) and ``from_start`` (k, (P + 1) k): the start values of
    pieces ``0..P`` (``P``: the end) from the end values of the integrated parts of
    pieces ``0..P-1`` and from the start values of the first piece.
    """

    LT: FloatArray
    top_grad: FloatArray
    cross: tuple[FloatArray, ...]
    cross_end: tuple[FloatArray, ...]
    alpha_end: tuple[FloatArray, ...]
    fac_top: FloatArray
    fac: tuple[FloatArray, ...]
    end_T: tuple[FloatArray, ...]
    widths: tuple[int, ...]
    from_ends: FloatArray
    from_start: FloatArray


@lru_cache(maxsize=32)
def _piece_tensors(K: int, P: int, k: int, n: int) -> _PieceTensors:
    local = piece_maps(K, P)
    m = K - k
    hk = (1.0 / P) ** k
    widths = [K + k + j * (K - 1 + k) for j in range(n - 2)]  # coefficients of xi_{j+2}
    LT = np.ascontiguousarray(np.transpose(local, (2, 0, 1)).reshape(K, P * K))
    fac_top = hk * _integration_factors(K, k)
    top_grad = np.zeros((P, 1, m, K + k))
    top_grad[:, 0, :, k:] = np.swapaxes(local[:, :, k:], 1, 2) * fac_top
    La = np.concatenate([local[:, :, k:], np.zeros((P, 1, m))], axis=1)  # (P, K + 1, m)
    fac = [hk * _integration_factors(D + K - 1, k) for D in widths]
    end_T = [np.ascontiguousarray(_end_weights(D + K - 1 + k, k)[:, k:].T) for D in widths]
    cross, cross_end, alpha_end = [], [], []
    for D, f, eT in zip(widths, fac, end_T, strict=True):
        M = La[:, _band_index(D, D + K - 1, K)] * f[:, None]  # (P, D, E, m)
        M = np.ascontiguousarray(np.swapaxes(M, 2, 3))  # (P, D, m, E)
        cross.append(M.reshape(P, D, -1))
        cross_end.append(np.ascontiguousarray((M @ eT).reshape(P, D, -1)))
        # W[s, i, d] = (f eT)[i + s, d]: the end value d of h**k I^k[r**(i + s)].
        shift = np.arange(K)[:, None] + np.arange(D)[None, :]  # (K, D): i + s
        W = (f[:, None] * eT)[shift]  # (K, D, k)
        alpha_end.append(np.ascontiguousarray(W.reshape(K, D * k)))
    # Start values of piece q + 1 are the end values of piece q: s' = s M^T + e (rows), with
    # M the end values of the Taylor part; so the start values of pieces 0..P are
    # s_0 (M^T)^q + sum_{p < q} e_p (M^T)^(q - 1 - p) (entries q**i / i!, exact).
    MT = (_end_weights(k, k) * _taylor_factors(k)).T
    powers = [np.eye(k)]
    for _ in range(P):
        powers.append(powers[-1] @ MT)
    from_start = np.hstack(powers)  # (k, (P + 1) k)
    from_ends = np.zeros((P * k, (P + 1) * k))
    for p in range(P):
        for q in range(p + 1, P + 1):
            from_ends[p * k : (p + 1) * k, q * k : (q + 1) * k] = powers[q - 1 - p]
    for arr in (LT, top_grad, fac_top, *cross, *cross_end, *alpha_end, *fac, *end_T,
                from_start, from_ends):  # fmt: skip
        arr.setflags(write=False)
    return _PieceTensors(
        LT, top_grad, tuple(cross), tuple(cross_end), tuple(alpha_end), fac_top, tuple(fac),
        tuple(end_T), tuple(widths), from_ends, from_start,
    )  # fmt: skip


def _next_state(
    x: FloatArray,
    A: FloatArray,
    ten: _PieceTensors,
    j: int,
    start: FloatArray,
    lay: _Layout,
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
        width, alpha_map, cross = E, _band(A, D) * ten.fac[j], ten.cross[j]
    else:
        acc = np.empty((P, S, C, k))  # only its end values
        width, cross = k, ten.cross_end[j]
        alpha_map = (A.reshape(P * S, K) @ ten.alpha_end[j]).reshape(P, S, D, k)
    acc[:, :, :live] = _product(x[:, :, :live], alpha_map)
    if live < C:
        acc[:, :, live:] = 0.0
    if order >= 1:
        rows = 1 + 2 * m if order == 2 else 1
        # Products of the value and gradient rows with the columns of dA/dy_a.
        src = x[:, :, :rows].reshape(P, S * rows, D)
        prod = _product(src, cross).reshape(P, S, rows * m, width)
        acc[:, :, 1 : 1 + m] += prod[:, :, :m]
        if order == 2:
            n_aa = lay.pair_first.size
            hess = acc[:, :, 1 + 2 * m :]
            hess[:, :, :n_aa] += prod[:, :, lay.pair_first] + prod[:, :, lay.pair_second]
            hess[:, :, n_aa:] += prod[:, :, (1 + m) * m :]
    ends = _product(acc, ten.end_T[j]) if need_poly else acc  # (P, S, C, k)
    flat = ends.transpose(1, 2, 0, 3).reshape(S * C, P * k)
    starts = _product(flat, ten.from_ends).reshape(S, C, P + 1, k)
    starts[:, 0] += (start @ ten.from_start).reshape(P + 1, k)
    if not need_poly:
        return None, starts[:, :, P]
    out[..., :k] = starts[:, :, :P].transpose(2, 0, 1, 3) * _taylor_factors(k)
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
        lay = _layout(m, order)
        C = lay.n_channels
        ten = _piece_tensors(K, P, k, n)
        inv = _taylor_factors(k)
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
