"""The chained-form model: state layout, right-hand side, equilibria.

The state of an order-``k`` chain of length ``n`` stacks the chained coordinates
and their derivatives up to order ``k - 1``::

    z = (xi_1..xi_n, xi_1'..xi_n', ..., xi_1^(k-1)..xi_n^(k-1))

and the dynamics are ``xi_1^(k) = u1``, ``xi_2^(k) = u2``,
``xi_j^(k) = xi_{j-1} u1`` for ``j = 3..n``. The second-order chained form of
the paper is ``order=2, length=3``: ``z = (z1..z6) = (xi1, xi2, xi3, xi1', xi2', xi3')``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray, as_float_array

__all__ = ["SECOND_ORDER", "ChainedForm"]


@dataclass(frozen=True)
class ChainedForm:
    """A chained-form system ``xi^(order) = (u1, u2, xi2 u1, ..., xi_{n-1} u1)``.

    Parameters
    ----------
    order : int
        Differential order ``k >= 1`` of the chain (2 for the paper's system).
    length : int
        Number of chained coordinates ``n >= 3``.
    """

    order: int = 2
    length: int = 3

    def __post_init__(self) -> None:
        if not isinstance(self.order, int) or self.order < 1:
            raise ValueError(f"order must be an integer >= 1, got {self.order!r}")
        if not isinstance(self.length, int) or self.length < 3:
            raise ValueError(f"length must be an integer >= 3, got {self.length!r}")

    @property
    def n_states(self) -> int:
        """Number of states, ``order * length``."""
        return self.order * self.length

    @property
    def n_inputs(self) -> int:
        """Number of inputs (always 2)."""
        return 2

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names ``z1..z{n_states}``, in state order."""
        return tuple(f"z{i + 1}" for i in range(self.n_states))

    @property
    def state_labels(self) -> tuple[str, ...]:
        """Readable labels: ``xi1``, ``xi1'``, ``xi1^(3)``, ... in state order."""
        labels: list[str] = []
        for d in range(self.order):
            mark = "" if d == 0 else ("'" * d if d <= 2 else f"^({d})")
            labels.extend(f"xi{j + 1}{mark}" for j in range(self.length))
        return tuple(labels)

    @property
    def input_names(self) -> tuple[str, str]:
        """Input names ``("u1", "u2")``."""
        return ("u1", "u2")

    def rhs(self, z: ArrayLike, u: ArrayLike) -> FloatArray:
        """Time derivative of the state.

        Parameters
        ----------
        z : array_like, shape (..., n_states)
            States.
        u : array_like, shape (..., 2)
            Inputs; broadcast against the leading dimensions of ``z``.

        Returns
        -------
        ndarray, shape (..., n_states)
        """
        z = np.asarray(z, dtype=np.float64)
        u = np.asarray(u, dtype=np.float64)
        self._check_state_shape(z, "z")
        if u.ndim == 0 or u.shape[-1] != 2:
            raise ValueError(f"u must have shape (..., 2), got {u.shape}")
        n = self.length
        lead = np.broadcast_shapes(z.shape[:-1], u.shape[:-1])
        out = np.empty((*lead, self.n_states))
        out[..., : self.n_states - n] = z[..., n:]
        u1 = u[..., 0]
        out[..., self.n_states - n] = u1
        out[..., self.n_states - n + 1] = u[..., 1]
        out[..., self.n_states - n + 2 :] = z[..., 1 : n - 1] * u1[..., None]
        return out

    def is_equilibrium(self, z: ArrayLike, *, atol: float = 0.0) -> np.ndarray:
        """Whether each state is an equilibrium (all derivatives zero).

        Parameters
        ----------
        z : array_like, shape (..., n_states)
        atol : float
            Largest derivative magnitude treated as zero.

        Returns
        -------
        ndarray of bool, shape (...)
        """
        z = as_float_array(z, "z")
        self._check_state_shape(z, "z")
        return np.all(np.abs(z[..., self.length :]) <= atol, axis=-1)

    def equilibrium(self, positions: ArrayLike) -> FloatArray:
        """The rest state with the given positions.

        Parameters
        ----------
        positions : array_like, shape (..., length)

        Returns
        -------
        ndarray, shape (..., n_states)
        """
        p = as_float_array(positions, "positions")
        if p.ndim == 0 or p.shape[-1] != self.length:
            raise ValueError(f"positions must have shape (..., {self.length}), got {p.shape}")
        out = np.zeros((*p.shape[:-1], self.n_states))
        out[..., : self.length] = p
        return out

    def _check_state_shape(self, z: np.ndarray, name: str) -> None:
        if z.ndim == 0 or z.shape[-1] != self.n_states:
            raise ValueError(f"{name} must have shape (..., {self.n_states}), got {z.shape}")


SECOND_ORDER = ChainedForm(order=2, length=3)
"""The second-order chained form of the paper (6 states, 2 inputs)."""
