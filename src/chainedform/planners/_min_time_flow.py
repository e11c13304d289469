"""Private: exact end states of bang-bang inputs and their derivatives in the switching times.

A :class:`Switching` gives each input as a sequence of constant *arcs* (values in units of
the input bound, e.g. ``(1, -1, 1, -1, 1)``); the parameter vector
``theta = (tau_1..tau_m1, sigma_1..sigma_m2, T)`` holds the switching times of ``u1``
(non-decreasing), those of ``u2``, and the duration. Merged in time order they cut
``[0, T]`` into pieces with both inputs constant, on which the chained form's flow is
exact and affine in the state, ``z -> A z + b`` (:func:`._ocp_flow.constant_input_flow`).

Derivatives: moving a switching time ``tau`` of input ``i`` later lengthens the arc before
it, so ``d z(T) / d tau = Phi(T, tau) B_i(z(tau)) (v_before - v_after)``, where
``Phi(T, tau)`` is the product of the later pieces' ``A`` and ``B_i(z) = d rhs / d u_i``;
``d z(T) / d T = rhs(z(T), u(T-))``. The end state is continuously differentiable in
``theta`` (when two switching times cross, the jump of the vector field at each depends on
the state only), so a smooth optimiser can let switches pass each other and arcs vanish.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._validation import FloatArray
from ..model import ChainedForm
from ._ocp_flow import constant_input_flow

__all__ = ["Switching", "boundary_states", "end_state", "pieces"]

IntArray = NDArray[np.intp]


@dataclass(frozen=True)
class Switching:
    """Arc values of both inputs, in units of their bounds.

    Parameters
    ----------
    values1, values2 : tuple of float
        Values of ``u1 / U1`` and ``u2 / U2`` on their successive arcs (at least one each);
        input ``i`` has ``len(values_i) - 1`` switching times.
    """

    values1: tuple[float, ...]
    values2: tuple[float, ...]

    def __post_init__(self) -> None:
        for name in ("values1", "values2"):
            values = tuple(float(v) for v in getattr(self, name))
            if not values or not all(abs(v) <= 1.0 for v in values):
                raise ValueError(f"{name} must be one or more arc values in [-1, 1]")
            object.__setattr__(self, name, values)

    @property
    def n_switches(self) -> tuple[int, int]:
        """Number of switching times of ``u1`` and of ``u2``."""
        return len(self.values1) - 1, len(self.values2) - 1

    @property
    def n_params(self) -> int:
        """Length of ``theta``: every switching time and the duration."""
        return len(self.values1) + len(self.values2) - 1

    def ordering(self) -> FloatArray:
        """``G`` with ``G @ theta >= 0`` exactly when ``0 <= tau_1 <= .. <= tau_m1 <= T`` and
        the same for ``u2``'s times; shape ``(m1 + m2 + 2, n_params)``."""
        m1, m2 = self.n_switches
        n = self.n_params
        rows = []
        for offset, count in ((0, m1), (m1, m2)):
            cols = [offset + i for i in range(count)] + [n - 1]
            previous = -1
            for c in cols:
                row = np.zeros(n)
                row[c] = 1.0
                if previous >= 0:
                    row[previous] = -1.0
                rows.append(row)
                previous = c
        return np.array(rows)


@functools.lru_cache(maxsize=256)
def _map_coefficients(model: ChainedForm, u1: float, u2: float) -> FloatArray:
    """Power-series coefficients in the duration ``h`` of one piece's flow ``[b | A + b]``.

    Shape ``((n - 1) k + 1, n_states, n_states + 1)``: column 0 is the image of the zero
    state, column ``1 + i`` that of the ``i``-th unit state. Computed once per input pair by
    running :func:`._ocp_flow.constant_input_flow` on polynomials in ``h``.
    """
    ns = model.n_states
    degree = (model.length - 1) * model.order
    h = np.polynomial.Polynomial([0.0, 1.0])
    out = np.zeros((degree + 1, ns, ns + 1))
    for column in range(ns + 1):
        z = [1.0 if i + 1 == column else 0.0 for i in range(ns)]
        for row, value in enumerate(constant_input_flow(model, z, u1, u2, h)):
            coef = np.atleast_1d(getattr(value, "coef", value))
            out[: len(coef), row, column] = coef
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=256)
def _structure_maps(model: ChainedForm, switching: Switching) -> FloatArray:
    """:func:`_map_coefficients` of every arc pair ``(values1[i], values2[j])`` at index
    ``i * len(values2) + j``."""
    return np.stack(
        [_map_coefficients(model, a, b) for a in switching.values1 for b in switching.values2]
    )


def _affine_maps(
    model: ChainedForm, switching: Switching, c1: IntArray, c2: IntArray, h: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``A`` (P, n_states, n_states) and ``b`` (P, n_states): each piece's flow ``A z + b``,
    for pieces on arcs ``c1`` of ``u1`` and ``c2`` of ``u2`` with durations ``h``."""
    coeffs = _structure_maps(model, switching)[c1 * len(switching.values2) + c2]
    powers = h[:, None] ** np.arange(coeffs.shape[1])
    full = np.einsum("pm,pmij->pij", powers, coeffs)
    b = full[:, :, 0]
    return full[:, :, 1:] - b[:, :, None], b


def _merge(
    switching: Switching, theta: FloatArray
) -> tuple[IntArray, FloatArray, FloatArray, IntArray, IntArray]:
    """Sorted switching order, the cut times, piece durations and each piece's arc of
    ``u1`` and of ``u2``."""
    m1, m2 = switching.n_switches
    times = theta[: m1 + m2]
    order = np.argsort(times, kind="stable")
    cuts = np.concatenate([[0.0], times[order], [theta[-1]]])
    cuts = np.maximum.accumulate(np.maximum(cuts, 0.0))
    h = np.diff(cuts)
    first = order < m1  # which sorted switch belongs to u1
    c1 = np.concatenate([[0], np.cumsum(first)])
    c2 = np.concatenate([[0], np.cumsum(~first)])
    return order, cuts, h, c1, c2


def pieces(switching: Switching, theta: FloatArray) -> list[tuple[float, float, float, float]]:
    """``(start, duration, u1, u2)`` of the pieces of positive duration (unit inputs)."""
    _, cuts, h, c1, c2 = _merge(switching, np.asarray(theta, dtype=np.float64))
    v1, v2 = switching.values1, switching.values2
    return [
        (float(cuts[p]), float(h[p]), v1[c1[p]], v2[c2[p]]) for p in range(len(h)) if h[p] > 0.0
    ]


def end_state(
    model: ChainedForm,
    switching: Switching,
    theta: FloatArray,
    start: FloatArray,
    *,
    jacobian: bool = True,
) -> tuple[FloatArray, FloatArray | None]:
    """End state after the unit-bound inputs of ``(switching, theta)`` from ``start``.

    Parameters
    ----------
    model : ChainedForm
    switching : Switching
    theta : ndarray, shape (n_params,)
        Switching times of ``u1``, of ``u2`` (s), then the duration ``T`` (s).
    start : ndarray, shape (n_states,)
    jacobian : bool
        Also return ``d end / d theta``.

    Returns
    -------
    end : ndarray, shape (n_states,)
    jac : ndarray, shape (n_states, n_params), or None
    """
    m1, m2 = switching.n_switches
    order, _, h, c1, c2 = _merge(switching, theta)
    A, b = _affine_maps(model, switching, c1, c2, h)
    n_pieces = len(h)
    ns = model.n_states
    xs = np.empty((n_pieces + 1, ns))
    xs[0] = start
    for p in range(n_pieces):
        xs[p + 1] = A[p] @ xs[p] + b[p]
    if not jacobian:
        return xs[-1], None
    phi = np.empty((n_pieces + 1, ns, ns))
    phi[n_pieces] = np.eye(ns)
    for p in range(n_pieces - 1, -1, -1):
        phi[p] = phi[p + 1] @ A[p]
    jac = np.empty((ns, m1 + m2 + 1))
    k = m1 + m2
    # One call of the vector field: at every switch with u = 0, (1, 0) and (0, 1) (so
    # B_i = rhs(z, e_i) - rhs(z, 0)), and at the end with the last arcs' inputs.
    at = np.concatenate([np.tile(xs[1:-1], (3, 1)), xs[-1:]])
    u = np.zeros((3 * k + 1, 2))
    u[k : 2 * k, 0] = 1.0
    u[2 * k : 3 * k, 1] = 1.0
    u[-1] = (switching.values1[-1], switching.values2[-1])
    field = model.rhs(at, u)
    if k:
        v1, v2 = np.asarray(switching.values1), np.asarray(switching.values2)
        jumps = np.concatenate([v1[:-1] - v1[1:], v2[:-1] - v2[1:]])[order]
        rest = field[:k]
        kick = np.where((order < m1)[:, None], field[k : 2 * k], field[2 * k : 3 * k]) - rest
        jac[:, order] = np.einsum("kij,kj->ik", phi[1:-1], kick * jumps[:, None])
    jac[:, -1] = field[-1]
    return xs[-1], jac


def boundary_states(
    model: ChainedForm, switching: Switching, theta: FloatArray, start: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """States at every cut and their derivatives in ``theta``.

    Returns
    -------
    states : ndarray, shape (P + 1, n_states)
        At ``0``, the sorted switching times and ``T``.
    d_states : ndarray, shape (P + 1, n_states, n_params)
    durations : ndarray, shape (P,)
        Piece durations (s).
    d_durations : ndarray, shape (P, n_params)
    u2 : ndarray, shape (P,)
        ``u2`` (unit bound) on each piece.

    Along a piece, ``d z_{p+1} = A_p d z_p + rhs(z_{p+1}, u_p) d h_p``.
    """
    n_params = switching.n_params
    order, _, h, c1, c2 = _merge(switching, theta)
    A, b = _affine_maps(model, switching, c1, c2, h)
    n_pieces = len(h)
    d_cuts = np.zeros((n_pieces + 1, n_params))
    d_cuts[np.arange(1, n_pieces), order] = 1.0
    d_cuts[n_pieces, n_params - 1] = 1.0
    d_h = np.diff(d_cuts, axis=0)
    u = np.stack([np.asarray(switching.values1)[c1], np.asarray(switching.values2)[c2]], axis=1)
    xs = np.empty((n_pieces + 1, model.n_states))
    dxs = np.zeros((n_pieces + 1, model.n_states, n_params))
    xs[0] = start
    for p in range(n_pieces):
        xs[p + 1] = A[p] @ xs[p] + b[p]
        field = model.rhs(xs[p + 1], u[p])
        dxs[p + 1] = A[p] @ dxs[p] + np.outer(field, d_h[p])
    return xs, dxs, h, d_h, u[:, 1]
