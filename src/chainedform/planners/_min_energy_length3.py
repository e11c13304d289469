"""Private: the staged minimum-energy search of chains of length 3, for N problems at once.

Every problem of the batch goes through the same stages (:mod:`._min_energy_newton` does
the Newton steps, all rows of all problems stacked):

1. the origin and the *dual-direction* starts of :mod:`._kkt_starts`, at most
   :data:`CERTIFY_ITERATIONS` steps to the looser tolerance :data:`CERTIFY_RTOL`; a problem
   stops at its first converged point with ``H(lam) >= 0`` (certified global);
2. for the problems left: order 2, the starts bracketed on a grid of multipliers
   (:mod:`._min_energy_grid`); other orders, the fixed multiplier and boundary starts; while
   the unfinished rows of stage 1 go on (nothing is started twice), up to
   :data:`SEARCH_ITERATIONS` steps in all, again stopping a problem at a certified point;
3. for the problems where nothing converged: the fixed start set (order 2), then the
   denser fallback grid, 60 steps.

The least-energy converged point of each problem is polished (full Newton steps) and its
certificate checked; the dual lower bound comes from :mod:`._min_energy_bound`. One problem
is the case ``N = 1``: the scalar and the batch planner run this same code.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._kkt_starts import (
    _boundary_at,
    _boundary_grid,
    _support_direction,
    dual_crossings,
    multiplier_starts,
)
from ._legendre import EndConditionMaps
from ._min_energy_bound import dual_bound
from ._min_energy_grid import grid_rows
from ._min_energy_newton import (
    CERTIFICATE_TOL,
    CONVERGED,
    EXHAUSTED,
    best_rows,
    margins,
    newton_rows,
    polish_rows,
    solve_stacked,
)
from ._reduced import (
    ReducedBatch,
    _quadratic_part,
    reduce_batch,
)

__all__ = [
    "CERTIFY_ITERATIONS",
    "SEARCH_ITERATIONS",
    "Length3Solution",
    "solve_length3",
    "with_bound",
]

#: Newton iterations of stage 1 (origin and dual-direction starts, stopped at a certified
#: minimum): on the benchmark problems nearly every certificate found within 15 comes
#: within 10; the rows still running go on in stage 2.
CERTIFY_ITERATIONS = 10

#: Newton iterations of stage 2 (every start, counting stage 1's for its rows). The best
#: point of every benchmark problem converged within 10 iterations; 15 keeps a margin.
SEARCH_ITERATIONS = 15

#: Stage 1 stops at a certified point converged to this relative KKT residual; the polish
#: then takes it to ``1e-12``, checked.
CERTIFY_RTOL = 1e-9

#: Stage 2 and 3 tolerance (relative KKT residual).
SEARCH_RTOL = 1e-12

#: Dual-angle starts on the boundary and 2 % inside and outside it: when ``f`` is small but
#: not zero the optimum sits just off the boundary, where Newton from the boundary itself
#: (``H`` singular) can go astray.
_DUAL_RADII = (1.0, 0.98, 1.02)
_DUAL_SCALES = np.array(_DUAL_RADII * 2)
_DUAL_SIGNS = np.repeat([1.0, -1.0], len(_DUAL_RADII))


@dataclass(frozen=True, eq=False)
class Length3Solution:
    """The chosen point of each of ``N`` problems (arrays with leading ``N``).

    Attributes
    ----------
    reduced : ReducedBatch
    ok : bool (N,)
        Some start converged (otherwise the other fields of the row are meaningless).
    y, lam : (N, n), (N, k)
        Free coefficients and multipliers (of ``|y|**2``).
    objective : (N,)
        ``|y|**2 + offset``: energy times ``T**(2k - 1)``.
    residual, margin : (N,)
        KKT residual after the polish; least eigenvalue of ``H(lam)``.
    lower_bound : (N,)
        Dual lower bound on the objective over the polynomial class.
    stage, n_starts, n_converged : int (N,)
    """

    reduced: ReducedBatch
    ok: np.ndarray
    y: FloatArray
    lam: FloatArray
    objective: FloatArray
    residual: FloatArray
    margin: FloatArray
    lower_bound: FloatArray
    stage: np.ndarray
    n_starts: np.ndarray
    n_converged: np.ndarray


def _dual_directions(maps: EndConditionMaps, kappa: FloatArray) -> tuple[np.ndarray, FloatArray]:
    """Problem index and unit direction of every dual direction (rows grouped by problem)."""
    k = maps.order
    N = kappa.shape[0]
    if k == 1:
        return np.arange(N), np.where(kappa[:, :1] >= 0.0, 1.0, -1.0)
    if k == 2:
        pid, _, t = dual_crossings(maps, kappa)
        return pid, np.stack([np.cos(t), np.sin(t)], axis=1)
    dirs = np.concatenate([_support_direction(maps, kappa[i]) for i in range(N)])
    return np.arange(N), dirs


def _dual_rows(
    maps: EndConditionMaps, kappa: FloatArray
) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """Stage-1 rows without the origin: ``r lam_d`` for ``r`` in ``_DUAL_RADII`` with
    ``y = +t null`` then ``-t null`` (:func:`._kkt_starts.dual_starts`), grouped by problem."""
    pid, dirs = _dual_directions(maps, kappa)
    lam_d, null_d, q_d = _boundary_at(maps, dirs)
    kp = kappa[pid]
    t = np.sqrt(
        np.maximum(0.0, -np.sum(q_d * kp, axis=1)) / np.maximum(np.sum(q_d * q_d, axis=1), 1e-300)
    )
    y_d = null_d * t[:, None]
    # Blocks: radius r lam_d with +y_d for r in _DUAL_RADII, then the same with -y_d (the
    # products by 1 and -1 are exact).
    pid6 = np.tile(pid, 2 * len(_DUAL_RADII))
    order = np.argsort(pid6, kind="stable")
    lam6 = (_DUAL_SCALES[:, None, None] * lam_d).reshape(-1, lam_d.shape[1])
    y6 = (_DUAL_SIGNS[:, None, None] * y_d).reshape(-1, y_d.shape[1])
    return pid6[order], lam6[order], y6[order]


@lru_cache(maxsize=32)
def _inverse_h(maps: EndConditionMaps, fallback: bool) -> tuple[FloatArray, FloatArray]:
    """The multiplier starts and ``H(lam)^-1`` at each (zero where singular), cached."""
    lam = multiplier_starts(maps, fallback)
    Q = _quadratic_part(maps)
    n = Q.shape[1]
    H = np.eye(n) + (lam @ Q.reshape(Q.shape[0], n * n)).reshape(-1, n, n)
    with np.errstate(all="ignore"):
        inv = solve_stacked(H, np.broadcast_to(np.eye(n), H.shape).copy())
    inv[~np.all(np.isfinite(inv), axis=(1, 2))] = 0.0
    inv.setflags(write=False)
    return lam, inv


def _search_rows(
    maps: EndConditionMaps, reduced: ReducedBatch, pids: np.ndarray, fallback: bool
) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """Stage-2 (or fallback) rows of problems ``pids``: the multiplier starts with their
    stationary points ``-H^-1 f(lam)``, then the boundary starts ``+-t null``."""
    lam_m, inv = _inverse_h(maps, fallback)
    f = reduced.f[pids]  # (P, k, n)
    kappa = reduced.kappa[pids]
    fl = np.einsum("sk,pkn->psn", lam_m, f)  # (P, S, n)
    y_m = -np.einsum("snj,psj->psn", inv, fl)
    _, lam_g, null_g, q_g = _boundary_grid(maps, 12)
    t = np.sqrt(np.maximum(0.0, -(kappa @ q_g.T)) / np.maximum(np.sum(q_g * q_g, axis=1), 1e-300))
    y_g = null_g[None] * t[:, :, None]  # (P, A, n)
    P = pids.size
    lam = np.concatenate([lam_m, lam_g, lam_g])
    y = np.concatenate([y_m, y_g, -y_g], axis=1)
    S = lam.shape[0]
    return np.repeat(pids, S), np.tile(lam, (P, 1)), y.reshape(P * S, -1)


def _main_rows(
    maps: EndConditionMaps, reduced: ReducedBatch, pids: np.ndarray
) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """Stage-2 starts: order 2, the bracketed grid starts (:mod:`._min_energy_grid`); other
    orders, the full start set."""
    if maps.order != 2:
        return _search_rows(maps, reduced, pids, False)
    return grid_rows(maps, reduced, pids)


def solve_length3(
    maps: EndConditionMaps,
    z0: ArrayLike,
    zf: ArrayLike,
    duration: ArrayLike,
    *,
    bound: bool = True,
    split: bool = False,
) -> Length3Solution:
    """The staged search (module docstring) for states ``z0``, ``zf`` of shape (N, 3 k).

    Without ``bound`` the lower bounds are left NaN (:func:`with_bound` adds them);
    ``split`` tightens them (:func:`with_bound`)."""
    reduced = reduce_batch(maps, z0, zf, duration)
    Q, f, kappa = reduced.Q, reduced.f, reduced.kappa
    N, n, k = len(reduced), reduced.n_free, maps.order
    # Stage 1: the origin and the dual-direction starts.
    pid_d, lam_d, y_d = _dual_rows(maps, kappa)
    pid1 = np.concatenate([np.arange(N), pid_d])
    order = np.argsort(pid1, kind="stable")
    pid1 = pid1[order]
    lam1 = np.concatenate([np.zeros((N, k)), lam_d])[order]
    y1 = np.concatenate([np.zeros((N, n)), y_d])[order]
    one = newton_rows(
        Q, f, kappa, pid1, lam1, y1, max_iter=CERTIFY_ITERATIONS, rtol=CERTIFY_RTOL,
        certify=True, n_problems=N,
    )  # fmt: skip
    stage = np.where(one.stopped, 1, 0)
    n_starts = np.bincount(pid1, minlength=N)
    # Candidates: every converged row so far.
    pids, ys, lams = [pid1], [one.y], [one.lam]
    conv = [one.status == CONVERGED]
    cert_rows = best_rows(pid1, np.square(one.y).sum(axis=1), one.certified, N)
    # The certified point of stage 1, polished and checked; a point that fails goes on.
    chosen = np.full(N, -1)
    done = cert_rows >= 0
    y = np.zeros((N, n))
    lam = np.zeros((N, k))
    residual = np.full(N, np.inf)
    margin = np.full(N, -np.inf)
    if done.any():
        idx = np.flatnonzero(done)
        yp, lp, res, mp, ok = _polished_certified(
            reduced, idx, one.y[cert_rows[idx]], one.lam[cert_rows[idx]]
        )
        y[idx], lam[idx], residual[idx], margin[idx] = yp, lp, res, mp
        done[idx[~ok]] = False
        stage[idx[~ok]] = 0
    left = np.flatnonzero(~done)
    if not left.size:  # every problem certified in stage 1
        n_converged = np.bincount(pid1[one.status == CONVERGED], minlength=N)
        objective = np.square(y).sum(axis=1) + reduced.offset
        sol = Length3Solution(
            reduced, done, y, lam, objective, residual, margin, np.full(N, np.nan), stage,
            n_starts, n_converged,
        )  # fmt: skip
        return with_bound(maps, sol, split=split) if bound else sol
    # Stage 2: new starts, plus the unfinished rows of stage 1 with their budget left.
    carry = (one.status == EXHAUSTED) & ~done[pid1]
    pid2, lam2, y2 = _main_rows(maps, reduced, left)
    pid_c = np.concatenate([pid1[carry], pid2])
    lam_c = np.concatenate([one.lam[carry], lam2])
    y_c = np.concatenate([one.y[carry], y2])
    budget = np.concatenate(
        [
            np.full(int(carry.sum()), SEARCH_ITERATIONS - CERTIFY_ITERATIONS),
            np.full(pid2.size, SEARCH_ITERATIONS),
        ]
    )
    order = np.argsort(pid_c, kind="stable")
    pid_c, lam_c, y_c, budget = pid_c[order], lam_c[order], y_c[order], budget[order]
    two = newton_rows(
        Q, f, kappa, pid_c, lam_c, y_c, max_iter=SEARCH_ITERATIONS, rtol=SEARCH_RTOL,
        certify=True, n_problems=N, budget=budget,
    )  # fmt: skip
    n_starts += np.bincount(pid2, minlength=N)
    stage[left] = 2
    pids.append(pid_c)
    ys.append(two.y)
    lams.append(two.lam)
    conv.append(two.status == CONVERGED)
    # Problems with nothing converged yet: the full start set (order 2), then the
    # denser fallback grid with more iterations.
    fallbacks = [(False, SEARCH_ITERATIONS)] if k == 2 else []
    for fallback, iters in [*fallbacks, (True, 60)]:
        got = np.zeros(N, dtype=bool)
        for p_, c_ in zip(pids, conv, strict=True):
            got[p_[c_]] = True
        lost = np.flatnonzero(~got & ~done)
        if not lost.size:
            break
        pid3, lam3, y3 = _search_rows(maps, reduced, lost, fallback)
        three = newton_rows(
            Q, f, kappa, pid3, lam3, y3, max_iter=iters, rtol=SEARCH_RTOL,
            certify=True, n_problems=N,
        )  # fmt: skip
        n_starts += np.bincount(pid3, minlength=N)
        stage[lost] = 3
        pids.append(pid3)
        ys.append(three.y)
        lams.append(three.lam)
        conv.append(three.status == CONVERGED)
    all_pid, all_y = np.concatenate(pids), np.concatenate(ys)
    all_lam, all_conv = np.concatenate(lams), np.concatenate(conv)
    n_converged = np.bincount(all_pid[all_conv], minlength=N)
    # Stage-1 certified problems keep their (polished) certified point; the others their
    # best converged one, polished here.
    valid = all_conv & ~done[all_pid]
    best = best_rows(all_pid, np.square(all_y).sum(axis=1), valid, N)
    chosen[~done] = best[~done]
    ok = done | (chosen >= 0)
    sel = np.flatnonzero(~done & ok)
    if sel.size:
        y[sel], lam[sel], residual[sel] = polish_rows(
            Q, f[sel], kappa[sel], all_y[chosen[sel]], all_lam[chosen[sel]]
        )
    if sel.size:
        margin[sel] = margins(Q, lam[sel])
    objective = np.square(y).sum(axis=1) + reduced.offset
    # The plan's own energy bounds the optimum from above: a bound above it is rounding.
    sol = Length3Solution(
        reduced, ok, y, lam, objective, residual, margin, np.full(N, np.nan), stage, n_starts,
        n_converged,
    )  # fmt: skip
    return with_bound(maps, sol, split=split) if bound else sol


def with_bound(
    maps: EndConditionMaps,
    sol: Length3Solution,
    rows: np.ndarray | None = None,
    *,
    split: bool = False,
) -> Length3Solution:
    """``sol`` with the dual lower bounds of problems ``rows`` (default all) filled in
    (:func:`._min_energy_bound.dual_bound`, tightened by splitting with ``split``; at most
    the objective: a bound above the plan's own energy is rounding)."""
    if rows is None:
        red, y, lam, margin, ok = sol.reduced, sol.y, sol.lam, sol.margin, sol.ok
        lower = np.minimum(dual_bound(maps, red, y, lam, margin, ok, split=split), sol.objective)
        return replace(sol, lower_bound=lower)
    r = sol.reduced
    red = ReducedBatch(r.Q, r.f[rows], r.kappa[rows], r.offset[rows], r.a_fixed[rows],
                       r.b_fixed[rows])  # fmt: skip
    out = sol.lower_bound.copy()
    out[rows] = np.minimum(
        dual_bound(
            maps, red, sol.y[rows], sol.lam[rows], sol.margin[rows], sol.ok[rows], split=split
        ),
        sol.objective[rows],
    )
    return replace(sol, lower_bound=out)


def _polished_certified(
    reduced: ReducedBatch, idx: np.ndarray, y: FloatArray, lam: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, np.ndarray]:
    """The certified stage-1 points of problems ``idx`` polished, their margins, and whether
    they still pass: residual within ``1e-12 (1 + max abs(kappa) + |y|**2)`` and
    ``H(lam) >= 0``."""
    Q, f, kappa = reduced.Q, reduced.f[idx], reduced.kappa[idx]
    yp, lp, res = polish_rows(Q, f, kappa, y, lam)
    tol = 1e-12 * (1.0 + np.abs(kappa).max(axis=1) + np.square(yp).sum(axis=1))
    mp = margins(Q, lp)
    return yp, lp, res, mp, np.asarray((res <= tol) & (mp >= -CERTIFICATE_TOL))
