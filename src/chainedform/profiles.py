"""Rest-to-rest motion profiles on normalised time, for chained forms of any order.

A profile is a shape ``p(s)`` on ``s in [0, 1]`` with ``p(0) = 0``, ``p(1) = 1``
and, for a chain of order ``k``, ``p^(i)(0) = p^(i)(1) = 0`` for ``i = 1..k-1``.
A phase of duration ``T`` that moves one channel by ``D`` uses the input
``u(tau) = D p^(k)(tau / T) / T**k``; then the channel moves by ``D p(tau / T)``
and its ``i``-th derivative changes by ``D p^(i)(tau / T) / T**i``.

Exact figures of a phase follow from two coefficients of the shape at order ``k``:

* energy ``integral u**2 dtau = energy_coefficient_at(k) * D**2 / T**(2k - 1)``;
* peak ``max abs(u) = peak_coefficient_at(k) * abs(D) / T**k``, so the shortest
  phase under ``abs(u) <= U`` lasts ``(peak_coefficient_at(k) * abs(D) / U)**(1/k)``.

The paper's system has order 2; the properties ``energy_coefficient`` and
``peak_coefficient`` and the methods ``position``, ``velocity``, ``acceleration``
and ``integral`` are the order-2 figures.

Every profile is stored as quasi-polynomial pieces (sums of ``s**m cos(2 pi j s)``
and ``s**m sin(2 pi j s)``), from which the exact flows of every chained form
follow. New profiles subclass :class:`PiecewiseProfile` (implementing
:meth:`~PiecewiseProfile.shape_pieces` and the peak coefficient) and are added
with :func:`register_profile`; plans, files, the simulator and plots then handle
them without change.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from . import _quasipoly as qp
from ._validation import FloatArray, finite_float, positive_float

__all__ = [
    "BangBang",
    "MinimumEnergy",
    "PiecewiseProfile",
    "Profile",
    "ProfilePiece",
    "Sinusoid",
    "available_profiles",
    "get_profile",
    "min_duration",
    "register_profile",
]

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


def _trig(m_coef: dict[tuple[int, int], complex], n_powers: int, half: int) -> qp.Coeffs:
    c = np.zeros((n_powers, 2 * half + 1), dtype=np.complex128)
    for (m, j), value in m_coef.items():
        c[m, j + half] += value
    return c


@dataclass(frozen=True)
class Sinusoid(PiecewiseProfile):
    """The paper's sinusoidal profile, for chain orders 1, 2 and 3.

    ``p(s) = s - sin(2 pi s) / (2 pi)``: with ``w = 2 pi / T`` the input is
    ``a w**2 sin(w tau)`` at order 2 (amplitude ``a = D / (2 pi)``),
    ``(D / T) (1 - cos(w tau))`` at order 1 and ``4 pi**2 D cos(w tau) / T**3`` at
    order 3 (which jumps at the ends, as order 3 allows). Energy coefficients
    ``3/2``, ``2 pi**2``, ``8 pi**4``; peak coefficients ``2``, ``2 pi``, ``4 pi**2``.
    """

    name: ClassVar[str] = "sinusoid"
    orders: ClassVar[tuple[int, ...] | None] = (1, 2, 3)

    def shape_pieces(self, order: int) -> tuple[tuple[float, float, qp.Coeffs], ...]:
        # sin(2 pi s) = (e^(i 2 pi s) - e^(-i 2 pi s)) / (2 i)
        k = 1.0 / (TWO_PI * 2j)
        return ((0.0, 1.0, _trig({(1, 0): 1.0, (0, 1): -k, (0, -1): k}, 2, 1)),)

    def peak_coefficient_at(self, order: int) -> float:
        self.check_order(order)
        return (2.0, TWO_PI, TWO_PI * TWO_PI)[order - 1]

    def amplitude(self, displacement: float) -> float:
        """The paper's ``a`` in ``u = a w**2 sin(w tau)``: ``D / (2 pi)``."""
        return displacement / TWO_PI


def smoothstep_coefficients(order: int) -> FloatArray:
    """Power-series coefficients of the degree ``2 order - 1`` rest-to-rest polynomial.

    ``p(s) = s**k sum_{i<k} binom(k - 1 + i, i) (1 - s)**i`` with ``k = order``:
    ``s``, ``3 s**2 - 2 s**3``, ``10 s**3 - 15 s**4 + 6 s**5``, ...
    """
    P = np.polynomial.polynomial
    total: Any = np.zeros(1)
    for i in range(order):
        term = P.polymul(P.polypow([0.0, 1.0], order), P.polypow([1.0, -1.0], i))
        total = P.polyadd(total, math.comb(order - 1 + i, i) * term)
    return np.asarray(total, dtype=np.float64)


@dataclass(frozen=True)
class MinimumEnergy(PiecewiseProfile):
    """The minimum-energy rest-to-rest profile, for every chain order.

    At order ``k`` the position is the degree ``2k - 1`` polynomial with ``k - 1``
    derivatives at rest at both ends (``s``; ``3 s**2 - 2 s**3``;
    ``10 s**3 - 15 s**4 + 6 s**5``; ...), which minimises ``integral u**2`` among
    rest-to-rest motions of the ``k``-th order integrator. At order 2 the input
    ``6 D (1 - 2 tau / T) / T**2`` is linear in time: energy coefficient ``12``,
    peak coefficient ``6`` (at both ends), amplitude ``6 D``. Order 1: ``1`` and
    ``1``; order 3: ``720`` and ``60``.
    """

    name: ClassVar[str] = "min_energy"
    orders: ClassVar[tuple[int, ...] | None] = None

    def shape_pieces(self, order: int) -> tuple[tuple[float, float, qp.Coeffs], ...]:
        return ((0.0, 1.0, smoothstep_coefficients(order)[:, None]),)

    def amplitude(self, displacement: float) -> float:
        """``6 D``: at order 2 the input is ``(6 D / T**2) (1 - 2 tau / T)``."""
        return 6.0 * displacement


#: Switch points and signs of the bang-bang input by order (normalised time).
_BANG_PATTERNS: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {
    1: ((0.0, 1.0), (1.0,)),
    2: ((0.0, 0.5, 1.0), (1.0, -1.0)),
    3: ((0.0, 0.25, 0.75, 1.0), (1.0, -1.0, 1.0)),
}


@dataclass(frozen=True)
class BangBang(PiecewiseProfile):
    """The minimum-time rest-to-rest profile under ``abs(u) <= U`` (bang-bang).

    Order 2: ``p''(s) = 4`` on ``[0, 1/2)`` and ``-4`` on ``[1/2, 1]``: full
    acceleration, then full braking, so the input is ``+-4 D / T**2``; energy
    coefficient ``16``, peak coefficient ``4``, so the shortest phase under
    ``abs(u) <= U`` lasts ``2 sqrt(abs(D) / U)``, the time-optimal value. Order 1:
    a constant input (``1``, ``1``). Order 3: ``+-32`` switching at ``1/4`` and
    ``3/4`` (``1024``, ``32``). The input jumps at the switches
    (:attr:`discontinuities`), where the simulator restarts. Amplitude ``4 D``
    (the order-2 input during the first half times ``T**2``).
    """

    name: ClassVar[str] = "bang_bang"
    orders: ClassVar[tuple[int, ...] | None] = (1, 2, 3)

    def shape_pieces(self, order: int) -> tuple[tuple[float, float, qp.Coeffs], ...]:
        cuts, signs = _BANG_PATTERNS[order]
        # Integrate the +-1 pattern order times piece by piece, then normalise p(1) = 1.
        P = np.polynomial.polynomial
        pieces: list[tuple[float, float, FloatArray]] = []
        state = np.zeros(order)  # p, p', ..., p^(order-1) at the piece start
        for (s0, s1), sign in zip(itertools.pairwise(cuts), signs, strict=True):
            # Polynomial in (s - s0): Taylor terms of the state plus sign (s - s0)**k / k!
            local = np.zeros(order + 1)
            for d in range(order):
                local[d] = state[d] / math.factorial(d)
            local[order] = sign / math.factorial(order)
            # Re-expand in global s: substitute (s - s0).
            glob: Any = np.zeros(1)
            for m, coef in enumerate(local):
                glob = P.polyadd(glob, coef * P.polypow([-s0, 1.0], m))
            pieces.append((s0, s1, np.asarray(glob, dtype=np.float64)))
            h = s1 - s0
            state = np.array(
                [
                    sum(local[m] * math.perm(m, d) * h ** (m - d) for m in range(d, order + 1))
                    for d in range(order)
                ]
            )
        total = state[0]
        return tuple((s0, s1, (c / total)[:, None]) for s0, s1, c in pieces)

    def amplitude(self, displacement: float) -> float:
        """``4 D``: at order 2 the input is ``+4 D / T**2`` then ``-4 D / T**2``."""
        return 4.0 * displacement


_REGISTRY: dict[str, Callable[..., Profile]] = {}


def register_profile(name: str, factory: Callable[..., Profile]) -> None:
    """Register ``factory(**params)`` under ``name`` (used by plan files and ``profile=``)."""
    if name in _REGISTRY:
        raise ValueError(f"a profile named {name!r} is already registered")
    _REGISTRY[name] = factory


def available_profiles() -> tuple[str, ...]:
    """Names of the registered profiles."""
    return tuple(sorted(_REGISTRY))


def get_profile(spec: Profile | str | Mapping[str, Any]) -> Profile:
    """Resolve a profile from an instance, a registered name, or ``{"name": ..., **params}``.

    Raises
    ------
    ValueError
        If the name is not registered or the parameters are rejected.
    TypeError
        If ``spec`` is of none of the accepted kinds.
    """
    if isinstance(spec, str):
        name, params = spec, {}
    elif isinstance(spec, Mapping):
        params = dict(spec)
        name = params.pop("name", None)
        if not isinstance(name, str):
            raise ValueError(f"a profile mapping needs a string 'name', got {spec!r}")
    elif isinstance(spec, Profile):
        return spec
    else:
        raise TypeError(
            f"profile must be a Profile, a name or a mapping, got {type(spec).__name__}"
        )
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"unknown profile {name!r}; available: {', '.join(available_profiles())}"
        ) from None
    try:
        return factory(**params)
    except TypeError as exc:
        raise ValueError(f"bad parameters for profile {name!r}: {exc}") from exc


def min_duration(
    profile: Profile | str, displacement: float, max_input: float, *, order: int = 2
) -> float:
    """Shortest duration of a phase moving by ``displacement`` with ``abs(u) <= max_input``.

    Parameters
    ----------
    profile : Profile or str
    displacement : float
        Displacement ``D`` of the phase (same unit as the moved coordinate).
    max_input : float
        Bound ``U > 0`` on the absolute input (coordinate unit per s**order).
    order : int
        Order of the chain (2 for the paper's system).

    Returns
    -------
    float
        ``(peak_coefficient_at(order) * abs(D) / U)**(1 / order)`` in seconds
        (0 when ``D = 0``).
    """
    prof = get_profile(profile)
    bound = positive_float(max_input, "max_input")
    ratio = (
        prof.peak_coefficient_at(order) * abs(finite_float(displacement, "displacement")) / bound
    )
    return math.sqrt(ratio) if order == 2 else float(ratio ** (1.0 / order))


register_profile("sinusoid", Sinusoid)
register_profile("min_energy", MinimumEnergy)
register_profile("bang_bang", BangBang)
