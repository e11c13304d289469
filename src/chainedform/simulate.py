"""Independent numerical check: integrate the model under a plan's input law.

The integrator never sees a plan's closed-form flow, only its inputs
``plan.inputs(t)`` and the model's right-hand side. Because inputs jump at
switching times, the integration is restarted at every breakpoint.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray, as_float_array, positive_float
from .errors import SolverError
from .model import SECOND_ORDER, ChainedForm
from .plans import Plan

__all__ = ["SimulationResult", "simulate"]

InputFunction = Callable[[float], ArrayLike]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Output times in s.
    states : ndarray, shape (m, n_states)
        Integrated states.
    inputs : ndarray, shape (m, 2)
        Inputs applied at ``t`` (right-continuous).
    max_deviation : float or None
        For a plan, ``max abs(states - plan.states(t))`` over all times and
        components; ``None`` for an input function.
    final_error : float or None
        For a plan with a goal in its metadata, ``max abs(states[-1] - goal)``.
    n_rhs : int
        Right-hand-side evaluations used.
    """

    t: FloatArray
    states: FloatArray
    inputs: FloatArray
    max_deviation: float | None
    final_error: float | None
    n_rhs: int

    @property
    def final_state(self) -> FloatArray:
        """Integrated state at the last output time, shape ``(n_states,)``."""
        return self.states[-1]


def _internal_discontinuities(plan: Plan) -> list[float]:
    """Times inside segments where an input jumps (e.g. the middle of a bang-bang phase)."""
    return [seg.start + float(tau) for seg in plan.segments for tau in seg.input_discontinuities()]


def simulate(
    source: Plan | InputFunction,
    z0: ArrayLike | None = None,
    t_eval: ArrayLike | None = None,
    *,
    t_span: tuple[float, float] | None = None,
    breakpoints: Sequence[float] | None = None,
    model: ChainedForm | None = None,
    solver: str = "DOP853",
    rtol: float = 1e-11,
    atol: float = 1e-12,
    max_step: float = np.inf,
) -> SimulationResult:
    """Integrate the model with ``solve_ivp``, restarting at every switching time.

    Parameters
    ----------
    source : Plan or callable
        A plan (its input law is used, never its closed-form flow), or
        ``u(t) -> (2,)`` giving the inputs at time ``t``.
    z0 : array_like, shape (n_states,), optional
        Initial state; defaults to ``plan.start`` for a plan (required otherwise).
    t_eval : array_like, shape (m,), optional
        Output times; defaults to the plan's grid with every breakpoint.
    t_span : (float, float), optional
        Integration interval for an input function (defaults to the plan's).
    breakpoints : sequence of float, optional
        Times where an input function jumps; the integration restarts there.
    model : ChainedForm, optional
        The model to integrate: by default a plan's own ``plan.model``, and the
        paper's second-order chain for an input function. A plan must be
        simulated on its own model.
    solver : str
        A ``solve_ivp`` method; the default ``"DOP853"`` suits these smooth pieces.
    rtol, atol : float
        Integrator tolerances.
    max_step : float
        Largest integrator step in s.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SolverError
        If ``solve_ivp`` fails on any piece.
    ValueError, TypeError
        For bad arguments (non-finite, wrong shapes, missing ``z0`` or ``t_span``).
    """
    from scipy.integrate import solve_ivp

    rtol = positive_float(rtol, "rtol")
    atol = positive_float(atol, "atol")
    if isinstance(source, Plan):
        plan: Plan | None = source
        input_fn: InputFunction = lambda t: source.inputs(t)  # noqa: E731
        lo, hi = (source.t0, source.t_end) if t_span is None else t_span
        cuts = [*source.breakpoints, *_internal_discontinuities(source)]
        x0 = source.start if z0 is None else as_float_array(z0, "z0")
        default_eval = source.time_grid()
    elif callable(source):
        plan = None
        input_fn = source
        if z0 is None or t_span is None:
            raise ValueError("simulating an input function needs z0 and t_span=(t0, t1)")
        lo, hi = t_span
        cuts = [lo, hi]
        x0 = as_float_array(z0, "z0")
        default_eval = np.linspace(lo, hi, 501)
    else:
        raise TypeError(f"source must be a Plan or a callable u(t), got {type(source).__name__}")
    if plan is not None:
        if model is not None and model != plan.model:
            raise ValueError(f"the plan drives {plan.model}; it cannot be simulated on {model}")
        model = plan.model
    elif model is None:
        model = SECOND_ORDER
    lo, hi = float(lo), float(hi)
    if not hi > lo:
        raise ValueError(f"t_span must have t1 > t0, got ({lo}, {hi})")
    if x0.shape != (model.n_states,):
        raise ValueError(f"z0 must have shape ({model.n_states},), got {x0.shape}")
    if breakpoints is not None:
        cuts.extend(float(b) for b in breakpoints)
    edges = np.unique(np.clip(np.array([lo, hi, *cuts]), lo, hi))
    times = default_eval if t_eval is None else as_float_array(t_eval, "t_eval").reshape(-1)
    if times.size == 0 or times.min() < lo or times.max() > hi:
        raise ValueError(f"t_eval must be non-empty and within [{lo}, {hi}]")
    times = np.sort(times)

    states = np.empty((times.size, model.n_states))
    state = np.array(x0, dtype=np.float64)
    n_rhs = 0
    for a, b in itertools.pairwise(edges):
        mid = 0.5 * (a + b)

        def rhs(
            t: float, z: np.ndarray, _mid: float = mid, _a: float = a, _b: float = b
        ) -> FloatArray:
            # Evaluate the input inside the open piece so a jump at its ends is never seen.
            tc = min(max(t, _a), _b)
            if tc in (_a, _b):
                tc = _a + (_b - _a) * (1e-12 if tc == _a else 1.0 - 1e-12)
            u = np.asarray(input_fn(tc), dtype=np.float64).reshape(2)
            return model.rhs(z, u)

        inside = (times >= a) & ((times < b) | ((b == edges[-1]) & (times <= b)))
        piece_eval = np.union1d(times[inside], [b])
        sol = solve_ivp(
            rhs,
            (a, b),
            state,
            method=solver,
            rtol=rtol,
            atol=atol,
            t_eval=piece_eval,
            max_step=max_step,
        )
        if not sol.success:
            raise SolverError(f"solve_ivp ({solver}) failed on [{a:g}, {b:g}] s: {sol.message}")
        n_rhs += int(sol.nfev)
        states[inside] = sol.y.T[: int(np.count_nonzero(inside))]
        state = sol.y[:, -1]
    inputs = np.array([np.asarray(input_fn(t), dtype=np.float64).reshape(2) for t in times])
    deviation = final_error = None
    if plan is not None:
        deviation = float(np.max(np.abs(states - plan.states(times))))
        goal = (plan.meta or {}).get("goal")
        if goal is not None and times[-1] == plan.t_end:
            final_error = float(np.max(np.abs(states[-1] - np.asarray(goal, dtype=np.float64))))
    return SimulationResult(times, states, inputs, deviation, final_error, n_rhs)
