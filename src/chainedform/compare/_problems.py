"""Seeded benchmark problems of the comparison campaign."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import FloatArray, as_float_array, finite_float, positive_float
from ..paper import PAPER_GOAL, PAPER_START

__all__ = ["PROBLEM_KINDS", "Problem", "make_problems", "paper_problem"]

#: ``"paper"``: the paper's example; ``"rest"``: rest to rest; ``"moving"``: a moving start.
PROBLEM_KINDS = ("paper", "rest", "moving")

#: The paper's example: four phases of 1 s.
PAPER_DURATION = 4.0


@dataclass(frozen=True, eq=False)
class Problem:
    """One planning problem: move from ``start`` to the equilibrium ``goal`` in ``duration``.

    Parameters
    ----------
    index : int
        Position in the campaign (0 is the paper's example when included).
    kind : {"paper", "rest", "moving"}
        How the problem was made.
    start : array_like, shape (6,)
        Start state (velocities non-zero only for ``"moving"``).
    goal : array_like, shape (6,)
        Goal equilibrium (zero velocities).
    duration : float
        Total duration ``T`` in s given to every method.
    """

    index: int
    kind: str
    start: FloatArray
    goal: FloatArray
    duration: float

    def __post_init__(self) -> None:
        if isinstance(self.index, bool) or not isinstance(self.index, (int, np.integer)):
            raise TypeError(f"index must be an integer, got {self.index!r}")
        object.__setattr__(self, "index", int(self.index))
        if self.kind not in PROBLEM_KINDS:
            raise ValueError(f"kind must be one of {', '.join(PROBLEM_KINDS)}, got {self.kind!r}")
        for name in ("start", "goal"):
            arr = as_float_array(getattr(self, name), name)
            if arr.shape != (6,):
                raise ValueError(f"{name} must have shape (6,), got {arr.shape}")
            arr = arr.copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if np.any(self.goal[3:] != 0.0):
            raise ValueError("goal must be an equilibrium (zero velocities)")
        object.__setattr__(self, "duration", positive_float(self.duration, "duration"))

    @property
    def at_rest(self) -> bool:
        """Whether the start is an equilibrium."""
        return bool(np.all(self.start[3:] == 0.0))

    def to_dict(self) -> dict[str, Any]:
        """JSON/CSV-friendly description."""
        return {
            "problem": self.index,
            "kind": self.kind,
            "start": [float(v) for v in self.start],
            "goal": [float(v) for v in self.goal],
            "duration": self.duration,
        }


def paper_problem(index: int = 0) -> Problem:
    """The paper's example: ``(3, 0.5, 1)`` at rest to the origin in 4 s."""
    return Problem(
        index,
        "paper",
        np.array([*PAPER_START, 0.0, 0.0, 0.0]),
        np.array([*PAPER_GOAL, 0, 0, 0]),
        4.0,
    )


def _positions(rng: np.random.Generator, scale: float) -> FloatArray:
    return np.asarray(rng.uniform(-scale, scale, size=3), dtype=np.float64)


def make_problems(
    n: int,
    *,
    seed: int = 0,
    duration: float = PAPER_DURATION,
    moving_fraction: float = 0.25,
    position_scale: float = 2.0,
    velocity_scale: float = 1.0,
    include_paper: bool = True,
) -> tuple[Problem, ...]:
    """A reproducible set of problems: the paper's example, then ``n`` random ones.

    Parameters
    ----------
    n : int
        Number of random problems (``>= 0``).
    seed : int
        Seed of :func:`numpy.random.default_rng`; the same seed gives the same problems.
    duration : float, default 4.0
        Total duration ``T`` in s of every random problem (the paper's example keeps 4 s).
    moving_fraction : float in [0, 1], default 0.25
        Expected share of random problems whose start has non-zero velocities.
    position_scale : float, default 2.0
        Start and goal positions are uniform in ``[-scale, scale]**3``.
    velocity_scale : float, default 1.0
        Start velocities of moving problems are uniform in ``[-scale, scale]**3``.
    include_paper : bool, default True
        Put the paper's example first (index 0).

    Returns
    -------
    tuple of Problem
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n (the number of random problems) must be an integer >= 0, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be an integer, got {seed!r}")
    T = positive_float(duration, "duration")
    frac = finite_float(moving_fraction, "moving_fraction")
    if not 0.0 <= frac <= 1.0:
        raise ValueError(f"moving_fraction must lie in [0, 1], got {frac!r}")
    pscale = positive_float(position_scale, "position_scale")
    vscale = positive_float(velocity_scale, "velocity_scale")
    rng = np.random.default_rng(int(seed))
    problems: list[Problem] = [paper_problem(0)] if include_paper else []
    for _ in range(int(n)):
        start = np.zeros(6)
        goal = np.zeros(6)
        start[:3] = _positions(rng, pscale)
        goal[:3] = _positions(rng, pscale)
        moving = bool(rng.uniform() < frac)
        if moving:
            start[3:] = rng.uniform(-vscale, vscale, size=3)
        problems.append(Problem(len(problems), "moving" if moving else "rest", start, goal, T))
    return tuple(problems)
