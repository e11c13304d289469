"""Segments in which both inputs are in-phase cosines over one period.

On a segment of duration ``T`` with ``w = 2 pi / T``::

    u1(tau) = a1 w**2 cos(w tau),    u2(tau) = a2 w**2 cos(w tau)

``xi1`` and ``xi2`` oscillate, ``xi_i(tau) = xi_i(0) + xi_i'(0) tau + a_i (1 - cos(w tau))``,
and come back to their start values and velocities after the period (from
rest). On the paper's system, integrating ``xi3'' = xi2 u1`` from any ``z0`` gives
(the flow itself is computed by the exact engine of :mod:`chainedform._flow`, on
every chained form)::

    xi3'(tau) = v3 + a1 w (x2 + a2) sin(w tau) + a1 v2 (w tau sin(w tau) + cos(w tau) - 1)
                - a1 a2 (w**2 tau / 2 + w sin(2 w tau) / 4)
    xi3(tau)  = x3 + v3 tau + a1 (x2 + a2) (1 - cos(w tau))
                + a1 v2 (2 sin(w tau) / w - tau cos(w tau) - tau)
                - a1 a2 (w**2 tau**2 / 4 + (1 - cos(2 w tau)) / 8)

so over one period ``delta xi3' = -pi a1 a2 w`` and
``delta xi3 = v3 T - pi**2 a1 a2 - 2 a1 v2 T``, whatever ``xi2(0)``: the
holonomy that :func:`chainedform.planners.holonomy.holonomy` extracts.

Plan-file entry: ``{"kind": "harmonic", "start": t0, "duration": T, "a1": a1, "a2": a2}``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from ._flow import InputPiece
from ._validation import FloatArray, finite_float, positive_float
from .errors import PlanFormatError
from .model import ChainedForm
from .segments import SegmentBase, register_segment_kind

__all__ = ["HarmonicSegment"]


@dataclass(frozen=True)
class HarmonicSegment(SegmentBase):
    """Both inputs ``a_i w**2 cos(w tau)`` with ``w = 2 pi / duration`` (one period).

    Parameters
    ----------
    start : float
        Start time in s.
    duration : float
        Period ``T > 0`` in s.
    a1, a2 : float
        Amplitudes of the ``xi1`` and ``xi2`` oscillations (position units).
    """

    start: float
    duration: float
    a1: float
    a2: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite_float(self.start, "start"))
        object.__setattr__(self, "duration", positive_float(self.duration, "duration"))
        object.__setattr__(self, "a1", finite_float(self.a1, "a1"))
        object.__setattr__(self, "a2", finite_float(self.a2, "a2"))

    @property
    def kind(self) -> str:
        return "harmonic"

    @property
    def frequency(self) -> float:
        """Angular frequency ``w = 2 pi / T`` in rad/s."""
        return 2.0 * np.pi / self.duration

    def describe(self) -> str:
        """``"harmonic"``."""
        return "harmonic"

    @cached_property
    def _pieces(self) -> tuple[InputPiece, ...]:
        w2 = self.frequency**2
        # cos(2 pi x) = (e^(i 2 pi x) + e^(-i 2 pi x)) / 2
        u1 = np.array([[0.5, 0.0, 0.5]]) * self.a1 * w2
        u2 = np.array([[0.5, 0.0, 0.5]]) * self.a2 * w2
        return (InputPiece(0.0, self.duration, u1, u2, 2.0 * np.pi),)

    def input_pieces(self) -> tuple[InputPiece, ...]:
        """One piece: both inputs one cosine period."""
        return self._pieces

    def energy(self) -> float:
        """Exact ``integral (u1**2 + u2**2) = (a1**2 + a2**2) w**4 T / 2``."""
        return (self.a1**2 + self.a2**2) * self.frequency**4 * self.duration / 2.0

    def peak_inputs(self) -> FloatArray:
        """Exact ``(abs(a1), abs(a2)) w**2``, shape ``(2,)``."""
        return np.array([abs(self.a1), abs(self.a2)]) * self.frequency**2

    def shifted(self, start: float) -> HarmonicSegment:
        return HarmonicSegment(start, self.duration, self.a1, self.a2)

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "start": self.start,
            "duration": self.duration,
            "a1": self.a1,
            "a2": self.a2,
        }

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], model: ChainedForm | None = None
    ) -> HarmonicSegment:
        """Read the dictionary written by :meth:`to_dict`."""
        try:
            return cls(data["start"], data["duration"], data["a1"], data["a2"])
        except KeyError as exc:
            raise PlanFormatError(f"a harmonic segment lacks {exc.args[0]!r}") from None


register_segment_kind("harmonic", HarmonicSegment.from_dict)
