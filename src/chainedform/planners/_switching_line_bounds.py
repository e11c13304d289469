"""Private: lower bounds of the two-level cost on a piece of a line of fixed level.

On the line with one level fixed at ``fx`` and the other at ``y = fx + u``, both
lines of :mod:`._line_search` cost, with ``e = 1/k``, ``K = D3 - fx D1`` and
``beta`` the distance from ``fx`` to the end level of the free ``u2`` phase
(``g2 - fx`` with ``s1`` fixed, ``x2 - fx`` with ``s2`` fixed)::

    J(u) = const + w2 (abs(u)**e + abs(u - beta)**e) + w1 (abs(K / u)**e + abs(D1 - K / u)**e)

(the ``u2`` slot between the levels, the free ``u2`` slot, and the two ``u1``
slots ``K / u`` and ``D1 - K / u``). Between the pole ``u = 0`` and the cusps
``u = beta`` and ``u = K / D1`` (the single level) every term is monotone, which
gives both bounds of :class:`LineBounds`. On a first-order chain (``e = 1``) every term
is linear in ``u`` or ``1 / u`` there, so ``J = A + B u + C / u`` on such a piece and its
minimum is at an end or at ``u = sqrt(C / B)`` (:meth:`LineBounds.first_order_minima`).
"""

from __future__ import annotations

import math

from ._level_costs import LevelProblem

__all__ = ["RISE_RTOL", "LineBounds"]

#: Relative margin of :meth:`LineBounds.rises_from_cusp` (rounding of the bound itself).
RISE_RTOL = 1e-9


class LineBounds:
    """Bounds of ``J`` on pieces ``[lo, hi]`` of the line with level ``wk`` fixed at ``fx``.

    Parameters
    ----------
    wk : int
        The fixed level: 0 for ``s1``, 1 for ``s2``.
    fx : float
        Its value.
    problem : LevelProblem
        The problem, the weights of :func:`._level_costs.weighted_cost` and the order.
    """

    __slots__ = (
        "_const",
        "_d1",
        "_d3",
        "_e",
        "_free",
        "_fx",
        "_k",
        "_rise",
        "_single",
        "_vanishes_everywhere",
        "_w1",
        "_w2",
        "_wk",
    )

    def __init__(self, wk: int, fx: float, problem: LevelProblem) -> None:
        x2, g2, d1_total, d3_total, w1, w2, order = problem
        self._wk, self._fx, self._d1, self._d3, self._w1, self._w2 = (
            wk,
            fx,
            d1_total,
            d3_total,
            w1,
            w2,
        )
        self._e = e = 1.0 / order
        self._k = d3_total - fx * d1_total
        self._single = d3_total / d1_total if d1_total != 0.0 else None
        self._vanishes_everywhere = d1_total == 0.0 and d3_total == 0.0
        if wk == 0:  # the free u2 phase goes from s2 to g2; the constant one from x2 to s1
            self._free, self._const = g2, abs(fx - x2) ** e
        else:  # the free u2 phase goes from x2 to s1; the constant one from s2 to g2
            self._free, self._const = x2, abs(g2 - fx) ** e
        k = self._k
        # the per-line factors of rises_from_cusp: beta, the single level's u, w1 e abs(K)**e,
        # w1 abs(D1)**e, w1 e, w2 e, e - 1, 1 - e, abs(K), K, D1, w2
        self._rise = (
            self._free - fx,
            None if self._single is None else self._single - fx,
            w1 * e * abs(k) ** e,
            w1 * abs(d1_total) ** e,
            w1 * e,
            w2 * e,
            e - 1.0,
            1.0 - e,
            abs(k),
            k,
            d1_total,
            w2,
        )

    def floor(self, lo: float, hi: float) -> float:
        """A lower bound of ``J`` on ``[lo, hi]`` (``-inf`` if the pole is inside).

        Each of the five terms is bounded separately: ``abs(y - k)`` is least at the end
        nearer ``k`` (0 if ``k`` is inside), and the ``u1`` displacements are Moebius
        functions of ``y`` with the pole ``fx``, so their magnitudes are monotone between
        the pole and their zero (``y = D3 / D1``, where ``d1`` or ``d2`` vanishes).
        """
        fx = self._fx
        if lo <= fx <= hi:
            return -math.inf
        e, d1, d3, k, single = self._e, self._d1, self._d3, self._k, self._single
        to_lo, to_hi = abs(lo - fx), abs(hi - fx)
        near, far = (to_lo, to_hi) if to_lo < to_hi else (to_hi, to_lo)
        # the u1 displacement that vanishes at the single level y = D3 / D1 ...
        if self._vanishes_everywhere or (single is not None and lo <= single <= hi):
            vanishing = 0.0
        elif self._wk == 0:  # d1 = (D3 - y D1) / (fx - y)
            vanishing = min(abs((d3 - lo * d1) / (fx - lo)), abs((d3 - hi * d1) / (fx - hi)))
        else:  # d2 = D1 - K / (y - fx)
            vanishing = min(abs(d1 - k / (lo - fx)), abs(d1 - k / (hi - fx)))
        # ... and the other one, K / (y - fx) up to sign: least at the end farther from the pole
        other = abs(k) / far
        free = self._free
        if free < lo:
            gap = lo - free
        elif free > hi:
            gap = free - hi
        else:
            gap = 0.0
        return self._w2 * (self._const + near**e + gap**e) + self._w1 * (vanishing**e + other**e)

    def first_order_minima(self, a: float, c: float) -> list[float]:
        """First order only: the interior local minima of ``J`` on ``[a, c]``, a piece free of
        cusps (the pole may be inside).

        On each side of the pole every term keeps its sign, so
        ``J = A + B u + C / u`` with ``B = w2 (s_u - s_beta)`` and
        ``C = w1 K (s_q - s_d)`` (the signs of ``u``, ``beta - u``, ``q = K / u`` and
        ``D1 - q``, read at the middle): ``J`` has a minimum at ``u = s_u sqrt(C / B)``
        when ``C / B > 0`` and ``C u > 0``. The caller evaluates these levels and the ends.
        """
        fx, k, d1, w1, w2 = self._fx, self._k, self._d1, self._w1, self._w2
        beta = self._free - fx
        out = []
        for lo, hi in ((a, min(c, fx)), (max(a, fx), c)):
            if not lo < hi:
                continue
            u_mid = 0.5 * (lo + hi) - fx
            q_mid = k / u_mid if u_mid != 0.0 else 0.0
            s_u = math.copysign(1.0, u_mid)
            slope = w2 * (s_u - math.copysign(1.0, beta - u_mid))
            curve = w1 * k * (math.copysign(1.0, q_mid) - math.copysign(1.0, d1 - q_mid))
            if slope != 0.0 and curve / slope > 0.0 and curve * s_u > 0.0:
                y = fx + s_u * math.sqrt(curve / slope)
                if lo < y < hi:
                    out.append(y)
        return out

    def rises_from_cusp(self, a: float, c: float, cusp_at_a: bool) -> bool:
        """Whether ``J(y) >= J(cusp)`` on all of ``[a, c]``, a piece with one cusp end.

        The cusp is ``a`` (``cusp_at_a``) or ``c``: the free ``u2`` phase's level or the
        single level, where one slot vanishes and its term ``T`` leaves zero like
        ``T >= W t**e`` (``t = abs(y - cusp)``; ``W = w2``, or ``w1 abs(D1)**e / max
        abs(u)**e`` for the single level). Every other term is monotone on the piece and
        can only lower ``J`` if it decreases away from the cusp, by at most ``lam t``,
        ``lam`` the sum of the largest slopes of those terms. So
        ``J(y) - J(cusp) >= t**e (W - lam t**(1 - e)) >= 0`` when
        ``W >= lam (c - a)**(1 - e)``: no point of the piece beats the cusp.
        ``False`` is always safe (the piece is then searched).
        """
        fx, e = self._fx, self._e
        ua, uc = a - fx, c - fx
        if not ua * uc > 0.0:  # the pole is in the piece (or at an end)
            return False
        u_cusp, u_far = (ua, uc) if cusp_at_a else (uc, ua)
        lo_u, hi_u = (ua, uc) if ua < uc else (uc, ua)
        near0, far0 = (abs(ua), abs(uc)) if abs(ua) < abs(uc) else (abs(uc), abs(ua))
        beta, u_single, w1_e_k, w1_d1, w1_e, w2_e, e_less, one_less, abs_k, k, d1, w2 = self._rise
        at_free = u_cusp == beta
        if at_free:
            if u_single is not None and lo_u <= u_single <= hi_u:
                return False  # the u1 slot vanishes in the piece too
            weight = w2
        else:  # the cusp is the single level
            if lo_u <= beta <= hi_u:
                return False
            weight = w1_d1 / far0**e
        slope = 0.0
        if abs(u_far) < abs(u_cusp):  # w2 abs(u)**e decreases toward the pole
            slope += w2_e * near0**e_less
        elif k != 0.0:  # w1 abs(K / u)**e decreases away from it
            slope += w1_e_k * near0 ** (-e - 1.0)
        if at_free:  # w1 abs(D1 - K / u)**e, monotone (its zero is outside)
            v_cusp, v_far = abs(d1 - k / u_cusp), abs(d1 - k / u_far)
            if v_far < v_cusp:
                if v_far == 0.0:
                    return False
                slope += w1_e * v_far**e_less * abs_k / near0**2
        else:  # w2 abs(u - beta)**e, monotone (beta is outside)
            b_cusp, b_far = abs(u_cusp - beta), abs(u_far - beta)
            if b_far < b_cusp:
                slope += w2_e * b_far**e_less
        return weight >= slope * (hi_u - lo_u) ** one_less * (1.0 + RISE_RTOL)
