"""Segments in which both inputs are polynomials of normalised time.

On a segment of duration ``T`` with ``s = tau / T in [0, 1]``::

    u1(tau) = sum_i a_i s**i,    u2(tau) = sum_i b_i s**i

Every state of any chained form is then a polynomial in ``s``, so the flow is
exact: ``xi1`` and ``xi2`` integrate their input ``k`` times, and
``xi_j^(k) = xi_{j-1} u1`` integrates the product polynomial ``k`` times
(:mod:`chainedform._flow`). Piecewise-constant inputs (an optimal-control
transcription) are the case of degree 0.

Plan-file entry: ``{"kind": "polynomial", "start": t0, "duration": T,
"u1": [a_0, a_1, ...], "u2": [b_0, b_1, ...]}``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from . import _quasipoly as qp
from ._equality import fields_equal, fields_hash
from ._flow import InputPiece, pieces_energy
from ._validation import FloatArray, as_float_array, finite_float, positive_float
from .errors import PlanFormatError
from .model import ChainedForm
from .segments import SegmentBase, register_segment_kind

__all__ = ["PolynomialSegment"]


@dataclass(frozen=True, eq=False)
class PolynomialSegment(SegmentBase):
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

    @classmethod
    def _trusted(
        cls, start: float, duration: float, u1: FloatArray, u2: FloatArray
    ) -> PolynomialSegment:
        """Build without validation, for planners whose numbers are already checked.

        ``start`` and ``duration > 0`` must be finite Python floats, ``u1`` and ``u2``
        non-empty, finite, read-only 1-D float64 arrays that nobody writes to.
        """
        seg = object.__new__(cls)
        fields = seg.__dict__  # item stores: a frozen dataclass refuses attribute stores
        fields["start"] = start
        fields["duration"] = duration
        fields["u1"] = u1
        fields["u2"] = u2
        return seg

    def __eq__(self, other: object) -> bool:
        # The coefficient arrays compare by shape and value (dataclass equality cannot).
        return fields_equal(self, other)

    def __hash__(self) -> int:
        return fields_hash(self)

    @property
    def kind(self) -> str:
        return "polynomial"

    def describe(self) -> str:
        """``"polynomial"``."""
        return "polynomial"

    @cached_property
    def _pieces(self) -> tuple[InputPiece, ...]:
        return (InputPiece(0.0, self.duration, self.u1[:, None], self.u2[:, None], 0.0),)

    def input_pieces(self) -> tuple[InputPiece, ...]:
        """One piece: both inputs as polynomials in ``s``."""
        return self._pieces

    @cached_property
    def _peaks(self) -> tuple[float, float]:
        return qp.abs_max(self.u1[:, None], 0.0), qp.abs_max(self.u2[:, None], 0.0)

    def peak_inputs(self) -> FloatArray:
        """Exact ``(max abs(u1), max abs(u2))`` over the segment, shape ``(2,)``."""
        return np.array(self._peaks)

    @cached_property
    def _energy(self) -> float:
        return pieces_energy(self._pieces)

    def energy(self) -> float:
        """Exact ``integral (u1**2 + u2**2) dtau`` over the segment."""
        return self._energy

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
    def from_dict(
        cls, data: Mapping[str, Any], model: ChainedForm | None = None
    ) -> PolynomialSegment:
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
