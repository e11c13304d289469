"""The paper's numerical example and its published values.

Ito's example plans from ``z(0) = (3, 0.5, 1, 0, 0, 0)`` to ``z(4T) = 0`` with
``T = 1``, ``w = 2 pi`` and the input law of its equation (contr-input4case2b)::

    [0, T]:   u1 = 0,                 u2 =  a1 w^2 sin(w t)
    (T, 2T]:  u1 = -a2 w^2 sin(w t),  u2 = 0
    (2T, 3T]: u1 = 0,                 u2 = -a3 w^2 sin(w t)
    (3T, 4T]: u1 = -a4 w^2 sin(w t),  u2 = 0

with ``a1 = 0.5/(2 pi)``, ``a2 = a3 = 1/(2 pi)``, ``a4 = 2/(2 pi)``.
:func:`paper_input_law` is that law written out literally (absolute time, the
paper's signs), independent of :class:`~chainedform.segments.Phase`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray
from .planners import plan
from .plans import Plan

__all__ = [
    "PAPER_AMPLITUDES",
    "PAPER_ENERGY",
    "PAPER_GOAL",
    "PAPER_INPUTS",
    "PAPER_PEAKS",
    "PAPER_POSITIONS",
    "PAPER_START",
    "ComparisonRow",
    "compare_with_paper",
    "paper_example",
    "paper_input_law",
]

PAPER_START = (3.0, 0.5, 1.0)
PAPER_GOAL = (0.0, 0.0, 0.0)
#: Signed amplitudes of the four phases: u = a w^2 sin(w t) on the moving input.
PAPER_AMPLITUDES = (
    0.5 / (2 * math.pi),
    -1.0 / (2 * math.pi),
    -1.0 / (2 * math.pi),
    -2.0 / (2 * math.pi),
)
#: Moving input of each of the four phases.
PAPER_INPUTS = (2, 1, 2, 1)
#: Positions (xi1, xi2, xi3) at t = 1, 2, 3, 4 (velocities are zero there).
PAPER_POSITIONS = {
    1.0: (3.0, 1.0, 1.0),
    2.0: (2.0, 1.0, 0.0),
    3.0: (2.0, 0.0, 0.0),
    4.0: (0.0, 0.0, 0.0),
}
#: Exact energy 2 pi^2 * (0.5^2 + 1 + 1 + 2^2) of the paper's inputs.
PAPER_ENERGY = 2 * math.pi**2 * 6.25
#: Peak |u1| and |u2|.
PAPER_PEAKS = (4 * math.pi, 2 * math.pi)


def paper_example() -> Plan:
    """Our state-switching plan of the paper's example (four phases, T = 1 s each)."""
    result: Plan = plan(
        PAPER_START, PAPER_GOAL, method="state_switching", switch_value=1.0, phase_duration=1.0
    )
    return result


def paper_input_law(t: ArrayLike) -> FloatArray:
    """The paper's inputs, written as in its equation; shape ``t.shape + (2,)``.

    Right-continuous at the switches (the paper's intervals are left-open; the
    inputs vanish there, so both conventions agree).
    """
    t = np.asarray(t, dtype=np.float64)
    w = 2 * math.pi
    a1, a2, a3, a4 = 0.5 / (2 * math.pi), 1 / (2 * math.pi), 1 / (2 * math.pi), 2 / (2 * math.pi)
    sw = w**2 * np.sin(w * t)
    u = np.zeros((*t.shape, 2))
    p1 = t < 1.0
    p2 = (t >= 1.0) & (t < 2.0)
    p3 = (t >= 2.0) & (t < 3.0)
    p4 = t >= 3.0
    u[..., 1] = np.where(p1, a1 * sw, 0.0) + np.where(p3, -a3 * sw, 0.0)
    u[..., 0] = np.where(p2, -a2 * sw, 0.0) + np.where(p4, -a4 * sw, 0.0)
    return u


@dataclass(frozen=True)
class ComparisonRow:
    """One row of :func:`compare_with_paper`: a quantity, ours, the paper's, and |diff|."""

    quantity: str
    ours: float
    paper: float

    @property
    def difference(self) -> float:
        return abs(self.ours - self.paper)


def compare_with_paper(
    our_plan: Plan | None = None, *, simulate_check: bool = True
) -> list[ComparisonRow]:
    """Compare a plan of the example with the paper's published values.

    Rows: amplitudes a1..a4 (signed), positions at t = 1, 2, 3, 4 (and the largest
    velocity there), the energy, peaks, the final error, and (when
    ``simulate_check``) the largest deviation between our exact trajectory and an
    independent integration of the paper's literal input law.
    """
    from .simulate import simulate

    p = paper_example() if our_plan is None else our_plan
    rows: list[ComparisonRow] = []
    for k, (seg, a_paper, moving) in enumerate(
        zip(p.segments, PAPER_AMPLITUDES, PAPER_INPUTS, strict=False), start=1
    ):
        rows.append(ComparisonRow(f"a{k} (on u{moving})", float(seg.amplitude), a_paper))  # type: ignore[attr-defined]
        rows.append(ComparisonRow(f"phase {k} input", float(seg.input), float(moving)))  # type: ignore[attr-defined]
    times = np.array(sorted(PAPER_POSITIONS))
    z = p.states(times)
    for t, zi in zip(times, z, strict=True):
        for j, name in enumerate(("xi1", "xi2", "xi3")):
            rows.append(ComparisonRow(f"{name}(t={t:g})", float(zi[j]), PAPER_POSITIONS[t][j]))
        rows.append(ComparisonRow(f"max |velocity|(t={t:g})", float(np.max(np.abs(zi[3:]))), 0.0))
    rows.append(ComparisonRow("energy", p.energy(), PAPER_ENERGY))
    peaks = p.peak_inputs()
    rows.append(ComparisonRow("peak |u1|", float(peaks[0]), PAPER_PEAKS[0]))
    rows.append(ComparisonRow("peak |u2|", float(peaks[1]), PAPER_PEAKS[1]))
    rows.append(ComparisonRow("final error", float(np.max(np.abs(p.final_state))), 0.0))
    if simulate_check:
        grid = p.time_grid(401)
        sim = simulate(
            paper_input_law,
            np.array([*PAPER_START, 0, 0, 0]),
            grid,
            t_span=(0.0, 4.0),
            breakpoints=[1.0, 2.0, 3.0],
        )
        dev = float(np.max(np.abs(sim.states - p.states(grid))))
        rows.append(ComparisonRow("paper's input law, integrated, vs our plan", dev, 0.0))
    return rows
