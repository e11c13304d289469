"""Private: the options of the state-switching planner, validated together, once.

The problem's own fields (``total_duration``, ``max_input``, ``max_abs_xi2``) are
validated by :class:`~chainedform.Problem`; here they are combined with the
method's options into a :class:`SwitchingOptions` that the planner trusts. The
rules are the truth table of ``docs/state_switching.md`` (tested by
``tests/test_switching_truth_table.py``):

* timing: ``total_duration`` and ``phase_duration`` exclude each other; without an
  objective, ``total_duration`` means ``"energy"``, ``max_input`` alone means
  ``"time"``, anything else equal phases of ``phase_duration`` (default 1 s);
  ``"time"`` needs ``max_input`` and no duration; ``"energy"``/``"peak"`` need
  ``total_duration``;
* levels: ``switch_value`` belongs to the paper's sequence (default 1, or
  ``"optimal"``); the other sequences choose their levels themselves. Free levels
  minimise the figure of the plan returned: ``J`` for an optimal time split, the
  energy of equal phases otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any

from .._validation import duration_float, magnitude_float
from ..problem import Problem
from ..profiles import PiecewiseProfile, Profile, get_profile

__all__ = ["SWITCHING_OBJECTIVES", "SWITCHING_SEQUENCES", "SwitchingOptions", "resolve_options"]

#: Phase sequences of the state-switching family (see docs/state_switching.md).
SWITCHING_SEQUENCES = ("paper", "two_level", "four_phase", "three_phase")
#: Objectives of the state-switching planner's time split.
SWITCHING_OBJECTIVES = ("energy", "peak", "time")


@dataclass(frozen=True)
class SwitchingOptions:
    """Validated options of one state-switching call.

    ``objective`` is resolved: ``None`` means equal phases of ``phase_duration``.
    ``switch_value`` is ``None`` except for the paper sequence (a float or
    ``"optimal"``). ``order`` is the chain's order ``k``; ``peak_coefficient`` and
    ``energy_coefficient`` are the profile's at that order.
    """

    sequence: str
    objective: str | None
    profile: Profile
    switch_value: float | str | None
    phase_duration: float | None
    total_duration: float | None
    max_input: tuple[float, float] | None
    max_abs_xi2: float | None
    order: int
    peak_coefficient: float
    energy_coefficient: float

    @cached_property
    def fixed_levels(self) -> bool:
        """Whether the levels are given: the paper's sequence with a numeric switch value."""
        return self.sequence == "paper" and isinstance(self.switch_value, float)

    @cached_property
    def is_paper_default(self) -> bool:
        """The paper's five steps with equal phases, a fixed level and no input bound."""
        return self.fixed_levels and self.objective is None and self.max_input is None

    def meta(self) -> dict[str, Any]:
        """The options as plan metadata (only those that apply): a fresh dictionary."""
        out = dict(self._meta_items)
        if self.max_input is not None:
            out["max_input"] = list(self.max_input)  # a list of its own for every plan
        return out

    @cached_property
    def _meta_items(self) -> dict[str, Any]:
        out: dict[str, Any] = {"sequence": self.sequence, "objective": self.objective}
        out["profile"] = self.profile.name
        if self.switch_value is not None:
            out["switch_value_option"] = self.switch_value
        for key in ("phase_duration", "total_duration", "max_abs_xi2"):
            value = getattr(self, key)
            if value is not None:
                out[key] = value
        if self.max_input is not None:
            out["max_input"] = None  # its place among the keys
        return out


def _profile_for(profile: Profile | str, order: int) -> Profile:
    prof = get_profile(profile)
    if not prof.supports(order):
        if isinstance(prof, PiecewiseProfile):
            prof.check_order(order)
        raise ValueError(
            f"profile {prof.name!r} does not support chain order {order}; use "
            "profile='min_energy', which exists for every order"
        )
    return prof


def _switch_value(switch_value: Any) -> float | str:
    if switch_value is None:
        return 1.0
    if isinstance(switch_value, str):
        if switch_value != "optimal":
            raise TypeError(
                f"switch_value must be a real number (non-zero) or 'optimal', got {switch_value!r}"
            )
        return switch_value
    return magnitude_float(switch_value, "switch_value")


def resolve_options(
    problem: Problem,
    *,
    sequence: str,
    objective: str | None,
    profile: Profile | str,
    switch_value: Any,
    phase_duration: Any,
) -> SwitchingOptions:
    """Check the method's options against each other and the problem; resolve the defaults.

    The result depends only on its arguments and is immutable, so it is remembered
    for hashable ones (planning repeats the same options).

    Raises
    ------
    ValueError, TypeError
        Naming the option, what is wrong and how to fix it.
    """
    order = problem.model.order
    if (
        sequence == "paper"
        and objective is None
        and switch_value is None
        and phase_duration is None
        and type(profile) is str
        and profile == "sinusoid"
        and problem.total_duration is None
        and problem.max_input is None
        and problem.max_abs_xi2 is None
    ):  # the paper's defaults, the common call: one dictionary lookup
        opts = _DEFAULTS.get(order)
        if opts is None:
            opts = _resolve("paper", None, "sinusoid", None, None, order, None, None, None)
            if len(_DEFAULTS) < 64:
                _DEFAULTS[order] = opts
        return opts
    args = (
        sequence,
        objective,
        profile,
        switch_value,
        phase_duration,
        order,
        problem.total_duration,
        problem.max_input,
        problem.max_abs_xi2,
    )
    try:
        return _remembered(*args)  # type: ignore[arg-type]
    except TypeError as exc:
        if "unhashable" not in str(exc):
            raise
        return _resolve(*args)


def _resolve(
    sequence: str,
    objective: str | None,
    profile: Profile | str,
    switch_value: Any,
    phase_duration: Any,
    order: int,
    total: float | None,
    bounds: tuple[float, float] | None,
    max_abs_xi2: float | None,
) -> SwitchingOptions:
    if sequence not in SWITCHING_SEQUENCES:
        raise ValueError(
            f"unknown sequence {sequence!r}; choose one of {', '.join(SWITCHING_SEQUENCES)}"
        )
    if objective is not None and objective not in SWITCHING_OBJECTIVES:
        raise ValueError(
            f"unknown objective {objective!r}; choose one of {', '.join(SWITCHING_OBJECTIVES)} "
            "(or None)"
        )
    prof = _profile_for(profile, order)
    if phase_duration is not None:
        phase_duration = duration_float(phase_duration, "phase_duration")
    if phase_duration is not None and total is not None:
        raise ValueError(
            "give either phase_duration (equal phases) or total_duration (the time split is "
            "optimised), not both"
        )
    if objective is None:
        if total is not None:
            objective = "energy"
        elif bounds is not None and phase_duration is None:
            objective = "time"
    if objective == "time":
        if bounds is None:
            raise ValueError(
                "objective='time' needs max_input=(U1, U2), the input bounds that limit the speed"
            )
        if total is not None or phase_duration is not None:
            raise ValueError(
                "objective='time' chooses the durations itself; drop total_duration and "
                "phase_duration (or use objective='energy' with total_duration)"
            )
    elif objective in ("energy", "peak"):
        if total is None:
            raise ValueError(
                f"objective={objective!r} needs total_duration=T (s); for equal phases give "
                "phase_duration without an objective"
            )
    elif phase_duration is None:
        phase_duration = 1.0
    if sequence == "paper":
        switch_value = _switch_value(switch_value)
    elif switch_value is not None:
        raise ValueError(
            f"switch_value applies to sequence='paper' only; sequence={sequence!r} chooses its "
            "levels itself (drop switch_value)"
        )
    peak, energy = prof.peak_coefficient_at(order), prof.energy_coefficient_at(order)
    return SwitchingOptions(
        sequence=sequence,
        objective=objective,
        profile=prof,
        switch_value=switch_value,
        phase_duration=phase_duration,
        total_duration=total,
        max_input=bounds,
        max_abs_xi2=max_abs_xi2,
        order=order,
        peak_coefficient=peak,
        energy_coefficient=energy,
    )


# typed: True and 1, or 1 and 1.0, are different options (a bool is refused)
_remembered = lru_cache(maxsize=256, typed=True)(_resolve)
#: The resolved paper defaults, by chain order.
_DEFAULTS: dict[int, SwitchingOptions] = {}
