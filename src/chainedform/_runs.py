"""Private: a plan's segments grouped into the runs shown in tables and figures.

An optimal-control plan is tens or hundreds of consecutive polynomial pieces (one per
interval of its grid); tables and figures show such a run as one entry, "u (N pieces)".
Every other segment (a phase, a harmonic pair, a Fourier stage) is a run of its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .segments import Segment

__all__ = ["GROUPED_KINDS", "SegmentRun", "segment_runs"]

#: Segment kinds whose consecutive pieces form one run.
GROUPED_KINDS = frozenset({"polynomial"})


@dataclass(frozen=True)
class SegmentRun:
    """Consecutive segments ``segments[first:stop]`` shown as one entry.

    Parameters
    ----------
    first, stop : int
        Index of the first segment and one past the last.
    label : str
        ``segment.describe()`` for one segment, ``"u (N pieces)"`` for a grouped run.
    start, end : float
        Start time of the first segment and end time of the last, in s.
    """

    first: int
    stop: int
    label: str
    start: float
    end: float

    @property
    def count(self) -> int:
        """Number of segments in the run."""
        return self.stop - self.first

    @property
    def duration(self) -> float:
        """Duration of the run in s."""
        return self.end - self.start


def segment_runs(segments: Sequence[Segment]) -> tuple[SegmentRun, ...]:
    """The runs of ``segments``: consecutive pieces of a grouped kind together, every other
    segment alone."""
    runs: list[SegmentRun] = []
    k = 0
    while k < len(segments):
        stop = k + 1
        kind = segments[k].kind
        if kind in GROUPED_KINDS:
            while stop < len(segments) and segments[stop].kind == kind:
                stop += 1
        count = stop - k
        label = segments[k].describe() if count == 1 else f"u ({count} pieces)"
        runs.append(SegmentRun(k, stop, label, float(segments[k].start), segments[stop - 1].end))
        k = stop
    return tuple(runs)
