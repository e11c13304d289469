"""Private: minimum energy on chains of length >= 4 (a local search, bounded below).

``xi_j`` is of degree ``j - 2`` in ``u1``'s coefficients and linear in ``u2``'s: the end
conditions are polynomial (:mod:`._min_energy_chain`) and a trust-region SQP
(:mod:`._min_energy_sqp`) runs from deterministic starts: first from the least energetic
feasible points that Levenberg-Marquardt reaches from wide starts about the optimum of the
chain's first three coordinates (:func:`wide_starts`) together with the first fixed starts
of :func:`._min_energy_sqp.chain_starts`, then, if none converged, from the other fixed
starts, and last, if still none converged, from the feasible points reached from further
wide starts. Those three coordinates alone are a relaxation of the problem (the same
unknowns, fewer constraints), so their dual lower bound (:mod:`._min_energy_bound`) bounds
this one too.

Measured on 20 random problems per model (positions in ``[-3, 3]``, ``T = 4``): with the
fixed starts alone, order 2 with length 5 landed on 10, order 3 with length 5 on 5, order
1 with length 6 on 18; with the feasible starts added, on 20, 15 and 20. On 20 others
(half the starts moving for orders 2 and 3): order 3 with length 5 on 18 without the last
stage, on 20 with it; order 2 with length 6 on 14 (on the others Levenberg-Marquardt
reaches one feasible point or none, even from 192 wide starts, and the SQP converges from
none), order 3 with length 6 on 5 (the same, with the largest basis).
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
from ._min_energy_sqp import chain_starts, feasible_points, solve_chain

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

#: Starts of the feasibility search (:func:`wide_starts`), their radii relative to the size
#: of the fixed starts, and how many of the feasible points reached the SQP polishes (with
#: 3, the minimum found hung on which of two feasible points of nearly the same size the
#: search reached, and on 7 of 120 test problems a lower minimum was missed).
WIDE_STARTS = 48
WIDE_RADII = (10.0, 20.0, 40.0, 80.0)
WIDE_KEEP = 4

#: The last resort, only when neither stage converged: the feasibility search from this
#: many further wide starts (the same seed and radii, continued) and the SQP from the
#: least energetic feasible points it reaches (on chains of length 5 of order 3, 48 wide
#: starts reach none on some problems, where a few of these do).
WIDE_RETRY = 144
WIDE_RETRY_KEEP = 12


def wide_starts(starts: FloatArray, count: int) -> FloatArray:
    """The second fixed start (the first three coordinates' optimum, or a point about the
    origin) and ``count - 1`` points about it at radii :data:`WIDE_RADII` times the largest
    fixed start: the optimum of long chains lies at coefficients up to ~100 times those of
    the first three coordinates (seed 1 directions)."""
    centre = starts[1]
    r = max(1.0, float(np.max(np.linalg.norm(starts, axis=1))))
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(count - 1, starts.shape[1]))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    radii = r * np.array(WIDE_RADII)[np.arange(count - 1) % len(WIDE_RADII)]
    return np.vstack([centre[None], centre + radii[:, None] * dirs])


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
    # Stage 1: the SQP from the feasible points that Levenberg-Marquardt reaches from wide
    # starts (the least energetic few) and from the first fixed starts, together (either
    # alone ends, on some problems, in a minimum of twice the energy of the other's);
    # stage 2, only if none converged: the other fixed starts; stage 3, only if still none
    # converged: feasible points from more wide starts.
    wide = feasible_points(chain, wide_starts(starts, WIDE_STARTS))[:WIDE_KEEP]
    found = solve_chain(chain, np.vstack([wide, starts[:LONG_CHAIN_FIRST]]))
    if found is None:
        found = solve_chain(chain, starts[LONG_CHAIN_FIRST:])
    if found is None:
        more = wide_starts(starts, WIDE_STARTS + WIDE_RETRY)[WIDE_STARTS:]
        points = feasible_points(chain, more)[:WIDE_RETRY_KEEP]
        if points.shape[0]:
            found = solve_chain(chain, points)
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
