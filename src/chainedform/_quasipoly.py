"""Private: exact arithmetic on quasi-polynomials, the one engine behind every flow.

A quasi-polynomial in a local variable ``x`` (normalised time on a piece) is

    f(x) = Re sum_{m, j} c[m, j] x**m exp(i (j - J) w x),     j = 0..2J

stored as a coefficient array ``c`` of shape ``(..., M, 2J + 1)`` (leading batch
dimensions allowed) together with a base angular frequency ``w`` (rad per unit
of ``x``) that all operands of an operation share. Polynomials are ``J = 0``
(and may be real arrays); the sinusoid profile is ``J = 1``; products of
sinusoids raise ``J``. Products, antiderivatives and derivatives of such sums
are again such sums, so the states of any chained form driven by polynomial
and sinusoidal inputs are computed exactly (up to rounding) by this module.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._real_rows import real_rows

__all__ = [
    "abs_max",
    "at_one",
    "derivative",
    "evaluate",
    "evaluate_rows",
    "integrate",
    "multiply",
    "pad_to",
    "poly_integrate",
    "poly_multiply",
    "reparametrise",
    "scale",
]

Coeffs = NDArray[Any]


def pad_to(c: Coeffs, n_powers: int, n_freqs: int) -> Coeffs:
    """``c`` padded with zeros to shape ``(..., n_powers, n_freqs)`` (frequencies centred)."""
    m, f = c.shape[-2:]
    if (m, f) == (n_powers, n_freqs):
        return c
    extra = (n_freqs - f) // 2
    out = np.zeros((*c.shape[:-2], n_powers, n_freqs), dtype=c.dtype)
    out[..., :m, extra : extra + f] = c
    return out


def scale(c: Coeffs, factor: ArrayLike) -> Coeffs:
    """``factor * c`` with ``factor`` of shape ``(...)`` (one number per batch entry)."""
    return np.asarray(factor)[..., None, None] * c


def multiply(a: Coeffs, b: Coeffs) -> Coeffs:
    """Coefficients of the product ``f_a f_b`` (shape ``(..., Ma + Mb - 1, Fa + Fb - 1)``)."""
    ma, fa = a.shape[-2:]
    mb, fb = b.shape[-2:]
    if fa == 1 and fb == 1:  # two polynomials
        return poly_multiply(a[..., 0], b[..., 0])[..., None]
    if ma * fa > mb * fb:
        a, b, ma, fa, mb, fb = b, a, mb, fb, ma, fa
    lead = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    dtype = np.result_type(a.dtype, b.dtype)
    out = np.zeros((*lead, ma + mb - 1, fa + fb - 1), dtype=dtype)
    for m in range(ma):
        for f in range(fa):
            coef = a[..., m, f]
            if not np.any(coef):
                continue
            out[..., m : m + mb, f : f + fb] += coef[..., None, None] * b
    return out


def poly_multiply(a: Coeffs, b: Coeffs) -> Coeffs:
    """Power series of the product of two polynomials ``a``, ``b`` of shape ``(..., M)``
    (plain power series, no frequency axis): shape ``(..., Ma + Mb - 1)``."""
    if a.ndim == 1 and b.ndim == 1:
        return np.convolve(a, b)
    ma, mb = a.shape[-1], b.shape[-1]
    if ma > mb:
        a, b, ma, mb = b, a, mb, ma
    lead = np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    out = np.zeros((*lead, ma + mb - 1), dtype=np.result_type(a.dtype, b.dtype))
    for m in range(ma):
        coef = a[..., m]
        if not np.any(coef):
            continue
        out[..., m : m + mb] += coef[..., None] * b
    return out


#: ``(1, 2, 3, ...)`` as floats: the divisors of an antiderivative's power series (grown
#: on demand; slices are read-only views).
_DIVISORS = np.arange(1.0, 65.0)
_DIVISORS.setflags(write=False)


def _divisors(m: int) -> NDArray[np.float64]:
    """``(1, 2, ..., m)`` as floats, read-only."""
    global _DIVISORS
    if m > _DIVISORS.size:
        grown = np.arange(1.0, 2 * m + 1.0)
        grown.setflags(write=False)
        _DIVISORS = grown
    return _DIVISORS[:m]


def poly_integrate(c: Coeffs, factor: ArrayLike, start: ArrayLike) -> Coeffs:
    """``start + factor * integral_0^x c``: power series ``(..., M + 1)`` of ``c`` ``(..., M)``.

    ``factor`` and ``start`` (shapes ``(...)``) broadcast with ``c``'s batch; this is
    :func:`integrate` followed by :func:`scale` and a constant term, in one pass (the
    same operations, so the same rounding).
    """
    m = c.shape[-1]
    factor = np.asarray(factor)
    one = c.ndim == 1 and factor.ndim == 0 and type(start) is float
    if one and c.dtype.char in "dD" and factor.dtype.char == "d":  # one polynomial
        out = np.empty(m + 1, dtype=c.dtype)
        tail = out[1:]
        np.divide(c, _divisors(m), out=tail)
        np.multiply(tail, factor, out=tail)
        out[0] = start
        return out
    start = np.asarray(start)
    lead = np.broadcast_shapes(c.shape[:-1], factor.shape, start.shape)
    dtype = np.result_type(c.dtype, factor.dtype, start.dtype)
    out = np.empty((*lead, m + 1), dtype=dtype)
    np.divide(c, _divisors(m), out=out[..., 1:])
    out[..., 1:] *= factor[..., None]
    out[..., 0] = start
    return out


@lru_cache(maxsize=256)
def _integration_maps(n_powers: int, n_freqs: int, w: float) -> tuple[NDArray, NDArray]:
    """Maps ``G[f]`` (``(M + 1, M)``) and ``g[f]`` (``(M,)``) of the antiderivative from 0.

    For ``lam = i (f - J) w != 0``:
    ``integral_0^x r**m e^(lam r) dr = e^(lam x) sum_l (-1)**l m!/(m-l)! x**(m-l) / lam**(l+1)
    - (-1)**m m! / lam**(m+1)``; the constant goes to the ``x**0`` term of frequency 0.
    """
    half = (n_freqs - 1) // 2
    gmat = np.zeros((n_freqs, n_powers + 1, n_powers), dtype=np.complex128)
    const = np.zeros((n_freqs, n_powers), dtype=np.complex128)
    for f in range(n_freqs):
        j = f - half
        if j == 0:
            for m in range(n_powers):
                gmat[f, m + 1, m] = 1.0 / (m + 1)
            continue
        lam = 1j * j * w
        for m in range(n_powers):
            fact = 1.0
            for ell in range(m + 1):
                gmat[f, m - ell, m] = (-1) ** ell * fact / lam ** (ell + 1)
                fact *= m - ell
            const[f, m] = -((-1) ** m) * math.factorial(m) / lam ** (m + 1)
    gmat.setflags(write=False)
    const.setflags(write=False)
    return gmat, const


def integrate(c: Coeffs, w: float) -> Coeffs:
    """Antiderivative vanishing at ``x = 0``: shape ``(..., M + 1, F)``."""
    m, f = c.shape[-2:]
    if f == 1:
        out = np.zeros((*c.shape[:-2], m + 1, 1), dtype=c.dtype)
        out[..., 1:, 0] = c[..., :, 0] / np.arange(1, m + 1)
        return out
    gmat, const = _integration_maps(m, f, float(w))
    out = np.zeros((*c.shape[:-2], m + 1, f), dtype=np.result_type(c.dtype, np.complex128))
    # out[..., p, f] = sum_m G[f, p, m] c[..., m, f]  (G is triangular: p <= m + 1)
    for k in range(m):
        ck = c[..., k, :]
        for p in range(k + 2):
            out[..., p, :] += gmat[:, p, k] * ck
        out[..., 0, (f - 1) // 2] += (const[:, k] * ck).sum(axis=-1)
    return out


def derivative(c: Coeffs, w: float) -> Coeffs:
    """Coefficients of ``f'(x)`` (same shape)."""
    m, f = c.shape[-2:]
    freq = 1j * w * (np.arange(f) - (f - 1) // 2)
    out = c * freq if f > 1 else np.zeros_like(c)
    if m > 1:
        out = out.astype(np.result_type(out.dtype, c.dtype), copy=True)
        out[..., :-1, :] += c[..., 1:, :] * np.arange(1, m)[:, None]
    return out


def evaluate(c: Coeffs, w: float, x: ArrayLike) -> NDArray[np.float64]:
    """Values at points ``x`` of shape ``(..., S)`` (broadcast with ``c``'s batch): ``(..., S)``."""
    x = np.asarray(x, dtype=np.float64)
    m, f = c.shape[-2:]
    lead = c.shape[:-2] if x.ndim == 1 else np.broadcast_shapes(c.shape[:-2], x.shape[:-1])
    if lead == c.shape[:-2]:
        rows = c.reshape(-1, m, f)
    else:
        rows = np.broadcast_to(c, (*lead, m, f)).reshape(-1, m, f)
    if x.size == x.shape[-1]:  # points shared by every batch entry: one compiled set of rows
        return real_rows(rows, w).rows(x.reshape(-1)).reshape(*lead, x.shape[-1])
    points = np.broadcast_to(x, (*lead, x.shape[-1])).reshape(-1, x.shape[-1])
    out = np.empty(points.shape)
    for r in range(rows.shape[0]):
        out[r] = real_rows(rows[r : r + 1], w).rows(points[r])[0]
    return out.reshape(*lead, x.shape[-1])


def evaluate_rows(c: Coeffs, w: float, x: ArrayLike) -> NDArray[np.float64]:
    """Values of each of ``R`` quasi-polynomials ``c`` (shape ``(R, M, F)``) at points ``x``
    (shape ``(S,)``): ``(R, S)``."""
    return real_rows(c, w).rows(x)


def at_one(c: Coeffs, w: float) -> NDArray[np.float64]:
    """Values at ``x = 1``, shape ``(...)``; exact sums when ``w`` is a multiple of ``2 pi``."""
    f = c.shape[-1]
    if f == 1:
        return np.asarray(c.sum(axis=(-2, -1)).real, dtype=np.float64)
    turns = w / (2.0 * math.pi)
    if turns == round(turns):
        return np.asarray(c.sum(axis=(-2, -1)).real, dtype=np.float64)
    phases = np.exp(1j * w * (np.arange(f) - (f - 1) // 2))
    return np.asarray((c.sum(axis=-2) * phases).sum(axis=-1).real, dtype=np.float64)


def reparametrise(c: Coeffs, w: float, x0: float, h: float) -> tuple[Coeffs, float]:
    """Coefficients of ``g(y) = f(x0 + h y)`` and their base frequency ``h w``.

    Parameters
    ----------
    c : ndarray, shape (M, F)
        Coefficients of ``f`` with base frequency ``w``.
    x0, h : float
        Offset and length of the new unit interval in ``x``.
    """
    m, f = c.shape[-2:]
    # (x0 + h y)**p = sum_q binom(p, q) x0**(p - q) h**q y**q
    shift = np.zeros((m, m))
    for p in range(m):
        for q in range(p + 1):
            shift[q, p] = math.comb(p, q) * x0 ** (p - q) * h**q
    out = np.einsum("qp,...pf->...qf", shift, c)
    if f > 1:
        out = out * np.exp(1j * w * x0 * (np.arange(f) - (f - 1) // 2))
    return out, h * w


#: Above this many coefficients (polynomials) or frequencies (trigonometric sums) the roots of
#: the derivative are found by bracketing on a grid and safeguarded Newton steps instead of a
#: companion matrix (whose eigenvalues cost the cube of the size).
_COMPANION_MAX = 40


def abs_max(c: Coeffs, w: float) -> float:
    """Exact ``max_{x in [0, 1]} abs(f(x))`` of a polynomial (``F = 1``) or of a pure
    trigonometric sum (``M = 1``): endpoints and the real critical points.

    The critical points are roots of ``f'``. For small sizes they come from a companion
    matrix: of the polynomial ``f'``, or, for a trigonometric sum, of the polynomial
    ``z**J f'`` in ``z = exp(i w x)`` on the unit circle. For long ones (more than
    ``_COMPANION_MAX`` terms) they are bracketed by the sign changes of ``f'`` on a grid
    several times finer than the spacing of its roots (Chebyshev points for polynomials)
    and refined by safeguarded Newton steps, all brackets at once: time linear in the size
    per pass over the grid instead of cubic.
    """
    m, f = c.shape[-2:]
    candidates = [0.0, 1.0]
    if f == 1:
        poly = np.asarray(c[:, 0].real, dtype=np.float64)
        if m > _COMPANION_MAX:
            return _abs_max_bracketed(poly[:, None], 0.0, _chebyshev_grid(4 * m + 16))
        if m > 2:
            roots = _poly_roots(poly[1:] * _divisors(m - 1))  # the roots of f'
            real = roots.real[(np.abs(roots.imag) < 1e-9) & (roots.real > 0.0) & (roots.real < 1.0)]
            candidates.extend(real.tolist())
    elif m == 1 and w > 0.0:
        half = (f - 1) // 2
        if f > _COMPANION_MAX:
            cycles = half * w / (2.0 * math.pi)  # periods of the highest frequency on [0, 1]
            return _abs_max_bracketed(c, w, np.linspace(0.0, 1.0, int(8 * cycles) + 17))
        # f'(x) = sum_j i j w c_j e^(i j w x); times z**half, coefficients in ascending z.
        dcoef = 1j * w * (np.arange(f) - half) * c[0]
        if np.any(dcoef):
            roots = np.polynomial.polynomial.polyroots(np.trim_zeros(dcoef, "b"))
            for z in np.atleast_1d(roots):
                if abs(abs(z) - 1.0) < 1e-7:
                    theta = float(np.angle(z)) % (2.0 * math.pi)
                    turn = 0
                    while theta + 2.0 * math.pi * turn <= w:
                        x = (theta + 2.0 * math.pi * turn) / w
                        if 0.0 < x < 1.0:
                            candidates.append(x)
                        turn += 1
    else:
        raise ValueError("abs_max needs a polynomial or a pure trigonometric sum")
    return float(np.max(np.abs(evaluate(c, w, np.array(candidates)))))


def _poly_roots(c: NDArray[np.float64]) -> NDArray[Any]:
    """Complex roots of the power series ``c`` (shape ``(M,)``, trailing zeros ignored).

    The eigenvalues of the companion matrix that ``numpy.polynomial.polynomial.polyroots``
    uses, without its generic conversions.
    """
    nonzero = np.flatnonzero(c)
    if nonzero.size == 0 or nonzero[-1] == 0:
        return np.zeros(0, dtype=np.complex128)
    c = c[: nonzero[-1] + 1]
    n = c.size - 1
    if n == 1:
        return np.array([-c[0] / c[1]], dtype=np.complex128)
    comp = np.zeros((n, n))
    comp.reshape(-1)[n :: n + 1] = 1.0
    comp[:, -1] -= c[:-1] / c[-1]
    return np.asarray(np.linalg.eigvals(comp), dtype=np.complex128)


def _chebyshev_grid(n: int) -> NDArray[np.float64]:
    """``n`` Chebyshev extreme points mapped to ``[0, 1]``, ends included, ascending."""
    return np.asarray(0.5 - 0.5 * np.cos(np.linspace(0.0, math.pi, n)), dtype=np.float64)


def _abs_max_bracketed(c: Coeffs, w: float, grid: NDArray[np.float64]) -> float:
    """``max abs(f)`` over ``grid`` and the roots of ``f'`` bracketed by its sign changes there.

    The roots are refined together: Newton steps on ``f'`` (with ``f''``), replaced by the
    bracket's midpoint whenever a step leaves the bracket, until the brackets or steps reach
    the rounding of ``x``.
    """
    d1 = derivative(c, w)
    d2 = derivative(d1, w)
    slope = evaluate(d1, w, grid)
    values = [evaluate(c, w, grid)]
    sign = np.sign(slope)
    cut = np.nonzero(sign[:-1] * sign[1:] < 0.0)[0]
    lo, hi = grid[cut].copy(), grid[cut + 1].copy()
    lo_sign = sign[cut]
    x = 0.5 * (lo + hi)
    for _ in range(100):
        if x.size == 0:
            break
        g1, g2 = evaluate(d1, w, x), evaluate(d2, w, x)
        left = np.sign(g1) == lo_sign
        lo = np.where(left, x, lo)
        hi = np.where(left, hi, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = x - g1 / g2
        inside = np.isfinite(step) & (step > lo) & (step < hi)
        new = np.where(inside, step, 0.5 * (lo + hi))
        done = (np.abs(new - x) <= 4.0 * np.spacing(np.maximum(np.abs(x), 1.0))) | (g1 == 0.0)
        x = np.where(g1 == 0.0, x, new)
        if bool(np.all(done)):
            break
    values.append(evaluate(c, w, x))
    return float(np.max(np.abs(np.concatenate(values))))
