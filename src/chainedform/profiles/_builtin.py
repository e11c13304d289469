"""Private: the built-in profiles (sinusoid, minimum energy, bang-bang)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .. import _quasipoly as qp
from .._validation import FloatArray
from ._base import TWO_PI, PiecewiseProfile

__all__ = ["BangBang", "MinimumEnergy", "Sinusoid", "smoothstep_coefficients"]


def _trig(m_coef: dict[tuple[int, int], complex], n_powers: int, half: int) -> qp.Coeffs:
    c = np.zeros((n_powers, 2 * half + 1), dtype=np.complex128)
    for (m, j), value in m_coef.items():
        c[m, j + half] += value
    return c


@dataclass(frozen=True)
class Sinusoid(PiecewiseProfile):
    """The paper's sinusoidal profile, for chain orders 1, 2 and 3.

    ``p(s) = s - sin(2 pi s) / (2 pi)``: with ``w = 2 pi / T`` the input is
    ``a w**2 sin(w tau)`` at order 2 (amplitude ``a = D / (2 pi)``),
    ``(D / T) (1 - cos(w tau))`` at order 1 and ``4 pi**2 D cos(w tau) / T**3`` at
    order 3 (which jumps at the ends, as order 3 allows). Energy coefficients
    ``3/2``, ``2 pi**2``, ``8 pi**4``; peak coefficients ``2``, ``2 pi``, ``4 pi**2``.
    """

    name: ClassVar[str] = "sinusoid"
    orders: ClassVar[tuple[int, ...] | None] = (1, 2, 3)

    def shape_pieces(self, order: int) -> tuple[tuple[float, float, qp.Coeffs], ...]:
        # sin(2 pi s) = (e^(i 2 pi s) - e^(-i 2 pi s)) / (2 i)
        k = 1.0 / (TWO_PI * 2j)
        return ((0.0, 1.0, _trig({(1, 0): 1.0, (0, 1): -k, (0, -1): k}, 2, 1)),)

    def peak_coefficient_at(self, order: int) -> float:
        self.check_order(order)
        return (2.0, TWO_PI, TWO_PI * TWO_PI)[order - 1]

    def amplitude(self, displacement: float) -> float:
        """The paper's ``a`` in ``u = a w**2 sin(w tau)``: ``D / (2 pi)``."""
        return displacement / TWO_PI


def smoothstep_coefficients(order: int) -> FloatArray:
    """Power-series coefficients of the degree ``2 order - 1`` rest-to-rest polynomial.

    ``p(s) = s**k sum_{i<k} binom(k - 1 + i, i) (1 - s)**i`` with ``k = order``:
    ``s``, ``3 s**2 - 2 s**3``, ``10 s**3 - 15 s**4 + 6 s**5``, ...
    """
    P = np.polynomial.polynomial
    total: Any = np.zeros(1)
    for i in range(order):
        term = P.polymul(P.polypow([0.0, 1.0], order), P.polypow([1.0, -1.0], i))
        total = P.polyadd(total, math.comb(order - 1 + i, i) * term)
    return np.asarray(total, dtype=np.float64)


@dataclass(frozen=True)
class MinimumEnergy(PiecewiseProfile):
    """The minimum-energy rest-to-rest profile, for every chain order.

    At order ``k`` the position is the degree ``2k - 1`` polynomial with ``k - 1``
    derivatives at rest at both ends (``s``; ``3 s**2 - 2 s**3``;
    ``10 s**3 - 15 s**4 + 6 s**5``; ...), which minimises ``integral u**2`` among
    rest-to-rest motions of the ``k``-th order integrator. At order 2 the input
    ``6 D (1 - 2 tau / T) / T**2`` is linear in time: energy coefficient ``12``,
    peak coefficient ``6`` (at both ends), amplitude ``6 D``. Order 1: ``1`` and
    ``1``; order 3: ``720`` and ``60``.
    """

    name: ClassVar[str] = "min_energy"
    orders: ClassVar[tuple[int, ...] | None] = None

    def shape_pieces(self, order: int) -> tuple[tuple[float, float, qp.Coeffs], ...]:
        return ((0.0, 1.0, smoothstep_coefficients(order)[:, None]),)

    def amplitude(self, displacement: float) -> float:
        """``6 D``: at order 2 the input is ``(6 D / T**2) (1 - 2 tau / T)``."""
        return 6.0 * displacement


#: Switch points and signs of the bang-bang input by order (normalised time).
_BANG_PATTERNS: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {
    1: ((0.0, 1.0), (1.0,)),
    2: ((0.0, 0.5, 1.0), (1.0, -1.0)),
    3: ((0.0, 0.25, 0.75, 1.0), (1.0, -1.0, 1.0)),
}


@dataclass(frozen=True)
class BangBang(PiecewiseProfile):
    """The minimum-time rest-to-rest profile under ``abs(u) <= U`` (bang-bang).

    Order 2: ``p''(s) = 4`` on ``[0, 1/2)`` and ``-4`` on ``[1/2, 1]``: full
    acceleration, then full braking, so the input is ``+-4 D / T**2``; energy
    coefficient ``16``, peak coefficient ``4``, so the shortest phase under
    ``abs(u) <= U`` lasts ``2 sqrt(abs(D) / U)``, the time-optimal value. Order 1:
    a constant input (``1``, ``1``). Order 3: ``+-32`` switching at ``1/4`` and
    ``3/4`` (``1024``, ``32``). The input jumps at the switches
    (:attr:`discontinuities`), where the simulator restarts. Amplitude ``4 D``
    (the order-2 input during the first half times ``T**2``).
    """

    name: ClassVar[str] = "bang_bang"
    orders: ClassVar[tuple[int, ...] | None] = (1, 2, 3)

    def shape_pieces(self, order: int) -> tuple[tuple[float, float, qp.Coeffs], ...]:
        cuts, signs = _BANG_PATTERNS[order]
        # Integrate the +-1 pattern order times piece by piece, then normalise p(1) = 1.
        P = np.polynomial.polynomial
        pieces: list[tuple[float, float, FloatArray]] = []
        state = np.zeros(order)  # p, p', ..., p^(order-1) at the piece start
        for (s0, s1), sign in zip(itertools.pairwise(cuts), signs, strict=True):
            # Polynomial in (s - s0): Taylor terms of the state plus sign (s - s0)**k / k!
            local = np.zeros(order + 1)
            for d in range(order):
                local[d] = state[d] / math.factorial(d)
            local[order] = sign / math.factorial(order)
            # Re-expand in global s: substitute (s - s0).
            glob: Any = np.zeros(1)
            for m, coef in enumerate(local):
                glob = P.polyadd(glob, coef * P.polypow([-s0, 1.0], m))
            pieces.append((s0, s1, np.asarray(glob, dtype=np.float64)))
            h = s1 - s0
            state = np.array(
                [
                    sum(local[m] * math.perm(m, d) * h ** (m - d) for m in range(d, order + 1))
                    for d in range(order)
                ]
            )
        total = state[0]
        return tuple((s0, s1, (c / total)[:, None]) for s0, s1, c in pieces)

    def amplitude(self, displacement: float) -> float:
        """``4 D``: at order 2 the input is ``+4 D / T**2`` then ``-4 D / T**2``."""
        return 4.0 * displacement
