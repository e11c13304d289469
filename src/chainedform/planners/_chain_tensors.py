"""Private: the cached tensors of the long-chain constraints of ``min_energy``.

Everything :mod:`._min_energy_chain` needs that depends only on the basis size ``K``, the
number of pieces ``P``, the order ``k`` and the length ``n`` (index arrays of band
matrices, integration and end-value weights, the layout of the packed jets, the maps of
the pieces' start values), built once per combination and cached, and the blocked
products that keep every BLAS call on one thread.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from .._validation import FloatArray
from ._legendre import piece_maps

__all__ = [
    "GEMM_LIMIT",
    "JetLayout",
    "PieceTensors",
    "band_index",
    "band_matrix",
    "band_product",
    "end_weights",
    "integration_factors",
    "jet_layout",
    "piece_tensors",
    "taylor_factors",
]

#: Multiply-adds of one matrix product below which OpenBLAS keeps to one thread; products
#: are cut into pieces of at most this size (threads cost ~100 times the arithmetic of
#: these small products on a loaded machine).
GEMM_LIMIT = 1 << 18


@lru_cache(maxsize=64)
def band_index(width: int, rows: int, pad: int) -> npt.NDArray[np.intp]:
    """``idx[j, i] = i - j`` where ``0 <= i - j < pad``, else ``pad`` (a zero entry), shape
    (width, rows): ``x_padded[..., idx]`` is the band matrix with ``(v @ band)[i] = sum_j
    v[j] x[i - j]`` (the polynomial product of ``v`` with the coefficients ``x``)."""
    i = np.arange(rows)[None, :] - np.arange(width)[:, None]
    out = np.where((i >= 0) & (i < pad), i, pad)
    out.setflags(write=False)
    return out


def band_matrix(x: FloatArray, width: int) -> FloatArray:
    """Band matrices of the coefficients ``x`` (..., K): shape (..., width, width + K - 1)."""
    K = x.shape[-1]
    padded = np.concatenate([x, np.zeros((*x.shape[:-1], 1))], axis=-1)
    return np.asarray(padded[..., band_index(width, width + K - 1, K)], dtype=np.float64)


def band_product(x: FloatArray, band: FloatArray) -> FloatArray:
    """``x @ band`` (matrices in the last two axes, leading axes broadcast), in blocks of
    rows of ``x`` that keep every BLAS call on one thread."""
    C, D = x.shape[-2:]
    E = band.shape[-1]
    step = max(1, GEMM_LIMIT // max(1, D * E))
    if step >= C:
        return np.asarray(x @ band, dtype=np.float64)
    lead = np.broadcast_shapes(x.shape[:-2], band.shape[:-2])
    out = np.empty((*lead, C, E))
    for c in range(0, C, step):
        out[..., c : c + step, :] = x[..., c : c + step, :] @ band
    return out


@lru_cache(maxsize=64)
def integration_factors(n_powers: int, order: int) -> FloatArray:
    """``m! / (m + k)!``: the ``k``-fold antiderivative maps ``r**m`` to this times ``r**(m+k)``."""
    out = np.array([math.factorial(m) / math.factorial(m + order) for m in range(n_powers)])
    out.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def end_weights(n_powers: int, order: int) -> FloatArray:
    """``E[d, m] = m! / (m - d)!``: ``d``-th derivatives at ``r = 1`` of ``r**m``, (k, D)."""
    out = np.zeros((order, n_powers))
    for d in range(order):
        for m in range(d, n_powers):
            out[d, m] = math.factorial(m) / math.factorial(m - d)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=16)
def taylor_factors(order: int) -> FloatArray:
    out = 1.0 / np.array([math.factorial(d) for d in range(order)])
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class JetLayout:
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
def jet_layout(m: int, order: int) -> JetLayout:
    N = 2 * m
    if order < 2:
        none = np.zeros(0, dtype=np.intp)
        return JetLayout(m, 1 + N if order == 1 else 1, none, none, np.zeros((0, 0), np.intp))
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
    return JetLayout(m, 1 + N + n_hess, first, second, full)


@dataclass(frozen=True, eq=False)
class PieceTensors:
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
def piece_tensors(K: int, P: int, k: int, n: int) -> PieceTensors:
    local = piece_maps(K, P)
    m = K - k
    hk = (1.0 / P) ** k
    widths = [K + k + j * (K - 1 + k) for j in range(n - 2)]  # coefficients of xi_{j+2}
    LT = np.ascontiguousarray(np.transpose(local, (2, 0, 1)).reshape(K, P * K))
    fac_top = hk * integration_factors(K, k)
    top_grad = np.zeros((P, 1, m, K + k))
    top_grad[:, 0, :, k:] = np.swapaxes(local[:, :, k:], 1, 2) * fac_top
    La = np.concatenate([local[:, :, k:], np.zeros((P, 1, m))], axis=1)  # (P, K + 1, m)
    fac = [hk * integration_factors(D + K - 1, k) for D in widths]
    end_T = [np.ascontiguousarray(end_weights(D + K - 1 + k, k)[:, k:].T) for D in widths]
    cross, cross_end, alpha_end = [], [], []
    for D, f, eT in zip(widths, fac, end_T, strict=True):
        M = La[:, band_index(D, D + K - 1, K)] * f[:, None]  # (P, D, E, m)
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
    MT = (end_weights(k, k) * taylor_factors(k)).T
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
    return PieceTensors(
        LT, top_grad, tuple(cross), tuple(cross_end), tuple(alpha_end), fac_top, tuple(fac),
        tuple(end_T), tuple(widths), from_ends, from_start,
    )  # fmt: skip
