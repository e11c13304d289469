"""Private: the profile protocol and the piecewise base every built-in profile derives from."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .. import _quasipoly as qp
from .._validation import FloatArray

__all__ = ["TWO_PI", "PiecewiseProfile", "Profile", "ProfilePiece"]

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, eq=False)
class ProfilePiece:
    """The ``order``-th derivative of a profile on ``[s0, s1]``, in the piece's own variable.

    ``p^(order)(s0 + (s1 - s0) x) = Re sum c[m, j] x**m exp(i (j - J) w x)`` for
    ``x in [0, 1]`` (see :mod:`chainedform._quasipoly`).
    """

    s0: float
    s1: float
    coeffs: qp.Coeffs
    w: float


@runtime_checkable
class Profile(Protocol):
    """Protocol of a rest-to-rest shape ``p(s)`` on ``s in [0, 1]`` (see the module docstring)."""

    @property
    def name(self) -> str:
        """Registry name, stored in plan files."""
        ...

    @property
    def orders(self) -> tuple[int, ...] | None:
        """Chain orders the profile supports (``None``: every order)."""
        ...

    def supports(self, order: int) -> bool:
        """Whether the shape rests to order ``order - 1`` at both ends."""
        ...

    def derivative_pieces(self, order: int) -> tuple[ProfilePiece, ...]:
        """``p^(order)`` as quasi-polynomial pieces covering ``[0, 1]``."""
        ...

    def derivative(self, s: ArrayLike, d: int, *, order: int = 2) -> FloatArray:
        """``p^(d)(s)`` of the order-``order`` shape; right-continuous where it jumps."""
        ...

    def energy_coefficient_at(self, order: int) -> float:
        """``integral_0^1 (p^(order))**2 ds``."""
        ...

    def peak_coefficient_at(self, order: int) -> float:
        """``max_s abs(p^(order)(s))``."""
        ...

    def discontinuities_at(self, order: int) -> tuple[float, ...]:
        """Normalised times inside ``(0, 1)`` where ``p^(order)`` may jump."""
        ...

    def amplitude(self, displacement: float) -> float:
        """The coefficient a user reads off the input law (profile specific)."""
        ...

    def params(self) -> dict[str, Any]:
        """Parameters beyond the name, as JSON-compatible values."""
        ...


class PiecewiseProfile:
    """Base of the built-in profiles: everything follows from :meth:`shape_pieces`.

    Subclasses define ``name``, ``orders``, :meth:`shape_pieces` (``p`` itself as
    quasi-polynomial pieces in the global ``s`` with base frequency ``2 pi``),
    :meth:`peak_coefficient_at` and :meth:`amplitude`.
    """

    name: ClassVar[str] = ""
    orders: ClassVar[tuple[int, ...] | None] = None

    def shape_pieces(self, order: int) -> tuple[tuple[float, float, qp.Coeffs], ...]:
        """``((s0, s1, coefficients of p(s) in s), ...)``, base frequency ``2 pi``."""
        raise NotImplementedError

    def peak_coefficient_at(self, order: int) -> float:
        """``max_s abs(p^(order)(s))`` (exact: the largest piece maximum)."""
        return _peak_coefficient(self, order)

    def amplitude(self, displacement: float) -> float:
        """The coefficient a user reads off the input law (profile specific)."""
        raise NotImplementedError

    def params(self) -> dict[str, Any]:
        """Parameters beyond the name (none for the built-in profiles)."""
        return {}

    def supports(self, order: int) -> bool:
        """Whether the shape rests to order ``order - 1`` at both ends."""
        return self.orders is None or order in self.orders

    def check_order(self, order: int) -> None:
        """Raise ``ValueError`` naming the supported orders unless ``supports(order)``."""
        if not self.supports(order):
            raise ValueError(
                f"profile {self.name!r} is defined for chain orders "
                f"{', '.join(map(str, self.orders or ()))}, not order {order}; use "
                "profile='min_energy', which exists for every order"
            )

    def derivative_pieces(self, order: int) -> tuple[ProfilePiece, ...]:
        """``p^(order)`` as pieces in each piece's own variable ``x in [0, 1]``."""
        return _derivative_pieces(self, order, order)

    def _pieces_of(self, d: int, order: int) -> tuple[ProfilePiece, ...]:
        return _derivative_pieces(self, d, order)

    def derivative(self, s: ArrayLike, d: int, *, order: int = 2) -> FloatArray:
        """``p^(d)(s)`` of the order-``order`` shape, any shape of ``s``; right-continuous."""
        s = np.asarray(s, dtype=np.float64)
        pieces = self._pieces_of(d, order)
        out = np.empty(s.shape)
        flat_s = s.reshape(-1)
        flat = out.reshape(-1)
        for idx, piece in enumerate(pieces):
            last = idx == len(pieces) - 1
            mask = (flat_s >= piece.s0) if idx else np.ones(flat_s.shape, dtype=bool)
            if not last:
                mask &= flat_s < piece.s1
            if np.any(mask):
                x = (flat_s[mask] - piece.s0) / (piece.s1 - piece.s0)
                flat[mask] = qp.evaluate(piece.coeffs, piece.w, x)
        return out

    def energy_coefficient_at(self, order: int) -> float:
        """``integral_0^1 (p^(order))**2 ds``, exact."""
        return _energy_coefficient(self, order)

    def discontinuities_at(self, order: int) -> tuple[float, ...]:
        """Interior piece boundaries (where ``p^(order)`` may jump)."""
        return tuple(p.s0 for p in self.derivative_pieces(order)[1:])

    # Order-2 figures of the paper's system.
    @property
    def energy_coefficient(self) -> float:
        """``integral_0^1 p''(s)**2 ds`` (order 2)."""
        return self.energy_coefficient_at(2)

    @property
    def peak_coefficient(self) -> float:
        """``max_s abs(p''(s))`` (order 2)."""
        return self.peak_coefficient_at(2)

    @property
    def discontinuities(self) -> tuple[float, ...]:
        """Normalised times where ``p''`` jumps (order 2)."""
        return self.discontinuities_at(2)

    def position(self, s: ArrayLike) -> FloatArray:
        """``p(s)`` (order 2)."""
        return self.derivative(s, 0)

    def velocity(self, s: ArrayLike) -> FloatArray:
        """``p'(s)`` (order 2)."""
        return self.derivative(s, 1)

    def acceleration(self, s: ArrayLike) -> FloatArray:
        """``p''(s)`` (order 2); right-continuous where it jumps."""
        return self.derivative(s, 2)

    def integral(self, s: ArrayLike) -> FloatArray:
        """``integral_0^s p(r) dr`` (order 2)."""
        return self.derivative(s, -1)


@lru_cache(maxsize=512)
def _derivative_pieces(profile: PiecewiseProfile, d: int, order: int) -> tuple[ProfilePiece, ...]:
    """``p^(d)`` (``d = -1``: the antiderivative from 0) as pieces in local variables."""
    if isinstance(profile, PiecewiseProfile):
        profile.check_order(order)
    out = []
    running = 0.0
    for s0, s1, coeffs in profile.shape_pieces(order):
        c = np.asarray(coeffs)
        if d >= 0:
            for _ in range(d):
                c = qp.derivative(c, TWO_PI)
            local, w = qp.reparametrise(c, TWO_PI, s0, s1 - s0)
        else:
            local, w = qp.reparametrise(c, TWO_PI, s0, s1 - s0)
            local = qp.scale(qp.integrate(local, w), s1 - s0)
            local = local.astype(np.result_type(local.dtype, np.float64), copy=True)
            local[0, (local.shape[-1] - 1) // 2] += running
            running = float(qp.at_one(local, w))
        local = np.array(local)
        local.setflags(write=False)
        out.append(ProfilePiece(float(s0), float(s1), local, float(w)))
    return tuple(out)


@lru_cache(maxsize=256)
def _peak_coefficient(profile: PiecewiseProfile, order: int) -> float:
    return max(qp.abs_max(p.coeffs, p.w) for p in profile.derivative_pieces(order))


@lru_cache(maxsize=256)
def _energy_coefficient(profile: PiecewiseProfile, order: int) -> float:
    return float(
        sum(
            (p.s1 - p.s0)
            * float(qp.at_one(qp.integrate(qp.multiply(p.coeffs, p.coeffs), p.w), p.w))
            for p in profile.derivative_pieces(order)
        )
    )
