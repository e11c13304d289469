"""Private: the CasADi multiple-shooting transcription behind ``method="ocp"``.

Decision vector ``w = (X_0, ..., X_N, U_0, ..., U_{N-1}[, T])`` with states
``X_k`` of shape ``(n_states,)`` at the grid times ``t_k = k T / N`` and inputs
``U_k`` of shape ``(2,)`` held constant on ``[t_k, t_{k+1})``. The defects
``F(X_k, U_k, h) - X_{k+1}`` vanish, where ``F`` is the *exact* flow of the model
under constant inputs (:func:`._ocp_flow.constant_input_flow`, a polynomial in ``h``
of degree ``(n - 1) k``; for the paper's system it is the degree-4 polynomial that
one classical RK4 step also reproduces): the transcription has no discretisation
error on any model, and the returned piecewise-constant plan satisfies the end
conditions to the NLP's constraint tolerance.

Start and goal are imposed as equal lower and upper bounds on ``X_0`` and
``X_N``; input bounds are bounds on ``U``. The solver objects are cached per
``(model, n_intervals, objective, solver options)``: start, goal, duration and bounds
enter through parameters and bounds, so repeated solves reuse one build.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..model import ChainedForm
from ._ocp_flow import constant_input_flow

__all__ = ["NLPSolution", "build_solver", "import_casadi", "solve_nlp"]

N_INPUTS = 2


def import_casadi() -> Any:
    """Import CasADi or raise an ``ImportError`` naming the extra to install."""
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - casadi is a dev dependency
        raise ImportError(
            "method 'ocp' needs CasADi; install it with: pip install 'chainedform[ocp]'"
        ) from exc
    return casadi


def _step(ca: Any, model: ChainedForm) -> Any:
    """``F(x, u, h) -> x_next``: the exact flow of ``model`` under constant inputs."""
    x = ca.SX.sym("x", model.n_states)
    u = ca.SX.sym("u", N_INPUTS)
    h = ca.SX.sym("h")
    z = [x[i] for i in range(model.n_states)]
    x_next = ca.vertcat(*constant_input_flow(model, z, u[0], u[1], h))
    return ca.Function("flow", [x, u, h], [x_next])


@functools.lru_cache(maxsize=16)
def build_solver(model: ChainedForm, n_intervals: int, objective: str, options_json: str) -> Any:
    """The cached IPOPT ``nlpsol`` for ``model``, ``n_intervals`` and ``objective``.

    For ``"energy"`` the parameter is the duration ``T``; for ``"time"`` the
    last decision variable is ``T`` and there is no parameter.
    """
    ca = import_casadi()
    n = n_intervals
    step = _step(ca, model).map(n)
    X = ca.SX.sym("X", model.n_states, n + 1)
    U = ca.SX.sym("U", N_INPUTS, n)
    if objective == "energy":
        T = ca.SX.sym("T")
        w = ca.vertcat(ca.vec(X), ca.vec(U))
        p = T
        cost = (T / n) * ca.sumsqr(U)
    else:
        T = ca.SX.sym("T")
        w = ca.vertcat(ca.vec(X), ca.vec(U), T)
        p = ca.SX.sym("p", 0)
        cost = T
    h = T / n
    defects = step(X[:, :-1], U, ca.repmat(h, 1, n)) - X[:, 1:]
    nlp = {"x": w, "p": p, "f": cost, "g": ca.vec(defects)}
    opts = {"ipopt": json.loads(options_json), "print_time": False, "error_on_fail": False}
    name = f"ocp_{objective}_{n}_k{model.order}_n{model.length}"
    return ca.nlpsol(name, "ipopt", nlp, opts)


@dataclass(frozen=True)
class NLPSolution:
    """Solution of one transcribed problem.

    Attributes
    ----------
    states : ndarray, shape (N + 1, n_states)
        States at the grid times.
    inputs : ndarray, shape (N, 2)
        Input held on each interval.
    duration : float
        Total duration in s.
    status : str
        IPOPT's return status.
    success : bool
        Whether IPOPT reports convergence.
    iterations : int
        IPOPT iterations.
    """

    states: FloatArray
    inputs: FloatArray
    duration: float
    status: str
    success: bool
    iterations: int


def solve_nlp(
    *,
    model: ChainedForm,
    start: FloatArray,
    goal: FloatArray,
    n_intervals: int,
    objective: str,
    duration: float,
    input_bounds: tuple[float, float],
    duration_bounds: tuple[float, float],
    guess_states: FloatArray,
    guess_inputs: FloatArray,
    ipopt_options: dict[str, Any],
) -> NLPSolution:
    """Solve one problem; ``duration`` is fixed (energy) or the initial guess (time)."""
    n = n_intervals
    solver = build_solver(model, n, objective, json.dumps(ipopt_options, sort_keys=True))
    n_states = model.n_states
    inf = np.inf
    lbx_x = np.full((n + 1, n_states), -inf)
    ubx_x = np.full((n + 1, n_states), inf)
    lbx_x[0] = ubx_x[0] = start
    lbx_x[-1] = ubx_x[-1] = goal
    u1, u2 = input_bounds
    lbx_u = np.tile([-u1, -u2], (n, 1))
    ubx_u = np.tile([u1, u2], (n, 1))
    # CasADi's vec() is column-major: X (n_states, N+1) -> X_0, X_1, ... in turn.
    parts_lb = [lbx_x.reshape(-1), lbx_u.reshape(-1)]
    parts_ub = [ubx_x.reshape(-1), ubx_u.reshape(-1)]
    x0 = [guess_states.reshape(-1), guess_inputs.reshape(-1)]
    if objective == "time":
        parts_lb.append(np.array([duration_bounds[0]]))
        parts_ub.append(np.array([duration_bounds[1]]))
        x0.append(np.array([duration]))
        p: Any = np.zeros(0)
    else:
        p = np.array([duration])
    n_g = n_states * n
    result = solver(
        x0=np.concatenate(x0),
        lbx=np.concatenate(parts_lb),
        ubx=np.concatenate(parts_ub),
        lbg=np.zeros(n_g),
        ubg=np.zeros(n_g),
        p=p,
    )
    stats = solver.stats()
    w = np.asarray(result["x"], dtype=np.float64).reshape(-1)
    n_x = n_states * (n + 1)
    states = w[:n_x].reshape(n + 1, n_states)
    inputs = w[n_x : n_x + N_INPUTS * n].reshape(n, N_INPUTS)
    T = float(w[-1]) if objective == "time" else float(duration)
    return NLPSolution(
        states=states,
        inputs=inputs,
        duration=T,
        status=str(stats.get("return_status", "unknown")),
        success=bool(stats.get("success", False)),
        iterations=int(stats.get("iter_count", -1)),
    )
