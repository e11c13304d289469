"""Private: a ``min_energy`` solution's coefficients made into plan pieces and checked.

The optimal coefficients (scaled Legendre coefficients of both inputs over ``[0, T]``)
become the local power series of equal :class:`~chainedform.PolynomialSegment` pieces
(:func:`piece_coefficients`), whose exact flow must land on the goal (:func:`check_end`);
:func:`length3_columns` and :func:`empty_meta` give the plans' metadata.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import FloatArray
from ..model import ChainedForm
from ._legendre import piece_maps
from ._min_energy_bound import GAP_TOL, relative_gap
from ._min_energy_length3 import Length3Solution
from ._min_energy_long import LONG_CHAIN_PIECES

__all__ = [
    "END_RTOL",
    "SHORT_CHAIN_PIECES",
    "check_end",
    "empty_meta",
    "legendre_rows",
    "length3_columns",
    "n_pieces",
    "piece_coefficients",
]

#: Largest accepted end error of the returned plan, relative to the problem's position scale
#: ``1 + max abs`` of the start, goal and scaled coefficients. The closed form lands to
#: ~1e-15; the power series of the segment costs up to ~1e-10 relative at K = 8.
END_RTOL = 1e-9


def empty_meta(goal: FloatArray, T: float, K: int) -> dict[str, Any]:
    return {
        "method": "min_energy",
        "goal": goal.tolist(),
        "total_duration": T,
        "n_coefficients": K,
        "energy": 0.0,
        "lower_bound": 0.0,
        "gap": 0.0,
        "certified": True,
    }


#: Pieces of the plan on chains of length 3 of orders 1 and 2: the same polynomial on two
#: halves. On one piece the power series of a degree-7 polynomial (coefficients up to 6e4
#: times the Legendre ones) leaves end errors up to 1e-9 of the problem's scale; on halves
#: the local series are 2**7 times smaller and the flow is exact to ~2e-12.
SHORT_CHAIN_PIECES = 2


def n_pieces(model: ChainedForm) -> int:
    """Pieces of the plan: 2 for chains of length 3 and orders 1, 2; else 8."""
    return SHORT_CHAIN_PIECES if model.length == 3 and model.order <= 2 else LONG_CHAIN_PIECES


def piece_coefficients(
    a: FloatArray, b: FloatArray, T: float, K: int, P: int, k: int
) -> tuple[FloatArray, FloatArray]:
    """Power series of the inputs on each of ``P`` pieces, (N, P, K), from the scaled
    Legendre coefficients ``a``, ``b`` (N, K)."""
    local = piece_maps(K, P)
    scale_T = T**k
    u1 = np.einsum("qmk,nk->nqm", local, a) / scale_T
    u2 = np.einsum("qmk,nk->nqm", local, b) / scale_T
    return u1, u2


def check_end(
    final: FloatArray, zf: FloatArray, z0: FloatArray, a: FloatArray, b: FloatArray
) -> FloatArray:
    """Per problem: the end error and its tolerance ``END_RTOL (1 + max abs)`` of the states
    and scaled coefficients (the position scale of the motion). Returns ``error - tol``."""
    scale = 1.0 + np.max(np.abs(np.concatenate([z0, zf, a, b], axis=1)), axis=1)
    error = np.max(np.abs(final - zf), axis=1)
    return np.asarray(np.where(np.isfinite(error), error - END_RTOL * scale, np.inf))


def length3_columns(sol: Length3Solution, T: float, k: int) -> dict[str, np.ndarray]:
    """Per-problem metadata of the length-3 solutions (input units)."""
    a, b = sol.reduced.coefficients(sol.y)
    unit = T ** (2 * k - 1)
    gap = relative_gap(sol.objective, sol.lower_bound)
    return {
        "energy": sol.objective / unit,
        "lower_bound": sol.lower_bound / unit,
        "gap": gap,
        "certified": gap < GAP_TOL,
        "legendre_u1": a / T**k,
        "legendre_u2": b / T**k,
        "multipliers": sol.lam,
        "n_starts": sol.n_starts,
        "n_converged": sol.n_converged,
        "search_stage": sol.stage,
    }


def legendre_rows(values: np.ndarray) -> np.ndarray:
    """The rows of ``values`` (S, K) as an array of ``S`` lists (rows of different lengths)."""
    out = np.empty(values.shape[0], dtype=object)
    for i, row in enumerate(values):
        out[i] = row.tolist()
    return out
