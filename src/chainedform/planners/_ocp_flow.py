"""Private: the exact flow of any chained form under constant inputs, for any arithmetic.

With ``u1``, ``u2`` constant on ``[0, h]``, every coordinate is a polynomial in the
elapsed time ``tau``: ``xi1 = sum_d xi1^(d)(0) tau**d / d! + u1 tau**k / k!``, ``xi2``
likewise, and ``xi_j = (Taylor part) + u1 I^k[xi_{j-1}]`` for ``j >= 3``, where ``I^k``
is the ``k``-fold antiderivative from 0: the triangular recursion of the core engine
(:mod:`chainedform._flow`) with degree-0 inputs, so the product with ``u1`` is a scalar
product and ``xi_n`` has degree ``(n - 1) k``. The functions use only ``+``, ``*`` and
numeric constants on the state entries and inputs, so they run on floats, NumPy arrays
and CasADi ``SX``/``MX`` symbols alike (the multiple-shooting transcription is exact on
every model).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..model import ChainedForm

__all__ = ["constant_input_flow"]


def _integrated(coeffs: list[Any], order: int) -> list[Any]:
    """Coefficients ``order..`` of the ``order``-fold antiderivative from 0 of
    ``sum c_m tau**m`` (its coefficients below ``order`` vanish)."""
    return [c * (math.factorial(m) / math.factorial(m + order)) for m, c in enumerate(coeffs)]


def _at(coeffs: list[Any], h: Any, derivative: int) -> Any:
    """``d``-th derivative at ``tau = h`` of ``sum c_m tau**m``, by Horner's scheme."""
    terms = [
        c * (math.factorial(m) / math.factorial(m - derivative))
        for m, c in enumerate(coeffs)
        if m >= derivative
    ]
    out: Any = terms[-1] if terms else 0.0
    for c in reversed(terms[:-1]):
        out = out * h + c
    return out


def constant_input_flow(
    model: ChainedForm, z: Sequence[Any], u1: Any, u2: Any, h: Any
) -> list[Any]:
    """State after time ``h`` from ``z`` under constant inputs ``(u1, u2)``, exactly.

    Parameters
    ----------
    model : ChainedForm
    z : sequence, length n_states
        Start state in the model's order (floats or symbols).
    u1, u2, h
        Inputs and duration (floats or symbols).

    Returns
    -------
    list, length n_states
        The end state in the model's order.
    """
    k, n = model.order, model.length
    out: list[Any] = [None] * (k * n)
    previous: list[Any] = []
    for j in range(n):
        taylor = [z[d * n + j] * (1.0 / math.factorial(d)) for d in range(k)]
        if j == 0:
            driven = _integrated([u1], k)
        elif j == 1:
            driven = _integrated([u2], k)
        else:
            driven = _integrated([c * u1 for c in previous], k)
        coeffs = taylor + driven
        for d in range(k):
            out[d * n + j] = _at(coeffs, h, d)
        previous = coeffs
    return out
