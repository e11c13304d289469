"""Private: the checks every state-switching plan passes before it is returned.

The rest-to-rest phases of a plan start at rest, so their exact end map is the
displacement algebra of the state switching (any order ``k``, length 3): a
``u2`` phase moves ``xi2`` by ``D``; a ``u1`` phase moves ``xi1`` by ``D`` and
``xi3`` by ``xi2 D`` (``(xi3 - xi2 xi1)^(k) = 0`` while ``xi2`` is held); every
derivative comes back to rest. Composing it in floating point from the start
(or the brake's end) shows whether rounding kept the plan on the goal; the input
bounds are checked on the exact peaks of the plan's segments.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._validation import FloatArray
from ..errors import SolverError
from ..segments import Phase
from ._verify import GOAL_RTOL, TINY_SCALE

__all__ = [
    "TINY_SCALE",
    "check_input_bounds",
    "check_landing",
    "level_conditioning",
    "rest_to_rest_end",
]


def rest_to_rest_end(
    positions: Sequence[float], phases: Sequence[Phase]
) -> tuple[tuple[float, float, float], float, float]:
    """End positions of rest-to-rest phases from rest, the largest ``abs(xi2)`` and how far
    ``xi1`` moves.

    Parameters
    ----------
    positions : sequence of 3 floats
        ``(xi1, xi2, xi3)`` at rest where the phases begin.
    phases : sequence of Phase

    Returns
    -------
    end : (float, float, float)
        ``(xi1, xi2, xi3)`` after the phases.
    max_abs_xi2 : float
        The largest ``abs(xi2)`` at the phase boundaries (the profiles are monotone).
    moved : float
        ``sum abs(D)`` over the ``u1`` phases (for :func:`level_conditioning`).
    """
    x1, x2, x3 = positions
    top = abs(x2)
    moved = 0.0
    for seg in phases:
        d = seg.displacement
        if seg.input == 2:
            x2 += d
            if abs(x2) > top:
                top = abs(x2)
        else:
            x3 += x2 * d
            x1 += d
            moved += abs(d)
    return (x1, x2, x3), top, moved


def check_landing(
    positions: Sequence[float],
    phases: Sequence[Phase],
    goal: Sequence[float],
    scale: float,
) -> tuple[float, float, float, float]:
    """Raise :class:`~chainedform.SolverError` unless the phases end at ``goal``.

    ``positions`` and ``goal`` are 3 floats each; ``scale`` is the problem's scale
    (:func:`._verify.problem_scale`, the same for ``xi1..xi3``). Returns the end error,
    the relative error, the largest ``abs(xi2)`` along the phases and how far ``xi1``
    moves (see :func:`rest_to_rest_end`).
    """
    (e1, e2, e3), top, moved = rest_to_rest_end(positions, phases)
    g1, g2, g3 = goal
    error = max(abs(e1 - g1), abs(e2 - g2), abs(e3 - g3))
    relative = error / scale
    if not relative <= GOAL_RTOL:
        raise SolverError(
            f"the state-switching plan misses the goal by {error!r} (relative "
            f"{relative:.3g} > {GOAL_RTOL:g} of the problem's scale): its levels are too far "
            "from the problem's xi2 for floating point; give a switch_value near the start's "
            "or the goal's xi2, or use sequence='three_phase' (levels at the start's and the "
            "goal's xi2)"
        )
    return error, relative, top, moved


def level_conditioning(moved: float, x2: float, g2: float, scale3: float) -> float:
    """How much the evaluated flow may lose to rounding, relative to ``xi3``'s scale.

    A level reached from ``xi2`` of magnitude ``L = max(abs(xi2_0), abs(xi2_f))`` carries a
    rounding of about ``eps L``, which ``u1`` phases moving ``xi1`` by ``moved`` in all
    (``sum abs(D)``, :func:`rest_to_rest_end`) carry into ``xi3`` as ``eps L moved``: large
    when the level is far below the problem's ``xi2``.
    """
    return 2.0**-52 * max(abs(x2), abs(g2)) * moved / scale3


def check_input_bounds(peaks: FloatArray, bounds: tuple[float, float] | None, rtol: float) -> None:
    """Raise :class:`~chainedform.SolverError` if the exact peaks exceed ``bounds``."""
    if bounds is not None and (
        peaks[0] > bounds[0] * (1.0 + rtol) or peaks[1] > bounds[1] * (1.0 + rtol)
    ):  # pragma: no cover - the durations are chosen to meet the bounds
        raise SolverError(f"internal error: peaks {np.asarray(peaks).tolist()} exceed {bounds}")
