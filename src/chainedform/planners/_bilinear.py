"""The KKT multi-start solver of the reduced minimum-energy problem (:mod:`._reduced`).

For a chain of order ``k`` and length 3 the end conditions on ``xi1``, ``xi2`` and
their derivatives fix the first ``k`` coefficients of each input. What remains is,
in the free coefficients ``y = (a_k.., b_k..)`` of dimension ``n = 2 (K - k)``::

    minimise   |y|**2 + offset
    subject to c_i(y) = y^T Q_i y + 2 f_i^T y + kappa_i = 0,   i = 0..k-1  (T**i xi3^(i))

with ``Q_i`` symmetric and indefinite (only the ``a``-``b`` blocks are non-zero).
KKT points solve ``H(lam) y + f(lam) = 0`` and ``c(y) = 0`` with
``H(lam) = I + sum lam_i Q_i`` and ``f(lam) = sum lam_i f_i``: ``n + k``
equations in ``(y, lam)``. The Lagrangian dual (``max_lam min_y``) has a gap
on many problems (e.g. the paper's example: bound 3.605, optimum 3.869),
so the solver runs Newton's method on the KKT system from a fixed,
deterministic set of multiplier starts (each with ``y = -H(lam)^-1 f(lam)``)
and boundary starts (:mod:`._kkt_starts`), vectorised over starts, and keeps
the feasible point of least energy (every feasible point's energy bounds the
optimum from above, so no second-order test is needed to pick among them).
A KKT point with ``H(lam) >= 0`` is a certified global minimum (zero gap,
:func:`certificate_margin`); :func:`solve_kkt` can stop at the first one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ._min_energy_newton import (
    CERTIFICATE_TOL,
    CONVERGED,
    best_rows,
    margins,
    newton_rows,
    polish_rows,
    solve_stacked,
)
from ._reduced import ReducedProblem, reduce_problem

__all__ = [
    "CERTIFICATE_TOL",
    "KKTResult",
    "ReducedProblem",
    "certificate_margin",
    "kkt_residual",
    "polish",
    "reduce_problem",
    "solve_kkt",
    "stationary_point",
]


@dataclass(frozen=True, eq=False)
class KKTResult:
    """Outcome of :func:`solve_kkt`.

    Attributes
    ----------
    y : ndarray, shape (n,)
        Free coefficients of the best feasible KKT point.
    multipliers : ndarray, shape (k,)
    objective : float
        ``|y|**2 + offset`` (energy times ``T**(2k - 1)``).
    n_starts, n_converged : int
        Starts tried and starts that reached a KKT point.
    certified : bool
        ``H(multipliers) >= 0`` (to :data:`CERTIFICATE_TOL`): a certified global minimum.
    residual : float
        :func:`kkt_residual` at ``(y, multipliers)`` when known (after :func:`polish`).
    """

    y: FloatArray
    multipliers: FloatArray
    objective: float
    n_starts: int
    n_converged: int
    certified: bool = False
    residual: float = float("nan")


def stationary_point(problem: ReducedProblem, lam: ArrayLike) -> FloatArray:
    """``y = -H(lam)^-1 f(lam)`` for multipliers ``lam`` (S, k); zero where ``H`` is singular."""
    lam = np.atleast_2d(np.asarray(lam, dtype=np.float64))
    n = problem.n_free
    Q = problem.Q
    H = np.eye(n) + (lam @ Q.reshape(Q.shape[0], n * n)).reshape(-1, n, n)
    with np.errstate(all="ignore"):
        y = -solve_stacked(H, (lam @ problem.f)[..., None])[..., 0]
    y[~np.all(np.isfinite(y), axis=1)] = 0.0
    return np.asarray(y, dtype=np.float64)


def solve_kkt(
    problem: ReducedProblem,
    starts: ArrayLike,
    y_starts: ArrayLike | None = None,
    *,
    max_iter: int = 25,
    rtol: float = 1e-12,
    certify: bool = False,
) -> KKTResult | None:
    """Newton's method on the KKT system of one problem from every start at once
    (:func:`._min_energy_newton.newton_rows` with one problem); the converged point of
    least energy, or ``None`` if no start converged.

    Parameters
    ----------
    problem : ReducedProblem
    starts : array_like, shape (S, k)
        Initial multipliers.
    y_starts : array_like, shape (S, n), optional
        Initial free coefficients; default ``-H(lam)^-1 f(lam)``.
    max_iter, rtol, certify
        As in :func:`._min_energy_newton.newton_rows`.
    """
    lam = np.atleast_2d(np.asarray(starts, dtype=np.float64))
    y = stationary_point(problem, lam) if y_starts is None else np.array(y_starts, dtype=float)
    pid = np.zeros(lam.shape[0], dtype=np.intp)
    out = newton_rows(
        problem.Q,
        problem.f[None],
        problem.kappa[None],
        pid,
        lam,
        y,
        max_iter=max_iter,
        rtol=rtol,
        certify=certify,
        n_problems=1,
    )
    conv = out.status == CONVERGED
    if not conv.any():
        return None
    cert = best_rows(pid, np.square(out.y).sum(axis=1), out.certified, 1)[0]
    i = cert if cert >= 0 else best_rows(pid, np.square(out.y).sum(axis=1), conv, 1)[0]
    yb = out.y[i]
    return KKTResult(
        yb,
        out.lam[i],
        float(yb @ yb + problem.offset),
        lam.shape[0],
        int(conv.sum()),
        bool(out.certified[i]),
    )


def certificate_margin(problem: ReducedProblem, lam: ArrayLike) -> float:
    """Least eigenvalue of ``H(lam) = [[I, B^T], [B, I]]``, i.e. ``1 - sigma_max(B)``.

    A KKT point ``(y, lam)`` with ``H(lam) >= 0`` is a global minimum: ``y``
    minimises the convex Lagrangian ``L(., lam)``, whose value there equals the
    objective, and ``L(y', lam) = |y'|**2 + offset`` for every feasible ``y'``
    (zero duality gap: the Lagrangian dual bound is attained).
    """
    return float(margins(problem.Q, np.atleast_2d(np.asarray(lam, dtype=np.float64)))[0])


def kkt_residual(problem: ReducedProblem, y: ArrayLike, lam: ArrayLike) -> float:
    """``max abs`` of the KKT residuals ``(H(lam) y + f(lam), c(y))`` at one point."""
    y = np.asarray(y, dtype=np.float64)
    lam = np.asarray(lam, dtype=np.float64)
    W = np.einsum("ijk,k->ij", problem.Q, y) + problem.f  # (k, n)
    stationarity = y + lam @ W
    return float(max(np.max(np.abs(stationarity)), np.max(np.abs(problem.residuals(y)))))


def polish(problem: ReducedProblem, result: KKTResult, *, n_steps: int = 3) -> KKTResult:
    """Up to ``n_steps`` more full Newton steps on the chosen KKT point
    (:func:`._min_energy_newton.polish_rows` with one problem)."""
    y, lam, res = polish_rows(
        problem.Q,
        problem.f[None],
        problem.kappa[None],
        result.y[None],
        result.multipliers[None],
        n_steps=n_steps,
    )
    return KKTResult(
        y[0],
        lam[0],
        float(y[0] @ y[0] + problem.offset),
        result.n_starts,
        result.n_converged,
        result.certified,
        float(res[0]),
    )
