"""Private: the size of the Legendre basis of ``min_energy``, and its growth.

The basis has ``K`` functions per input: at least :func:`min_coefficients` (more free
coefficients than polynomial end conditions), by default :func:`default_coefficients`, at
most :data:`MAX_COEFFICIENTS` (the power series of the plan's segments lose accuracy
beyond). On chains of length 3 the default basis grows where it costs energy: the
optimum padded with zeros is the same plan in a basis of :data:`BASIS_STEP` more
functions per input, and one Newton step there predicts the energy a larger basis would
save (:func:`basis_gain`); where that exceeds :data:`BASIS_GAIN_RTOL`, Newton's method goes
on in the larger basis (:func:`refine_basis`, :func:`refinements`).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ..model import ChainedForm
from ._legendre import EndConditionMaps, end_condition_maps
from ._min_energy_assembly import SHORT_CHAIN_PIECES, n_pieces
from ._min_energy_bound import dual_bound
from ._min_energy_length3 import SEARCH_ITERATIONS, SEARCH_RTOL, Length3Solution
from ._min_energy_newton import CONVERGED, margins, newton_rows, polish_rows
from ._reduced import ReducedBatch, _constraint_parts, constraint_blocks, reduce_batch

__all__ = [
    "BASIS_GAIN_RTOL",
    "BASIS_STEP",
    "GROWN_SHORT_LIMIT",
    "MAX_COEFFICIENTS",
    "basis_gain",
    "basis_size",
    "default_coefficients",
    "grown_limit",
    "min_coefficients",
    "refine_basis",
    "refinements",
]

#: Largest basis size: the power series in ``s`` of ``phi_k`` has integer coefficients
#: ``C(k, j) C(k + j, j)`` times ``sqrt(2k + 1)``, up to 6e7 for ``K = 12`` (2e9 for
#: ``K = 14``), and rounding in the power-series sums grows with them: at ``K = 12`` inputs
#: are exact to ~1e-10 relative and the segment energy to ~1e-9.
MAX_COEFFICIENTS = 12

#: The default basis grows by two functions per input while one Newton step in the larger
#: basis, from the optimum padded with zeros, predicts a relative energy gain above this
#: (:func:`basis_gain`; on the benchmark problems the true gain is 1.00 to 1.15 times the
#: prediction, and the largest gain left, 2.3e-4, keeps the energy within 1.001 of the
#: continuous optimum with a margin of four).
BASIS_GAIN_RTOL = 2e-4


def min_coefficients(model: ChainedForm) -> int:
    """Least basis size for ``model``: ``k + ceil(((n - 2) k + 1) / 2)``.

    The ``2 (K - k)`` free coefficients must exceed the ``(n - 2) k`` polynomial end
    conditions (4 for the paper's chain).
    """
    k, n = model.order, model.length
    return k + math.ceil(((n - 2) * k + 1) / 2)


def default_coefficients(model: ChainedForm) -> int:
    """Default basis size: ``max(8, min_coefficients + 2, 2 k + 4)``, at most
    :data:`MAX_COEFFICIENTS` (8 for the paper's chain; 10 for order 3: with 8, the first three
    coefficients of each input are fixed and the energy stays ~0.3 % above the optimum)."""
    k = model.order
    return min(MAX_COEFFICIENTS, max(8, min_coefficients(model) + 2, 2 * k + 4))


def basis_size(value: Any, model: ChainedForm) -> int:
    """The basis size the caller asked for (``None``: :func:`default_coefficients`), checked."""
    if value is None:
        return default_coefficients(model)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"n_coefficients must be an integer, got {type(value).__name__} {value!r}")
    K = int(value)
    low = min_coefficients(model)
    if not low <= K <= MAX_COEFFICIENTS:
        raise ValueError(
            f"n_coefficients must be between {low} and {MAX_COEFFICIENTS} for {model} "
            f"(polynomial degree {low - 1} to {MAX_COEFFICIENTS - 1} per input), got {K}; "
            f"the default is {default_coefficients(model)} (8 reaches the optimal-control "
            f"energy to about 1e-5 on the paper's example)"
        )
    return K


#: Basis functions added per input at each refinement of the default basis.
BASIS_STEP = 2


#: Largest basis the default grows to on the chains planned on two pieces (length 3,
#: orders 1 and 2): with 12 functions the pieces' power series round the end state to about
#: 1e-9 of the problem's scale, the planners' tolerance, where the single plan and the
#: batch (which sum them in another order) could disagree; 10 lands to ~3e-11.
GROWN_SHORT_LIMIT = 10


def grown_limit(model: ChainedForm) -> int:
    """Largest basis the default basis of ``model`` grows to."""
    return GROWN_SHORT_LIMIT if n_pieces(model) == SHORT_CHAIN_PIECES else MAX_COEFFICIENTS


def refinements(
    sol: Length3Solution,
    z0: FloatArray,
    zf: FloatArray,
    T: float,
    K: int,
    model: ChainedForm,
    *,
    split: bool = False,
) -> list[tuple[int, np.ndarray, Length3Solution]]:
    """The default basis adapted: ``(K', index, solution)`` for every larger basis some
    problems of ``sol`` moved to (nested: each ``index`` a subset of the previous one;
    ``split``: their bounds tightened, see :func:`refine_basis`).

    Problems whose optimum one Newton step in the basis of ``BASIS_STEP`` more functions per
    input would lower by more than ``BASIS_GAIN_RTOL`` (relative) are solved there, from
    their padded optimum, and so on up to :func:`grown_limit` functions per input.
    """
    k = model.order
    largest = grown_limit(model)
    out: list[tuple[int, np.ndarray, Length3Solution]] = []
    while K + BASIS_STEP <= largest:
        K += BASIS_STEP
        if out:
            index = out[-1][1]
            maps = end_condition_maps(K, k)
            moved, new = refine_basis(sol, z0[index], zf[index], T, maps, split=split)
            moved = index[moved]
        else:
            moved, new = refine_basis(sol, z0, zf, T, end_condition_maps(K, k), split=split)
        if new is None:
            break
        sol = new
        out.append((K, moved, sol))
    return out


def _padded(y: FloatArray, m: int, grow: int) -> FloatArray:
    """Free coefficients ``(a_free, b_free)`` (S, 2 m) with ``grow`` zeros after each half."""
    S = y.shape[0]
    out = np.zeros((S, 2 * (m + grow)))
    out[:, :m] = y[:, :m]
    out[:, m + grow : 2 * m + grow] = y[:, m:]
    return out


@lru_cache(maxsize=32)
def _gain_map(big_maps: EndConditionMaps, K: int) -> FloatArray:
    """``M`` with ``(Q_i y + f_i)_new = (v @ M)[i]`` in the larger basis ``big_maps``, for
    the padded optimum ``y`` of the basis of ``K`` functions:
    ``v = (y_a, y_b, a_fixed, b_fixed, w2)``, ``w2`` the scaled start values of ``xi2`` and
    its derivatives; shape ``(2 m + 3 k, k * 2 g)`` (``g`` new coefficients per input, the
    new ones of ``a`` first). Its blocks are those of :func:`._reduced.reduce_batch` that
    couple the old coefficients (and the states) to the new ones."""
    k = big_maps.order
    m = K - k
    blocks = constraint_blocks(big_maps)  # (k, m', m'): rows b, columns a
    B_ab, B_ba, _, moments = _constraint_parts(big_maps)
    g = blocks.shape[1] - m
    out = np.zeros((2 * m + 3 * k, k, 2 * g))
    out[:m, :, g:] = np.transpose(blocks[:, m:, :m], (2, 0, 1))  # y_a -> new b rows
    out[m : 2 * m, :, :g] = np.transpose(blocks[:, :m, m:], (1, 0, 2))  # y_b -> new a
    out[2 * m : 2 * m + k, :, g:] = 0.5 * np.transpose(B_ba[:, m:, :], (2, 0, 1))
    out[2 * m + k : 2 * m + 2 * k, :, :g] = 0.5 * np.transpose(B_ab[:, :, m:], (1, 0, 2))
    out[2 * m + 2 * k :, :, :g] = 0.5 * moments[:, :, K:]
    flat = out.reshape(2 * m + 3 * k, k * 2 * g)
    flat.setflags(write=False)
    return flat


def basis_gain(
    big_maps: EndConditionMaps,
    small: ReducedBatch,
    z0: FloatArray,
    duration: float,
    y: FloatArray,
    lam: FloatArray,
) -> FloatArray:
    """The energy gain (times ``T**(2k - 1)``) one Newton step in the larger basis
    ``big_maps`` predicts from the optimum ``y`` of the smaller basis padded with zeros.

    The bases are nested: padded, ``y`` gives the same inputs, so it satisfies the
    constraints of the larger basis (the fixed coefficients do not change), and its
    stationarity residual ``r = y + sum lam_i (Q_i y + f_i)`` vanishes but in the new
    coefficients, where it is ``sum lam_i (Q_i y + f_i)_new`` (computed here from the
    coupling blocks alone, :func:`_gain_map`). The Lagrangian changes by
    ``2 r.d + d^T H d`` along ``d``, so one step lowers the energy by about
    ``r^T H^-1 r``, here ``|r|**2`` (``H`` is near the identity on the new coefficients).

    Parameters
    ----------
    big_maps : EndConditionMaps
        Maps of the larger basis.
    small : ReducedBatch
        The ``S`` problems reduced in the smaller basis.
    z0 : ndarray, shape (S, 3 k)
        Their start states.
    duration : float
        ``T`` in s.
    y, lam : ndarray, shapes (S, 2 m), (S, k)
        Optimum and multipliers in the smaller basis.

    Returns
    -------
    ndarray, shape (S,)
        ``|r|**2``, to compare with the objective ``|y|**2 + offset``.
    """
    k = big_maps.order
    S, n = y.shape
    M = _gain_map(big_maps, n // 2 + k)
    w2 = z0.reshape(S, k, 3)[:, :, 1]
    if k > 1:
        w2 = w2 * float(duration) ** np.arange(k)
    v = np.concatenate([y, small.a_fixed, small.b_fixed, w2], axis=1)
    r = (lam[:, None, :] @ (v @ M).reshape(S, k, M.shape[1] // k))[:, 0]
    return np.asarray(np.square(r).sum(axis=1), dtype=np.float64)


def refine_basis(
    sol: Length3Solution,
    z0: ArrayLike,
    zf: ArrayLike,
    duration: float,
    big_maps: EndConditionMaps,
    *,
    split: bool = False,
) -> tuple[np.ndarray, Length3Solution | None]:
    """The problems of ``sol`` whose optimum the larger basis ``big_maps``
    lowers by more than :data:`BASIS_GAIN_RTOL` (:func:`basis_gain`), solved there.

    Newton's method runs in the larger basis from each such padded optimum (the same inputs,
    so already feasible) with its multipliers; a problem is refined where it converges to a
    lower energy, polished, and its certificate and dual bound are those of the larger basis.

    Parameters
    ----------
    sol : Length3Solution
        The ``N`` problems solved in the smaller basis.
    z0, zf : array_like, shape (N, 3 k)
        Their start and goal states.
    duration : float
        ``T`` in s.
    big_maps : EndConditionMaps
        Maps of the larger basis (the same order).
    split : bool
        Tighten the dual bounds by splitting (:func:`._min_energy_bound.dual_bound`).

    Returns
    -------
    index : ndarray of int
        Problems of ``sol`` refined (possibly none).
    solution : Length3Solution or None
        Their solutions in the larger basis (``None`` when none is refined).
    """
    z0 = np.asarray(z0, dtype=np.float64)
    zf = np.asarray(zf, dtype=np.float64)
    gain = basis_gain(big_maps, sol.reduced, z0, duration, sol.y, sol.lam)
    idx = np.flatnonzero(sol.ok & (gain > BASIS_GAIN_RTOL * sol.objective))
    if not idx.size:
        return idx, None
    R = idx.size
    big = reduce_batch(big_maps, z0[idx], zf[idx], duration)
    Q, f, kappa = big.Q, big.f, big.kappa
    m = sol.y.shape[1] // 2
    yp = _padded(sol.y[idx], m, big.n_free // 2 - m)
    out = newton_rows(
        Q, f, kappa, np.arange(R), sol.lam[idx], yp, max_iter=SEARCH_ITERATIONS,
        rtol=SEARCH_RTOL, certify=False, n_problems=R,
    )  # fmt: skip
    y, lam, residual = polish_rows(Q, f, kappa, out.y, out.lam)
    objective = np.square(y).sum(axis=1) + big.offset
    better = (out.status == CONVERGED) & (objective < sol.objective[idx])
    if not better.any():
        return idx[:0], None
    keep = np.flatnonzero(better)
    idx = idx[keep]
    sub = ReducedBatch(
        Q, f[keep], kappa[keep], big.offset[keep], big.a_fixed[keep], big.b_fixed[keep]
    )
    y, lam, residual, objective = y[keep], lam[keep], residual[keep], objective[keep]
    margin = margins(Q, lam)
    good = np.ones(keep.size, dtype=bool)
    lower = np.minimum(dual_bound(big_maps, sub, y, lam, margin, good, split=split), objective)
    return idx, Length3Solution(
        sub, good, y, lam, objective, residual, margin, lower, sol.stage[idx],
        sol.n_starts[idx] + 1, sol.n_converged[idx] + 1,
    )  # fmt: skip
