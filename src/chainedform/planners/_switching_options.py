"""Private: validation of the state-switching planner's options, all in one place."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import finite_float, nonzero_float, positive_float
from ..profiles import Profile, get_profile

__all__ = ["OBJECTIVES", "SEQUENCES", "SwitchingOptions", "resolve_options"]

#: Phase sequences of the state-switching family (see docs/state_switching.md).
SEQUENCES = ("paper", "two_level", "four_phase", "three_phase")
#: Objectives of the optimised plans.
OBJECTIVES = ("energy", "peak", "time")


@dataclass(frozen=True)
class SwitchingOptions:
    """Validated options (see :func:`~chainedform.planners.state_switching.state_switching`).

    ``objective`` is resolved: ``None`` means equal phases of ``phase_duration``.
    ``switch_value`` is ``None`` except for the paper sequence (a float or ``"optimal"``).
    """

    sequence: str
    objective: str | None
    profile: Profile
    switch_value: float | str | None
    phase_duration: float | None
    total_duration: float | None
    max_input: tuple[float, float] | None
    max_abs_xi2: float | None

    @property
    def is_paper_default(self) -> bool:
        """The paper's five steps with equal phases and a fixed level (the vectorised path)."""
        return (
            self.sequence == "paper"
            and self.objective is None
            and isinstance(self.switch_value, float)
            and self.max_input is None
        )

    def meta(self) -> dict[str, Any]:
        """The options as plan metadata (only those that apply)."""
        out: dict[str, Any] = {"sequence": self.sequence, "objective": self.objective}
        out["profile"] = self.profile.name
        if self.switch_value is not None:
            out["switch_value_option"] = self.switch_value
        for key in ("phase_duration", "total_duration", "max_abs_xi2"):
            value = getattr(self, key)
            if value is not None:
                out[key] = value
        if self.max_input is not None:
            out["max_input"] = list(self.max_input)
        return out


def _max_input(value: Any) -> tuple[float, float]:
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        u = positive_float(value, "max_input")
        return (u, u)
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(
            f"max_input must be a pair (U1, U2) of positive numbers, got {type(value).__name__} "
            f"{value!r}"
        )
    if len(value) != 2:
        raise ValueError(f"max_input must be a pair (U1, U2), got {len(value)} numbers: {value!r}")
    return (
        positive_float(value[0], "max_input[0] (U1)"),
        positive_float(value[1], "max_input[1] (U2)"),
    )


def resolve_options(
    *,
    sequence: str,
    objective: str | None,
    profile: Profile | str,
    switch_value: float | str | None,
    phase_duration: float | None,
    total_duration: float | None,
    max_input: Any,
    max_abs_xi2: float | None,
) -> SwitchingOptions:
    """Check every option and their combinations; resolve the defaults.

    Raises
    ------
    ValueError, TypeError
        Naming the option, what is wrong and how to fix it.
    """
    if sequence not in SEQUENCES:
        raise ValueError(f"unknown sequence {sequence!r}; choose one of {', '.join(SEQUENCES)}")
    if objective is not None and objective not in OBJECTIVES:
        raise ValueError(
            f"unknown objective {objective!r}; choose one of {', '.join(OBJECTIVES)} (or None)"
        )
    prof = get_profile(profile)
    if phase_duration is not None:
        phase_duration = positive_float(phase_duration, "phase_duration")
    if total_duration is not None:
        total_duration = positive_float(total_duration, "total_duration")
    bounds = None if max_input is None else _max_input(max_input)
    if max_abs_xi2 is not None:
        max_abs_xi2 = positive_float(max_abs_xi2, "max_abs_xi2")
    if phase_duration is not None and total_duration is not None:
        raise ValueError(
            "give either phase_duration (equal phases) or total_duration (the time split is "
            "optimised), not both"
        )
    if objective is None:
        if total_duration is not None:
            objective = "energy"
        elif bounds is not None and phase_duration is None:
            objective = "time"
    if objective == "time":
        if bounds is None:
            raise ValueError(
                "objective='time' needs max_input=(U1, U2), the input bounds that limit the speed"
            )
        if total_duration is not None or phase_duration is not None:
            raise ValueError(
                "objective='time' chooses the durations itself; drop total_duration and "
                "phase_duration (or use objective='energy' with total_duration)"
            )
    elif objective in ("energy", "peak"):
        if total_duration is None:
            raise ValueError(
                f"objective={objective!r} needs total_duration=T (s); for equal phases give "
                "phase_duration without an objective"
            )
    elif phase_duration is None:
        phase_duration = 1.0
    if sequence == "paper":
        if switch_value is None:
            switch_value = 1.0
        elif isinstance(switch_value, str):
            if switch_value != "optimal":
                raise TypeError(
                    f"switch_value must be a real number (non-zero) or 'optimal', got "
                    f"{switch_value!r}"
                )
        else:
            switch_value = nonzero_float(switch_value, "switch_value")
        if max_abs_xi2 is not None and isinstance(switch_value, float):
            if abs(switch_value) > max_abs_xi2:
                from ..errors import InfeasibleError

                raise InfeasibleError(
                    f"switch_value={switch_value!r} violates max_abs_xi2={max_abs_xi2!r}; use "
                    f"|switch_value| <= {max_abs_xi2!r}, switch_value='optimal', or "
                    f"max_abs_xi2 >= {abs(switch_value)!r}"
                )
    elif switch_value is not None:
        raise ValueError(
            f"switch_value applies to sequence='paper' only; sequence={sequence!r} chooses its "
            "levels itself (drop switch_value)"
        )
    if total_duration is not None and not math.isfinite(total_duration):  # pragma: no cover
        raise ValueError("total_duration must be finite")
    if max_abs_xi2 is not None:
        finite_float(max_abs_xi2, "max_abs_xi2")
    return SwitchingOptions(
        sequence=sequence,
        objective=objective,
        profile=prof,
        switch_value=switch_value,
        phase_duration=phase_duration,
        total_duration=total_duration,
        max_input=bounds,
        max_abs_xi2=max_abs_xi2,
    )
