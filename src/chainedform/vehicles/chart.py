"""The chart of the chained coordinates and the checks that keep trajectories inside it.

Every vehicle here has a chained coordinate ``z[heading_index] = +-tan(th)``
(``xi2`` for all but the car, whose ``xi3`` it is), which exists only for
``abs(th) < pi/2`` and whose inputs grow like ``1 / cos(th)^2`` near the edge. A
trajectory is accepted when its angle stays within a user-set ``max_angle``
(default 80 deg), i.e. ``abs(tan th) <= tan(max_angle)``; for ``heading_index == 1``
that bound is also what planners honouring the bound ``max_abs_xi2`` are given.
:func:`chart_exit` watches any scalar quantity of the chained state the same way
(the car's steering angle, for instance).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, equilibrium_positions, finite_float
from ..errors import ChartError
from ..plans import Plan

__all__ = [
    "DEFAULT_MAX_ANGLE",
    "chart_bound",
    "chart_exit",
    "check_chart",
    "check_pose",
    "component",
]

#: Default largest accepted ``abs(th)``: 80 degrees, in rad.
DEFAULT_MAX_ANGLE = math.radians(80.0)

_SAMPLES_PER_SEGMENT = 257


#: Rounding slack of the chart check: a plan whose planner held ``abs(tan th)`` at the bound
#: ``tan(max_angle)`` touches it up to rounding.
CHART_RTOL = 1e-9


def validate_max_angle(max_angle: Any) -> float:
    """``max_angle`` as a float in ``(0, pi/2)`` rad, or ``ValueError``."""
    value = finite_float(max_angle, "max_angle")
    if not 0.0 < value < 0.5 * math.pi:
        raise ValueError(
            f"max_angle must lie strictly between 0 and pi/2 rad (90 deg), got {value!r} rad "
            f"({math.degrees(value):.4g} deg); it is in radians, e.g. math.radians(80)"
        )
    return value


def chart_bound(max_angle: float = DEFAULT_MAX_ANGLE) -> float:
    """``tan(max_angle)``: the largest accepted ``abs(xi2)``."""
    return math.tan(validate_max_angle(max_angle))


def check_pose(
    pose: ArrayLike, name: str, max_angle: float = DEFAULT_MAX_ANGLE, *, n_state: int = 6
) -> FloatArray:
    """A rest pose inside the chart.

    Parameters
    ----------
    pose : array_like
        For a second-order vehicle (``n_state == 6``) a pose ``(x, y, th)`` or a
        6-state at rest; for a first-order vehicle (every state is a rest state)
        ``(x, y, th)`` or a full state of ``n_state`` numbers, the missing
        components (the car's steering angle) taken as 0.
    name : str
        Argument name used in error messages.
    max_angle : float
        Largest accepted ``abs(th)`` in rad.
    n_state : int
        Length of the vehicle's physical state.

    Returns
    -------
    ndarray, shape (3,) for ``n_state == 6``, else ``(n_state,)``

    Raises
    ------
    ChartError
        If ``abs(th) > max_angle``.
    NotAtRestError
        If a 6-vector has non-zero velocities.
    """
    if n_state == 6:
        p = equilibrium_positions(pose, name)
        if p.shape != (3,):
            raise ValueError(f"{name} must be one pose (x, y, th), got shape {p.shape}")
    else:
        given = as_float_array(pose, name)
        if given.shape not in ((3,), (n_state,)):
            raise ValueError(
                f"{name} must be one pose (x, y, th) or one state of {n_state} numbers, "
                f"got shape {given.shape}"
            )
        p = np.zeros(n_state)
        p[: given.size] = given
    th = float(p[2])
    limit = validate_max_angle(max_angle)
    if abs(th) > limit:
        raise ChartError(
            f"{name}: th = {th:.6g} rad ({math.degrees(th):.4g} deg) exceeds max_angle "
            f"{math.degrees(limit):.4g} deg; the chained form needs abs(th) < 90 deg: rotate the "
            "world frame so headings stay near its x axis, or raise max_angle (below 90 deg)"
        )
    return p


#: A scalar quantity of chained states: ``(..., n_states) -> (...)``.
StateQuantity = Callable[[FloatArray], FloatArray]


def component(index: int) -> StateQuantity:
    """The quantity ``z[..., index]``."""

    def value(z: FloatArray) -> FloatArray:
        return np.asarray(z[..., index])

    return value


def _on_segment(plan: Plan, k: int, tau: ArrayLike, quantity: StateQuantity) -> FloatArray:
    seg = plan.segments[k]
    tau = np.asarray(tau, dtype=np.float64)
    return np.asarray(quantity(seg.flow(plan.boundary_states[k], tau, model=plan.model)))


def chart_exit(
    plan: Plan, bound: float, *, index: int = 1, quantity: StateQuantity | None = None
) -> tuple[float, float, float, float] | None:
    """First time where ``abs(q(z))`` exceeds ``bound``, and the peak of ``abs(q(z))``.

    The quantity ``q`` is ``z[index]`` (default ``xi2``) unless ``quantity`` is given.
    Each segment is sampled at 257 points and its three highest sampled local
    maxima of ``abs(q)`` are refined by bounded scalar minimisation, so
    excursions narrower than the sampling are found too; the first crossing is
    then located by Brent's method.

    Parameters
    ----------
    plan : Plan
        A chained plan (any model).
    bound : float
        Largest accepted ``abs(q)``.
    index : int
        Position of the chained coordinate watched, when ``quantity`` is not given.
    quantity : callable, optional
        ``quantity(z)`` for states ``z`` of shape ``(..., n_states)``, shape ``(...)``.

    Returns
    -------
    None or (t_exit, q_exit, t_peak, q_peak)
        ``None`` when ``abs(q) <= bound`` throughout; otherwise the first
        crossing time (s) and ``q`` there, and the time and value of the largest ``abs(q)``.
    """
    from scipy.optimize import minimize_scalar

    q = component(index) if quantity is None else quantity
    if not plan.segments:
        x2 = float(q(plan.start))
        return None if abs(x2) <= bound else (plan.t0, x2, plan.t0, x2)
    first: tuple[float, float] | None = None
    peak = (-1.0, plan.t0, 0.0)
    for k, seg in enumerate(plan.segments):
        tau = np.linspace(0.0, seg.duration, _SAMPLES_PER_SEGMENT)
        a = np.abs(_on_segment(plan, k, tau, q))
        left = np.concatenate([[-np.inf], a[:-1]])
        right = np.concatenate([a[1:], [-np.inf]])
        is_max = (a >= left) & (a >= right) & ((a > left) | (a > right))
        # Plateaus (the quantity held constant) need no refinement; keep the three highest maxima.
        maxima = np.flatnonzero(is_max)
        candidates = [int(i) for i in maxima[np.argsort(-a[maxima])][:3]]
        refined: list[tuple[float, float]] = []
        for i in candidates:
            lo, hi = tau[max(i - 1, 0)], tau[min(i + 1, tau.size - 1)]
            res = minimize_scalar(
                lambda s, k=k: -abs(float(_on_segment(plan, k, s, q))),
                bounds=(lo, hi),
                method="bounded",
                options={"xatol": 1e-12 * max(seg.duration, 1.0)},
            )
            t_best, v_best = (float(res.x), -float(res.fun)) if -res.fun > a[i] else (tau[i], a[i])
            refined.append((t_best, v_best))
            if v_best > peak[0]:
                peak = (v_best, seg.start + t_best, float(_on_segment(plan, k, t_best, q)))
        if first is None:
            over = [(t, v) for t, v in refined if v > bound]
            over_samples = np.flatnonzero(a > bound)
            if over or over_samples.size:
                t_over = min([t for t, _ in over] + [float(tau[j]) for j in over_samples[:1]])
                first = _first_crossing(plan, k, tau, bound, t_over, q)
    if first is None:
        return None
    return first[0], first[1], peak[1], peak[2]


def _first_crossing(
    plan: Plan, k: int, tau: FloatArray, bound: float, t_over: float, quantity: StateQuantity
) -> tuple[float, float]:
    """Earliest local time before ``t_over`` where ``abs(q)`` reaches ``bound`` (brentq)."""
    from scipy.optimize import brentq

    seg = plan.segments[k]
    grid = np.append(tau[tau < t_over], t_over)
    a = np.abs(_on_segment(plan, k, grid, quantity))
    idx = int(np.flatnonzero(a > bound)[0])
    if idx == 0:
        t_cross = 0.0
    else:
        t_cross = float(
            brentq(
                lambda s: abs(float(_on_segment(plan, k, s, quantity))) - bound,
                grid[idx - 1],
                grid[idx],
                xtol=1e-14 * max(seg.duration, 1.0),
            )
        )
    return seg.start + t_cross, float(_on_segment(plan, k, t_cross, quantity))


def check_chart(
    plan: Plan, max_angle: float = DEFAULT_MAX_ANGLE, *, sign: float = 1.0, index: int = 1
) -> None:
    """Raise ``ChartError`` if the plan's angle ``th = sign * atan(z[index])`` passes ``max_angle``.

    Parameters
    ----------
    plan : Plan
        A chained plan.
    max_angle : float
        Largest accepted ``abs(th)`` in rad, in ``(0, pi/2)``.
    sign : float
        ``+1`` when ``xi2 = tan th`` (hovercraft, PPR), ``-1`` when ``xi2 = -tan th`` (PVTOL);
        only used to report the physical angle.
    index : int
        Position of ``sign * tan(th)`` in the chained state (the vehicle's ``heading_index``).

    Raises
    ------
    ChartError
        Naming the first time the angle passes ``max_angle`` and the largest angle reached.
    """
    limit = validate_max_angle(max_angle)
    found = chart_exit(plan, math.tan(limit) * (1.0 + CHART_RTOL), index=index)
    if found is None:
        return
    t_exit, x_exit, t_peak, x_peak = found
    deg_exit = math.degrees(sign * math.atan(x_exit))
    deg_peak = math.degrees(sign * math.atan(x_peak))
    if index == 1:  # xi2 = +-tan(th): the planners' level and bound act on the heading
        hint = "use a smaller switch_value (1 is 45 deg), a planner option max_abs_xi2, or"
    else:
        hint = "plan a motion that turns less, or use"
    raise ChartError(
        f"the trajectory leaves the chart at t = {t_exit:.6g} s, where th = {deg_exit:.4g} deg "
        f"passes max_angle = {math.degrees(limit):.4g} deg (it reaches {deg_peak:.4g} deg at "
        f"t = {t_peak:.6g} s); {hint} a larger max_angle (below 90 deg)"
    )
