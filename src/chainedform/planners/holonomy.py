"""Holonomy extraction (reconstruction), ``method="holonomy"``.

A **reconstruction** of the approach of M. Ito, "Motion planning of a second-order
nonholonomic chained form system based on holonomy extraction", Electronics
8(11):1337, 2019, made from that paper's abstract only (its formulas were not
available); it is not claimed to be the published algorithm.

A pair of in-phase cosine inputs over one period ``T = 2 pi / w``,
``u1 = a1 w**2 cos(w t)`` and ``u2 = a2 w**2 cos(w t)``
(:class:`~chainedform.harmonic.HarmonicSegment`), brings ``xi1``, ``xi2`` and
their velocities back (from rest) and, whatever ``xi2(0)``, changes
``xi3' `` by ``-pi a1 a2 w`` and ``xi3`` by ``xi3'(0) T - pi**2 a1 a2``. The
pairs ``(a1, a2)`` then ``(-a1, a2)`` cancel the velocity change and move
``xi3`` by ``-2 pi**2 a1 a2``: a net motion extracted from the holonomy of
the loop. The planner, between equilibria:

1. ``u1`` alone moves ``xi1`` to its goal (``xi3`` moves by ``xi2(0)`` times
   that displacement);
2. ``u2`` alone moves ``xi2`` to its goal;
3. two cosine pairs move ``xi3`` by what remains, ``D3``, with
   ``a1 a2 = -D3 / (2 pi**2)``.

``a2`` is free: by default ``abs(a1) = abs(a2)``, which minimises the energy
of the pairs, with the sign of ``a2`` chosen so that the sweep of ``xi2``
(``[xi2, xi2 + 2 a2]``) heads towards zero.
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from .._validation import duration_float, magnitude_float
from ..harmonic import HarmonicSegment
from ..plans import Plan
from ..problem import Problem
from ..profiles import Profile, get_profile
from ..segments import Phase, Segment
from ._capabilities import PAPER_MODEL, Capabilities
from ._registry import plan, register_planner
from ._verify import verify_plan

__all__ = ["holonomy", "pair_amplitudes"]


def pair_amplitudes(
    displacement: float, xi2_level: float, xi2_amplitude: float | None = None
) -> tuple[float, float]:
    """Amplitudes ``(a1, a2)`` of the first pair that moves ``xi3`` by ``displacement``.

    Parameters
    ----------
    displacement : float
        Net change ``D3`` of ``xi3`` over the two pairs.
    xi2_level : float
        ``xi2`` during the pairs (only used to pick the default sign of ``a2``).
    xi2_amplitude : float, optional
        ``a2`` (non-zero); by default ``sqrt(abs(D3) / (2 pi**2))`` signed
        against ``xi2_level``, which balances ``abs(a1) = abs(a2)``.

    Returns
    -------
    (float, float)
        ``a1 = -D3 / (2 pi**2 a2)`` and ``a2``; ``(0, 0)`` when ``D3 = 0``.
    """
    if displacement == 0.0:
        return 0.0, 0.0
    if xi2_amplitude is None:
        a2 = math.sqrt(abs(displacement)) / (math.sqrt(2.0) * math.pi)  # no underflow
        a2 = -a2 if xi2_level > 0.0 else a2
    else:
        a2 = xi2_amplitude
    return -displacement / (2.0 * math.pi**2 * a2), a2


def holonomy(start: ArrayLike, goal: ArrayLike, **options: Any) -> Plan:
    """Holonomy-extraction plan: ``plan(start, goal, method="holonomy", **options)``."""
    return cast(Plan, plan(start, goal, method="holonomy", **options))


def solve_holonomy(
    problem: Problem,
    *,
    phase_duration: float = 1.0,
    pair_duration: float = 1.0,
    xi2_amplitude: float | None = None,
    profile: Profile | str = "sinusoid",
) -> Plan:
    """Holonomy-extraction plan (a reconstruction, see the module docstring).

    Parameters
    ----------
    problem : Problem
        Rest to rest on the paper's system.
    phase_duration : float, default 1.0
        Duration in s of the ``u1`` phase and of the ``u2`` phase.
    pair_duration : float, default 1.0
        Period ``T`` in s of each cosine pair.
    xi2_amplitude : float, optional
        ``a2`` of the pairs (non-zero; ``xi2`` sweeps ``[xi2, xi2 + 2 a2]``);
        default: energy-optimal ``abs(a1) = abs(a2)``.
    profile : Profile or str, default "sinusoid"
        Rest-to-rest profile of the two single-input phases.

    Returns
    -------
    Plan
        Up to two :class:`~chainedform.segments.Phase` segments followed by two
        :class:`~chainedform.harmonic.HarmonicSegment`; steps with nothing to do
        are dropped. ``meta`` holds ``method``, ``goal``, the options, ``a1``,
        ``a2`` and ``xi3_displacement`` (``D3``).

    Raises
    ------
    ValueError, TypeError
        For malformed states, non-positive durations or ``xi2_amplitude = 0``.
    """
    p0, pf = problem.start_positions, problem.goal_positions
    t_phase = duration_float(phase_duration, "phase_duration")
    t_pair = duration_float(pair_duration, "pair_duration")
    a2_opt = None
    if xi2_amplitude is not None:
        a2_opt = magnitude_float(xi2_amplitude, "xi2_amplitude", nonzero=False)
        if a2_opt == 0.0:
            raise ValueError(
                "xi2_amplitude must be non-zero (a1 = -D3 / (2 pi^2 a2)); "
                "leave it unset for the energy-optimal choice"
            )
    prof = get_profile(profile)
    x1, x2, x3 = (float(v) for v in p0)
    g1, g2, g3 = (float(v) for v in pf)
    d1, d2 = g1 - x1, g2 - x2
    d3 = g3 - x3 - x2 * d1
    a1, a2 = pair_amplitudes(d3, g2, a2_opt)
    segments: list[Segment] = []
    t = 0.0
    for moving, disp in ((1, d1), (2, d2)):
        if disp != 0.0:
            segments.append(Phase(moving, t, t_phase, disp, prof))
            t += t_phase
    if d3 != 0.0:
        segments.append(HarmonicSegment(t, t_pair, a1, a2))
        segments.append(HarmonicSegment(t + t_pair, t_pair, -a1, a2))
    meta: dict[str, Any] = {
        "method": "holonomy",
        "goal": [g1, g2, g3, 0.0, 0.0, 0.0],
        "phase_duration": t_phase,
        "pair_duration": t_pair,
        "xi2_amplitude": a2_opt,
        "profile": prof.name,
        "a1": a1,
        "a2": a2,
        "xi3_displacement": d3,
    }
    result = Plan(np.array([x1, x2, x3, 0.0, 0.0, 0.0]), tuple(segments), meta=meta)
    return verify_plan(
        result,
        problem,
        "holonomy",
        hint="the cosine pairs cancel poorly at this scale; give xi2_amplitude near the "
        "problem's xi2, or use method='state_switching'",
    )


register_planner(
    "holonomy",
    solve_holonomy,
    options={"phase_duration", "pair_duration", "xi2_amplitude", "profile"},
    capabilities=Capabilities(models=PAPER_MODEL),
    summary="holonomy extraction (reconstruction): u1, u2, then two cosine pairs for xi3",
)
