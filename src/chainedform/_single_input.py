"""Private: rest-to-rest phases of one input, vectorised over problems.

The flow and the end states of ``N`` phases that share a moving input and a
profile (the :class:`~chainedform.BatchPlan` path), computed by the one exact
engine of :mod:`chainedform._flow`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import _quasipoly as qp
from ._flow import chain_coefficients, chain_end
from ._validation import FloatArray
from .model import SECOND_ORDER, ChainedForm
from .profiles import Profile

__all__ = ["single_input_end", "single_input_flow"]


def single_input_flow(
    moving: int,
    displacement: ArrayLike,
    duration: ArrayLike,
    profile: Profile,
    z0: ArrayLike,
    tau: ArrayLike,
    *,
    model: ChainedForm = SECOND_ORDER,
) -> FloatArray:
    """Exact flow of rest-to-rest phases of one input, vectorised over problems.

    From any state (velocities need not be zero): the moving input is
    ``D p^(k)(tau / T) / T**k`` along the profile at the model's order ``k``, the
    other input is zero; the states follow from :mod:`chainedform._flow`.

    Parameters
    ----------
    moving : {1, 2}
        The input that moves.
    displacement, duration : array_like, shape (...)
        ``D`` and ``T`` per problem (``T > 0``, or ``T = 0`` together with ``D = 0``).
    profile : Profile
    z0 : array_like, shape (..., n_states)
        State at the start of the phase.
    tau : array_like, shape (..., m)
        Local times in ``[0, T]``; the leading dimensions broadcast with ``z0``'s.
    model : ChainedForm
        The chained form (default: the paper's).

    Returns
    -------
    ndarray, shape (..., m, n_states)
    """
    if moving not in (1, 2):
        raise ValueError(f"moving input must be 1 or 2, got {moving!r}")
    z0 = np.asarray(z0, dtype=np.float64)
    d = np.asarray(displacement, dtype=np.float64)
    t_len = np.asarray(duration, dtype=np.float64)
    tau = np.asarray(tau, dtype=np.float64)
    k = model.order
    t_safe = np.where(t_len > 0.0, t_len, 1.0)
    gain = d / t_safe**k
    zero = np.zeros((1, 1))
    lead = np.broadcast_shapes(z0.shape[:-1], d.shape, t_len.shape, tau.shape[:-1])
    out = np.empty((*lead, tau.shape[-1], model.n_states))
    pieces = profile.derivative_pieces(k)
    z = np.broadcast_to(z0, (*lead, model.n_states))
    s = tau / t_safe[..., None]
    for idx, piece in enumerate(pieces):
        u = qp.scale(piece.coeffs, gain)
        u1, u2 = (u, zero) if moving == 1 else (zero, u)
        h = (piece.s1 - piece.s0) * t_safe
        coeffs = chain_coefficients(model, z, u1, u2, h, piece.w)
        last = idx == len(pieces) - 1
        inside = (s >= piece.s0) if idx else np.ones(s.shape, dtype=bool)
        if not last:
            inside &= s < piece.s1
        x = (s - piece.s0) / (piece.s1 - piece.s0)
        values = np.moveaxis(qp.evaluate(coeffs, piece.w, x[..., None, :]), -2, -1)
        out = np.where(inside[..., None], values, out) if idx else values
        if not last:
            z = qp.at_one(coeffs, piece.w)
    return out


def single_input_end(
    moving: int,
    displacement: ArrayLike,
    duration: ArrayLike,
    profile: Profile,
    z0: ArrayLike,
    *,
    model: ChainedForm = SECOND_ORDER,
) -> FloatArray:
    """End states of rest-to-rest phases of one input, vectorised over problems.

    The same flow as :func:`single_input_flow` evaluated at ``tau = T`` only.

    Parameters
    ----------
    moving : {1, 2}
    displacement, duration : array_like, shape (...)
        ``D`` and ``T`` per problem (``T = 0`` together with ``D = 0`` leaves ``z0``).
    profile : Profile
    z0 : array_like, shape (..., n_states)
    model : ChainedForm

    Returns
    -------
    ndarray, shape (..., n_states)
    """
    if moving not in (1, 2):
        raise ValueError(f"moving input must be 1 or 2, got {moving!r}")
    z = np.asarray(z0, dtype=np.float64)
    d = np.asarray(displacement, dtype=np.float64)
    t_len = np.asarray(duration, dtype=np.float64)
    t_safe = np.where(t_len > 0.0, t_len, 1.0)
    gain = d / t_safe**model.order
    zero = np.zeros((1, 1))
    lead = np.broadcast_shapes(z.shape[:-1], d.shape, t_len.shape)
    z = np.broadcast_to(z, (*lead, model.n_states))
    for piece in profile.derivative_pieces(model.order):
        u = qp.scale(piece.coeffs, gain)
        u1, u2 = (u, zero) if moving == 1 else (zero, u)
        z = chain_end(model, z, u1, u2, (piece.s1 - piece.s0) * t_safe, piece.w)
    return np.where((t_len > 0.0)[..., None], z, np.asarray(z0, dtype=np.float64))
