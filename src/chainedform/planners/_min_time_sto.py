"""Private: switching-time optimisation of one bang-bang structure (``method="min_time"``).

For a :class:`~._min_time_flow.Switching` (unit bounds), minimise the duration ``T``
over ``theta = (switching times, T)`` subject to the exact end condition
``z(T) = goal`` and the ordering ``0 <= tau_1 <= ... <= T`` of each input's switches:
a smooth problem in a handful of unknowns, solved by SLSQP with the exact Jacobian of
:func:`~._min_time_flow.end_state`. Arcs may shrink to zero length; :func:`simplify`
removes them and :func:`polish` brings the end state to rounding level by minimum-norm
Newton steps on the remaining switching times.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray
from ..model import ChainedForm
from ._min_time_flow import Switching, end_state

__all__ = ["LocalResult", "optimise", "polish", "simplify"]

#: ``theta -> (g, dg / dtheta)`` of extra constraints ``g >= 0``.
Inequality = Callable[[FloatArray], tuple[FloatArray, FloatArray]]

#: Arcs shorter than this fraction of the duration are removed by :func:`simplify`
#: (SLSQP keeps active ordering constraints to rounding level).
EMPTY_ARC = 1e-9


@dataclass(frozen=True)
class LocalResult:
    """A local minimum (or the last iterate) of one structure.

    Attributes
    ----------
    switching : Switching
    theta : ndarray, shape (switching.n_params,)
        Switching times (s) of ``u1``, of ``u2``, then the duration (s).
    residual : float
        ``max abs(z(T) - goal)`` (unit-bound coordinates).
    iterations : int
        SLSQP iterations.
    converged : bool
        Whether SLSQP reported a KKT point.
    """

    switching: Switching
    theta: FloatArray
    residual: float
    iterations: int
    converged: bool

    @property
    def duration(self) -> float:
        """``T`` in s."""
        return float(self.theta[-1])


def optimise(
    model: ChainedForm,
    switching: Switching,
    theta0: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    *,
    max_iter: int,
    inequality: Inequality | None = None,
) -> LocalResult:
    """Minimise ``T`` from ``theta0`` (SLSQP, exact Jacobian).

    ``inequality(theta) -> (g, dg/dtheta)`` adds the constraints ``g >= 0`` (which SLSQP
    meets to its tolerance: the caller checks what it needs exactly).
    """
    from scipy.optimize import minimize  # lazily: a bare ``import chainedform`` stays light

    cache: dict[bytes, tuple[FloatArray, FloatArray | None]] = {}

    def evaluated(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        key = theta.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = end_state(model, switching, theta, start)
        end, jac = cache[key]
        assert jac is not None
        return end, jac

    grad = np.zeros(switching.n_params)
    grad[-1] = 1.0
    order = switching.ordering()
    constraints = [
        {
            "type": "eq",
            "fun": lambda th: evaluated(th)[0] - goal,
            "jac": lambda th: evaluated(th)[1],
        },
        {"type": "ineq", "fun": lambda th: order @ th, "jac": lambda th: order},
    ]
    if inequality is not None:
        constraints.append(
            {
                "type": "ineq",
                "fun": lambda th: inequality(th)[0],
                "jac": lambda th: inequality(th)[1],
            }
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = minimize(
            lambda th: th[-1],
            np.asarray(theta0, dtype=np.float64),
            jac=lambda th: grad,
            method="SLSQP",
            constraints=constraints,
            options={"maxiter": max_iter, "ftol": 1e-13},
        )
    theta = np.asarray(result.x, dtype=np.float64)
    end, _ = end_state(model, switching, theta, start, jacobian=False)
    residual = float(np.max(np.abs(end - goal)))
    ordered = bool(np.all(order @ theta >= -EMPTY_ARC * abs(theta[-1])))
    if not (np.all(np.isfinite(theta)) and ordered):
        residual = float("inf")
    return LocalResult(switching, theta, residual, int(result.nit), bool(result.success))


def _arcs(values: tuple[float, ...], times: FloatArray, T: float) -> list[tuple[float, float]]:
    cuts = np.concatenate([[0.0], np.clip(times, 0.0, T), [T]])
    return [(v, float(d)) for v, d in zip(values, np.diff(cuts), strict=True)]


def _clean(arcs: list[tuple[float, float]], tol: float) -> list[tuple[float, float]]:
    """Drop arcs no longer than ``tol`` and merge neighbours of equal value."""
    out: list[tuple[float, float]] = []
    for value, length in arcs:
        if length <= tol:
            continue
        if out and out[-1][0] == value:
            out[-1] = (value, out[-1][1] + length)
        else:
            out.append((value, length))
    return out or [(arcs[0][0], 0.0)]


def simplify(switching: Switching, theta: FloatArray) -> tuple[Switching, FloatArray]:
    """The same inputs without empty arcs (shorter than ``EMPTY_ARC * T``)."""
    m1, _ = switching.n_switches
    T = float(theta[-1])
    tol = EMPTY_ARC * T
    one = _clean(_arcs(switching.values1, theta[:m1], T), tol)
    two = _clean(_arcs(switching.values2, theta[m1:-1], T), tol)
    times = [np.cumsum([d for _, d in arcs])[:-1] for arcs in (one, two)]
    new = Switching(tuple(v for v, _ in one), tuple(v for v, _ in two))
    return new, np.concatenate([times[0], times[1], [T]])


def polish(
    model: ChainedForm,
    switching: Switching,
    theta: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    *,
    steps: int = 4,
) -> tuple[FloatArray, float]:
    """Minimum-norm Newton steps on ``z(T) = goal``; the best iterate and its residual."""
    best = np.array(theta, dtype=np.float64)
    end, jac = end_state(model, switching, best, start)
    best_residual = float(np.max(np.abs(end - goal)))
    current = best
    order = switching.ordering()
    for _ in range(steps):
        if best_residual == 0.0:
            break
        assert jac is not None
        step = np.linalg.lstsq(jac, goal - end, rcond=None)[0]
        current = current + step
        if np.any(order @ current < 0.0):
            break
        end, jac = end_state(model, switching, current, start)
        residual = float(np.max(np.abs(end - goal)))
        if not residual < best_residual:
            break
        best, best_residual = current, residual
    return best, best_residual
