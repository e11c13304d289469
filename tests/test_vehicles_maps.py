"""Vehicle maps: round trips, the chained dynamics reproduced, the Lagrangian model, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chainedform import SECOND_ORDER
from chainedform.errors import ChartError
from chainedform.vehicles import PVTOL, Hovercraft, PPRArm, get_vehicle

VEHICLES = [
    Hovercraft(),
    PPRArm(),
    PVTOL(),
    Hovercraft(3.0, 0.2),
    PPRArm(1.0, 0.7, 2.0, 0.01, -0.3),
]
IDS = ["hovercraft", "ppr", "pvtol", "hovercraft-2", "ppr-negative-d"]
# |th| up to 1.4 rad (80 deg): 1/cos^2 is about 35 there, so maps amplify rounding by < 100.
MAX_TH = 1.4
# Round-trip tolerance (absolute), the bound; measured worst case over 200 seeds is
# 2e-13 (rounding of O(10) numbers through tan/atan/cos with gains 1/cos^2 <= 35).
RT_TOL = 1e-10


def _random_states(seed: int, n: int = 64) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2.0, 2.0, (n, 6))
    q[:, 2] = rng.uniform(-MAX_TH, MAX_TH, n)
    f = rng.uniform(-5.0, 5.0, (n, 2))
    return q, f


def _scale(*arrays: np.ndarray) -> float:
    return max(1.0, *(float(np.max(np.abs(a))) for a in arrays))


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
@settings(max_examples=15)
@given(seed=st.integers(0, 2**32 - 1))
def test_state_and_input_round_trips(vehicle, seed):
    q, f = _random_states(seed)
    z = vehicle.to_chained(q)
    assert np.max(np.abs(vehicle.from_chained(z) - q)) <= RT_TOL
    u = vehicle.inputs_to_chained(q, f)
    assert np.max(np.abs(vehicle.inputs_from_chained(z, u) - f)) <= RT_TOL
    # and the other way round, from random chained states and inputs
    rng = np.random.default_rng(seed + 1)
    z2 = rng.uniform(-3.0, 3.0, (64, 6))
    u2 = rng.uniform(-5.0, 5.0, (64, 2))
    q2 = vehicle.from_chained(z2)
    assert np.all(np.abs(q2[:, 2]) < 0.5 * math.pi)
    assert np.max(np.abs(vehicle.to_chained(q2) - z2)) <= RT_TOL
    f2 = vehicle.inputs_from_chained(z2, u2)
    assert np.max(np.abs(vehicle.inputs_to_chained(q2, f2) - u2)) <= RT_TOL


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_chained_dynamics_reproduced_from_physical(vehicle):
    """Physical rhs pushed through the exact tangent map equals the chained rhs.

    Random chained states and inputs; the physical inputs come from the
    back-map, the physical accelerations from the vehicle's own dynamics (the
    Lagrangian model for the arm), so nothing is circular. No finite differences.
    """
    rng = np.random.default_rng(7)
    z = rng.uniform(-3.0, 3.0, (200, 6))
    u = rng.uniform(-5.0, 5.0, (200, 2))
    q = vehicle.from_chained(z)
    q_dot = vehicle.dynamics(q, vehicle.inputs_from_chained(z, u))
    pushed = np.concatenate(
        [vehicle.to_chained(q)[:, 3:], vehicle.chained_accelerations(q, q_dot[:, 3:])], axis=1
    )
    expected = SECOND_ORDER.rhs(z, u)
    # Rounding only: values are O(10) with amplification by 1/cos^2 <= 10 for |xi2| <= 3.
    assert np.max(np.abs(pushed - expected)) <= 1e-10 * _scale(expected)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_tangent_map_is_the_derivative_of_the_state_map(vehicle):
    """Complex-step derivative of the state map along the physical flow (exact to rounding)."""
    q, f = _random_states(11)
    q_dot = vehicle.dynamics(q, f)
    h = 1e-30
    jvp = np.imag(vehicle._to_chained(q + 1j * h * q_dot)) / h
    z = vehicle.to_chained(q)
    expected = np.concatenate([z[:, 3:], vehicle.chained_accelerations(q, q_dot[:, 3:])], axis=1)
    assert np.max(np.abs(jvp - expected)) <= 1e-11 * _scale(expected)


def test_hovercraft_dynamics_and_maps_match_the_formulas():
    v = Hovercraft(mass=4.0, inertia=0.5)
    q = np.array([1.0, 2.0, 0.3, 0.4, -0.2, 0.7])
    f = np.array([3.0, -1.5])
    qd = v.dynamics(q, f)
    np.testing.assert_allclose(qd[3:], [3 * math.cos(0.3) / 4, 3 * math.sin(0.3) / 4, -1.5 / 0.5])
    z = v.to_chained(q)
    np.testing.assert_allclose(z, [1.0, math.tan(0.3), 2.0, 0.4, 0.7 / math.cos(0.3) ** 2, -0.2])


def test_pvtol_centre_of_oscillation_is_the_chained_point():
    v = PVTOL(eps=0.3)
    q = np.array([1.0, 2.0, 0.4, 0.0, 0.0, 0.0])
    z = v.to_chained(q)
    assert z[1] == pytest.approx(-math.tan(0.4))
    assert z[2] == pytest.approx(1.0 - 0.3 * math.sin(0.4))  # xi3 = xc
    assert z[0] == pytest.approx(2.0 + 0.3 * math.cos(0.4))  # xi1 = yc


def test_ppr_uniform_rod_centre_of_percussion():
    arm = PPRArm.uniform_rod(0.9, 2.0)
    assert arm.percussion_distance == pytest.approx(2 * 0.9 / 3, rel=1e-15)
    assert PPRArm().percussion_distance == pytest.approx(2 * 0.5 / 3, rel=1e-15)


@pytest.mark.parametrize("arm", [PPRArm(), PPRArm(1.0, 0.7, 2.0, 0.01, -0.3)])
def test_ppr_lagrangian_model(arm):
    """Equations of motion: MATH.md rows, a symmetric positive mass matrix, power balance."""
    q, f = _random_states(3, 50)
    acc = arm.dynamics(q, f)[:, 3:]
    m = arm.mass_matrix(q)
    assert np.allclose(m, np.swapaxes(m, -1, -2))
    assert np.all(np.linalg.eigvalsh(m) > 0)
    x_dd, y_dd, th_dd = acc.T
    th, w = q[:, 2], q[:, 5]
    m1, m2, m3, i3, d = arm.m1, arm.m2, arm.m3, arm.inertia3, arm.d
    rows = [
        (m1 + m2 + m3) * x_dd - m3 * d * (np.sin(th) * th_dd + np.cos(th) * w**2) - f[:, 0],
        (m2 + m3) * y_dd + m3 * d * (np.cos(th) * th_dd - np.sin(th) * w**2) - f[:, 1],
        (i3 + m3 * d**2) * th_dd - m3 * d * np.sin(th) * x_dd + m3 * d * np.cos(th) * y_dd,
    ]
    assert np.max(np.abs(rows)) <= 1e-12 * _scale(f, acc)
    # dT/dt = q'^T M q'' + 1/2 q'^T M' q' must equal the power of the joint forces.
    v = q[:, 3:]
    m_dot = np.zeros_like(m)
    m_dot[:, 0, 2] = m_dot[:, 2, 0] = -m3 * d * np.cos(th) * w
    m_dot[:, 1, 2] = m_dot[:, 2, 1] = -m3 * d * np.sin(th) * w
    power = np.einsum("ni,nij,nj->n", v, m, acc) + 0.5 * np.einsum("ni,nij,nj->n", v, m_dot, v)
    np.testing.assert_allclose(power, np.einsum("ni,ni->n", v[:, :2], f), atol=1e-11)


@pytest.mark.parametrize("vehicle", VEHICLES[:3], ids=IDS[:3])
def test_states_outside_the_chart_are_refused(vehicle):
    q = np.zeros(6)
    q[2] = 0.5 * math.pi
    with pytest.raises(ChartError, match="outside the chart"):
        vehicle.to_chained(q)
    with pytest.raises(ChartError):
        vehicle.inputs_to_chained(q, np.zeros(2))
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 6\)"):
        vehicle.to_chained(np.zeros(5))


@pytest.mark.parametrize(
    ("factory", "kwargs", "match"),
    [
        (Hovercraft, {"mass": 0.0}, "Hovercraft.mass must be positive"),
        (Hovercraft, {"inertia": -1.0}, "Hovercraft.inertia must be positive"),
        (Hovercraft, {"width": math.nan}, "Hovercraft.width must be finite"),
        (PPRArm, {"d": 0.0}, "PPRArm.d must be non-zero"),
        (PPRArm, {"m3": -1.0}, "PPRArm.m3 must be positive"),
        (PPRArm, {"inertia3": -0.1}, "PPRArm.inertia3 must be >= 0"),
        (PVTOL, {"eps": math.inf}, "PVTOL.eps must be finite"),
        (PVTOL, {"span": 0.0}, "PVTOL.span must be positive"),
    ],
)
def test_non_physical_parameters_are_refused(factory, kwargs, match):
    with pytest.raises(ValueError, match=match):
        factory(**kwargs)


def test_parameter_types_and_registry():
    with pytest.raises(TypeError, match=r"Hovercraft\.mass must be a real number"):
        Hovercraft(mass="heavy")
    with pytest.raises(ValueError, match="unknown vehicle 'boat'; available vehicles"):
        get_vehicle("boat")
    with pytest.raises(TypeError, match="vehicle 'pvtol'"):
        get_vehicle("pvtol", mass=1.0)
    v = get_vehicle("ppr", m1=3.0)
    assert isinstance(v, PPRArm) and v.m1 == 3.0
    assert type(v)(**v.params()) == v
