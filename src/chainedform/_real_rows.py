"""Private: fast evaluation of quasi-polynomials at many points (real form, one matrix product).

A quasi-polynomial ``Re sum c[m, j] x**m exp(i (j - J) w x)`` (see
:mod:`chainedform._quasipoly`) is, with conjugate frequencies combined,

    f(x) = f(0) + sum_{j>=1} (A[0, j] (cos(j w x) - 1) + B[0, j] sin(j w x))
                + sum_{m>=1} x**m (A[m, 0] + sum_{j>=1} A[m, j] cos(j w x) + B[m, j] sin(j w x)).

:class:`RealRows` holds ``R`` such functions as one coefficient matrix over the basis
functions that any of them uses (``1``, ``cos - 1``, ``sin``, ``x**m``, ``x**m cos``,
``x**m sin``), so evaluating them is: the basis at the points (one ``sin`` pair for the
base frequency; harmonics by exact angle-addition identities), then one matrix product.
The change from ``f(0)`` is accurate relative to its own size near ``x = 0`` (a flat
start stays flat: every basis function but ``1`` vanishes there exactly).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import FloatArray

__all__ = ["PRODUCT_SIZE", "RealRows", "fill_basis", "real_rows", "row_products"]

#: Points per block: the basis of a block stays in the processor's cache.
_BLOCK = 4096
#: Largest ``rows * inner * columns`` of one matrix product here: above about this size a
#: BLAS library starts threads, which cost far more than these small products (and compete
#: with other processes), so larger products run as stacks of products of this size.
PRODUCT_SIZE = 1 << 17


@dataclass(frozen=True, eq=False)
class RealRows:
    """``R`` real quasi-polynomials of one base frequency, ready to evaluate.

    Parameters
    ----------
    w : float
        Base angular frequency, rad per unit ``x``.
    basis : tuple of (int, int, int)
        Basis functions ``(m, j, kind)``: ``x**m cos(j w x)`` (``kind = 0``; for ``m = 0``
        the function is ``cos(j w x) - 1``, and ``(0, 0, 0)`` is the constant ``1``) or
        ``x**m sin(j w x)`` (``kind = 1``). The first is always ``(0, 0, 0)``.
    coef : ndarray, shape (K, R)
        Coefficient of each basis function (``K = len(basis)``) in each row.
    """

    w: float
    basis: tuple[tuple[int, int, int], ...]
    coef: FloatArray

    @property
    def n_rows(self) -> int:
        """Number ``R`` of functions."""
        return int(self.coef.shape[1])

    def values(self, x: ArrayLike, out: NDArray[np.float64] | None = None) -> FloatArray:
        """Values at points ``x`` (shape ``(S,)``, unitless): shape ``(S, R)``.

        ``out`` (shape ``(S, R)``) receives the values when given.
        """
        x = np.asarray(x, dtype=np.float64).reshape(-1)
        if out is None:
            out = np.empty((x.size, self.n_rows))
        if len(self.basis) == 1:  # constants
            out[...] = self.coef[0]
            return out
        for lo, block in self._blocks(x):
            row_products(block.T, self.coef, out[lo : lo + block.shape[1]])
        return out

    def rows(self, x: ArrayLike) -> FloatArray:
        """Values at points ``x`` (shape ``(S,)``, unitless), one row per function: ``(R, S)``."""
        x = np.asarray(x, dtype=np.float64).reshape(-1)
        out = np.empty((self.n_rows, x.size))
        if len(self.basis) == 1:
            out[...] = self.coef[0][:, None]
            return out
        for lo, block in self._blocks(x):
            row_products(block.T, self.coef, out[:, lo : lo + block.shape[1]].T)
        return out

    def _blocks(self, x: FloatArray) -> Iterator[tuple[int, FloatArray]]:
        """``(start, basis at the block's points)`` for blocks of ``x``; the basis is
        ``(K, points)`` in a buffer reused from block to block."""
        buf = np.empty((len(self.basis), min(x.size, _BLOCK)))
        for lo in range(0, x.size, _BLOCK):
            xs = x[lo : lo + _BLOCK]
            block = buf[:, : xs.size]
            fill_basis(self.w, self.basis, xs, block)
            yield lo, block


def row_products(a: FloatArray, b: FloatArray, out: NDArray[np.float64]) -> None:
    """``out = a @ b`` for ``a`` of shape ``(S, K)`` and ``b`` ``(K, R)`` (any strides) into
    ``out`` ``(S, R)``, as a stack of products of at most :data:`PRODUCT_SIZE`."""
    n, inner = a.shape
    cols = b.shape[1]
    rows = max(1, PRODUCT_SIZE // max(1, inner * cols))
    full = n - n % rows if n > rows else 0
    if full:  # (splitting the first axis is a view for any strides)
        stacked = np.reshape(out[:full], (-1, rows, cols), copy=False)
        np.matmul(a[:full].reshape(-1, rows, inner), b, out=stacked)
    if full < n:
        np.matmul(a[full:], b, out=out[full:])


def fill_basis(
    w: float, basis: tuple[tuple[int, int, int], ...], x: FloatArray, out: FloatArray
) -> None:
    """Each basis function ``(m, j, kind)`` (see :class:`RealRows`) at the points ``x``
    (shape ``(S,)``) into the rows of ``out`` (shape ``(K, S)``)."""
    top_j = max(j for _, j, _ in basis)
    top_m = max(m for m, _, _ in basis)
    # One buffer for every intermediate row (fresh temporaries cost more than the products).
    work = np.empty((3 + max(top_m - 1, 0) + top_j, x.size))
    sin, cm1 = _harmonics(w, x, top_j, work[:3])
    powers = [x, x]
    for m in range(2, top_m + 1):
        powers.append(np.multiply(powers[-1], x, out=work[1 + m]))
    cos_rows = work[2 + max(top_m, 1) :]
    cos: dict[int, FloatArray] = {}
    for k, (m, j, kind) in enumerate(basis):
        row = out[k]
        if m == 0:
            if j == 0:
                row.fill(1.0)
            else:
                np.copyto(row, sin[j] if kind else cm1[j])
        elif j == 0:
            np.copyto(row, powers[m])
        elif kind:
            np.multiply(powers[m], sin[j], out=row)
        else:
            if j not in cos:
                cos[j] = np.add(cm1[j], 1.0, out=cos_rows[j - 1])
            np.multiply(powers[m], cos[j], out=row)


def _harmonics(w: float, x: FloatArray, top: int, work: FloatArray) -> tuple[list[Any], list[Any]]:
    """``sin(j w x)`` and ``cos(j w x) - 1`` for ``j = 0..top`` (index ``j``; ``j = 0`` unused).

    The base frequency from ``sin`` of the angle and of its half (``cos - 1 = -2 sin**2``
    of the half angle, accurate near 0); higher harmonics by the doubling and addition
    identities, which keep ``cos - 1`` a sum of terms of one sign near 0. The base
    harmonic is computed in the rows of ``work`` (shape ``(3, S)``).
    """
    sin: list[Any] = [None] * (top + 1)
    cm1: list[Any] = [None] * (top + 1)
    if top == 0:
        return sin, cm1
    half = np.multiply(x, w, out=work[0])  # the angle, then its half's sine
    sin[1] = np.sin(half, out=work[1])
    np.multiply(half, 0.5, out=half)
    np.sin(half, out=half)
    cm1[1] = np.multiply(half, -2.0, out=work[2])
    cm1[1] *= half
    for j in range(2, top + 1):
        if j % 2 == 0:
            s, c = sin[j // 2], cm1[j // 2]
            sin[j] = 2.0 * s * (1.0 + c)
            cm1[j] = -2.0 * s * s
        else:
            s, c = sin[j - 1], cm1[j - 1]
            # sin(a + b) = sin a + sin b + sin a (cos b - 1) + (cos a - 1) sin b
            sin[j] = s + sin[1] + s * cm1[1] + c * sin[1]
            # cos(a + b) - 1 = (cos a - 1) + (cos b - 1) + (cos a - 1)(cos b - 1) - sin a sin b
            cm1[j] = c + cm1[1] + c * cm1[1] - s * sin[1]
    return sin, cm1


def real_rows(c: NDArray[Any], w: float) -> RealRows:
    """Compile quasi-polynomial coefficients ``c`` (shape ``(R, M, F)``) for evaluation.

    Parameters
    ----------
    c : ndarray, shape (R, M, F)
        Coefficients (complex, or real for polynomials ``F = 1``) in ``x``.
    w : float
        Base angular frequency, rad per unit ``x``.
    """
    n_rows, n_powers, n_freqs = c.shape
    half = (n_freqs - 1) // 2
    # full[m, j, kind, r]: the coefficient of basis function (m, j, kind) in row r
    full = np.zeros((n_powers, half + 1, 2, n_rows))
    if n_freqs == 1:
        full[:, 0, 0] = c[:, :, 0].real.T
    else:
        ct = c.transpose(1, 2, 0)
        pos, neg = ct[:, half:], ct[:, half::-1]
        full[:, :, 0] = (pos + neg).real
        full[:, 0, 0] *= 0.5
        full[:, :, 1] = (neg - pos).imag
        full[0, 0, 0] = full[0, :, 0].sum(axis=0)  # f(0); A[0, j] multiply cos - 1
    used = np.any(full, axis=-1)
    used[0, 0, 0] = True
    ms, js, kinds = np.nonzero(used)
    coef = full[ms, js, kinds]  # (K, R), C-contiguous
    basis = tuple(zip(ms.tolist(), js.tolist(), kinds.tolist(), strict=True))
    return RealRows(float(w), basis, coef)
