"""Linearisation along plans: exact chained Jacobians, vehicle Jacobians, the fast reference."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import chainedform as cf
from chainedform.tracking import (
    Reference,
    chained_jacobians,
    finite_difference_jacobians,
    plan_jacobians,
    vehicle_jacobians,
)
from chainedform.vehicles import Hovercraft, plan_vehicle

# Central differences with step h = 6e-6 err by O(h^2 f''') + O(eps / h), about 1e-10 on
# these O(1) states; 1e-6 is the agreement asked of the exact Jacobians.
FD_TOL = 1e-6


@given(
    order=st.integers(1, 3),
    length=st.integers(3, 6),
    seed=st.integers(0, 2**32 - 1),
)
def test_chained_jacobians_match_central_differences(order, length, seed):
    model = cf.ChainedForm(order=order, length=length)
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(5, model.n_states))
    u = rng.normal(size=(5, 2))
    a, b = chained_jacobians(model, z, u)
    a_fd, b_fd = finite_difference_jacobians(model.rhs, z, u)
    assert a.shape == (5, model.n_states, model.n_states)
    assert b.shape == (5, model.n_states, 2)
    np.testing.assert_allclose(a, a_fd, atol=FD_TOL)
    np.testing.assert_allclose(b, b_fd, atol=FD_TOL)


def test_the_rhs_is_bilinear_so_the_linearisation_is_exact_in_each_argument():
    # f(z + dz, u) = f(z, u) + A dz exactly (f is linear in z for fixed u), likewise in u.
    model = cf.ChainedForm(order=2, length=4)
    rng = np.random.default_rng(3)
    z, u = rng.normal(size=model.n_states), rng.normal(size=2)
    dz, du = rng.normal(size=model.n_states), rng.normal(size=2)
    a, b = chained_jacobians(model, z, u)
    np.testing.assert_allclose(model.rhs(z + dz, u), model.rhs(z, u) + a @ dz, atol=1e-13)
    np.testing.assert_allclose(model.rhs(z, u + du), model.rhs(z, u) + b @ du, atol=1e-13)


def test_plan_jacobians_are_taken_at_the_plans_exact_state_and_input():
    plan = cf.plan([1.0, 0.3, -0.5], [0, 0, 0], switch_value=0.5, phase_duration=0.5)
    t = np.linspace(0.0, plan.duration, 37)
    a, b = plan_jacobians(plan, t)
    a2, b2 = chained_jacobians(plan.model, plan.states(t), plan.inputs(t))
    assert a.shape == (37, 6, 6)
    np.testing.assert_array_equal(a, a2)
    np.testing.assert_allclose(b, b2, atol=1e-15)


def test_hovercraft_jacobians_match_the_analytic_ones():
    v = Hovercraft(mass=2.0, inertia=0.5)
    q = np.array([0.3, -0.2, 0.4, 0.1, 0.2, -0.3])
    f = np.array([1.5, 0.2])
    a, b = vehicle_jacobians(v, q, f)
    th, force = q[2], f[0]
    a_exact = np.zeros((6, 6))
    a_exact[:3, 3:] = np.eye(3)
    a_exact[3, 2] = -force * np.sin(th) / v.mass
    a_exact[4, 2] = force * np.cos(th) / v.mass
    b_exact = np.zeros((6, 2))
    b_exact[3, 0] = np.cos(th) / v.mass
    b_exact[4, 0] = np.sin(th) / v.mass
    b_exact[5, 1] = 1.0 / v.inertia
    np.testing.assert_allclose(a, a_exact, atol=FD_TOL)
    np.testing.assert_allclose(b, b_exact, atol=FD_TOL)


def test_ppr_jacobians_predict_the_first_order_change_of_its_lagrangian_model():
    # The arm's q'' = M(q)^-1 ((F1, F2, 0) - c(q, q')) has no simple closed-form Jacobian;
    # a step of 1e-7 changes q' by A dq up to O(1e-14) (second order) plus the FD error.
    traj = plan_vehicle("ppr", (-0.3, 0.1, 0.2), (0, 0, 0), phase_duration=0.5)
    t = 0.8
    q, f = traj.states(t), traj.inputs(t)
    vehicle = traj.vehicle
    dq = 1e-7 * np.array([1.0, -2.0, 0.5, 0.3, 0.1, -0.4])
    a, _ = vehicle_jacobians(vehicle, q, f)
    q_next = vehicle.dynamics(q + dq, f)
    np.testing.assert_allclose(q_next, vehicle.dynamics(q, f) + a @ dq, atol=1e-12)


def test_reference_evaluates_the_plan_exactly_and_fast_path_agrees():
    traj = plan_vehicle("hovercraft", (-0.3, 0.1, 0.0), (0, 0, 0), phase_duration=0.5)
    ref = Reference.of(traj)
    t = np.linspace(0.0, traj.duration, 101)
    z, u = ref.chained(t)
    np.testing.assert_array_equal(z, traj.plan.states(t))
    np.testing.assert_array_equal(u, traj.plan.inputs(t))
    for k in (3, 40, 77):
        zk, uk = ref.chained(float(t[k]))
        np.testing.assert_allclose(zk, z[k], atol=1e-15)
        np.testing.assert_allclose(uk, u[k], atol=1e-15)
    q, f = ref.physical(t)
    np.testing.assert_allclose(q, traj.states(t), atol=1e-15)
    np.testing.assert_allclose(f, traj.inputs(t), atol=1e-12)


def test_reference_on_a_later_clock_and_on_a_given_piece():
    plan = cf.plan([1.0, 0.2, 0.3, 0.1, 0.0, 0.2], np.zeros(6), method="min_energy",
                   total_duration=2.0)  # fmt: skip
    ref = Reference(plan, 5.0)
    assert (ref.t0, ref.t_end) == (5.0, 7.0)
    z, _ = ref.chained(np.array([5.5, 6.5]))
    np.testing.assert_allclose(z, plan.states(np.array([0.5, 1.5])), atol=1e-14)
    switching = Reference.of(plan_vehicle("hovercraft", (-0.3, 0.1, 0), (0, 0, 0),
                                          phase_duration=0.5))  # fmt: skip
    cut = float(switching.cuts[1])
    left, _ = switching.at(cut, piece=0)  # the left limit at the cut: the same state
    right, _ = switching.at(cut, piece=1)
    np.testing.assert_allclose(left, right, atol=1e-14)
    with pytest.raises(ValueError, match="t must lie"):
        ref.chained(np.array([4.0]))


def test_jacobian_bad_input_names_the_argument():
    model = cf.ChainedForm(order=2, length=3)
    with pytest.raises(ValueError, match="z must have shape"):
        chained_jacobians(model, np.zeros(5), np.zeros(2))
    with pytest.raises(ValueError, match="u must have shape"):
        chained_jacobians(model, np.zeros(6), np.zeros(3))
    with pytest.raises(TypeError, match="model must be a ChainedForm"):
        chained_jacobians("paper", np.zeros(6), np.zeros(2))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="step must be positive"):
        finite_difference_jacobians(model.rhs, np.zeros(6), np.zeros(2), step=0.0)
    with pytest.raises(ValueError, match="coordinates='physical' needs a vehicle"):
        plan_jacobians(cf.plan([1, 0, 0], [0, 0, 0]), [0.5], coordinates="physical")
