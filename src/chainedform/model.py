"""The chained-form model: state layout, right-hand side, equilibria.

The state of an order-``k`` chain of length ``n`` stacks the chained coordinates
and their derivatives up to order ``k - 1``::

    z = (xi_1..xi_n, xi_1'..xi_n', ..., xi_1^(k-1)..xi_n^(k-1))

and the dynamics are ``xi_1^(k) = u1``, ``xi_2^(k) = u2``,
``xi_j^(k) = xi_{j-1} u1`` for ``j = 3..n``. The second-order chained form of
the paper is ``order=2, length=3``: ``z = (z1..z6) = (xi1, xi2, xi3, xi1', xi2', xi3')``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray, as_float_array, finite_real_list
from .errors import NotAtRestError

__all__ = ["SECOND_ORDER", "ChainedForm"]


@dataclass(frozen=True)
class ChainedForm:
    """A chained-form system ``xi^(order) = (u1, u2, xi2 u1, ..., xi_{n-1} u1)``.

    Order 1 is the kinematic chained form (unicycle ``length=3``, car ``length=4``,
    n-trailer systems); order 2 with length 3 is the paper's system.

    Parameters
    ----------
    order : int
        Differential order ``k >= 1`` of the chain (2 for the paper's system).
    length : int
        Number of chained coordinates ``n >= 3``.
    """

    order: int = 2
    length: int = 3
    _zero_derivatives: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, low in (("order", 1), ("length", 3)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"ChainedForm {name} must be an integer >= {low}, got {value!r}")
            if value < low:
                raise ValueError(f"ChainedForm {name} must be an integer >= {low}, got {value!r}")
            object.__setattr__(self, name, int(value))
        # The zero derivatives that complete positions to a state (the scalar planning path).
        object.__setattr__(self, "_zero_derivatives", (0.0,) * (self.order - 1) * self.length)

    def __str__(self) -> str:
        return f"ChainedForm(order={self.order}, length={self.length})"

    @property
    def is_paper(self) -> bool:
        """Whether this is the paper's second-order chain of length 3."""
        return self.order == 2 and self.length == 3

    def to_dict(self) -> dict[str, int]:
        """``{"order": k, "length": n}`` (the ``"model"`` entry of plan files)."""
        return {"order": self.order, "length": self.length}

    @classmethod
    def from_dict(cls, data: object) -> ChainedForm:
        """Read ``{"order": k, "length": n}``; ``ValueError``/``TypeError`` on anything else."""
        if not isinstance(data, dict) or set(data) != {"order", "length"}:
            raise ValueError(
                "a model must be an object with exactly the keys 'order' and 'length', got "
                f"{data!r}"
            )
        return cls(order=data["order"], length=data["length"])

    def state(self, value: ArrayLike, name: str = "state", *, at_rest: bool = False) -> FloatArray:
        """Validate a state given as ``length`` positions (at rest) or ``n_states`` numbers.

        Parameters
        ----------
        value : array_like, shape (..., length) or (..., n_states)
        name : str
            Argument name for error messages.
        at_rest : bool
            Require zero derivatives (raises :class:`~chainedform.NotAtRestError`).

        Returns
        -------
        ndarray, shape (..., n_states)
            A new array (positions are completed with zero derivatives).
        """
        n = self.length
        if (type(value) is list or type(value) is tuple) and len(value) == n and not at_rest:
            # Positions from Python numbers: the scalar planning path.
            if finite_real_list(value):
                return np.array([*value, *self._zero_derivatives], dtype=np.float64)
        arr = as_float_array(value, name)
        if arr.ndim == 1 and not at_rest:  # one state: the scalar planning path
            if arr.shape[0] == self.n_states:
                return np.array(arr, dtype=np.float64)
            if arr.shape[0] == n:
                out1 = np.zeros(self.n_states)
                out1[:n] = arr
                return out1
        if arr.ndim == 0 or arr.shape[-1] not in (n, self.n_states):
            full = "" if n == self.n_states else f" or (..., {self.n_states}) (a full state)"
            raise ValueError(
                f"{name} must have shape (..., {n}) (positions){full} for {self}, got shape "
                f"{arr.shape}"
            )
        if arr.shape[-1] == self.n_states and n != self.n_states:
            if at_rest and np.any(arr[..., n:] != 0.0):
                raise NotAtRestError(
                    f"{name} must be at rest (all derivatives zero) here, got derivatives "
                    f"{arr[..., n:].tolist() if arr.size <= 24 else 'with non-zero entries'}; "
                    f"give the {n} positions only"
                )
            return np.array(arr, dtype=np.float64)
        out = np.zeros((*arr.shape[:-1], self.n_states))
        out[..., :n] = arr
        return out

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
