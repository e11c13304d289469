"""Segments in which both inputs are polynomials of normalised time.

On a segment of duration ``T`` with ``s = tau / T in [0, 1]``::

    u1(tau) = sum_i a_i s**i,    u2(tau) = sum_i b_i s**i

Every state is then a polynomial in ``s``, so the flow is exact: ``xi1`` and
``xi2`` integrate their input twice, and ``xi3'' = xi2 u1`` integrates the
product polynomial twice. Piecewise-constant inputs (an optimal-control
transcription) are the case of degree 0.

Plan-file entry: ``{"kind": "polynomial", "start": t0, "duration": T,
"u1": [a_0, a_1, ...], "u2": [b_0, b_1, ...]}``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.polynomial import polynomial as P
from numpy.typing import ArrayLike

from ._validation import FloatArray, as_float_array, finite_float, positive_float
from .errors import PlanFormatError
from .segments import register_segment_kind

__all__ = ["PolynomialSegment"]


def _integrate(c: ArrayLike) -> FloatArray:
    """Antiderivative vanishing at ``s = 0`` of power-series coefficients ``c``."""
    return np.asarray(P.polyint(np.asarray(c, dtype=np.float64)), dtype=np.float64)


def _abs_max_on_unit(c: FloatArray) -> float:
    """Exact ``max_{s in [0, 1]} abs(sum c_i s**i)`` (endpoints and critical points)."""
    candidates = [0.0, 1.0]
    if c.size > 2:
        roots = P.polyroots(P.polyder(c))
        candidates.extend(float(r.real) for r in roots if abs(r.imag) < 1e-12 and 0 < r.real < 1)
    return float(np.max(np.abs(P.polyval(np.array(candidates), c))))


@dataclass(frozen=True, eq=False)
class PolynomialSegment:
    """Both inputs polynomial in ``s = tau / duration``.

    Parameters
    ----------
    start : float
        Start time in s.
    duration : float
        Duration ``T > 0`` in s.
    u1, u2 : array_like, shape (K,)
        Power-series coefficients in ``s`` of each input (input units); they
        may differ in length.
    """

    start: float
    duration: float
    u1: FloatArray
    u2: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite_float(self.start, "start"))
        object.__setattr__(self, "duration", positive_float(self.duration, "duration"))
        for name in ("u1", "u2"):
            c = as_float_array(getattr(self, name), name).reshape(-1)
            if c.size == 0:
                c = np.zeros(1)
            c = c.copy()
            c.setflags(write=False)
            object.__setattr__(self, name, c)

    @property
    def kind(self) -> str:
        return "polynomial"

    @property
    def end(self) -> float:
        return self.start + self.duration

    def inputs(self, tau: ArrayLike) -> FloatArray:
        """Inputs at local times ``tau`` (s), shape ``tau.shape + (2,)``."""
        s = np.asarray(tau, dtype=np.float64) / self.duration
        return np.stack([P.polyval(s, self.u1), P.polyval(s, self.u2)], axis=-1)

    def state_polynomials(self, z0: ArrayLike) -> tuple[FloatArray, ...]:
        """Coefficients in ``s`` of the six states from ``z0`` (shape ``(6,)``)."""
        z0 = np.asarray(z0, dtype=np.float64)
        T = self.duration
        out: list[FloatArray] = [np.zeros(1)] * 6
        for pos, vel, u in ((0, 3, self.u1), (1, 4, self.u2)):
            iu = _integrate(u)
            out[vel] = P.polyadd([z0[vel]], T * iu)
            out[pos] = P.polyadd([z0[pos], z0[vel] * T], T * T * _integrate(iu))
        prod = P.polymul(out[1], self.u1)
        ip = _integrate(prod)
        out[5] = P.polyadd([z0[5]], T * ip)
        out[2] = P.polyadd([z0[2], z0[5] * T], T * T * _integrate(ip))
        return tuple(np.asarray(c, dtype=np.float64) for c in out)

    def flow(self, z0: ArrayLike, tau: ArrayLike) -> FloatArray:
        """Exact states from ``z0`` at local times ``tau``: ``tau.shape + (6,)``."""
        s = np.asarray(tau, dtype=np.float64) / self.duration
        return np.stack([P.polyval(s, c) for c in self.state_polynomials(z0)], axis=-1)

    def energy(self) -> float:
        """Exact ``integral (u1**2 + u2**2) dtau = T integral_0^1 (u1**2 + u2**2) ds``."""
        total = 0.0
        for c in (self.u1, self.u2):
            total += float(
                P.polyval(1.0, _integrate(np.asarray(P.polymul(c, c), dtype=np.float64)))
            )
        return self.duration * total

    def peak_inputs(self) -> FloatArray:
        """Exact ``(max abs(u1), max abs(u2))`` over the segment, shape ``(2,)``."""
        return np.array([_abs_max_on_unit(self.u1), _abs_max_on_unit(self.u2)])

    def shifted(self, start: float) -> PolynomialSegment:
        return PolynomialSegment(start, self.duration, self.u1, self.u2)

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "start": self.start,
            "duration": self.duration,
            "u1": [float(v) for v in self.u1],
            "u2": [float(v) for v in self.u2],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PolynomialSegment:
        """Read the dictionary written by :meth:`to_dict`."""
        try:
            return cls(data["start"], data["duration"], data["u1"], data["u2"])
        except KeyError as exc:
            raise PlanFormatError(f"a polynomial segment lacks {exc.args[0]!r}") from None

    @classmethod
    def constant(cls, start: float, duration: float, u: Sequence[float]) -> PolynomialSegment:
        """A segment with constant inputs ``u = (u1, u2)``."""
        return cls(start, duration, np.array([u[0]]), np.array([u[1]]))


register_segment_kind("polynomial", PolynomialSegment.from_dict)
