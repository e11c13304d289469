"""The chained-form model: layout, right-hand side, equilibria."""

from __future__ import annotations

import numpy as np
import pytest

import chainedform as cf


def test_second_order_layout() -> None:
    m = cf.SECOND_ORDER
    assert (m.order, m.length, m.n_states, m.n_inputs) == (2, 3, 6, 2)
    assert m.state_names == ("z1", "z2", "z3", "z4", "z5", "z6")
    assert m.state_labels == ("xi1", "xi2", "xi3", "xi1'", "xi2'", "xi3'")


def test_rhs_matches_the_papers_affine_form() -> None:
    rng = np.random.default_rng(0)
    z = rng.normal(size=(4, 5, 6))
    u = rng.normal(size=(4, 5, 2))
    f = cf.SECOND_ORDER.rhs(z, u)
    expected = np.concatenate(
        [z[..., 3:], u[..., :1], u[..., 1:], (z[..., 1] * u[..., 0])[..., None]], axis=-1
    )
    np.testing.assert_array_equal(f, expected)
    assert f.shape == (4, 5, 6)


def test_rhs_broadcasts_inputs() -> None:
    z = np.ones((3, 6))
    f = cf.SECOND_ORDER.rhs(z, [2.0, 3.0])
    assert f.shape == (3, 6)
    np.testing.assert_array_equal(f[:, 3:], [[2.0, 3.0, 2.0]] * 3)


def test_longer_higher_order_chain() -> None:
    m = cf.ChainedForm(order=3, length=4)
    assert m.n_states == 12
    z = np.arange(12.0)
    f = m.rhs(z, [2.0, 5.0])
    np.testing.assert_array_equal(f[:8], z[4:])
    # xi1''' = u1, xi2''' = u2, xi3''' = xi2 u1, xi4''' = xi3 u1
    np.testing.assert_array_equal(f[8:], [2.0, 5.0, z[1] * 2.0, z[2] * 2.0])


def test_equilibrium() -> None:
    m = cf.SECOND_ORDER
    assert m.is_equilibrium([1, 2, 3, 0, 0, 0])
    assert not m.is_equilibrium([1, 2, 3, 0, 1e-3, 0])
    np.testing.assert_array_equal(m.is_equilibrium(np.zeros((2, 3, 6))), np.ones((2, 3), bool))
    np.testing.assert_array_equal(m.equilibrium([1, 2, 3]), [1, 2, 3, 0, 0, 0])


@pytest.mark.parametrize(("kwargs", "match"), [({"order": 0}, "order"), ({"length": 2}, "length")])
def test_bad_model(kwargs: dict[str, int], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        cf.ChainedForm(**kwargs)


def test_rhs_bad_shapes() -> None:
    with pytest.raises(ValueError, match=r"z must have shape \(\.\.\., 6\)"):
        cf.SECOND_ORDER.rhs(np.zeros(5), [0, 0])
    with pytest.raises(ValueError, match=r"u must have shape"):
        cf.SECOND_ORDER.rhs(np.zeros(6), [0, 0, 0])
