"""TV-LQR: weight validation, the Riccati solution against the algebraic one, failures."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

import chainedform as cf
from chainedform.errors import SolverError
from chainedform.tracking import TVLQR, Reference, chained_jacobians, tvlqr_gains
from chainedform.tracking.lqr import check_weight


def _cruise(duration: float) -> cf.Plan:
    """u1 = 1, u2 = 0 from rest at xi2 = 0: A and B are constant along the plan (LTI)."""
    seg = cf.PolynomialSegment(0.0, duration, np.array([1.0]), np.array([0.0]))
    return cf.Plan(np.zeros(6), [seg])


def test_long_horizon_riccati_solution_is_the_algebraic_one():
    # Along a 30 s cruise the finite-horizon P(0) has converged to the stabilising CARE
    # solution (closed-loop poles near -1 to -3 rad/s: e^-30 is far below the tolerance).
    plan = _cruise(30.0)
    q, r = np.diag([10.0, 10.0, 10.0, 1.0, 1.0, 1.0]), np.diag([1.0, 2.0])
    gains = tvlqr_gains(plan, Q=q, R=r, rtol=1e-9, atol=1e-11)
    a, b = chained_jacobians(plan.model, plan.states(0.0), plan.inputs(0.0))
    care = solve_continuous_are(a, b, q, r)
    p0 = gains.riccati(0.0)
    np.testing.assert_allclose(p0, care, rtol=1e-6, atol=1e-6 * np.abs(care).max())
    np.testing.assert_allclose(gains.gain(0.0), np.linalg.solve(r, b.T @ care), rtol=1e-5,
                               atol=1e-6)  # fmt: skip
    # The terminal condition holds at the end, within the series' fit tolerance
    # (10 rtol relative to max abs(P), about 1e-8 * 40 here).
    np.testing.assert_allclose(gains.riccati(30.0), q, atol=1e-6)


def test_riccati_table_matches_a_tight_independent_integration():
    from scipy.integrate import solve_ivp

    plan = cf.plan([1.0, 0.3, -0.5], [0, 0, 0], switch_value=0.5, phase_duration=0.5)
    gains = tvlqr_gains(plan, Q=100.0, R=1.0)
    ref = Reference.of(plan)
    n = 6

    def rhs(t, p):
        z, u = ref.chained(float(t))
        a, b = chained_jacobians(plan.model, z, u)
        pm = p.reshape(n, n)
        return -(a.T @ pm + pm @ a - pm @ b @ b.T @ pm + 100.0 * np.eye(n)).ravel()

    # Backwards over the pieces with a tight tolerance, restarted at the switches.
    p_end = 100.0 * np.eye(n)
    cuts = ref.cuts
    for k in range(ref.n_pieces - 1, -1, -1):
        sol = solve_ivp(rhs, (cuts[k + 1], cuts[k]), p_end.ravel(), rtol=1e-11, atol=1e-9,
                        method="DOP853", dense_output=True)  # fmt: skip
        for t in np.linspace(cuts[k], cuts[k + 1], 5)[1:-1]:
            exact = sol.sol(t).reshape(n, n)
            # 1e-5 relative: the default Riccati tolerance (rtol 1e-5 and the fit within 10x).
            np.testing.assert_allclose(gains.riccati(float(t)), exact, rtol=0,
                                       atol=1e-4 * np.abs(exact).max())  # fmt: skip
        p_end = sol.y[:, -1].reshape(n, n)


def test_gains_are_vectorised_and_symmetric():
    plan = cf.plan([1.0, 0.3, -0.5], [0, 0, 0], switch_value=0.5, phase_duration=0.5)
    gains = tvlqr_gains(plan)
    t = np.linspace(0.0, plan.duration, 9)
    p = gains.riccati(t)
    k = gains.gain(t)
    assert p.shape == (9, 6, 6) and k.shape == (9, 2, 6)
    np.testing.assert_allclose(p, np.swapaxes(p, -1, -2), atol=1e-12)
    for i in (0, 4, 8):
        np.testing.assert_allclose(k[i], gains.gain(float(t[i])), rtol=1e-12, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(p) > 0.0)  # Q > 0, so P > 0 all along


@pytest.mark.parametrize(
    ("value", "name", "definite", "message"),
    [
        (np.array([[1.0, 2.0], [0.0, 1.0]]), "Q", False, "Q must be symmetric"),
        (np.diag([1.0, -1.0]), "Q", False, "Q must be positive semidefinite"),
        (-1.0, "Q", False, "Q must be positive semidefinite"),
        (0.0, "R", True, "R must be positive definite"),
        (np.diag([1.0, 0.0]), "R", True, "R must be positive definite"),
        ([1.0, 0.0], "R", True, "R must be positive definite"),
        (np.ones((2, 3)), "R", True, "R must be a number, a diagonal"),
        (np.zeros((2, 2, 2)), "Qf", False, "Qf must be a number, a diagonal"),
        ([1.0, np.nan], "Q", False, "Q must contain only finite numbers"),
    ],
)
def test_bad_weights_name_the_argument(value, name, definite, message):
    with pytest.raises(ValueError, match=message):
        check_weight(value, name, definite=definite)


def test_weight_shapes_are_checked_against_the_system():
    plan = cf.plan([1.0, 0.3, -0.5], [0, 0, 0])
    with pytest.raises(ValueError, match="Q has shape"):
        tvlqr_gains(plan, Q=np.eye(5))
    with pytest.raises(ValueError, match="R has 3 diagonal entries"):
        tvlqr_gains(plan, R=[1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="Qf has 4 diagonal entries"):
        tvlqr_gains(plan, Qf=[1.0] * 4)
    with pytest.raises(ValueError, match="R must be positive definite"):
        TVLQR(R=np.diag([1.0, -1.0]))
    with pytest.raises(ValueError, match="coordinates must be"):
        TVLQR(coordinates="polar")
    with pytest.raises(ValueError, match="method must be one of"):
        TVLQR(method="Euler")


def test_a_riccati_solve_that_fails_raises_solver_error():
    # Inputs of 1e200 put 1e200 into A: P' overflows and the integrator cannot step.
    seg = cf.PolynomialSegment(0.0, 1.0, np.array([1e200]), np.array([0.0]))
    plan = cf.Plan(np.zeros(6), [seg])
    with pytest.raises(SolverError, match="Riccati"):
        tvlqr_gains(plan, Q=1.0, R=1.0)
