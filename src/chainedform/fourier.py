"""Segments in which both inputs are finite Fourier series over the segment.

On a segment of duration ``T`` with ``w = 2 pi / T``::

    u_i(tau) = sum_j ( C_ij cos(j w tau) + S_ij sin(j w tau) ),   j = 0..J

(``S_i0`` is ignored). The sinusoidal steering of Murray and Sastry uses such
segments (``u1 = a sin(w tau)``, ``u2 = b cos(q w tau)``), and constant inputs
are the case ``J = 0``. The states of every chained form are then finite sums of
``tau**m cos(j w tau)`` and ``tau**m sin(j w tau)``, computed exactly by
:mod:`chainedform._flow`.

Plan-file entry: ``{"kind": "fourier", "start": t0, "duration": T,
"u1_cos": [...], "u1_sin": [...], "u2_cos": [...], "u2_sin": [...]}``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _quasipoly as qp
from ._equality import fields_equal, fields_hash
from ._flow import InputPiece
from ._validation import FloatArray, as_float_array, finite_float, positive_float
from .errors import PlanFormatError
from .model import ChainedForm
from .segments import SegmentBase, register_segment_kind

__all__ = ["FourierSegment"]

_FIELDS = ("u1_cos", "u1_sin", "u2_cos", "u2_sin")


def _series(cos: FloatArray, sin: FloatArray) -> qp.Coeffs:
    """Quasi-polynomial coefficients (shape ``(1, 2J + 1)``) of a Fourier series in ``x``."""
    half = max(cos.size, sin.size) - 1
    c = np.zeros((1, 2 * half + 1), dtype=np.complex128)
    c[0, half] = cos[0] if cos.size else 0.0
    for j in range(1, half + 1):
        a = cos[j] if j < cos.size else 0.0
        b = sin[j] if j < sin.size else 0.0
        # a cos(t) + b sin(t) = (a - i b)/2 e^(it) + (a + i b)/2 e^(-it)
        c[0, half + j] = 0.5 * (a - 1j * b)
        c[0, half - j] = 0.5 * (a + 1j * b)
    return c


@dataclass(frozen=True, eq=False)
class FourierSegment(SegmentBase):
    """Both inputs finite Fourier series on ``w = 2 pi / duration``.

    Parameters
    ----------
    start : float
        Start time in s.
    duration : float
        Duration ``T > 0`` in s (the fundamental period).
    u1_cos, u1_sin, u2_cos, u2_sin : array_like, shape (J + 1,)
        Coefficients of ``cos(j w tau)`` and ``sin(j w tau)``, ``j = 0..J``, in
        input units; they may differ in length (missing ones are zero).
    """

    start: float
    duration: float
    u1_cos: FloatArray
    u1_sin: FloatArray
    u2_cos: FloatArray
    u2_sin: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite_float(self.start, "start"))
        object.__setattr__(self, "duration", positive_float(self.duration, "duration"))
        for name in _FIELDS:
            c = as_float_array(getattr(self, name), name).reshape(-1)
            c = (c if c.size else np.zeros(1)).copy()
            c.setflags(write=False)
            object.__setattr__(self, name, c)

    @classmethod
    def constant(cls, start: float, duration: float, u: ArrayLike) -> FourierSegment:
        """A segment with constant inputs ``u = (u1, u2)``."""
        u1, u2 = (float(v) for v in np.asarray(u, dtype=np.float64).reshape(2))
        zero = np.zeros(1)
        return cls(start, duration, np.array([u1]), zero, np.array([u2]), zero)

    def __eq__(self, other: object) -> bool:
        # The coefficient arrays compare by shape and value (dataclass equality cannot).
        return fields_equal(self, other)

    def __hash__(self) -> int:
        return fields_hash(self)

    @property
    def kind(self) -> str:
        return "fourier"

    @property
    def frequency(self) -> float:
        """Fundamental angular frequency ``w = 2 pi / T`` in rad/s."""
        return 2.0 * np.pi / self.duration

    def describe(self) -> str:
        """``"fourier"``."""
        return "fourier"

    @cached_property
    def _pieces(self) -> tuple[InputPiece, ...]:
        u1 = _series(self.u1_cos, self.u1_sin)
        u2 = _series(self.u2_cos, self.u2_sin)
        return (InputPiece(0.0, self.duration, u1, u2, 2.0 * np.pi),)

    def input_pieces(self) -> tuple[InputPiece, ...]:
        """One piece: both series over one fundamental period."""
        return self._pieces

    def shifted(self, start: float) -> FourierSegment:
        """The same segment starting at ``start`` (s)."""
        return FourierSegment(start, self.duration, *(getattr(self, f) for f in _FIELDS))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self.kind, "start": self.start, "duration": self.duration}
        for name in _FIELDS:
            out[name] = [float(v) for v in getattr(self, name)]
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], model: ChainedForm | None = None) -> FourierSegment:
        """Read the dictionary written by :meth:`to_dict`."""
        try:
            return cls(data["start"], data["duration"], *(data[f] for f in _FIELDS))
        except KeyError as exc:
            raise PlanFormatError(f"a fourier segment lacks {exc.args[0]!r}") from None


register_segment_kind("fourier", FourierSegment.from_dict)
