"""Private: minimum energy on chains of length >= 4 (a local search, bounded below).

``xi_j`` is of degree ``j - 2`` in ``u1``'s coefficients and linear in ``u2``'s: the end
conditions are polynomial (:mod:`._min_energy_chain`) and a trust-region SQP
(:mod:`._min_energy_sqp`) runs from deterministic starts, among them the optimum of the
chain's first three coordinates. Those three coordinates alone are a relaxation of the
problem (the same unknowns, fewer constraints), so their dual lower bound
(:mod:`._min_energy_bound`) bounds this one too.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import FloatArray
from ..errors import SolverError
from ..model import ChainedForm
from ._legendre import EndConditionMaps
from ._min_energy_bound import GAP_TOL, relative_gap
from ._min_energy_chain import chain_problem
from ._min_energy_length3 import solve_length3
from ._min_energy_sqp import chain_starts, solve_chain

__all__ = ["LONG_CHAIN_PIECES", "solve_long_chain"]

#: Pieces of the plan on chains of length >= 4: the power series of a degree-11 polynomial
#: on an eighth of the interval keeps the flow of a chain of length 6 exact to ~1e-12 even
#: for coefficients of ~100 (on a quarter, rounding reaches ~1e-7 there).
LONG_CHAIN_PIECES = 8

#: Deterministic starts of the local search on chains of length >= 4 (the origin, the
#: optimum of the first three coordinates, pseudo-random points), and how many of them the
#: first stage tries.
LONG_CHAIN_STARTS = 32
LONG_CHAIN_FIRST = 6


def solve_long_chain(
    maps: EndConditionMaps,
    model: ChainedForm,
    z0: FloatArray,
    zf: FloatArray,
    T: float,
    K: int,
    meta: dict[str, Any],
) -> tuple[FloatArray, FloatArray]:
    """Chains of length >= 4: the local search; fills ``meta``; returns ``a``, ``b`` (1, K)."""
    k = model.order
    chain = chain_problem(model, z0, zf, T, K, LONG_CHAIN_PIECES)
    base = _length3_start(maps, model, z0, zf, T)
    starts = chain_starts(chain, None if base is None else base[0], LONG_CHAIN_STARTS)
    # Stage 1: the first few starts; stage 2, only if none converged: all of them.
    found = solve_chain(chain, starts[:LONG_CHAIN_FIRST])
    if found is None:
        found = solve_chain(chain, starts[LONG_CHAIN_FIRST:])
    if found is None:
        raise SolverError(
            f"min_energy: no start reached a KKT point of the end conditions on {model} "
            f"(start={z0.tolist()}, goal={zf.tolist()}, T={T}, K={K}); try another "
            f"n_coefficients or total_duration"
        )
    a, b = chain.coefficients(found.y)
    unit = T ** (2 * k - 1)
    # The first three coordinates alone are a relaxation: their dual bound bounds this one.
    lower = 0.0 if base is None else base[2]
    gap = float(relative_gap(np.array([found.objective]), np.array([lower]))[0])
    meta.update(
        {
            "energy": found.objective / unit,
            "lower_bound": lower / unit,
            "gap": gap,
            "certified": bool(gap < GAP_TOL),
            "legendre_u1": (a / T**k).tolist(),
            "legendre_u2": (b / T**k).tolist(),
            "multipliers": np.asarray(found.multipliers).tolist(),
            "n_starts": found.n_starts,
            "n_converged": found.n_converged,
            "local_minimum": found.local_minimum,
        }
    )
    return a[None], b[None]


def _length3_start(
    maps: EndConditionMaps, model: ChainedForm, z0: FloatArray, zf: FloatArray, T: float
) -> tuple[FloatArray, FloatArray, float] | None:
    """The optimum ``(y, lam)`` of the first three coordinates (the same free coefficients;
    multipliers of ``|y|**2``) and its dual lower bound (times ``T**(2k - 1)``), a start and a
    bound for longer chains; ``None`` if that search fails."""
    pick = (np.arange(model.order)[:, None] * model.length + np.arange(3)).reshape(-1)
    sol = solve_length3(maps, z0[pick][None], zf[pick][None], T)
    if not sol.ok[0]:
        return None
    return sol.y[0], sol.lam[0], float(sol.lower_bound[0])
