"""Independent check: integrate a vehicle's own physical dynamics under the planned inputs.

The integrator sees only ``vehicle.dynamics(q, f)`` (for the PPR arm the full
Lagrangian model, solving ``M(q) q'' = F - c(q, q')`` at every call) and the
open-loop physical inputs ``f(t)``, which come from the plan's exact chained
states and inputs through the vehicle's input map. ``solve_ivp`` is restarted
at every breakpoint of the plan (and at jumps inside segments), so no input
discontinuity is ever stepped across.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, positive_float
from ..errors import SolverError
from .trajectory import VehicleTrajectory

__all__ = ["VehicleSimulation", "simulate_vehicle"]


@dataclass(frozen=True, eq=False)
class VehicleSimulation:
    """Result of :func:`simulate_vehicle`.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Output times in s.
    states : ndarray, shape (m, n)
        Integrated physical states.
    inputs : ndarray, shape (m, 2)
        Physical inputs applied at ``t`` (right-continuous).
    max_deviation : float
        ``max abs(states - trajectory.states(t))`` over times and components.
    final_error : float
        ``max abs(states[-1] - goal state)`` over all ``n`` components.
    position_error : float
        Euclidean distance in m between the final and the goal ``(x, y)``.
    angle_error : float
        ``abs`` of the final angle error in rad.
    velocity_error : float
        Largest ``abs`` final velocity component (the goal is at rest); 0 for a
        first-order vehicle, whose state holds no velocities.
    n_rhs : int
        Right-hand-side evaluations.
    """

    t: FloatArray
    states: FloatArray
    inputs: FloatArray
    max_deviation: float
    final_error: float
    position_error: float
    angle_error: float
    velocity_error: float
    n_rhs: int

    @property
    def final_state(self) -> FloatArray:
        """Integrated state at the last time, shape ``(n,)``."""
        return self.states[-1]


def _pieces(traj: VehicleTrajectory) -> list[tuple[int, float, float]]:
    """``(segment index, t_a, t_b)`` of intervals free of input jumps."""
    out: list[tuple[int, float, float]] = []
    for k, seg in enumerate(traj.plan.segments):
        local = getattr(seg, "input_discontinuities", None)
        cuts = [0.0, *(float(c) for c in (local() if callable(local) else ())), seg.duration]
        cuts = sorted({min(max(c, 0.0), seg.duration) for c in cuts})
        for a, b in itertools.pairwise(cuts):
            if b > a:
                out.append((k, seg.start + a, seg.start + b))
    return out


def simulate_vehicle(
    trajectory: VehicleTrajectory,
    *,
    t_eval: ArrayLike | None = None,
    solver: str = "DOP853",
    rtol: float = 1e-12,
    atol: float = 1e-13,
) -> VehicleSimulation:
    """Integrate the vehicle's physical dynamics open loop under the planned inputs.

    Parameters
    ----------
    trajectory : VehicleTrajectory
    t_eval : array_like, shape (m,), optional
        Output times in s; by default about 501 times including every breakpoint.
    solver : str
        A ``solve_ivp`` method (``"DOP853"`` suits the smooth pieces).
    rtol, atol : float
        Integrator tolerances. The defaults are tighter than
        :func:`chainedform.simulate`'s because the physical models amplify
        integration error: the PPR arm's passive link is an inverted pendulum
        in the accelerated frame while it is pushed along its axis (growth rate
        ``sqrt(abs(x'') / K)``), so an error of ``1e-11`` can reach ``1e-7``
        at the end of a 6 s plan (measured; ``4e-9`` with these defaults).

    Returns
    -------
    VehicleSimulation

    Raises
    ------
    SolverError
        If ``solve_ivp`` fails on a piece.
    """
    from scipy.integrate import solve_ivp

    if not isinstance(trajectory, VehicleTrajectory):
        raise TypeError(f"trajectory must be a VehicleTrajectory, got {type(trajectory).__name__}")
    rtol = positive_float(rtol, "rtol")
    atol = positive_float(atol, "atol")
    vehicle, plan = trajectory.vehicle, trajectory.plan
    lo, hi = plan.t0, plan.t_end
    times = plan.time_grid() if t_eval is None else as_float_array(t_eval, "t_eval").ravel()
    if times.size == 0 or times.min() < lo or times.max() > hi:
        raise ValueError(f"t_eval must be non-empty and within the trajectory's [{lo}, {hi}] s")
    times = np.sort(times)
    state = vehicle.from_chained(plan.start)
    states = np.empty((times.size, state.shape[-1]))
    states[:] = state
    n_rhs = 0
    pieces = _pieces(trajectory)
    for n_piece, (k, a, b) in enumerate(pieces):
        seg = plan.segments[k]
        z_k = plan.boundary_states[k]

        def rhs(
            t: float,
            q: FloatArray,
            _seg: Any = seg,
            _z: FloatArray = z_k,
            _a: float = a,
            _b: float = b,
        ) -> FloatArray:
            # Inputs from inside the open piece, so a jump at its ends is never seen.
            tc = min(max(t, _a), _b)
            if tc in (_a, _b):
                tc = _a + (_b - _a) * (1e-12 if tc == _a else 1.0 - 1e-12)
            tau = np.array([tc - _seg.start])
            z = _seg.flow(_z, tau, model=plan.model)[0]
            f = vehicle.inputs_from_chained(z, _seg.inputs(tau)[0])
            return vehicle.dynamics(q, f)

        last = n_piece == len(pieces) - 1
        inside = (times >= a) & ((times < b) | (last & (times <= b)))
        piece_eval = np.union1d(times[inside], [b])
        sol = solve_ivp(rhs, (a, b), state, method=solver, rtol=rtol, atol=atol, t_eval=piece_eval)
        if not sol.success:
            raise SolverError(f"solve_ivp ({solver}) failed on [{a:g}, {b:g}] s: {sol.message}")
        n_rhs += int(sol.nfev)
        states[inside] = sol.y.T[: int(np.count_nonzero(inside))]
        state = sol.y[:, -1]
    exact = trajectory.states(times)
    goal = trajectory.goal_state
    end = states[-1] if times[-1] == hi else state
    velocities = end[3:] if vehicle.model.order >= 2 else end[:0]
    return VehicleSimulation(
        t=times,
        states=states,
        inputs=trajectory.inputs(times),
        max_deviation=float(np.max(np.abs(states - exact))),
        final_error=float(np.max(np.abs(end - goal))),
        position_error=float(np.hypot(*(end[:2] - goal[:2]))),
        angle_error=float(abs(end[2] - goal[2])),
        velocity_error=float(np.max(np.abs(velocities), initial=0.0)),
        n_rhs=n_rhs,
    )
